#pragma once
// Derived numbers of spec section 1, printed by `shearcell info`. They tell a user
// whether a scene is in the hard-sphere, quasistatic and overdamped regime.
#include "shearcell/core/material.hpp"

namespace shearcell {

struct DerivedNumbers {
    double collision_time;          // t_c = pi / sqrt(2k/m), s (spec section 1)
    double collision_time_damped;   // pi / sqrt(2k/m - (b/2m)^2), s: contact duration with drag
    double restitution;             // exp(-(b/2m) t_c,damped): binary restitution under drag
    double steps_per_collision;     // t_c / dt
    double drag_time;               // m / b, s (inf when b = 0)
    double gravity_overlap;         // m g / (k d), dimensionless
    double pressure_overlap;        // P d^2 / (k d) = P d / k, dimensionless (P = 0: 0)
    double inertial_number;         // A omega d sqrt(rho / P) (P or A = 0: 0)
    double stability_limit_dt;      // 2 / omega_max for a pair, omega_max = sqrt(2k/m), s
};

struct ShearParameters {
    double pressure = 0.0;   // Pa
    double amplitude = 0.0;  // rad
    double omega = 0.0;      // rad/s
};

[[nodiscard]] DerivedNumbers derive(const Material& mat, double gravity, double dt,
                                    const ShearParameters& shear);

}  // namespace shearcell
