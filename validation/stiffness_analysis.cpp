// Study 2, its analysis (study_stiffness.cpp has the runs and the physics of
// the design): overlaps against k at rest, by the cycle's phase and quenched
// at the turning points; the observables extrapolated to k -> infinity; the
// report, the figures and the criteria, from the runs file alone.
#include "stiffness_parts.hpp"
#include "study.hpp"

#include "shearcell/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <functional>
#include <numbers>

namespace shearcell::validation {

// The analysis: the slopes, fits, tables, figures and criteria from the runs alone.
StudyResult stiffness_analysis(const Json& in, const StudyContext& ctx) {
    StudyResult r;
    const StiffnessSizes sz = sizes_from_json(in.at("sizes"));
    const double d = Material{}.diameter;
    const double k_paper = Material{}.stiffness;
    const auto n_free = static_cast<std::size_t>(in.at("free_grains").num());
    const double deposit_seconds = in.at("deposit_seconds").num();
    std::vector<std::vector<KRun>> runs;  // [seed][factor]: the runs that completed
    for (std::size_t s = 0; s < in.at("runs").size(); ++s) {
        std::vector<KRun> per;
        for (std::size_t i = 0; i < in.at("runs")[s].size(); ++i) per.push_back(krun_from_json(in.at("runs")[s][i]));
        runs.push_back(std::move(per));
    }
    std::vector<KRun> omega_runs;  // the omega scan (StiffnessSizes::omega_k, omega_seeds)
    for (std::size_t i = 0; i < in.at("omega_runs").size(); ++i) omega_runs.push_back(krun_from_json(in.at("omega_runs")[i]));
    std::vector<std::vector<std::string>> stopped;  // seed, factor, the guard's message
    for (std::size_t i = 0; i < in.at("stopped").size(); ++i) {
        const Json& j = in.at("stopped")[i];
        stopped.push_back({j.at("seed").str(), g4(j.at("factor").num()), j.at("message").str()});  // md_table escapes it
    }

    // ---- overlaps against k --------------------------------------------------------
    std::vector<double> kx, mean0, max0, mean_sh, max_sh, ke_sh;  // pooled over seeds
    for (const auto& per : runs)
        for (const KRun& k : per) {
            kx.push_back(k.factor);
            mean0.push_back(k.rest0.mean_overlap);
            max0.push_back(k.rest0.max_overlap);
            mean_sh.push_back(k.shear_mean_overlap);
            max_sh.push_back(k.shear_max_overlap);
            ke_sh.push_back(k.shear_kinetic);
        }
    const double slope_mean0 = loglog_slope(kx, mean0), slope_max0 = loglog_slope(kx, max0);
    std::vector<double> kx_hard, mean0_hard, mean_sh_hard;  // k >= k_paper
    for (std::size_t i = 0; i < kx.size(); ++i)
        if (kx[i] >= 1.0) {
            kx_hard.push_back(kx[i]);
            mean0_hard.push_back(mean0[i]);
            mean_sh_hard.push_back(mean_sh[i]);
        }
    const double slope_mean0_hard = loglog_slope(kx_hard, mean0_hard);
    const double slope_mean_sh_hard = loglog_slope(kx_hard, mean_sh_hard);
    std::string local;  // seed 1: the slope between neighbouring k
    for (std::size_t i = 1; i < runs[0].size(); ++i)
        local += fmt::format("{}{}-{}: {:.3f}", i > 1 ? ", " : "", runs[0][i - 1].factor, runs[0][i].factor,
                             std::log(runs[0][i].rest0.mean_overlap / runs[0][i - 1].rest0.mean_overlap) /
                                 std::log(runs[0][i].factor / runs[0][i - 1].factor));
    const double slope_mean_sh = loglog_slope(kx, mean_sh), slope_max_sh = loglog_slope(kx, max_sh);

    // ---- the cycle by its phase ------------------------------------------------------
    // theta = 0 (the rest geometry, the walls fastest) against the turning points
    // (the walls at rest, the tilt largest), and the turning points quenched.
    const double mgd = Material{}.mass * 9.81 * d;  // J
    std::vector<double> zero_sh, turn_sh, turn_q, relaxed;  // pooled like kx
    std::vector<std::vector<std::string>> prows;
    double r0_lo = 1e300, r0_hi = 0.0, rt_lo = 1e300, rt_hi = 0.0, keep_lo = 1e300, keep_hi = 0.0;
    double ke0_lo = 1e300, ke0_hi = 0.0, ket_lo = 1e300, ket_hi = 0.0, rl_lo = 1e300, rl_hi = 0.0;
    for (std::size_t s = 0; s < runs.size(); ++s)
        for (const KRun& k : runs[s]) {
            const double turn = 0.5 * (k.turn_mean_overlap[0] + k.turn_mean_overlap[1]);
            const double arrive = 0.5 * (k.arrive[0].mean_overlap + k.arrive[1].mean_overlap);
            const double quenched = k.quenched_mean();
            const double rest = k.rest0.mean_overlap;
            zero_sh.push_back(k.zero_mean_overlap);
            turn_sh.push_back(turn);
            turn_q.push_back(quenched);
            relaxed.push_back(k.rest_cycles.mean_overlap);
            rl_lo = std::min(rl_lo, k.rest_cycles.mean_overlap / rest);
            rl_hi = std::max(rl_hi, k.rest_cycles.mean_overlap / rest);
            r0_lo = std::min(r0_lo, k.zero_mean_overlap / rest);
            r0_hi = std::max(r0_hi, k.zero_mean_overlap / rest);
            rt_lo = std::min(rt_lo, turn / rest);
            rt_hi = std::max(rt_hi, turn / rest);
            keep_lo = std::min(keep_lo, quenched / arrive);
            keep_hi = std::max(keep_hi, quenched / arrive);
            ke0_lo = std::min(ke0_lo, k.zero_kinetic / mgd);
            ke0_hi = std::max(ke0_hi, k.zero_kinetic / mgd);
            const double ket = 0.5 * (k.turn_kinetic[0] + k.turn_kinetic[1]) / mgd;  // as the table has it
            ket_lo = std::min(ket_lo, ket);
            ket_hi = std::max(ket_hi, ket);
            prows.push_back({fmt::format("{}", sz.seeds[s]), g4(k.factor), g4(rest), g4(k.zero_mean_overlap),
                             fmt::format("{:.3f}", k.zero_mean_overlap / rest), g4(k.zero_kinetic / mgd),
                             g4(k.turn_mean_overlap[0]), g4(k.turn_mean_overlap[1]), fmt::format("{:.3f}", turn / rest),
                             g4(0.5 * (k.turn_kinetic[0] + k.turn_kinetic[1]) / mgd),
                             fmt::format("{} -> {}", g4(k.arrive[0].mean_overlap), g4(k.quenched[0].mean_overlap)),
                             fmt::format("{} -> {}", g4(k.arrive[1].mean_overlap), g4(k.quenched[1].mean_overlap)),
                             fmt::format("{:.3f}", quenched / rest),
                             fmt::format("{} + {}", k.quench_steps[0], k.quench_steps[1]), g4(k.rest_cycles.mean_overlap),
                             fmt::format("{:.3f}", k.rest_cycles.mean_overlap / rest)});
        }
    const double slope_zero = loglog_slope(kx, zero_sh), slope_turn = loglog_slope(kx, turn_sh);
    const double slope_quenched = loglog_slope(kx, turn_q), slope_relaxed = loglog_slope(kx, relaxed);
    // The quenched turning points between the two stiffest k, mean over seeds: does r(k) level off?
    double q_hi = 0.0, q_lo = 0.0;
    int n_hi = 0, n_lo = 0;
    const double f_top = sz.factors.back(), f_next = sz.factors[sz.factors.size() - 2];
    for (std::size_t i = 0; i < kx.size(); ++i) {
        if (kx[i] == f_top) { q_hi += std::log(turn_q[i]); ++n_hi; }
        if (kx[i] == f_next) { q_lo += std::log(turn_q[i]); ++n_lo; }
    }
    const double slope_quenched_top = (q_hi / n_hi - q_lo / n_lo) / std::log(f_top / f_next);
    const QuenchedWindow qw = quenched_window(runs, sz.seeds, f_next, f_top);
    const double k_stiff = qw.k_from;
    const bool held_out = qw.held_out;
    const double slope_quenched_stiff = qw.slope_mean, slope_quenched_max_stiff = qw.slope_max;
    const std::string& window_seeds = qw.seeds_text;
    // Per seed: quenched / rest at k_stiff and at the stiffest k. Levelled off: within 10 %.
    std::string q_ratio_text;
    int levelled = 0, with_both = 0;
    for (std::size_t s = 0; s < runs.size(); ++s) {
        double a = 0.0, b = 0.0;
        for (const KRun& k : runs[s]) {
            const double ratio = k.quenched_ratio();
            if (k.factor == k_stiff) a = ratio;
            if (k.factor == f_top) b = ratio;
        }
        if (!(a > 0.0 && b > 0.0)) continue;
        ++with_both;
        levelled += std::abs(b / a - 1.0) < 0.1 ? 1 : 0;
        q_ratio_text += fmt::format("{}{:.3f} -> {:.3f} in seed {}", q_ratio_text.empty() ? "" : ", ", a, b, sz.seeds[s]);
    }
    const CollisionalPart coll = collisional_part(runs, sz.seeds, k_paper);
    // The relaxed state after the cycles over the rest value at the softest k that ran and at the stiffest.
    const double f_first = *std::min_element(kx.begin(), kx.end());
    double rl_first = 0.0, rl_top = 0.0;
    int n_first = 0, n_top = 0;
    for (std::size_t i = 0; i < kx.size(); ++i) {
        if (kx[i] == f_first) { rl_first += relaxed[i] / mean0[i]; ++n_first; }
        if (kx[i] == f_top) { rl_top += relaxed[i] / mean0[i]; ++n_top; }
    }
    rl_first /= n_first;
    rl_top /= n_top;

    // The overlap of a binary collision at the grains' rms speed during the
    // cycles: v / (d sqrt(2k/m)), v = sqrt(2 E_kin / m), in d.
    const auto collision_scale = [&](const KRun& k) {
        const Material mat;
        return std::sqrt(2.0 * k.shear_kinetic / mat.mass) / (d * std::sqrt(2.0 * k.factor * k_paper / mat.mass));
    };
    std::vector<std::vector<std::string>> krows;
    for (std::size_t s = 0; s < runs.size(); ++s)
        for (const KRun& k : runs[s])
            krows.push_back({fmt::format("{}", sz.seeds[s]), g4(k.factor), g4(k.factor * k_paper),
                             fmt::format("{}", k.steps_per_cycle), fmt::format("{:.3f}", k.steps_per_collision),
                             g4(k.rest0.mean_overlap), g4(k.rest0.max_overlap), g4(k.shear_mean_overlap),
                             g4(k.shear_max_overlap), g4(k.shear_kinetic / (Material{}.mass * 9.81 * d)),
                             g4(collision_scale(k)), fmt::format("{}", k.rest0.contacts),
                             fmt::format("{} + {}", k.settle0, k.settle1), fmt::format("{:.1f}", k.seconds)});

    // ---- observables against 1/k and the k -> infinity limit -------------------------
    // x = k_paper / k: the paper's k is x = 1, the hard-sphere limit x = 0. The
    // observables are linear in the overlap (a packing of the same contacts, each
    // shortened by delta d), so linear in x as long as delta << 1: the fit uses
    // k >= k_paper (delta ~ 1e-3 and below); a quadratic fit over every k is
    // the check on that (their difference is an extrapolation uncertainty).
    struct Observable {
        std::string name, unit;
        std::function<double(const KRun&)> value;
        bool relative;  // deviation relative to the limit (else absolute, in `unit`)
    };
    const std::vector<Observable> obs{
        {"phi (Voronoi), after compress", "1", [](const KRun& k) { return k.phi0.phi; }, true},
        {"phi_occupied, after compress", "1", [](const KRun& k) { return k.rest0.phi_occupied; }, true},
        {"packing height h, after compress", "d", [d](const KRun& k) { return k.rest0.height / d; }, true},
        {"s, after compress", "d", [d](const KRun& k) { return k.rest0.s / d; }, false},
        {"phi (Voronoi), last cycle's end", "1", [](const KRun& k) { return k.phi_end.phi; }, true},
        {"phi_occupied, last cycle's end", "1", [](const KRun& k) { return k.end_cycles.phi_occupied; }, true},
        {"packing height h, last cycle's end", "d", [d](const KRun& k) { return k.end_cycles.height / d; }, true},
        {"phi (Voronoi), relaxed after the cycles", "1", [](const KRun& k) { return k.phi_rest.phi; }, true},
        {"phi_occupied, relaxed after the cycles", "1", [](const KRun& k) { return k.rest_cycles.phi_occupied; }, true},
        {"packing height h, relaxed after the cycles", "d", [d](const KRun& k) { return k.rest_cycles.height / d; }, true},
        {"s, relaxed after the cycles", "d", [d](const KRun& k) { return k.rest_cycles.s / d; }, false},
        // The cells alone: the grain volume pi d^3/6 at every k, so the overlap's (1 - delta_max)^3 is out.
        {"phi (Voronoi, grain volume pi d^3/6), after compress", "1", [](const KRun& k) { return k.phi0.nominal; }, true},
        {"phi (Voronoi, grain volume pi d^3/6), relaxed after the cycles", "1",
         [](const KRun& k) { return k.phi_rest.nominal; }, true},
    };
    std::vector<std::vector<std::string>> orows;
    Json jobs = Json::array();
    double phi_dev_compress = 0.0;  // seed 1: phi(k_paper) - phi(inf), Voronoi, after compress
    std::vector<Plot> fit_plots{
        {"stiffness_phi.png", "Voronoi phi against k; lines: fit a + b k_paper/k (k >= k_paper), dotted: its k -> inf",
         "k / k_paper (1: the paper's k)", "phi (Voronoi)", true, false, {}},
        {"stiffness_height.png", "Packing height against k; lines: fit a + b k_paper/k (k >= k_paper), dotted: k -> inf",
         "k / k_paper (1: the paper's k)", "h / d", true, false, {}},
    };
    for (std::size_t s = 0; s < runs.size(); ++s) {
        const auto& per = runs[s];
        for (std::size_t oi = 0; oi < obs.size(); ++oi) {
            const Observable& o = obs[oi];
            std::vector<double> x, y, xs, ys;
            double at_paper = std::nan("");
            for (const KRun& k : per) {
                x.push_back(1.0 / k.factor);
                y.push_back(o.value(k));
                if (k.factor >= 1.0) {
                    xs.push_back(1.0 / k.factor);
                    ys.push_back(o.value(k));
                }
                if (k.factor == 1.0) at_paper = o.value(k);
            }
            const Intercept lin = fit_intercept(xs, ys, 1), quad = fit_intercept(x, y, 2);
            const double dev = o.relative ? (at_paper - lin.value) / lin.value : at_paper - lin.value;
            const double dev_err = o.relative ? lin.error / std::abs(lin.value) : lin.error;
            const double dev_quad = o.relative ? (at_paper - quad.value) / quad.value : at_paper - quad.value;
            if (s == 0 && oi == 0) phi_dev_compress = at_paper - lin.value;
            orows.push_back({fmt::format("{}", sz.seeds[s]), o.name, fmt::format("{:.6g}", at_paper),
                             fmt::format("{:.6g} +- {:.2g}", lin.value, lin.error), fmt::format("{:.6g}", quad.value),
                             o.relative ? fmt::format("{:.3g} +- {:.2g}", dev, dev_err)
                                        : fmt::format("{:.3g} +- {:.2g} d", dev, dev_err),
                             o.relative ? fmt::format("{:.3g}", dev_quad) : fmt::format("{:.3g} d", dev_quad)});
            Json j = Json::object();
            j.set("seed", static_cast<std::int64_t>(sz.seeds[s])).set("observable", o.name).set("unit", o.unit);
            j.set("x_kpaper_over_k", x).set("values", y).set("at_paper_k", at_paper);
            j.set("limit_linear", lin.value).set("limit_linear_error", lin.error).set("limit_quadratic", quad.value);
            j.set("deviation_at_paper_k", dev).set("deviation_relative", o.relative);
            jobs.push(std::move(j));
            // The plots: phi (Voronoi) and h at the three moments, seed by seed.
            const int plot = (oi == 0 || oi == 4 || oi == 7) ? 0 : (oi == 2 || oi == 6 || oi == 9) ? 1 : -1;
            if (plot >= 0) {
                const std::string moment = oi < 4 ? "after compress" : oi < 7 ? "cycle end" : "relaxed after cycles";
                const std::string label = fmt::format("{}{}", moment, runs.size() > 1 ? fmt::format(", seed {}", sz.seeds[s]) : "");
                std::vector<double> kf, fx, fy;
                for (const KRun& k : per) kf.push_back(k.factor);
                for (double f = 1.0; f <= 10.0 * sz.factors.back(); f *= 1.5) {
                    fx.push_back(f);
                    fy.push_back(lin.coeffs[0] + lin.coeffs[1] / f);
                }
                Plot& pl = fit_plots[static_cast<std::size_t>(plot)];
                const std::size_t colour = pl.series.size() / 3;
                pl.series.push_back({label, kf, y, fmt::format("C{}o", colour)});
                pl.series.push_back({"", fx, fy, fmt::format("C{}-", colour)});
                pl.series.push_back({"", {sz.factors.front(), 10.0 * sz.factors.back()}, {lin.value, lin.value},
                                     fmt::format("C{}:", colour)});
            }
        }
    }

    // ---- plots -----------------------------------------------------------------------
    std::vector<double> ref_x{sz.factors.front(), sz.factors.back()};
    const KRun* paper = nullptr;  // seed 1 at the paper's k
    for (const KRun& k : runs[0])
        if (k.factor == 1.0) paper = &k;
    if (!paper) throw BlowUpError("stiffness: the run at the paper's k stopped");
    const double m1 = paper->rest0.mean_overlap;
    r.plots.push_back({"stiffness_overlap.png", "Overlap against stiffness (dt ∝ 1/sqrt(k))", "k / k_paper",
                       "overlap / d", true, true,
                       {{"mean, at rest after compress", kx, mean0, "o"},
                        {"max, at rest after compress", kx, max0, "s"},
                        {"mean, time average over the cycles", kx, mean_sh, "^"},
                        {"max over the cycles", kx, max_sh, "v"},
                        {"mean, cycles at theta = 0", kx, zero_sh, "D"},
                        {"mean, turning points quenched", kx, turn_q, "P"},
                        {"slope -1", ref_x, {m1 / ref_x[0], m1 / ref_x[1]}, "k--"}}});
    for (Plot& p : fit_plots) r.plots.push_back(std::move(p));

    // ---- report ----------------------------------------------------------------------
    double run_seconds = deposit_seconds;
    for (const auto& per : runs)
        for (const KRun& k : per) run_seconds += k.seconds;
    r.markdown = fmt::format(
        "{} mode: a cell of L = {} d ({} free grains), A = {} rad, omega = {:.4g} rad/s, {} cycles, seeds {}. "
        "k = k_paper x {{{}}} (k_paper = {} N/m) with {} steps per cycle at k_paper and sqrt(k / k_paper) times "
        "that at k (rounded), so dt ∝ 1/sqrt(k) and every k has {:.2f} steps per binary collision "
        "t_c = pi/sqrt(2k/m) (table: to rounding). Each seed is deposited and cut once, at the stiffest k of the scan (the "
        "cut freezes the deposit's overlaps into the fixed walls as a strain whose stress ∝ k, so it must be "
        "that of the hardest grains); at each k the protocol's compress runs on that cut at k (the load ramped to P L^2 over 4 drag times, then at rest: "
        "\"after compress\"), then {} shear cycle(s) (8 samples per cycle for the overlap statistics), then at rest "
        "again (\"relaxed\"). So all k share one deposited packing per seed and the extrapolation carries no "
        "deposit-to-deposit noise; what differs between k is what the compress and the shear do at that k, and "
        "after the first rearrangement the (chaotic) sheared states differ too, which is the scatter about the "
        "fits. Depositing at each k would add the full seed-to-seed spread. Re-settling one compressed packing at each k "
        "was tried first and dropped: switching k x 30 on a loaded packing turns its overlaps into 30 times the "
        "load's forces, and the kicked packing resettles looser (a protocol artefact). The paper's own protocol "
        "deposits at k_paper; its state differs from the \"k_paper\" one here by that frozen deposit strain. "
        "Run time {:.1f} s.\n\n",
        ctx.quick() ? "Quick" : "Full", sz.edge, n_free, sz.amplitude, sz.omega, sz.cycles,
        fmt::join(sz.seeds, ", "), fmt::join(sz.factors, ", "), k_paper, sz.base_steps, paper->steps_per_collision,
        sz.cycles, run_seconds);
    r.markdown += "Overlaps (in d) and the kinetic energy per grain during the cycles (in m g d), steps to rest "
                  "(the compress at k + the rest after the cycles):\n\n";
    r.markdown += md_table({"seed", "k/k_paper", "k (N/m)", "steps/cycle", "steps/collision", "mean, rest",
                            "max, rest", "mean, cycles", "max, cycles", "E_kin, cycles", "collision overlap at v_rms", "contacts, rest",
                            "settle steps", "run (s)"},
                           krows);
    if (!stopped.empty())
        r.markdown += "\nRuns stopped by a guard (left out of the slopes and fits):\n\n" +
                      md_table({"seed", "k/k_paper", "message"}, stopped);
    r.markdown += fmt::format(
        "\nLog-log slopes against k (every k{}): mean overlap at rest {:.4f} ({:.4f} for k >= k_paper; between "
        "neighbouring k/k_paper, seed {}: {}), max at rest {:.4f}; over the cycles (time average of the 8 samples "
        "per cycle): mean {:.4f} ({:.4f} for k >= k_paper), max {:.4f}. At rest the load sets the contact forces, "
        "so the overlap is F/(k d) ∝ 1/k (the pressure scale P d / k = {:.3g} d and the gravity scale "
        "m g/(k d) = {:.3g} d at k_paper). The contact count (table) falls as k grows: a softer packing under the "
        "same load has more contacts, and at the softest k these bend the curve.\n\n",
        runs.size() > 1 ? ", every seed" : "", slope_mean0, slope_mean0_hard, sz.seeds[0], local, slope_max0,
        slope_mean_sh, slope_mean_sh_hard, slope_max_sh,
        954.0 * d / k_paper, Material{}.mass * 9.81 / (k_paper * d));
    r.markdown += fmt::format(
        "**Why the overlap over the cycles does not fall as 1/k.** Along a cycle two things change: the "
        "walls' speed (largest at theta = 0, zero at the turning points theta = +-A) and the tilt they impose on "
        "the packing (zero at theta = 0, largest at +-A). The samples are taken apart by phase, averaged over the "
        "cycles: at theta = 0 (omega t = pi, 2 pi) and at +A and -A (omega t = pi/2, 3 pi/2). After the relaxed "
        "state the cycle is run once more to +A, the walls are held there (dtheta/dt is 0 there already) and the "
        "packing is brought to rest by the protocol's criterion (\"quenched\"), then on to -A and the same. "
        "Overlaps in d, kinetic energy per grain in m g d:\n\n{}\n"
        "At theta = 0, where the walls move fastest (kinetic energy {:.2g} to {:.2g} m g d), the mean overlap is "
        "{:.3f} to {:.3f} times the rest value (slope against k {:.4f}). At the turning points the walls stop and "
        "the kinetic energy is {:.2g} to {:.2g} m g d, and the mean overlap is {:.3f} to {:.3f} times the rest "
        "value (slope {:.4f}); held there and brought to rest, the packing keeps it: the quenched mean overlap is "
        "{:.3f} to {:.3f} times the arriving one (slope {:.4f} quenched, {:.4f} between the two stiffest k, {} and "
        "{} k_paper, mean over seeds). Brought to rest at theta = 0 after the cycles, it is {:.3f} to {:.3f} times "
        "the rest value before them (slope {:.4f}): {}.\n\n"
        "So the overlap of the sheared packing has two parts. (1) A static part: at the turning points the "
        "tilted walls hold the packing at contact forces above the load-set ones (it stays when the packing is "
        "quenched there). Its ratio to the rest value grows with k at the soft end, where the tilt is taken up "
        "elastically (a force ∝ k times the imposed strain), and should level off where rearrangements cap it at "
        "what the load can hold (∝ P, k-independent). From {} to {} k_paper the quenched/rest ratio goes {}: "
        "within 10 % (levelled off) in {} of {} seeds. Over k >= {} k_paper (the window read from seed {}: "
        "from there on its ratio is within 10 % of the stiffest k's) the quenched turning points fall as "
        "k^{:.4f} (mean overlap) and k^{:.4f} (max), pooled over {}. (2) A part that falls more slowly than 1/k, in the moving packing at theta = 0 (next "
        "paragraph): collisions at the speed the walls set (∝ k^-1/2) and overlap next to the hinges that does "
        "not depend on k. The time average over the cycles, k^{:.3f}, mixes the two. The largest overlap over the cycles sits on a free grain next to a hinge "
        "(table below): where a sidewall turns about its hinge line next to the fixed top, the gap between "
        "them changes by the distance from the hinge times theta, independently of k, and a grain caught in it "
        "takes that change as overlap.\n\n",
        md_table({"seed", "k/k_paper", "mean, rest", "theta = 0", "/ rest", "E_kin, theta = 0", "+A", "-A", "+-A / rest",
                  "E_kin, +-A", "+A: arriving -> quenched", "-A: arriving -> quenched", "quenched / rest",
                  "quench steps", "relaxed after the cycles (theta = 0)", "/ rest"},
                 prows),
        ke0_lo, ke0_hi, r0_lo, r0_hi, slope_zero, ket_lo, ket_hi, rt_lo, rt_hi, slope_turn, keep_lo, keep_hi,
        slope_quenched, slope_quenched_top, f_next, f_top, rl_lo, rl_hi, slope_relaxed,
        rl_hi < 1.1 ? std::string("within 10% of it, so what the cycles add at theta = 0 is not locked in once the "
                                  "walls are back")
                    : fmt::format("{:.3f} at {} k_paper and {:.3f} at {} k_paper (mean over seeds), so the cycles "
                                  "leave a static excess at the rest geometry too, growing with k",
                                  rl_first, f_first, rl_top, f_top),
        k_stiff, f_top, q_ratio_text.empty() ? std::string("(not measured)") : q_ratio_text, levelled, with_both,
        k_stiff, sz.seeds.front(), slope_quenched_stiff, slope_quenched_max_stiff, window_seeds, slope_mean_sh);
    r.markdown += fmt::format(
        "The quenched turning points' largest overlap, where it sits (its partner: free, fixed = the top, driven = "
        "a sidewall or the bottom; its free grain's distance from the nearer hinge line, d), and the overlap "
        "times k / k_paper, which a static force set by the load keeps constant:\n\n{}\n",
        md_table({"seed", "k/k_paper", "turning point", "mean (d)", "max (d)", "max x k/k_paper", "its partner",
                  "hinge distance (d)"},
                 qw.rows));
    r.markdown += coll.markdown;
    const OmegaPart wpart = omega_part(runs, omega_runs, sz, k_paper);
    r.markdown += wpart.markdown;
    r.markdown += where_the_overlap_sits(runs, sz.seeds);
    r.markdown += "Observables at the paper's k and extrapolated to k -> inf: the limit from a straight line in "
                  "k_paper/k through k >= k_paper (+- its standard error from the fit residuals), a quadratic "
                  "through every k as a check; the deviation at k_paper is relative for phi and h (the packing "
                  "height between the walls' inner faces), absolute (in d) for the wall coordinate s:\n\n";
    r.markdown += md_table({"seed", "observable", "at k_paper", "k -> inf (linear, k >= k_paper)",
                            "k -> inf (quadratic, all k)", "deviation at k_paper", "deviation (quadratic)"},
                           orows);

    // ---- criteria --------------------------------------------------------------------
    r.check("mean_overlap_rest_slope", "log-log slope of the mean overlap at rest (after compress) against k", slope_mean0, -1.1, -0.9,
            "-1 +- 0.1",
            "force balance under the fixed load fixes the contact forces, delta = F/(k d); the tolerance covers "
            "the change of the contact network with k (more contacts at larger overlap, z - z_c ~ delta^1/2), "
            "a few percent over the scan");
    r.check("max_overlap_rest_slope", "log-log slope of the max overlap at rest (after compress) against k", slope_max0, -1.1, -0.9,
            "-1 +- 0.1",
            "the largest contact force at rest is set by the load and the packing's force network, so it too is "
            "k-independent in the hard-sphere limit and its overlap falls as 1/k; one contact out of thousands, so "
            "the scatter about the line is larger than the mean's, and the tolerance is the mean's");
    // The decision of issue 21: 1/k is asserted where a load holds the packing
    // (at rest, and the turning points quenched); the moving packing's overlap
    // is reported with its k and omega dependence (the text), not asserted.
    const std::string quench_reason = fmt::format(
        "the static state the tilted walls hold: once rearrangements cap its contact forces at what the load can "
        "hold (where its ratio to the rest value levels off), they are k-independent and the overlap falls as 1/k; "
        "the window (k >= {} k_paper) is read from seed {} and the slope taken over {}; the tolerance as at rest",
        k_stiff, sz.seeds.front(), window_seeds);
    r.check("quenched_mean_overlap_slope_heldout",
            fmt::format("log-log slope of the mean overlap at the turning points, quenched, k >= {} k_paper", k_stiff),
            slope_quenched_stiff, -1.1, -0.9, "-1 +- 0.1", quench_reason);
    r.check("quenched_max_overlap_slope_heldout",
            fmt::format("log-log slope of the max overlap at the turning points, quenched, k >= {} k_paper", k_stiff),
            slope_quenched_max_stiff, -1.1, -0.9, "-1 +- 0.1",
            quench_reason + "; the largest of two quenched states, so its scatter is larger than the mean's");
    r.check("phi_bias_k_paper", "phi (Voronoi) at k_paper minus its k -> inf limit, after compress, seed 1", phi_dev_compress, -1e-3,
            1e-3, "abs <= 1e-3",
            "the paper quotes phi to three decimals (random close packing 0.64 against the onset 0.646), so its "
            "k must move phi by less than 1e-3 from the hard-sphere value");

    r.json.set("factors", sz.factors).set("k_paper", k_paper).set("edge", sz.edge).set("amplitude", sz.amplitude);
    r.json.set("omega", sz.omega).set("cycles", sz.cycles).set("k_over_kpaper", kx).set("mean_overlap_rest", mean0);
    r.json.set("max_overlap_rest", max0).set("mean_overlap_cycles", mean_sh).set("max_overlap_cycles", max_sh);
    r.json.set("kinetic_per_grain_cycles", ke_sh);
    r.json.set("slope_mean_rest", slope_mean0).set("slope_max_rest", slope_max0);
    r.json.set("slope_mean_rest_k_ge_kpaper", slope_mean0_hard).set("slope_mean_cycles_k_ge_kpaper", slope_mean_sh_hard);
    r.json.set("slope_mean_cycles", slope_mean_sh).set("slope_max_cycles", slope_max_sh);
    r.json.set("mean_overlap_theta0", zero_sh).set("mean_overlap_turning", turn_sh).set("mean_overlap_turning_quenched", turn_q);
    r.json.set("slope_mean_theta0", slope_zero).set("slope_mean_turning", slope_turn);
    r.json.set("mean_overlap_relaxed_after_cycles", relaxed).set("slope_mean_relaxed_after_cycles", slope_relaxed);
    r.json.set("slope_mean_turning_quenched", slope_quenched).set("slope_mean_turning_quenched_two_stiffest", slope_quenched_top);
    r.json.set("slope_mean_turning_quenched_stiff", slope_quenched_stiff).set("k_stiff", k_stiff);
    r.json.set("slope_collisional_excess_theta0", coll.slope);
    r.json.set("omega_k", sz.omega_k).set("omega_factors", sz.omega_factors);
    r.json.set("slope_excess_omega", wpart.excess_omega_slope).set("slope_excess_omega_sd", wpart.excess_omega_slope_sd);
    r.json.set("omega_seeds", static_cast<std::int64_t>(sz.omega_seeds));
    r.json.set("pinch_slope_k", wpart.pinch_k_slope).set("pinch_slope_omega", wpart.pinch_omega_slope);
    r.json.set("pinch_runs", wpart.pinch_runs).set("omega_part_runs", wpart.runs);
    r.json.set("pinch_omega_slopes", wpart.pinch_omega_slopes).set("pinch_k_slopes", wpart.pinch_k_slopes);
    r.json.set("slope_max_turning_quenched_stiff", slope_quenched_max_stiff).set("quenched_window_held_out", held_out);
    r.json.set("observables", std::move(jobs));
    return r;
}

}  // namespace shearcell::validation
