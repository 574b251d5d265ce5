#pragma once
// Prescribed motion of the driven grains (the shear cell's moving walls). With a
// Drive, the engine does not move driven grains itself: once per step, after the
// drift of the free grains, it calls place() with the step-end time t_{n+1}, and
// the drive sets the exact position and velocity of every driven grain. The
// velocities feed the energy ledger (work of the driven grains). One virtual
// call per step; nothing per grain is virtual.
#include "shearcell/core/grains.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace shearcell {

// What a drive's own flat walls did at one step end (see Drive::add_forces).
struct DriveForces {
    double energy = 0.0;       // J, their spring energy
    double power = 0.0;        // W, sum F . u: the power the moving walls deliver to the grains
    double max_overlap = 0.0;  // largest overlap with a wall, in d
    std::int64_t grain = -1;   // id of the grain with that overlap (-1: none)

    // Sums of disjoint sets of grains, in order (the first grain keeps a tie).
    DriveForces& operator+=(const DriveForces& o) {
        energy += o.energy;
        power += o.power;
        if (o.max_overlap > max_overlap) {
            max_overlap = o.max_overlap;
            grain = o.grain;
        }
        return *this;
    }
};

// The drive's own degrees of freedom at one instant, for the whole-system
// implicit integrator (integrate/grain_system.hpp), which integrates them with
// the grains. q[0] moves the driven grains (the shear cell's bottom wall: its
// coordinate s, m); q[1] is its rate for a wall with inertia (m/s).
struct DriveDofs {
    std::array<double, 2> q{};
    std::array<double, 2> rate{};  // dq/dt
};

// The rates of those degrees of freedom at (t, q) under Q_c = sum_j F_j . dx_j/dq0
// (N), the generalized contact force of the grains on the driven grains, and the
// derivatives the Newton iteration needs. The law must be linear in Q_c
// (d_force does not depend on it).
struct DofRates {
    std::array<double, 2> rate{};                // dq/dt
    std::array<double, 2> d_force{};             // d rate_m / d Q_c
    std::array<std::array<double, 2>, 2> d_q{};  // d rate_m / d q_l at fixed Q_c
};

class Drive {
public:
    virtual ~Drive() = default;

    // The threads a drive's per-grain passes may use (the engine's count, set
    // by the engine); results must not depend on it (core/threads.hpp).
    void set_threads(int threads) { threads_ = threads; }
    [[nodiscard]] int threads() const { return threads_; }
    // Sets x (m) and v (m/s) of every driven grain of g for the step end t (s).
    // Grains are reordered by the engine: a drive finds them by Grains::id. At
    // the call, free grains are at x_{n+1} and still carry v_n and a_n, so
    // x_n = x_{n+1} - v_n dt - a_n dt^2 / 2 (dt in s; 0 for the placement at the
    // start, before the first list build, when `nl` is empty). `nl` is the
    // current Verlet list: a drive with a load law finds the wall's contacts in it.
    virtual void place(double t, double dt, Grains& g, const VerletList& nl) = 0;
    // place(), and the positions the grains of `driven` (the driven grains'
    // indices, ascending) had before it into before.col(i): what the engine
    // calls each step. The default copies them first; a drive that places its
    // grains in a pass of its own may do both in that pass.
    virtual void place_recording(double t, double dt, Grains& g, const VerletList& nl,
                                 const std::vector<std::size_t>& driven, Eigen::Matrix3Xd& before) {
        (void)blocked_members<int>(driven, g.size(), threads_, [&](std::size_t k, int&) {
            before.col(static_cast<Eigen::Index>(k)) = g.x.col(static_cast<Eigen::Index>(k));
        });
        place(t, dt, g, nl);
    }

    // What the grain with this id is, for messages ("left sidewall", ...).
    // The default names its role.
    [[nodiscard]] virtual std::string grain_label(std::int64_t id, Role role) const {
        (void)id;
        return role_name(role);
    }

    // The affine fluid's shear rate (1/s) at time t (s), for a scene whose fluid
    // follows the drive's walls (the shear cell: theta_dot / cos^2 theta). The
    // engine asks only when the scene's fluid model is affine.
    [[nodiscard]] virtual double fluid_shear_rate(double t) const {
        (void)t;
        return 0.0;
    }

    // Adds to f (N) the forces that walls of the drive other than its grains
    // (the shear cell's backstop planes) exert on the free grains at the step
    // end t (s), after the pair loop. The default has none. `nl`, when given,
    // is the Verlet list the step has just checked: every grain is within
    // skin / 2 of where it stood at its last build (Engine::step), so a drive
    // may keep the grains near its walls from one build to the next.
    virtual DriveForces add_forces(double t, const Grains& g, Eigen::Matrix3Xd& f, const VerletList* nl) {
        (void)t, (void)g, (void)f, (void)nl;
        return {};
    }

    // ---- For the whole-system implicit integrator (cvode-bdf) -----------------
    // There, the engine does not call place(): the grain system asks for the
    // driven grains at any trial time and state, and the drive's own degrees of
    // freedom become states of the system.

    // How many degrees of freedom the drive integrates with the grains (0, 1 or
    // 2). With none, its grains are known functions of time.
    [[nodiscard]] virtual int dofs() const { return 0; }
    // Their values now (the last place() or adopt()).
    [[nodiscard]] virtual DriveDofs dof_state() const { return {}; }
    // For each index i in `driven` (g's order; g supplies ids and roles only):
    // x.col(i), the position (m) at (t, q); u.col(i), the velocity (m/s) with q
    // held fixed; e.col(i) = dx/dq0 (1). The grain's velocity is u + e dq0/dt.
    // A drive without dofs may still give e: the direction along which it
    // reports the grains' push, Q_c = sum_j F_j . e_j (adopt's `force`).
    virtual void driven_kinematics(double t, const DriveDofs& q, const Grains& g, std::span<const Eigen::Index> driven,
                                   Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& u, Eigen::Matrix3Xd& e) const = 0;
    // Whether the force on driven grain `id` enters Q_c (default: every grain
    // that moves with q0). A drive may move grains with q0 (e != 0) whose
    // forces its law leaves out: they are then part of the kinematics and the
    // Jacobian's coupling, not of Q_c.
    [[nodiscard]] virtual bool loads(std::int64_t id) const {
        (void)id;
        return true;
    }
    // dq/dt at (t, q) under the generalized contact force `force` (N).
    [[nodiscard]] virtual DofRates dof_rates(double t, const DriveDofs& q, double force) const {
        (void)t, (void)q, (void)force;
        return {};
    }
    // add_forces() with the drive in the trial state q (at t, with q.rate set),
    // for the right-hand side: the same forces and power, without recording
    // anything in the drive.
    virtual DriveForces add_forces_at(double t, const DriveDofs& q, const Grains& g, Eigen::Matrix3Xd& f) {
        (void)t, (void)q, (void)g, (void)f;
        return {};
    }
    // The integrator's state at the step end t: the drive takes q as its own
    // (what state queries report from now on), with `force` = Q_c at t and g
    // the grains at t (positions placed).
    virtual void adopt(double t, const DriveDofs& q, double force, const Grains& g) {
        (void)t, (void)q, (void)force, (void)g;
    }
    // Changes whenever the drive's law changes (a new load, a new shear, a wall
    // restart): the implicit integrator restarts its history there.
    [[nodiscard]] virtual std::uint64_t epoch() const { return 0; }

private:
    int threads_ = 1;
};

}  // namespace shearcell
