#include "shearcell/integrate/overdamped.hpp"

#include <cmath>

namespace shearcell {

KickResult overdamped_rates(Grains& g, const StepParams& p) {
    const double b = p.drag, inv_b = 1.0 / p.drag, weight = p.mass * p.gravity;
    const bool affine = p.fluid.model == FluidModel::affine;
    double drag_p = 0.0, fluid_p = 0.0, driven_p = 0.0, check = 0.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        const Role r = g.role[static_cast<std::size_t>(i)];
        if (r == Role::driven) driven_p -= g.f.col(i).dot(g.v.col(i));
        if (r != Role::free) continue;
        const double ux = affine ? p.fluid.shear_rate * (g.x(1, i) - p.fluid.y_ref) : 0.0;
        const Eigen::Vector3d rel(g.f(0, i) * inv_b, (g.f(1, i) - weight) * inv_b, g.f(2, i) * inv_b);
        g.v.col(i) = rel + Eigen::Vector3d(ux, 0.0, 0.0);
        g.a.col(i).setZero();
        drag_p += b * rel.squaredNorm();
        fluid_p -= b * rel.x() * ux;
        check += rel.sum();
    }
    return {0.0, drag_p, fluid_p, driven_p, std::isfinite(check)};
}

}  // namespace shearcell
