#include "shearcell/integrate/overdamped.hpp"

#include <cmath>

namespace shearcell {

KickResult overdamped_rates(Grains& g, const StepParams& p) {
    const BodyForces body = p.body;
    double drag_p = 0.0, fluid_p = 0.0, driven_p = 0.0, check = 0.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        const Role r = g.role[static_cast<std::size_t>(i)];
        if (r == Role::driven) driven_p -= g.f.col(i).dot(g.v.col(i));
        if (r != Role::free) continue;
        const double ux = body.fluid_vx(g.x(1, i));
        const Vec3d rel = body.balance_velocity(g.f.col(i).data());
        g.v.col(i) = Eigen::Vector3d(rel.x + ux, rel.y, rel.z);
        g.a.col(i).setZero();
        drag_p += body.dissipation(rel);
        fluid_p += body.fluid_power(rel, ux);
        check += rel.x + rel.y + rel.z;
    }
    return {0.0, drag_p, fluid_p, driven_p, std::isfinite(check)};
}

}  // namespace shearcell
