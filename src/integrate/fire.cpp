#include "shearcell/integrate/fire.hpp"

#include "shearcell/core/contact_pass.hpp"

#include <algorithm>
#include <cmath>

namespace shearcell {

FireResult fire_minimize(Grains& g, const Box& box, const ContactModel& law, VerletList& nl,
                         const FireSettings& s) {
    constexpr double alpha0 = 0.1, f_inc = 1.1, f_dec = 0.5, f_alpha = 0.99;
    constexpr int n_min = 5;
    double dt = s.dt_start, alpha = alpha0;
    int since_negative = 0;
    const auto n = g.cols();
    nl.build(g, box);
    for (Eigen::Index i = 0; i < n; ++i) g.v.col(i).setZero();

    FireResult res{0, 0.0, 0.0, false};
    ContactBuffers buffers;
    for (res.iterations = 0; res.iterations < s.max_iterations; ++res.iterations) {
        const ContactStats st = contact_pass(law, nl, g.x, g.f, buffers, s.threads);
        double power = 0.0, vnorm2 = 0.0, fnorm2 = 0.0, fmax2 = 0.0;
        for (Eigen::Index i = 0; i < n; ++i) {
            if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
            power += g.f.col(i).dot(g.v.col(i));
            vnorm2 += g.v.col(i).squaredNorm();
            const double f2 = g.f.col(i).squaredNorm();
            fnorm2 += f2;
            fmax2 = std::max(fmax2, f2);
        }
        res.max_overlap = st.max_overlap;
        res.max_force = std::sqrt(fmax2);
        if (st.max_overlap < s.overlap_tolerance || res.max_force < s.force_tolerance) {
            res.converged = true;
            break;
        }
        // FIRE mixing: steer the velocity towards the force, and restart on uphill motion.
        const double mix = fnorm2 > 0.0 ? alpha * std::sqrt(vnorm2 / fnorm2) : 0.0;
        if (power > 0.0) {
            if (++since_negative > n_min) {
                dt = std::min(dt * f_inc, s.dt_max);
                alpha *= f_alpha;
            }
        } else {
            since_negative = 0;
            dt *= f_dec;
            alpha = alpha0;
        }
        double max_disp2 = 0.0;
        Eigen::Matrix3Xd& since = nl.displacement();
        for (Eigen::Index i = 0; i < n; ++i) {
            if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
            if (power > 0.0)
                g.v.col(i) = (1.0 - alpha) * g.v.col(i) + mix * g.f.col(i);
            else
                g.v.col(i).setZero();
            g.v.col(i) += dt * g.f.col(i) / s.mass;  // semi-implicit Euler
            Eigen::Vector3d dx = dt * g.v.col(i);
            const double len = dx.norm();
            if (len > s.max_step) dx *= s.max_step / len;
            g.x.col(i) += dx;
            since.col(i) += dx;
            max_disp2 = std::max(max_disp2, since.col(i).squaredNorm());
        }
        if (nl.needs_rebuild(max_disp2)) nl.build(g, box);
    }
    for (Eigen::Index i = 0; i < n; ++i) g.v.col(i).setZero();
    return res;
}

}  // namespace shearcell
