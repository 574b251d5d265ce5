#include "shearcell/core/auto_dt.hpp"

#include "shearcell/core/contact_model.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace shearcell {

namespace {

// A touching pair with at least one mobile grain, and its stiffness block
// normal [n n^T + ratio (I - n n^T)] (contact/contact_law.hpp).
struct Contact {
    std::uint32_t i, j;  // grain indices
    bool mobile_i, mobile_j;
    Eigen::Vector3d n;   // unit, from j to i
    double normal, ratio;
};

}  // namespace

NetworkFrequency network_frequency(const Engine& engine) {
    const Grains& g = engine.grains();
    const VerletList& nl = engine.neighbors();
    const Material& mat = engine.scene().material;
    const ContactModel law = make_contact_model(mat);
    const double d = mat.diameter;
    NetworkFrequency out;
    out.omega_0 = std::sqrt(2.0 * scale_stiffness(law) / mat.mass);

    std::vector<Contact> contacts;
    double overlap_sum = 0.0;
    const auto mobile = [&](std::size_t i) { return g.role[i] == Role::free; };
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::uint32_t j = nl.neighbors()[k];
            if (!mobile(i) && !mobile(j)) continue;
            const Eigen::Vector3d r = engine.box().min_image(
                Eigen::Vector3d(g.x.col(static_cast<Eigen::Index>(i)) - g.x.col(static_cast<Eigen::Index>(j))));
            const double dist = r.norm();
            if (dist >= d || dist <= 0.0) continue;
            const PairStiffness ks = with_law(law, [&](const auto& l) { return l.stiffness(dist); });
            contacts.push_back({static_cast<std::uint32_t>(i), j, mobile(i), mobile(j), r / dist, ks.normal, ks.ratio});
            overlap_sum += 1.0 - dist / d;
        }
    out.contacts = contacts.size();
    if (contacts.empty()) return out;
    out.mean_overlap = overlap_sum / static_cast<double>(contacts.size());

    // Power iteration on M^-1 K over the mobile grains (u = 0 on the others),
    // from a fixed start vector, so the figure is the same on every run.
    const auto n = static_cast<Eigen::Index>(g.size());
    Eigen::Matrix3Xd u(3, n), ku(3, n);
    for (Eigen::Index i = 0; i < n; ++i)
        u.col(i) = mobile(static_cast<std::size_t>(i))
                       ? Eigen::Vector3d(std::sin(1.3 * static_cast<double>(i) + 0.1),
                                         std::cos(0.7 * static_cast<double>(i) + 0.2),
                                         std::sin(0.37 * static_cast<double>(i) + 0.3))
                       : Eigen::Vector3d::Zero();
    u /= u.norm();
    double lambda = 0.0;
    for (int it = 1; it <= 500; ++it) {
        ku.setZero();
        for (const Contact& c : contacts) {
            const Eigen::Vector3d du = u.col(c.i) - u.col(c.j);
            const double along = c.n.dot(du);
            const Eigen::Vector3d f = c.normal * (along * c.n + c.ratio * (du - along * c.n));
            if (c.mobile_i) ku.col(c.i) += f;
            if (c.mobile_j) ku.col(c.j) -= f;
        }
        ku /= mat.mass;
        const double next = u.cwiseProduct(ku).sum();  // Rayleigh quotient, |u| = 1
        const double norm = ku.norm();
        out.iterations = it;
        if (norm == 0.0) break;
        u = ku / norm;
        const bool converged = it > 10 && std::abs(next - lambda) <= 1e-6 * std::abs(next);
        lambda = next;
        if (converged) break;
    }
    out.omega_max = std::sqrt(std::max(0.0, lambda));
    return out;
}

// C, measured by the timestep study (validation/study_timestep.cpp, its
// full-mode cell: L = 8 d, seed 1, 888 free grains, the paper's material, P
// and dt0 = 4.386e-5 s) on 2026-12-18: the modified scheme's rms position
// error at t_h = 3.33 ms, 8.11e-5 d (notes/validation/report.md, k = 0), over
// delta_mean (omega_max dt0)^2 (omega_max t_h) with the cell's omega_max =
// 1.437e4 1/s and delta_mean = 2.27e-3 d at t = 0. (The harmonic phase error
// alone, 1/24 with the amplitude delta_mean, is 22 times larger: most of the
// network's overlap is static load, not oscillation.) The study's quick cell
// (L = 5 d) gives C = 1.03e-3: C grows with the cell, whose walls move faster.
double auto_dt_error_constant() { return 1.876e-3; }

double predicted_error(const NetworkFrequency& net, double dt, double horizon) {
    const double w = net.omega_max;
    return auto_dt_error_constant() * net.mean_overlap * (w * dt) * (w * dt) * (w * horizon);
}

AutoDt choose_dt(const NetworkFrequency& net, double target, double horizon) {
    AutoDt out;
    const double w_stab = std::max(net.omega_max, net.omega_0);
    out.stability_dt = stability_margin * 2.0 / w_stab;
    const double per_dt2 = predicted_error(net, 1.0, horizon);  // e(dt) = per_dt2 dt^2
    const double error_dt = per_dt2 > 0.0 ? std::sqrt(target / per_dt2) : out.stability_dt;
    out.stability_limited = error_dt >= out.stability_dt;
    out.dt = std::min(error_dt, out.stability_dt);
    out.predicted_error = predicted_error(net, out.dt, horizon);
    out.omega_dt = w_stab * out.dt;
    return out;
}

}  // namespace shearcell
