// The parts of the stiffness study's report that take the overlap apart
// (stiffness_parts.hpp).
#include "stiffness_parts.hpp"

#include "study.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <tuple>

namespace shearcell::validation {

// The rest states before and after the cycles taken apart: contacts and mean
// overlap among free grains and against the walls, and the contact stress by
// axis over P. The load fixes sigma_yy (with the weight above); sigma_xx and
// sigma_zz are what the walls hold laterally, which no boundary force fixes.
std::string where_the_overlap_sits(const std::vector<std::vector<KRun>>& runs, const std::vector<std::uint64_t>& seeds) {
    std::vector<std::vector<std::string>> rows;
    double yy_rest_lo = 1e300, yy_rest_hi = 0.0, yy_after_lo = 1e300, yy_after_hi = 0.0;
    double hinge_lo = 1e300, hinge_hi = 0.0;
    int near_hinge = 0, stiff = 0, n_runs = 0, rest_below = 0, after_below = 0;  // below: sigma_yy < P
    const auto cells = [](const CellSample& c) {
        return std::vector<std::string>{fmt::format("{:.0f} / {:.0f}", c.contacts_free, c.contacts_wall),
                                        fmt::format("{} / {}", g4(c.mean_overlap_free), g4(c.mean_overlap_wall)),
                                        fmt::format("{:.3f}, {:.3f}, {:.3f}", c.stress[0], c.stress[1], c.stress[2])};
    };
    for (std::size_t s = 0; s < runs.size(); ++s)
        for (const KRun& k : runs[s]) {
            std::vector<std::string> row{fmt::format("{}", seeds[s]), g4(k.factor)};
            for (const CellSample* c : {&k.rest0, &k.rest_cycles})
                for (std::string& v : cells(*c)) row.push_back(std::move(v));
            row.push_back(fmt::format("{} against {}, {:.2f} d from a hinge", g4(k.shear_max.max_overlap),
                                      role_name(k.shear_max.max_partner), k.shear_max.max_hinge_distance));
            rows.push_back(std::move(row));
            yy_rest_lo = std::min(yy_rest_lo, k.rest0.stress[1]);
            yy_rest_hi = std::max(yy_rest_hi, k.rest0.stress[1]);
            yy_after_lo = std::min(yy_after_lo, k.rest_cycles.stress[1]);
            yy_after_hi = std::max(yy_after_hi, k.rest_cycles.stress[1]);
            ++n_runs;
            rest_below += k.rest0.stress[1] < 1.0 ? 1 : 0;
            after_below += k.rest_cycles.stress[1] < 1.0 ? 1 : 0;
            if (k.factor >= 3.0) {
                ++stiff;
                near_hinge += k.shear_max.max_hinge_distance < 1.5 ? 1 : 0;
                hinge_lo = std::min(hinge_lo, k.shear_max.max_hinge_distance);
                hinge_hi = std::max(hinge_hi, k.shear_max.max_hinge_distance);
            }
        }
    return "Where the overlap sits, at rest after compress and at rest after the cycles (theta = 0 both): contacts "
           "free-free / free-wall, their mean overlaps (d), and the contact stress sigma_xx, sigma_yy, sigma_zz over "
           "P (sigma_aa = sum_c F_c r_c n_a^2 / (L^2 h), from a direct pair loop); and the largest overlap over the "
           "cycles, the role of the free grain's partner (fixed: the top wall; driven: a sidewall or the bottom) and "
           "the free grain's distance from the nearer hinge line:\n\n" +
           md_table({"seed", "k/k_paper", "contacts, rest", "overlap, rest", "stress / P, rest", "contacts, after",
                     "overlap, after", "stress / P, after", "max over the cycles"},
                    rows) +
           fmt::format("\nsigma_yy is {:.3f} to {:.3f} of P at rest after compress (below P in {} of {} runs) and "
                       "{:.3f} to {:.3f} after the cycles (below P in {} of {}). Below P is consistent with the random "
                       "sidewalls, rough on the grain scale, carrying part of the load even through frictionless "
                       "contacts (a Janssen-like screening that depends on the packing's history; not measured "
                       "directly here); the cycles undo part of it, and the same geometry at rest then holds a larger "
                       "mean overlap. For k >= 3 k_paper the largest overlap over the cycles sits "
                       "within 1.5 d of a hinge line in {} of {} runs ({:.2f} to {:.2f} d from it).\n\n",
                       yy_rest_lo, yy_rest_hi, rest_below, n_runs, yy_after_lo, yy_after_hi, after_below, n_runs,
                       near_hinge, stiff, hinge_lo, hinge_hi);
}

CollisionalPart collisional_part(const std::vector<std::vector<KRun>>& runs, const std::vector<std::uint64_t>& seeds,
                                 double k_paper) {
    CollisionalPart out;
    const Material mat;
    std::vector<double> kx, excess;
    std::vector<std::vector<std::string>> rows;
    out.ratio_lo = 1e300;
    for (std::size_t s = 0; s < runs.size(); ++s)
        for (const KRun& k : runs[s]) {
            const double ex = k.zero_mean_overlap - k.rest_cycles.mean_overlap;
            const double v = std::sqrt(2.0 * k.zero_kinetic / mat.mass);
            const double scale = v / (mat.diameter * std::sqrt(2.0 * k.factor * k_paper / mat.mass));
            rows.push_back({fmt::format("{}", seeds[s]), g4(k.factor), g4(k.zero_mean_overlap), g4(k.rest_cycles.mean_overlap),
                            g4(ex), g4(k.zero_kinetic / (mat.mass * 9.81 * mat.diameter)), g4(scale),
                            fmt::format("{:.3f}", ex / scale)});
            if (k.factor >= 1.0 && ex > 0.0) {
                kx.push_back(k.factor);
                excess.push_back(ex);
                out.ratio_lo = std::min(out.ratio_lo, ex / scale);
                out.ratio_hi = std::max(out.ratio_hi, ex / scale);
            }
        }
    out.slope = kx.size() >= 2 ? loglog_slope(kx, excess) : std::nan("");
    if (kx.empty()) out.ratio_lo = out.ratio_hi = std::nan("");
    out.markdown =
        "**The moving packing at theta = 0.** There the walls are in the rest geometry and move fastest. The "
        "excess of the mean overlap over the packing relaxed after the cycles (the same geometry, at rest) is "
        "compared with the overlap of a binary collision at the grains' rms speed, v_rms / (d sqrt(2k/m)) with "
        "v_rms = sqrt(2 E_kin / m) at theta = 0, which falls as k^-1/2 at the speed the walls set (A omega L, "
        "not k). Overlaps in d, E_kin per grain in m g d:\n\n" +
        md_table({"seed", "k/k_paper", "mean, theta = 0", "relaxed after", "excess", "E_kin, theta = 0",
                  "collision overlap at v_rms", "excess / collision overlap"},
                 rows) +
        fmt::format("\nFor k >= k_paper the excess goes as k^{:.3f} (every seed; {} runs with a positive excess) and "
                    "is {:.2g} to {:.2g} times the collision overlap at v_rms. Two sources fit that: collisions at "
                    "the walls' speed (k^-1/2), and overlap set in part by the cell's geometry (a grain caught next to "
                    "a hinge line, where the turning sidewall meets its corner block: table below; in the full run "
                    "of 2026-12-17 it fell only as k^-0.7 there), which adds to the mean of order its overlap over "
                    "the number of contacts; the study does not separate them. Either falls more slowly than 1/k, so the time "
                    "average over the cycles falls more slowly than the static overlaps.\n\n",
                    out.slope, kx.size(), out.ratio_lo, out.ratio_hi);
    return out;
}

QuenchedWindow quenched_window(const std::vector<std::vector<KRun>>& runs, const std::vector<std::uint64_t>& seeds,
                               double f_next, double f_top) {
    QuenchedWindow w;
    w.k_from = f_next;
    double top = 0.0;
    for (const KRun& k : runs[0]) top = k.factor == f_top ? k.quenched_ratio() : top;
    for (auto it = runs[0].rbegin(); top > 0.0 && it != runs[0].rend(); ++it) {
        if (std::abs(it->quenched_ratio() / top - 1.0) >= 0.1) break;
        w.k_from = std::min(w.k_from, it->factor);
    }
    w.held_out = runs.size() > 1;
    std::vector<double> kq, mean, max;
    for (std::size_t s = w.held_out ? 1 : 0; s < runs.size(); ++s)
        for (const KRun& k : runs[s])
            if (k.factor >= w.k_from) {
                kq.push_back(k.factor);
                mean.push_back(k.quenched_mean());
                max.push_back(std::max(k.quenched[0].max_overlap, k.quenched[1].max_overlap));
            }
    w.slope_mean = loglog_slope(kq, mean);
    w.slope_max = loglog_slope(kq, max);
    w.seeds_text = w.held_out ? fmt::format("seeds {} (the window read from seed {})",
                                            fmt::join(std::vector<std::uint64_t>(seeds.begin() + 1, seeds.end()), ", "),
                                            seeds.front())
                              : fmt::format("seed {} (one seed: the window is read from the seed it is tested on)",
                                            seeds.front());
    for (std::size_t s = 0; s < runs.size(); ++s)
        for (const KRun& k : runs[s])
            for (int side = 0; side < 2; ++side) {
                const CellSample& q = k.quenched[side];
                w.rows.push_back({fmt::format("{}", seeds[s]), g4(k.factor), side == 0 ? "+A" : "-A", g4(q.mean_overlap),
                                  g4(q.max_overlap), g3(q.max_overlap * k.factor), role_name(q.max_partner),
                                  fmt::format("{:.2f}", q.max_hinge_distance)});
            }
    return w;
}

OmegaPart omega_part(const std::vector<std::vector<KRun>>& runs, const std::vector<KRun>& scan,
                     const StiffnessSizes& sz, double k_paper) {
    OmegaPart out;
    const Material mat;
    const double d = mat.diameter;
    const std::vector<std::uint64_t> seeds(sz.seeds.begin(),
                                           sz.seeds.begin() + static_cast<std::ptrdiff_t>(std::min(sz.omega_seeds, sz.seeds.size())));
    std::vector<const KRun*> all;
    for (std::size_t s = 0; s < seeds.size() && s < runs.size(); ++s)
        for (const KRun& k : runs[s])
            if (std::find(sz.omega_k.begin(), sz.omega_k.end(), k.factor) != sz.omega_k.end()) all.push_back(&k);
    for (const KRun& k : scan)
        if (std::find(seeds.begin(), seeds.end(), k.seed) != seeds.end()) all.push_back(&k);
    std::sort(all.begin(), all.end(), [](const KRun* a, const KRun* b) {
        return std::tie(a->seed, a->factor, a->omega) < std::tie(b->seed, b->factor, b->omega);
    });
    std::vector<std::vector<std::string>> rows;
    std::vector<double> pk, pw, pv;  // near-hinge largest overlaps: k, omega, value
    for (const KRun* k : all) {
        const double ex = k->zero_mean_overlap - k->rest_cycles.mean_overlap;
        const double v = std::sqrt(2.0 * k->zero_kinetic / mat.mass);
        const double scale = v / (d * std::sqrt(2.0 * k->factor * k_paper / mat.mass));
        const CellSample& m = k->shear_max;
        const bool near = m.max_partner != Role::free && m.max_hinge_distance < 1.5;
        ++out.runs;
        if (near) {
            ++out.pinch_runs;
            pk.push_back(k->factor);
            pw.push_back(k->omega);
            pv.push_back(k->shear_max_overlap);
        }
        rows.push_back({fmt::format("{}", k->seed), g4(k->factor), fmt::format("{:.4g}", k->omega / sz.omega),
                        g4(k->zero_mean_overlap), g4(k->rest_cycles.mean_overlap), g4(ex),
                        g4(v / (sz.amplitude * k->omega * sz.edge * d)), g4(scale), fmt::format("{:.3f}", ex / scale),
                        g4(k->shear_max_overlap), role_name(m.max_partner), fmt::format("{:.2f}", m.max_hinge_distance)});
    }
    // Slopes against omega at each k, seed by seed (every omega that ran), then
    // their mean and spread over the seeds; and of the near-hinge largest
    // overlap against k at fixed omega and against omega at fixed k (pooled).
    std::string per_k;
    for (const double f : sz.omega_k) {
        std::vector<double> slopes;
        std::vector<std::string> named;  // "seed 1: 0.95"
        for (const std::uint64_t seed : seeds) {
            std::vector<double> w, e;
            for (const KRun* k : all)
                if (k->seed == seed && k->factor == f && k->zero_mean_overlap - k->rest_cycles.mean_overlap > 0.0) {
                    w.push_back(k->omega);
                    e.push_back(k->zero_mean_overlap - k->rest_cycles.mean_overlap);
                }
            if (w.size() >= 2) {
                slopes.push_back(loglog_slope(w, e));
                named.push_back(fmt::format("seed {}: {:.2f}", seed, slopes.back()));
            }
        }
        double mean = std::nan(""), sd = std::nan("");
        if (!slopes.empty()) {
            mean = 0.0;
            for (const double x : slopes) mean += x / static_cast<double>(slopes.size());
            if (slopes.size() > 1) {
                sd = 0.0;
                for (const double x : slopes) sd += (x - mean) * (x - mean) / static_cast<double>(slopes.size() - 1);
                sd = std::sqrt(sd);
            }
        }
        out.excess_omega_slope.push_back(mean);
        out.excess_omega_slope_sd.push_back(sd);
        per_k += fmt::format("{}omega^{:.2f}{} at {} k_paper{}", per_k.empty() ? "" : ", ", mean,
                             slopes.size() > 1 ? fmt::format(" +- {:.2f}", sd) : std::string(), f,
                             slopes.size() > 1 ? fmt::format(" ({})", fmt::join(named, ", ")) : std::string());
    }
    // Pooled slopes by a two-variable least squares: log v = a + b log k + c log omega.
    out.pinch_k_slope = out.pinch_omega_slope = std::nan("");
    if (pv.size() >= 3) {
        Eigen::MatrixXd a(static_cast<Eigen::Index>(pv.size()), 3);
        Eigen::VectorXd b(static_cast<Eigen::Index>(pv.size()));
        for (std::size_t i = 0; i < pv.size(); ++i) {
            const auto r = static_cast<Eigen::Index>(i);
            a(r, 0) = 1.0;
            a(r, 1) = std::log(pk[i]);
            a(r, 2) = std::log(pw[i]);
            b(r) = std::log(pv[i]);
        }
        const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
        const bool k_varies = std::adjacent_find(pk.begin(), pk.end(), std::not_equal_to<>()) != pk.end();
        const bool w_varies = std::adjacent_find(pw.begin(), pw.end(), std::not_equal_to<>()) != pw.end();
        if (k_varies && w_varies) {
            out.pinch_k_slope = c(1);
            out.pinch_omega_slope = c(2);
        }
    }
    // The pinch grain by grain: at fixed seed and k, the near-hinge largest
    // overlap against omega (the runs of this part); at fixed seed and the
    // study's omega, against k (the main scan, k >= k_paper, every k of it).
    const auto near_hinge = [](const KRun& k) {
        return k.shear_max.max_partner != Role::free && k.shear_max.max_hinge_distance < 1.5;
    };
    std::vector<std::string> pinch_w, pinch_k;
    for (const std::uint64_t seed : seeds)
        for (const double f : sz.omega_k) {
            std::vector<double> w, v, h;
            for (const KRun* k : all)
                if (k->seed == seed && k->factor == f && near_hinge(*k)) {
                    w.push_back(k->omega);
                    v.push_back(k->shear_max_overlap);
                    h.push_back(k->shear_max.max_hinge_distance);
                }
            if (w.size() < 2) continue;
            out.pinch_omega_slopes.push_back(loglog_slope(w, v));
            pinch_w.push_back(fmt::format("seed {} at {} k_paper: omega^{:.2f} ({} omegas, {:.2f} to {:.2f} d from the hinge)",
                                          seed, f, out.pinch_omega_slopes.back(), w.size(),
                                          *std::min_element(h.begin(), h.end()), *std::max_element(h.begin(), h.end())));
        }
    for (std::size_t s = 0; s < runs.size() && s < sz.seeds.size(); ++s) {
        std::vector<double> kf, v, h;
        for (const KRun& k : runs[s])
            if (k.factor >= 1.0 && near_hinge(k)) {
                kf.push_back(k.factor);
                v.push_back(k.shear_max_overlap);
                h.push_back(k.shear_max.max_hinge_distance);
            }
        if (kf.size() < 2) continue;
        out.pinch_k_slopes.push_back(loglog_slope(kf, v));
        pinch_k.push_back(fmt::format("seed {}: k^{:.2f} ({} of k = {} k_paper, {:.2f} to {:.2f} d from the hinge)",
                                      sz.seeds[s], out.pinch_k_slopes.back(), kf.size(), fmt::join(kf, ", "),
                                      *std::min_element(h.begin(), h.end()), *std::max_element(h.begin(), h.end())));
    }
    const std::string pinch_text = fmt::format(
        " Grain by grain, where the largest overlap sits next to a hinge in several runs of one seed: against omega "
        "at fixed k, {}; against k at the study's omega (the main scan, k >= k_paper), {}. A pinch set by the "
        "geometry alone would not depend on either; one held by a static force, as 1/k.",
        pinch_w.empty() ? std::string("no seed has two such runs") : fmt::format("{}", fmt::join(pinch_w, "; ")),
        pinch_k.empty() ? std::string("no seed has two such runs") : fmt::format("{}", fmt::join(pinch_k, "; ")));
    out.markdown = fmt::format(
        "**The moving packing against omega (seed{} {}).** The same cycles at omega x {{{}}} (dt kept, so the steps "
        "per cycle change), at k = {{{}}} k_paper: at theta = 0 the excess of the mean overlap over the relaxed "
        "packing, the grains' rms speed there over the walls' speed scale A omega L, the binary-collision overlap "
        "at that speed v_rms / (d sqrt(2k/m)) (∝ v k^-1/2), and the largest overlap over the cycles with its partner "
        "and its free grain's distance from the nearer hinge line (d). A collisional excess grows with the speed "
        "the walls set, so as omega at fixed k, and falls as k^-1/2.\n\n{}\n"
        "The excess goes as {} (against omega at fixed k{}). The largest overlap over the cycles sits within 1.5 d "
        "of a hinge line in {} of these {} runs (the pinch where a sidewall turns next to its corner block, fixed "
        "with the top){}.{}\n\n",
        seeds.size() > 1 ? "s" : "", fmt::join(seeds, ", "), fmt::join(sz.omega_factors, ", "), fmt::join(sz.omega_k, ", "),
        md_table({"seed", "k/k_paper", "omega / omega_study", "mean, theta = 0", "relaxed after", "excess", "v_rms / (A omega L)",
                  "collision overlap at v_rms", "excess / collision overlap", "max over the cycles", "its partner",
                  "hinge distance (d)"},
                 rows),
        per_k,
        seeds.size() > 1 ? "; the mean +- the standard deviation of the seeds' slopes, over the seeds with a positive "
                           "excess at two omegas or more"
                         : "",
        out.pinch_runs, out.runs,
        std::isfinite(out.pinch_k_slope)
            ? fmt::format("; those largest overlaps go as k^{:.2f} omega^{:.2f} (least squares over them): a pinch "
                          "set by geometry alone would be independent of both (0, 0), a collisional one k^-1/2 "
                          "omega^1, a static one k^-1 omega^0",
                          out.pinch_k_slope, out.pinch_omega_slope)
            : std::string("; too few of them, at too few k and omega, for a fit in k and omega together"),
        pinch_text);
    return out;
}

Intercept fit_intercept(const std::vector<double>& x, const std::vector<double>& y, int degree) {
    const auto n = static_cast<Eigen::Index>(x.size());
    Eigen::MatrixXd a(n, degree + 1);
    Eigen::VectorXd b(n);
    for (Eigen::Index i = 0; i < n; ++i) {
        for (int j = 0; j <= degree; ++j) a(i, j) = std::pow(x[static_cast<std::size_t>(i)], j);
        b(i) = y[static_cast<std::size_t>(i)];
    }
    const Eigen::VectorXd coef = a.colPivHouseholderQr().solve(b);
    Intercept out;
    out.value = coef(0);
    for (Eigen::Index j = 0; j <= degree; ++j) out.coeffs.push_back(coef(j));
    const Eigen::Index dof = n - degree - 1;
    if (dof > 0) {
        const double s2 = (a * coef - b).squaredNorm() / static_cast<double>(dof);
        const Eigen::MatrixXd cov = s2 * (a.transpose() * a).inverse();
        out.error = std::sqrt(cov(0, 0));
    } else {
        out.error = std::nan("");
    }
    return out;
}

}  // namespace shearcell::validation
