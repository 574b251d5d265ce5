#pragma once
// The one-body terms of the equations of motion (spec section 1), written once:
// Stokes drag against the background fluid and gravity, on a free grain at
// height y moving with velocity v,
//   F_body(y, v) = -b (v - u(y)) - m g ŷ,
//   u(y) = rate (y - y_ref) x̂ (affine fluid) or 0 (still fluid),
// with the derivatives ∂F/∂v = -b I and ∂F_x/∂y = b rate. Over m it is the
// acceleration a = F_c/m - g ŷ - (b/m)(v - u) of inertial grains; balanced
// against the contact force F_c it is the velocity of overdamped grains,
// v = u + (F_c - m g ŷ)/b. Per grain the drag dissipates b |v - u|^2 and the
// fluid does the work -b (v - u)·u (the energy ledger's drag terms).
//
// Velocity-Verlet's kick (integrate/verlet.cpp), overdamped stepping
// (integrate/overdamped.cpp) and the implicit GrainSystem's right-hand side and
// Jacobian (integrate/grain_system.cpp) take the terms from here. The functions
// are per grain and inline, so the kick stays one pass; copy the struct into a
// local before a loop so its constants are hoisted.
#include "shearcell/core/material.hpp"

namespace shearcell {

struct Vec3d {
    double x, y, z;
};

struct BodyForces {
    double mass;     // kg
    double drag;     // kg/s, b (0: no drag term)
    double gravity;  // m/s^2 along -y (0: no gravity term)
    Fluid fluid;     // a drive writes its rate into fluid.shear_rate

    [[nodiscard]] bool affine() const { return fluid.model == FluidModel::affine; }
    [[nodiscard]] double weight() const { return mass * gravity; }     // N, m g
    [[nodiscard]] double drag_rate() const { return drag * (1.0 / mass); }  // 1/s, b/m = -∂a/∂v
    // m/s: the fluid's velocity (along x) at height y, and ∂u_x/∂y (1/s).
    [[nodiscard]] double fluid_vx(double y) const { return affine() ? fluid.shear_rate * (y - fluid.y_ref) : 0.0; }
    [[nodiscard]] double fluid_gradient() const { return affine() ? fluid.shear_rate : 0.0; }

    [[nodiscard]] double inverse_mass() const { return 1.0 / mass; }  // 1/kg

    // m/s^2: F_c/m - g ŷ, the acceleration without the drag (f: the contact
    // force, N; inv_m = inverse_mass()). Gravity = false drops the term at
    // compile time (g = 0). The per-grain functions take 1/m and b/m from
    // their caller: a loop over grains that skips some computes them once
    // (GCC does not move a division out of a branch of a loop, since under
    // -ftrapping-math it could trap).
    template <bool Gravity = true>
    [[nodiscard]] Vec3d free_acceleration(const double* f, double inv_m) const {
        return {f[0] * inv_m, f[1] * inv_m + (Gravity ? -gravity : 0.0), f[2] * inv_m};
    }
    // m/s^2: fa - (b/m)(v - u), the drag added at velocity v, fluid u_x (bm = drag_rate()).
    [[nodiscard]] static Vec3d with_drag(const Vec3d& fa, const double* v, double u_x, double bm) {
        return {fa.x - bm * (v[0] - u_x), fa.y - bm * v[1], fa.z - bm * v[2]};
    }

    // m/s: the overdamped grain's velocity relative to the fluid, where the drag
    // balances the contact force f (N): (f - m g ŷ)/b. Its velocity is this + u.
    [[nodiscard]] Vec3d balance_velocity(const double* f) const {
        const double inv_b = 1.0 / drag;
        return {f[0] * inv_b, (f[1] - weight()) * inv_b, f[2] * inv_b};
    }

    // W, per grain, from the velocity relative to the fluid r = v - u: the
    // drag's dissipation b |r|^2 and the fluid's power -b r·u.
    [[nodiscard]] double dissipation(const Vec3d& r) const { return drag * (r.x * r.x + r.y * r.y + r.z * r.z); }
    [[nodiscard]] double fluid_power(const Vec3d& r, double u_x) const { return -drag * r.x * u_x; }

    // J: the potential energy of grains whose unwrapped heights sum to sum_y.
    [[nodiscard]] double potential(double sum_y) const { return weight() * sum_y; }
};

}  // namespace shearcell
