#pragma once
// Overdamped grain dynamics (the m -> 0 limit of spec eq. 2):
//   b (dx/dt - u(x)) = F_c(x) - m g ŷ,   so   dx/dt = u(x) + (F_c(x) - m g ŷ) / b
// with b the drag constant (kg/s), u the fluid velocity. There is no kinetic
// energy; the drag dissipates b |dx/dt - u|^2 = |F_c - m g ŷ|^2 / b.
//
// The explicit method is forward Euler, x_{n+1} = x_n + dt dx/dt(x_n): the
// engine's drift() with a = 0 and v = dx/dt. Linearized, x' = -(1/b) K x with K
// the stiffness matrix (grain_system.hpp), so Euler is stable for
// dt < 2 b / lambda_max(K). Gershgorin with |K_ij| = k per contact gives
// lambda_max <= 2 k z_max (z_max: the most contacts of a grain), hence the
// sufficient bound dt < b / (k z_max); for a pair (lambda_max = 2k) it is exact.
// The implicit alternative is ImplicitIntegrator with Dynamics::overdamped.
#include "shearcell/core/grains.hpp"
#include "shearcell/integrate/verlet.hpp"

namespace shearcell {

// Sets v = dx/dt of every free grain from the contact forces g.f at the
// current positions, and a = 0 (so drift() is a forward-Euler step). Returns the
// drag, fluid and driven powers at this state (kinetic = 0). p.drag must be > 0.
KickResult overdamped_rates(Grains& g, const StepParams& p);

// s: the forward-Euler stability bound b / (k z_max) (sufficient; exact for a
// pair, z_max = 1). b in kg/s, k in N/m.
[[nodiscard]] inline double euler_stable_dt(double drag, double stiffness, double z_max) {
    return drag / (stiffness * (z_max > 1.0 ? z_max : 1.0));
}

}  // namespace shearcell
