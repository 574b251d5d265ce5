#pragma once
// The bottom-wall load law integrated by SUNDIALS CVODE: BDF (variable order 1–5,
// variable step), Newton iterations with a dense 1x1 (overdamped) or 2x2
// (inertial) linear solver and the analytic Jacobian
//   overdamped:  ∂(ds/dt)/∂s = (dQ/ds) / b_w
//   inertial:    [[0, 1], [(dQ/ds) / m_b, −b_w / m_b]]  for y = (s, ds/dt)
// BDF is A(α)-stable, so the step follows the accuracy the tolerances ask for, not
// the stiff rate K/b_w. The stop time of each advance is its t1, so CVODE never
// steps past the grain step whose positions define the load.
// SUNDIALS types stay out of this header: the class lives in cvode_wall.cpp.
#include "shearcell/wall/wall_integrator.hpp"

#include <memory>

namespace shearcell {

[[nodiscard]] std::unique_ptr<WallIntegrator> make_cvode_wall(const WallSettings& settings,
                                                              double t0, WallState initial);

}  // namespace shearcell
