#pragma once
// Modified velocity-Verlet (spec section 1), with the linear drag implicit
// (trapezoidal) so it is stable for any b dt / m:
//   x_{n+1} = x_n + v_n dt + (1/2) a_n dt^2
//   v_{n+1} = [v_n + (dt/2)(a_n + (F_c(x_{n+1}) - m g ŷ + b u_{n+1}) / m)] / (1 + b dt / (2m))
//   a_{n+1} = (F_c(x_{n+1}) - m g ŷ - b (v_{n+1} - u_{n+1})) / m
// u is the fluid velocity at the grain. With b = g = 0 this is velocity-Verlet.
// The step is split into drift (positions) and kick (velocities); the engine
// computes the contact forces in between.
//
// Driven grains move with their own (prescribed) velocity, x += v dt, unless a
// Drive places them (StepParams::move_driven = false); fixed grains never move.
// Only free grains are integrated.
#include "shearcell/core/body_forces.hpp"
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/core/material.hpp"

namespace shearcell {

// How the drag enters the velocity update. `trapezoidal` is the modified
// scheme above (stable for any b dt / m). `explicit_half_step` is plain
// velocity-Verlet with the drag evaluated at the half-step velocity, as a
// general-purpose MD code applies a viscous force (LAMMPS fix viscous):
//   v_{n+1/2} = v_n + a_n dt/2,  a_{n+1} = (F_c(x_{n+1}) - m g y - b (v_{n+1/2} - u_{n+1})) / m,
//   v_{n+1} = v_{n+1/2} + a_{n+1} dt/2
// It is first order in the drag; the validation harness compares the two.
enum class DragScheme { trapezoidal, explicit_half_step };

struct StepParams {
    double dt;        // s
    BodyForces body;  // drag and gravity (a zero b or g: the term is not built)
    bool move_driven = true;  // false when a Drive places the driven grains (core/drive.hpp)
    DragScheme drag_scheme = DragScheme::trapezoidal;
    int threads = 1;  // of drift() and kick(); every count gives the same bits (verlet.cpp)
};

struct DriftResult {
    double max_displacement2;  // m^2, largest |displacement since last build|^2 of mobile grains
    double gravity_energy;     // J, sum m g y_unwrapped over free grains
    bool finite;               // false if any position became NaN/inf
};

// x_{n+1}; adds each grain's move to `since_build`.
DriftResult drift(Grains& g, Eigen::Matrix3Xd& since_build, const Box& box, const StepParams& p);

struct KickResult {
    double kinetic;        // J at step end
    double drag_power;     // W, sum b |v - u|^2 at step end (dissipation rate)
    double fluid_power;    // W, sum -b (v - u)·u at step end
    double driven_power;   // W, sum -F_j · v_j over driven grains (power they deliver)
    bool finite;           // false if any velocity became NaN/inf
};

// J: sum m g y over free grains, y unwrapped (what drift() returns each step).
[[nodiscard]] double gravity_energy(const Grains& g, const Box& box, const StepParams& p);

// v_{n+1} and a_{n+1} from the contact forces g.f at x_{n+1}.
KickResult kick(Grains& g, const StepParams& p);

// Accelerations and step-end powers at the current state (no velocity update):
// used to start a run, a_0 = (F_c(x_0) - m g ŷ - b (v_0 - u_0)) / m.
KickResult initial_acceleration(Grains& g, const StepParams& p);

}  // namespace shearcell
