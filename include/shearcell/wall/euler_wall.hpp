#pragma once
// The `explicit-euler` wall integrator: one forward-Euler step per advance,
//   s_{n+1} = s_n + dt f_s(s_n, v_n, t_n),   v_{n+1} = v_n + dt f_v(s_n, v_n, t_n)
// with f the load law (wall_integrator.hpp). It exists to show why the wall needs
// CVODE: against a bed of stiffness K the overdamped error is multiplied by
// (1 − dt K/b_w) per step, so at the paper's dt (dt K/b_w ≈ 13–20) it grows ~10x a
// step and the wall leaves its admissible range within a few steps, which is
// reported as a BlowUpError.
#include "shearcell/wall/wall_integrator.hpp"

#include <memory>

namespace shearcell {

[[nodiscard]] std::unique_ptr<WallIntegrator> make_explicit_euler_wall(const WallSettings& settings,
                                                                       double t0, WallState initial);

}  // namespace shearcell
