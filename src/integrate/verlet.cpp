#include "shearcell/integrate/verlet.hpp"

#include <cmath>

namespace shearcell {

DriftResult drift(Grains& g, Eigen::Matrix3Xd& since_build, const Box& box, const StepParams& p) {
    const double dt = p.dt, half_dt2 = 0.5 * p.dt * p.dt;
    const double ly = box.length().y();
    const auto n = static_cast<std::size_t>(g.cols());
    double* x = g.x.data();
    const double* v = g.v.data();
    const double* a = g.a.data();
    double* s = since_build.data();
    double max2 = 0.0, sum_y = 0.0, check = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const Role r = g.role[i];
        if (r == Role::fixed) continue;
        double d2 = 0.0;
        for (std::size_t c = 3 * i; c < 3 * i + 3; ++c) {
            const double dx = r == Role::free ? v[c] * dt + a[c] * half_dt2 : v[c] * dt;
            x[c] += dx;
            s[c] += dx;
            d2 += s[c] * s[c];
            check += x[c];
        }
        max2 = d2 > max2 ? d2 : max2;
        if (r == Role::free) sum_y += x[3 * i + 1] + g.image(1, static_cast<Eigen::Index>(i)) * ly;
    }
    return {max2, p.mass * p.gravity * sum_y, std::isfinite(check)};
}

namespace {

// One template per combination of terms, so a scene without drag or without an
// affine fluid pays nothing for them inside the loop.
template <bool Drag, bool Affine, bool Update>
KickResult kick_impl(Grains& g, const StepParams& p) {
    const double m = p.mass, b = p.drag, dt = p.dt, inv_m = 1.0 / m;
    const double denom = 1.0 / (1.0 + b * dt / (2.0 * m));
    const double gy = -p.gravity;  // gravity acceleration along y
    const double rate = p.fluid.shear_rate, y_ref = p.fluid.y_ref;
    const auto n = static_cast<std::size_t>(g.cols());
    const double* x = g.x.data();
    const double* f = g.f.data();
    double* v = g.v.data();
    double* a = g.a.data();
    double v2 = 0.0, drag_p = 0.0, fluid_p = 0.0, driven_p = 0.0, check = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const Role r = g.role[i];
        if (r != Role::free) {
            if (r == Role::driven)
                driven_p -= f[3 * i] * v[3 * i] + f[3 * i + 1] * v[3 * i + 1] + f[3 * i + 2] * v[3 * i + 2];
            continue;
        }
        const double ux = Affine ? rate * (x[3 * i + 1] - y_ref) : 0.0;
        const double u[3] = {ux, 0.0, 0.0};
        const double grav[3] = {0.0, gy, 0.0};
        for (std::size_t c = 0; c < 3; ++c) {
            const std::size_t k = 3 * i + c;
            const double fa = f[k] * inv_m + grav[c];  // contact + gravity acceleration
            if constexpr (Update) {
                const double num = v[k] + 0.5 * dt * (a[k] + fa + (Drag ? b * u[c] * inv_m : 0.0));
                v[k] = Drag ? num * denom : num;
            }
            const double rel = v[k] - u[c];
            a[k] = Drag ? fa - b * rel * inv_m : fa;
            v2 += v[k] * v[k];
            check += v[k];
            if constexpr (Drag) {
                drag_p += b * rel * rel;
                if constexpr (Affine) fluid_p -= b * rel * u[c];
            }
        }
    }
    return {0.5 * m * v2, drag_p, fluid_p, driven_p, std::isfinite(check)};
}

template <bool Update>
KickResult dispatch(Grains& g, const StepParams& p) {
    const bool drag = p.drag != 0.0;
    const bool affine = p.fluid.model == FluidModel::affine && p.fluid.shear_rate != 0.0;
    if (drag && affine) return kick_impl<true, true, Update>(g, p);
    if (drag) return kick_impl<true, false, Update>(g, p);
    return kick_impl<false, false, Update>(g, p);  // without drag the fluid does nothing
}

}  // namespace

KickResult kick(Grains& g, const StepParams& p) { return dispatch<true>(g, p); }
KickResult initial_acceleration(Grains& g, const StepParams& p) { return dispatch<false>(g, p); }

}  // namespace shearcell
