#pragma once
// Which equations of motion a scene integrates, and with which method.
//   inertial:   m dv/dt = F_c(x) - b (v - u(x)) - m g ŷ,  dx/dt = v     (spec eq. 2)
//   overdamped: b (dx/dt - u(x)) = F_c(x) - m g ŷ                       (the m -> 0 limit)
// u is the fluid velocity at the grain. Methods:
//   verlet:    explicit fixed steps: modified velocity-Verlet (inertial) or
//              forward Euler (overdamped, stable for dt < 2 b / lambda_max(K),
//              lambda_max <= 2 k z_max; a pair: dt < b / k)
//   cvode_bdf: SUNDIALS CVODE, BDF orders 1-5 with Newton iterations on a sparse
//              analytic Jacobian solved by KLU (integrate/implicit_integrator.hpp)
#include <string_view>

namespace shearcell {

enum class Dynamics { inertial, overdamped };
enum class IntegratorMethod { verlet, cvode_bdf };

[[nodiscard]] constexpr std::string_view to_string(Dynamics d) {
    return d == Dynamics::inertial ? "inertial" : "overdamped";
}
[[nodiscard]] constexpr std::string_view to_string(IntegratorMethod m) {
    return m == IntegratorMethod::verlet ? "verlet" : "cvode-bdf";
}

// CVODE's error control: weighted RMS of the local error <= 1 with weight
// 1 / (rtol |y_i| + atol_i). atol is given in d for positions; the velocity and
// energy components use the same number in their own units (see ImplicitIntegrator).
struct ImplicitTolerances {
    double rtol = 1e-6;     // 1
    double atol = 1e-8;     // d
    long max_steps = 100000;  // CVODE internal steps allowed per engine step
};

}  // namespace shearcell
