#include "shearcell/core/derived.hpp"

#include "shearcell/core/contact_model.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace shearcell {

DerivedNumbers derive(const Material& mat, double gravity, double dt, const ShearParameters& shear) {
    const double m = mat.mass, k = scale_stiffness(mat), d = mat.diameter, b = mat.drag;
    // Relative coordinate of a binary contact: m r'' = -2k (r - d) - b r', so
    // omega0^2 = 2k/m and the damping rate of the amplitude is b / (2m).
    const double omega0 = std::sqrt(2.0 * k / m);
    const double gamma = b / (2.0 * m);
    DerivedNumbers out{};
    out.collision_time = std::numbers::pi / omega0;
    const double wd2 = omega0 * omega0 - gamma * gamma;
    out.collision_time_damped = wd2 > 0.0 ? std::numbers::pi / std::sqrt(wd2) : std::numeric_limits<double>::infinity();
    out.restitution = wd2 > 0.0 ? std::exp(-gamma * out.collision_time_damped) : 0.0;
    out.steps_per_collision = out.collision_time / dt;
    out.drag_time = b > 0.0 ? m / b : std::numeric_limits<double>::infinity();
    out.gravity_overlap = m * gravity / (k * d);
    out.pressure_overlap = shear.pressure * d * d / (k * d);
    const double rho = m / (std::numbers::pi * d * d * d / 6.0);
    out.inertial_number = shear.pressure > 0.0 ? shear.amplitude * shear.omega * d * std::sqrt(rho / shear.pressure) : 0.0;
    out.stability_limit_dt = 2.0 / omega0;
    return out;
}

}  // namespace shearcell
