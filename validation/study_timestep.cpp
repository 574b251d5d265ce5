// Study 1: time-step convergence and work-precision (issue 6). One compressed
// cell is sheared from the same state (t = 0, the CVODE wall active) at
// dt = dt0 2^-k for both drag schemes of the grain integrator, against the
// modified scheme at dt0 2^-kref (the reference: the smallest dt, not a
// Richardson estimate, so its own error is stated as the k = kmax error / 4^(kref-kmax)).
// Errors are sampled along the run, because a dense sheared packing is
// chaotic: a difference between two runs grows exponentially, and once it
// reaches the overlap scale P d / k the runs go through different
// rearrangements and the error saturates at the grain scale whatever dt is.
// The order is therefore asserted at a short horizon, and shown against the
// horizon; a run from a perturbed state measures the divergence rate.
#include "cell_fixture.hpp"
#include "study.hpp"

#include "shearcell/core/auto_dt.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>
#include <random>
#include <set>

namespace shearcell::validation {

namespace {

using Pair = std::pair<std::int64_t, std::int64_t>;

// Pairs (by id, at least one free grain) that overlap now, from the Verlet list.
std::set<Pair> contact_set(const CellSim& sim) {
    const Grains& g = sim.engine->grains();
    const VerletList& nl = sim.engine->neighbors();
    const double d = sim.engine->scene().material.diameter;
    std::set<Pair> out;
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::uint32_t j = nl.neighbors()[k];
            const Eigen::Vector3d r = sim.engine->box().min_image(Eigen::Vector3d(g.x.col(static_cast<Eigen::Index>(i)) - g.x.col(j)));
            if (r.norm() >= d) continue;
            const std::int64_t a = g.id[i], b = g.id[j];
            out.insert({std::min(a, b), std::max(a, b)});
        }
    return out;
}

std::size_t set_difference_size(const std::set<Pair>& a, const std::set<Pair>& b) {
    std::size_t n = 0;
    for (const Pair& p : a) n += b.count(p) ? 0 : 1;
    for (const Pair& p : b) n += a.count(p) ? 0 : 1;
    return n;
}

struct Sample {
    Eigen::Matrix3Xd x;     // m, by id
    double s = 0.0;         // m, the bottom wall's coordinate
    double residual = 0.0;  // J, the energy ledger's residual
    std::set<Pair> contacts;
};
struct Run {
    std::vector<Sample> at;  // at t_j = j * every * dt0, j = 0..samples
    std::vector<double> s;   // m: s at every multiple of dt0 (a time every run passes)
    WallStats wall;          // at the horizon sample
};

struct Plan {
    double dt0 = 0.0;            // s
    std::int64_t every = 0;      // steps at dt0 between samples
    int samples = 0;             // samples after t = 0
    int horizon = 0;             // the sample where the order is asserted
};

Run shear_run(const CompressedCell& c, CellSimOptions opt, const Plan& p, int k) {
    opt.dt = p.dt0 / std::ldexp(1.0, k);
    CellSim sim = shear_from(c, opt);
    Run run;
    run.s.push_back(sim.drive->wall()->state().s);
    for (int j = 0; j <= p.samples; ++j) {
        for (std::int64_t i = 0; j > 0 && i < p.every; ++i) {
            sim.engine->run(std::int64_t{1} << k);
            run.s.push_back(sim.drive->wall()->state().s);
        }
        run.at.push_back({sim.positions_by_id(), sim.drive->wall()->state().s, sim.engine->ledger().residual(),
                          contact_set(sim)});
        if (j == p.horizon) run.wall = sim.drive->wall()->stats();
    }
    return run;
}

// Wall-clock seconds of the stepping from t = 0 to the horizon: the least of
// `reps` fresh runs (the machine is shared; the least is the least disturbed).
double time_to_horizon(const CompressedCell& c, CellSimOptions opt, const Plan& p, int k, int reps) {
    opt.dt = p.dt0 / std::ldexp(1.0, k);
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < reps; ++i) {
        CellSim sim = shear_from(c, opt);
        best = std::min(best, run_timed(sim, (p.every * p.horizon) << k));
    }
    return best;
}

struct Errors {
    double max = 0.0, rms = 0.0;  // d: position error over the free grains at t_j
    double s = 0.0;               // m: max |s - s_ref| over [0, t_j] (one scalar changes sign; a norm over the window does not)
};
Errors errors(const Run& run, const Run& ref, int j, const std::vector<std::int64_t>& ids, double d, std::int64_t every) {
    const Sample& a = run.at[static_cast<std::size_t>(j)];
    const Sample& b = ref.at[static_cast<std::size_t>(j)];
    Errors e;
    for (const std::int64_t id : ids) {
        const double r = (a.x.col(id) - b.x.col(id)).norm() / d;
        e.max = std::max(e.max, r);
        e.rms += r * r;
    }
    e.rms = std::sqrt(e.rms / static_cast<double>(ids.size()));
    for (std::size_t i = 0; i <= static_cast<std::size_t>(j * every); ++i) e.s = std::max(e.s, std::abs(run.s[i] - ref.s[i]));
    return e;
}


// A dt series: one run per k and its errors at the horizon.
struct DtSeries {
    std::vector<Run> runs;
    std::vector<double> dt, max, rms, s, residual, seconds, contacts_differ;
};

// The same cell with every free grain moved by eps * d in a random direction.
CompressedCell perturbed(const CompressedCell& c, double eps, std::uint64_t seed) {
    CompressedCell p = c;
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    Grains& g = p.state.grains;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
        const Eigen::Vector3d u(n(rng), n(rng), n(rng));
        g.x.col(i) += eps * c.cfg.material.diameter * u.normalized();
    }
    return p;
}

// The observed order from the points with y above `floor` (NaN when fewer than 3).
double slope_above(const std::vector<double>& x, const std::vector<double>& y, double floor) {
    std::vector<double> xs, ys;
    for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
        if (y[i] > floor) {
            xs.push_back(x[i]);
            ys.push_back(y[i]);
        }
    return xs.size() >= 3 ? loglog_slope(xs, ys) : std::nan("");
}
std::size_t count_above(const std::vector<double>& y, double floor) {
    return static_cast<std::size_t>(std::count_if(y.begin(), y.end(), [&](double v) { return v > floor; }));
}


}  // namespace

StudyResult study_timestep(const StudyContext& ctx) {
    StudyResult r;
    const double cpu_started = cpu_seconds();
    const bool q = ctx.quick();
    const double omega = 10.0 * std::numbers::pi;  // rad/s: a period of 0.2 s
    const std::int64_t per_cycle = 4560;            // the paper's dt, 4.386e-5 s
    const double edge = q ? 5.0 : 8.0;
    const CompressedCell cell = compressed_cell(cell_config(edge, 0.1, omega, per_cycle, 1), ctx.work / "compress");
    const Material& mat = cell.cfg.material;
    const double d = mat.diameter;
    const double overlap_scale = cell.cfg.scene.cell.pressure * d / mat.stiffness;  // in d: P d^2 / (k d) / d
    // Samples every 19 steps of dt0 (1/240 cycle, 0.83 ms) up to 1/8 cycle; the
    // order is asserted at 76 steps (1/60 cycle, 3.3 ms, about 9 binary
    // collision times), short of the divergence time measured below.
    const Plan plan{2.0 * std::numbers::pi / omega / static_cast<double>(per_cycle), 19, 30, 4};
    const int kmax = q ? 5 : 6, kref = kmax + 2;
    CellSimOptions base;
    // The wall's tolerance error below the smallest dt's splitting error: rtol
    // 1e-12 with atol_s = 1e-12 m; errors of s below 10 atol_s are tolerance
    // noise and stay out of the fit of s (shown in the table and figure).
    base.wall_rtol = 1e-12;
    const double s_floor = 10.0 * cell.cfg.scene.cell.wall_atol_s;
    const double t_h = static_cast<double>(plan.every * plan.horizon) * plan.dt0;
    auto t_of = [&](int j) { return static_cast<double>(plan.every * j) * plan.dt0; };

    const Run ref = shear_run(cell, base, plan, kref);
    std::vector<std::int64_t> ids;
    {
        CellSimOptions o = base;
        o.dt = plan.dt0;
        ids = free_ids(shear_from(cell, o));
    }
    const auto H = static_cast<std::size_t>(plan.horizon);
    const Sample& href = ref.at[H];

    auto dt_series = [&](DragScheme scheme, double rtol) {
        DtSeries s;
        CellSimOptions o = base;
        o.drag_scheme = scheme;
        o.wall_rtol = rtol;
        for (int k = 0; k <= kmax; ++k) {
            s.runs.push_back(shear_run(cell, o, plan, k));
            const Sample& h = s.runs.back().at[H];
            const Errors e = errors(s.runs.back(), ref, plan.horizon, ids, d, plan.every);
            s.dt.push_back(plan.dt0 / std::ldexp(1.0, k));
            s.max.push_back(e.max);
            s.rms.push_back(e.rms);
            s.s.push_back(e.s);
            s.residual.push_back(std::abs(h.residual));
            s.seconds.push_back(time_to_horizon(cell, o, plan, k, 3));
            s.contacts_differ.push_back(static_cast<double>(set_difference_size(h.contacts, href.contacts)));
        }
        return s;
    };
    const DtSeries mod = dt_series(DragScheme::trapezoidal, base.wall_rtol);
    const DtSeries pla = dt_series(DragScheme::explicit_half_step, base.wall_rtol);
    // What a user runs: the modified scheme at the config's default wall rtol
    // (work-precision only; no order is fitted, since its tolerance error is not
    // held below the splitting error of the smallest dt).
    const double rtol_default = cell.cfg.scene.cell.wall_rtol;
    const DtSeries dfl = dt_series(DragScheme::trapezoidal, rtol_default);
    const double p_max = loglog_slope(mod.dt, mod.max), p_rms = loglog_slope(mod.dt, mod.rms);
    const double p_s = slope_above(mod.dt, mod.s, s_floor), p_res = loglog_slope(mod.dt, mod.residual);
    const double x_max = loglog_slope(pla.dt, pla.max), x_rms = loglog_slope(pla.dt, pla.rms);
    const double x_s = slope_above(pla.dt, pla.s, s_floor), x_res = loglog_slope(pla.dt, pla.residual);

    // The order against the horizon, and the coarsest run's error along the run.
    std::vector<double> t_ms, o_max, o_s, o_res, c0;
    std::vector<std::vector<double>> err_t(static_cast<std::size_t>(kmax + 1));
    for (int j = 1; j <= plan.samples; ++j) {
        std::vector<double> mx, ss, rs;
        for (int k = 0; k <= kmax; ++k) {
            const Run& run = mod.runs[static_cast<std::size_t>(k)];
            const Errors e = errors(run, ref, j, ids, d, plan.every);
            mx.push_back(e.max);
            ss.push_back(e.s);
            rs.push_back(std::abs(run.at[static_cast<std::size_t>(j)].residual));
            err_t[static_cast<std::size_t>(k)].push_back(e.max);
        }
        t_ms.push_back(1e3 * t_of(j));
        o_max.push_back(loglog_slope(mod.dt, mx));
        o_s.push_back(slope_above(mod.dt, ss, s_floor));
        o_res.push_back(loglog_slope(mod.dt, rs));
        c0.push_back(static_cast<double>(set_difference_size(mod.runs[0].at[static_cast<std::size_t>(j)].contacts,
                                                             ref.at[static_cast<std::size_t>(j)].contacts)));
    }

    // Divergence: the k = 2 run again from positions moved by 1e-9 d.
    const double eps = 1e-9;
    const Run pert = shear_run(perturbed(cell, eps, 11), base, plan, 2);
    std::vector<double> growth;
    double lam = 0.0;
    {
        std::vector<double> tt, lg;
        for (int j = 1; j <= plan.samples; ++j) {
            const double e = errors(pert, mod.runs[2], j, ids, d, plan.every).max;
            growth.push_back(e);
            // The linear regime: far below the overlap scale.
            if (e < 1e-2 * overlap_scale) {
                tt.push_back(t_of(j));
                lg.push_back(std::log(e));
            }
        }
        // Least squares of ln(difference) against t: the largest Lyapunov exponent, 1/s.
        double st = 0, sl = 0, stt = 0, stl = 0;
        for (std::size_t i = 0; i < tt.size(); ++i) {
            st += tt[i];
            sl += lg[i];
            stt += tt[i] * tt[i];
            stl += tt[i] * lg[i];
        }
        const double n = static_cast<double>(tt.size());
        lam = tt.size() >= 2 ? (n * stl - st * sl) / (n * stt - st * st) : std::nan("");
    }
    double t_order = 0.0;  // ms: the last sample before the positions' order leaves 2 +- 0.3 for good
    for (std::size_t j = o_max.size(); j-- > 0;)
        if (t_order == 0.0 && std::abs(o_max[j] - 2.0) <= 0.3) t_order = t_ms[j];
    if (t_order == t_ms.back()) t_order = 0.0;
    double t_div = 0.0;  // ms: the first sample where the coarsest run's error passes the overlap scale
    for (std::size_t j = 0; j < err_t[0].size(); ++j)
        if (t_div == 0.0 && err_t[0][j] > overlap_scale) t_div = t_ms[j];

    // CVODE tolerance sweep of the wall law at dt0, against rtol 1e-12 at dt0
    // (the dt series' k = 0 run: the same dt, so the grains' discretisation error cancels).
    const std::vector<double> rtols{1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
    const Run& wref = mod.runs[0];  // rtol 1e-12 at dt0
    std::vector<double> w_s, w_x, w_sec, w_steps, w_rhs;
    std::vector<std::vector<std::string>> w_rows;
    for (const double rt : rtols) {
        CellSimOptions o = base;
        o.wall_rtol = rt;
        const Run run = shear_run(cell, o, plan, 0);
        const Errors e = errors(run, wref, plan.horizon, ids, d, plan.every);
        w_s.push_back(e.s);
        w_x.push_back(e.max);
        const double secs = time_to_horizon(cell, o, plan, 0, 3);
        w_sec.push_back(secs);
        w_steps.push_back(static_cast<double>(run.wall.steps));
        w_rhs.push_back(static_cast<double>(run.wall.rhs_evals));
        w_rows.push_back({fmt::format("{:.0e}", rt), g3(e.s), g3(e.max), fmt::format("{}", run.wall.steps),
                          fmt::format("{}", run.wall.rhs_evals), fmt::format("{}", run.wall.jac_evals),
                          fmt::format("{:.4f}", secs)});
    }

    // The implicit whole-system integrator (CVODE BDF + KLU: grains and the
    // bottom wall in one system, no splitting), a tolerance sweep sampled at
    // every dt0 up to t_h, against the same Verlet reference.
    // (rtol 1e-9 and 1e-10 at L = 8 d took over 20 minutes together: left out.)
    const std::vector<double> imp_rtols{1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
    Plan short_plan = plan;
    short_plan.samples = plan.horizon;
    std::vector<double> i_max, i_rms, i_s, i_res, i_sec, i_steps, i_rhs, i_fact;
    std::vector<std::vector<std::string>> i_rows;
    for (const double rt : imp_rtols) {
        CellSimOptions o = base;
        o.method = IntegratorMethod::cvode_bdf;
        o.tolerances.rtol = rt;
        o.tolerances.atol = 1e-2 * rt;  // in d: below rtol |x| (|x| ~ L), so rtol governs
        CellSim sim = shear_from(cell, [&] { CellSimOptions oo = o; oo.dt = plan.dt0; return oo; }());
        Run run;
        run.s.push_back(sim.drive->wall()->state().s);
        const auto t_start = std::chrono::steady_clock::now();
        for (int j = 0; j <= short_plan.samples; ++j) {
            for (std::int64_t i = 0; j > 0 && i < plan.every; ++i) {
                sim.engine->step();
                run.s.push_back(sim.drive->wall()->state().s);
            }
            run.at.push_back({sim.positions_by_id(), sim.drive->wall()->state().s, sim.engine->ledger().residual(), {}});
        }
        // One run (its sampling is a copy of the positions per dt0 x 19, negligible).
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        const ImplicitStats st = sim.engine->implicit_stats();
        const Errors e = errors(run, ref, plan.horizon, ids, d, plan.every);
        i_max.push_back(e.max);
        i_rms.push_back(e.rms);
        i_s.push_back(e.s);
        i_res.push_back(std::abs(run.at[H].residual));
        i_sec.push_back(secs);
        i_steps.push_back(static_cast<double>(st.steps));
        i_rhs.push_back(static_cast<double>(st.rhs_evals));
        i_fact.push_back(static_cast<double>(st.factorizations));
        i_rows.push_back({fmt::format("{:.0e}", rt), g3(e.max), g3(e.rms), g3(e.s), g3(std::abs(run.at[H].residual)),
                          fmt::format("{}", st.steps), fmt::format("{}", st.rhs_evals),
                          fmt::format("{}", st.jac_evals), fmt::format("{}", st.factorizations),
                          fmt::format("{}", st.error_test_failures), fmt::format("{:.3f}", secs)});
    }

    // s error at the config's default rtol (from the sweep).
    double s_default = std::nan("");
    for (std::size_t i = 0; i < rtols.size(); ++i)
        if (std::abs(rtols[i] / cell.cfg.scene.cell.wall_rtol - 1.0) < 1e-9) s_default = w_s[i];

    // The report.
    std::vector<std::vector<std::string>> rows;
    for (int k = 0; k <= kmax; ++k) {
        const auto i = static_cast<std::size_t>(k);
        rows.push_back({fmt::format("{}", k), fmt::format("{:.4g}", mod.dt[i]), g3(mod.max[i]), g3(mod.rms[i]), g3(mod.s[i]),
                        g3(mod.residual[i]), fmt::format("{:.0f}", mod.contacts_differ[i]), g3(pla.max[i]), g3(pla.rms[i]),
                        g3(pla.s[i]), g3(pla.residual[i]), fmt::format("{:.4f} / {:.4f}", mod.seconds[i], pla.seconds[i])});
    }
    const Run& r0 = mod.runs[0];
    r.markdown = fmt::format(
        "A cell of L = {} d ({} free grains, seed 1, A = 0.1, omega = 10 pi rad/s, the paper's material, P and "
        "dt0 = {:.4g} s = 1/{} cycle) is compressed once and sheared from that state at t = 0 (load held at P L^2, "
        "the overdamped bottom wall integrated by CVODE at rtol 1e-12, atol_s {:.0e} m, so the wall's tolerance error "
        "stays below the splitting error of the smallest dt), at dt = dt0 2^-k, k = 0..{}. The reference is the modified scheme at "
        "k = {} (the smallest dt, not a Richardson estimate); its own error is about the k = {} error / 16 = {:.2g} d. "
        "Errors are taken at the horizon t_h = {:.3g} ms = 1/60 cycle ({} steps of dt0, {:.1f} binary collision "
        "times t_c = pi/sqrt(2k/m)): positions of the free grains by id (max and rms, in d), the wall coordinate s "
        "(m: the maximum of |s - s_ref| over [0, t_h] at every multiple of dt0, since one scalar error can pass "
        "through zero at one instant), and the ledger residual |(E - E0) - (W_walls - D_drag)| (J; exact: 0). Seconds are wall-clock "
        "time of the stepping to t_h (std::chrono, one core, the least of 3 fresh runs).\n\n{}\n",
        edge, ids.size(), plan.dt0, per_cycle, cell.cfg.scene.cell.wall_atol_s, kmax, kref, kmax, mod.max.back() / 16.0, 1e3 * t_h,
        plan.every * plan.horizon, t_h / (std::numbers::pi / std::sqrt(2.0 * mat.stiffness / mat.mass)),
        md_table({"k", "dt (s)", "modified: max dx (d)", "rms dx (d)", "max ds (m)", "|residual| (J)", "contacts differing",
                  "plain VV: max dx (d)", "rms dx (d)", "max ds (m)", "|residual| (J)", "seconds mod / plain"},
                 rows));
    r.markdown += fmt::format(
        "\nObserved orders (least-squares slope over k = 0..{}; for s over the errors above 10 atol_s = {:.0e} m, "
        "{} of {} points for the modified scheme, {} for the plain one):\n\n{}\n"
        "Pairwise ratios e(dt)/e(dt/2), modified scheme: positions (max) {}; s {}; residual {}. "
        "Plain velocity-Verlet: positions (max) {}; s {}; residual {}. A ratio far from 4 (or 2) marks an error "
        "that changes sign between dt and dt/2, so that one of the two is a cancellation.\n\n",
        kmax, s_floor, count_above(mod.s, s_floor), mod.s.size(), count_above(pla.s, s_floor),
        md_table({"quantity", "modified velocity-Verlet (trapezoidal drag)", "plain velocity-Verlet (explicit half-step drag)"},
                 {{"positions, max over grains", g3(p_max), g3(x_max)},
                  {"positions, rms over grains", g3(p_rms), g3(x_rms)},
                  {"wall coordinate s", g3(p_s), g3(x_s)},
                  {"ledger residual", g3(p_res), g3(x_res)}}),
        pairwise_ratios(mod.max), pairwise_ratios(mod.s), pairwise_ratios(mod.residual), pairwise_ratios(pla.max), pairwise_ratios(pla.s), pairwise_ratios(pla.residual));
    r.markdown += fmt::format(
        "The plain scheme lags the drag by half a step, an error b/m dt/2 per unit time (b/m = {:.3g} 1/s) that is "
        "first order; at the largest dt the second-order contact error still dominates its positions, so their slope "
        "lies between 1 and 2 ({:.3g}), while s and the ledger, which see the drag of every grain, have orders {:.3g} "
        "and {:.3g}.\n\n",
        mat.drag / mat.mass, x_max, x_s, x_res);
    r.markdown += fmt::format(
        "**Why a short horizon.** The sheared packing is chaotic. The k = 2 run repeated from positions moved by "
        "{:.0e} d diverges with a rate of {:.3g} 1/s (least squares of ln max|dx| against t while it is below "
        "P d / k / 100), an e-folding time of {:.3g} ms. The coarsest run's position error passes the overlap scale "
        "P d / k = {:.3g} d at t = {} ms; from there the runs go through different rearrangements (the contact sets "
        "of the k = 0 run and the reference differ in {:.0f} pairs at t_h, {:.0f} at 1/8 cycle, of {} contacts), and the "
        "error saturates at the grain scale whatever dt is. The observed order of the positions against the horizon "
        "(figure) is within 2 +- 0.3 for the last time at t = {} ms and is {:.2g} at 1/8 cycle ({:.3g} ms): that fall is the "
        "divergence of chaotic trajectories (the finer runs reach the saturation later, which flattens the slope), "
        "not a loss of order of the scheme. Contact switching inside the horizon (the linear "
        "spring's force is continuous with a kink at contact) adds an O(dt^2) local velocity error per opening or "
        "closing, and a bounded number of them in a fixed horizon keep the global order 2, which is what the "
        "measurement at t_h shows. The ledger residual, a sum over all grains, has order {:.2g} at 1/8 cycle, and s "
        "{:.2g}.\n\n",
        eps, lam, 1e3 / lam, overlap_scale, t_div > 0.0 ? fmt::format("{:.3g}", t_div) : "(never)",
        mod.contacts_differ[0], c0.back(), href.contacts.size(), t_order > 0.0 ? fmt::format("{:.3g}", t_order) : "the end",
        o_max.back(), t_ms.back(), o_res.back(), o_s.back());
    double time_ratio_lo = 1e300, time_ratio_hi = 0.0;  // plain / modified seconds
    for (std::size_t i = 0; i < mod.seconds.size(); ++i) {
        time_ratio_lo = std::min(time_ratio_lo, pla.seconds[i] / mod.seconds[i]);
        time_ratio_hi = std::max(time_ratio_hi, pla.seconds[i] / mod.seconds[i]);
    }
    r.markdown += fmt::format(
        "**CVODE tolerance sweep** of the wall law at dt0, against rtol 1e-12 at dt0 (the same grain step, so only "
        "the wall's tolerance error remains), at t_h; CVODE's counters over the {} advances (one per grain step):\n\n{}\n"
        "For scale: the dt0 discretisation error of s is {:.3g} m (table above); the config's default rtol is {:.0e}. "
        "At the default rtol the wall's tolerance error of s is {:.2g} of the dt0 discretisation error. "
        "The wall's internal steps at rtol 1e-12 are {} at k = 0 and {} at k = {} (with {} times the advances): CVODE "
        "resolves the wall's own relaxation (rate k N_c / b_w), so its work grows far less than the number of grain "
        "steps. At rtol 1e-12 the wall takes {:.0f}% of the stepping time at dt0 (the time at rtol 1e-3 is the grains' "
        "share), so the dt sweeps' timings, all at rtol 1e-12, include that cost. At k = {} the plain scheme's position error is {:.3g} times the "
        "modified one's, in {:.2g} times its time; the two schemes evaluate the same forces per step, so that ratio "
        "is the noise of a shared machine ({:.2f} to {:.2f} over k = 0..{}).\n\n",
        r0.wall.advances, md_table({"rtol", "max ds (m)", "max dx (d)", "CVODE steps", "rhs evaluations", "Jacobians", "seconds"}, w_rows),
        mod.s[0], cell.cfg.scene.cell.wall_rtol, s_default / mod.s[0], r0.wall.steps, mod.runs.back().wall.steps, kmax,
        std::ldexp(1.0, kmax), 100.0 * (1.0 - w_sec.front() / mod.seconds[0]), kmax, pla.max.back() / mod.max.back(),
        pla.seconds.back() / mod.seconds.back(), time_ratio_lo, time_ratio_hi, kmax);
    std::vector<std::vector<std::string>> d_rows;
    for (std::size_t i = 0; i < dfl.dt.size(); ++i)
        d_rows.push_back({fmt::format("{}", i), g3(dfl.max[i]), g3(dfl.s[i]), fmt::format("{:.4f}", dfl.seconds[i]),
                          fmt::format("{:.4f}", mod.seconds[i])});
    // Where the default tolerance shows: the first k at which an error exceeds twice the rtol 1e-12 one.
    double x_ratio_hi = 0.0;
    int s_floor_k = -1;
    for (std::size_t i = 0; i < dfl.dt.size(); ++i) {
        x_ratio_hi = std::max(x_ratio_hi, dfl.max[i] / mod.max[i]);
        if (s_floor_k < 0 && dfl.s[i] > 2.0 * mod.s[i]) s_floor_k = static_cast<int>(i);
    }
    r.markdown += fmt::format(
        "The modified scheme at the default rtol {:.0e}, as a user runs it (work-precision panels). At k = 0 it "
        "takes {:.2g} of the time at rtol 1e-12; at k = {} its position error is {:.3g} times and its error of s "
        "{:.3g} times the ones at rtol 1e-12. So the default tolerance sets no visible floor on the positions in "
        "this range (at most {:.3g} times the rtol 1e-12 error at any k), and {}. "
        "Timings are the least of 3 runs on a shared machine.\n\n{}\n",
        rtol_default, dfl.seconds[0] / mod.seconds[0], kmax, dfl.max.back() / mod.max.back(), dfl.s.back() / mod.s.back(),
        x_ratio_hi,
        s_floor_k < 0 ? std::string("none on s either (within a factor 2 at every k)")
                      : fmt::format("it does set one on s from k = {} on (more than twice the rtol 1e-12 error "
                                    "there; {:.2g} m at k = {}), {:.2g} times the dt0 error of s",
                                    s_floor_k, dfl.s.back(), kmax, dfl.s.back() / mod.s[0]),
        md_table({"k", "max dx (d)", "max ds (m)", "seconds", "seconds at rtol 1e-12"}, d_rows));
    // How the tightest implicit run compares with the reference's own error.
    const double ref_err = mod.max.back() / 16.0;
    std::size_t best = 0;
    for (std::size_t i = 0; i < i_max.size(); ++i)
        if (i_max[i] < i_max[best]) best = i;
    const double p_imp = loglog_slope(imp_rtols, i_max);
    r.markdown += fmt::format(
        "**The implicit whole-system integrator** (integrator.method = \"cvode-bdf\": CVODE BDF with Newton and the "
        "sparse KLU Jacobian; the grains and the bottom wall's s are one ODE system, so there is no splitting between "
        "them), sampled at every dt0 (the engine's dt is only its output interval), from the same compressed state, "
        "against the same velocity-Verlet reference, atol = rtol / 100 d. Counters are CVODE's over the horizon; "
        "seconds of that one run:\n\n{}\n"
        "The position error falls with the tolerance as rtol^{:.2g} (least squares over the sweep); the "
        "smallest, {:.3g} d at rtol {:.0e}, is {:.2g} times the reference's own error estimate ({:.2g} d) and "
        "{:.2g} times that plus the implicit run's tolerance scale rtol L ({:.2g} d), the ratio the criterion "
        "below bounds: the two integrators, built independently, agree to within their error estimates combined. "
        "At equal position error "
        "the implicit integrator costs more than velocity-Verlet at this stiffness (work-precision panels): a "
        "contact is about 180 times underdamped, so BDF has to resolve the ringing with steps shorter than a "
        "collision, and each step costs Newton iterations with a sparse factorization (notes/performance.md). It is "
        "the reference and the solver for stiff and overdamped cases, not the production integrator at the paper's "
        "k.\n",
        md_table({"rtol", "max dx (d)", "rms dx (d)", "max ds (m)", "|residual| (J)", "CVODE steps", "rhs evaluations",
                  "Jacobians", "factorizations", "error-test failures", "seconds"},
                 i_rows),
        p_imp, i_max[best], imp_rtols[best], i_max[best] / ref_err, ref_err,
        i_max[best] / (ref_err + imp_rtols[best] * edge), imp_rtols[best] * edge);

    // time.dt = "auto" (core/auto_dt.hpp) on this cell: the chooser reads the
    // contact network at t = 0, picks dt for a target at t_h, and the run at
    // that dt (rounded down so that t_h is a whole number of steps) is
    // measured against the reference, as the dt series are. The model's
    // constant C is what this study measured on its full-mode cell (auto_dt.cpp);
    // the C this cell gives at dt0 is reported beside it.
    NetworkFrequency net;
    {
        CellSimOptions o = base;
        o.dt = plan.dt0;
        net = network_frequency(*shear_from(cell, o).engine);
    }
    const double measured_c = mod.rms[0] / predicted_error(net, plan.dt0, t_h) * auto_dt_error_constant();
    std::vector<std::vector<std::string>> a_rows;
    double auto_worst = 0.0;  // the largest |log2(error / target)|
    Json auto_runs = Json::array();
    for (const double target : {1e-4, 1e-5, 1e-6}) {
        const AutoDt a = choose_dt(net, target, t_h);
        const auto steps = static_cast<std::int64_t>(std::ceil(t_h / a.dt - 1e-9));
        CellSimOptions o = base;
        o.dt = t_h / static_cast<double>(steps);
        CellSim sim = shear_from(cell, o);
        sim.engine->run(steps);
        const Eigen::Matrix3Xd x = sim.positions_by_id();
        double err = 0.0;  // rms over the free grains, as the target
        for (const std::int64_t id : ids) err += (x.col(id) - href.x.col(id)).squaredNorm() / (d * d);
        err = std::sqrt(err / static_cast<double>(ids.size()));
        auto_worst = std::max(auto_worst, std::abs(std::log2(err / target)));
        a_rows.push_back({g3(target), g3(a.dt), fmt::format("{}", steps), g3(a.predicted_error), g3(err),
                          fmt::format("{:.2f}", err / target), fmt::format("{:.3f}", a.omega_dt),
                          a.stability_limited ? "stability" : "error"});
        Json j = Json::object();
        j.set("target", target).set("dt", a.dt).set("steps", steps).set("predicted", a.predicted_error).set("error", err);
        auto_runs.push(std::move(j));
    }
    r.markdown += fmt::format(
        "\n**time.dt = \"auto\"** (core/auto_dt.hpp). The chooser reads this cell's contact network at t = 0: "
        "omega_max = {:.4g} 1/s (power iteration, {} iterations; omega_0 = sqrt(2k/m) = {:.4g} 1/s), {} contacts "
        "with a free grain, mean overlap {:.3g} d. Its model of the rms position error of the free grains at t_h is "
        "C delta_mean (omega_max dt)^2 (omega_max t_h) with C = {:.4g}; at dt0 this cell gives C = {:.4g} (the "
        "modified scheme's rms error {:.3g} d). For each target, the chosen dt (rounded down to a whole number of "
        "steps to t_h) is run and measured against the reference:\n\n{}\n",
        net.omega_max, net.iterations, net.omega_0, net.contacts, net.mean_overlap, auto_dt_error_constant(),
        measured_c, mod.rms[0],
        md_table({"target (d, rms)", "chosen dt (s)", "steps to t_h", "predicted (d)", "measured (d)", "measured / target",
                  "omega_max dt", "limited by"},
                 a_rows));
    r.json.set("auto_dt", std::move(auto_runs)).set("auto_dt_measured_c", measured_c);
    r.json.set("network_omega_max", net.omega_max).set("network_mean_overlap", net.mean_overlap);

    const std::string why = "velocity-Verlet is second order for forces that are Lipschitz in x (the linear spring "
                            "with its kink at contact is); the trapezoidal drag is second order; the wall splitting "
                            "(linear interpolation of the grains over a step) is second order. 0.3 allows the "
                            "curvature of a fit whose largest dt is near the edge of the asymptotic range";
    r.check("order_positions_max", "observed order, positions (max over grains), modified velocity-Verlet, at t_h", p_max, 1.7, 2.3, "2 +- 0.3", why);
    r.check("order_positions_rms", "observed order, positions (rms over grains), modified velocity-Verlet, at t_h", p_rms, 1.7, 2.3, "2 +- 0.3", why);
    r.check("order_wall", "observed order, wall coordinate s, modified velocity-Verlet, at t_h", p_s, 1.7, 2.3, "2 +- 0.3", why);
    r.check("order_ledger", "observed order, ledger residual, modified velocity-Verlet, at t_h", p_res, 1.7, 2.3, "2 +- 0.3",
            "the ledger's path integrals are trapezoidal and the integrator's energy error is O(dt^2)");
    r.check("wall_tolerance", "wall tolerance error of s at the default rtol / dt0 discretisation error of s", s_default / mod.s[0], 0.0, 1.0,
            "< 1", "the default CVODE tolerance must not be what limits the accuracy at the paper's dt");
    r.check("implicit_tightest", "implicit (cvode-bdf) at its tightest rtol: max position error against the Verlet reference, over the "
            "reference's own error estimate plus the implicit run's tolerance scale",
            i_max[best] / (ref_err + imp_rtols[best] * edge), 0.0, 10.0, "< 10",
            fmt::format("independent integrators of one ODE system agree to within their error estimates: the "
                        "reference's (the k = kmax error / 16, order 2) and CVODE's (rtol |x|, |x| ~ L = edge d, in "
                        "d, a local error per step); 10 allows the growth of local errors over the horizon, e^(lambda "
                        "t_h) = {:.2g} at the measured divergence rate lambda", std::exp(lam * t_h)));
    r.check("auto_dt_meets_target", "time.dt = \"auto\": the largest |log2(measured error / target)| over the "
            "targets 1e-4, 1e-5, 1e-6 d at t_h",
            auto_worst, 0.0, 1.0, "<= 1",
            "the chosen dt meets its error target within a factor of two either way (issue 21); the model's C is "
            "this study's full-mode measurement, so the quick mode's smaller cell and other packing test how it "
            "carries over");
    if (q)
        r.check("cpu_time", "quick-mode CPU time of this study (s)", cpu_seconds() - cpu_started, 0.0, 120.0, "< 120",
                "the whole quick harness must run in under 5 minutes on one core; CPU time, so that a loaded "
                "machine does not fail it");

    // Plots.
    auto both = [&](const std::vector<double>& a, const std::vector<double>& b, const std::string& la, const std::string& lb) {
        return std::vector<validation::Series>{{la, mod.dt, a, "o-"}, {lb, pla.dt, b, "s--"}};
    };
    std::vector<double> dt2;
    for (const double h : mod.dt) dt2.push_back(mod.max[0] * (h / mod.dt[0]) * (h / mod.dt[0]));
    auto pos = both(mod.max, pla.max, "modified VV, max", "plain VV, max");
    pos.push_back({"modified VV, rms", mod.dt, mod.rms, "o:"});
    pos.push_back({"plain VV, rms", pla.dt, pla.rms, "s:"});
    pos.push_back({"dt^2", mod.dt, dt2, "k-"});
    r.plots.push_back({"timestep_positions.png", fmt::format("Free grains' position error at t = {:.3g} ms", 1e3 * t_h),
                       "dt (s)", "position error (d)", true, true, pos});
    r.plots.push_back({"timestep_wall.png", fmt::format("Wall coordinate error at t = {:.3g} ms", 1e3 * t_h), "dt (s)",
                       "|s - s_ref| (m)", true, true, both(mod.s, pla.s, "modified VV", "plain VV")});
    r.plots.push_back({"timestep_ledger.png", fmt::format("Energy ledger residual at t = {:.3g} ms", 1e3 * t_h), "dt (s)",
                       "|residual| (J)", true, true, both(mod.residual, pla.residual, "modified VV", "plain VV")});
    r.plots.push_back({"timestep_horizon.png", "Observed order (modified VV) against the horizon", "t (ms)",
                       "observed order", false, false,
                       {{"positions, max", t_ms, o_max, "o-"}, {"wall s", t_ms, o_s, "s-"}, {"ledger residual", t_ms, o_res, "^-"}}});
    std::vector<validation::Series> div;
    for (int k = 0; k <= kmax; ++k)
        div.push_back({fmt::format("dt = {:.3g} s", mod.dt[static_cast<std::size_t>(k)]), t_ms,
                       err_t[static_cast<std::size_t>(k)], "-"});
    div.push_back({fmt::format("dt = {:.3g} s, from a {:.0e} d perturbation", mod.dt[2], eps), t_ms, growth, "k--"});
    div.push_back({"overlap scale P d / k", {t_ms.front(), t_ms.back()}, {overlap_scale, overlap_scale}, "r:"});
    r.plots.push_back({"timestep_divergence.png", "Max position error against the reference along the run", "t (ms)",
                       "max |dx| (d)", false, true, div});
    r.plots.push_back({"timestep_work_precision.png", fmt::format("Work-precision: positions at t = {:.3g} ms", 1e3 * t_h),
                       "wall-clock seconds", "max position error (d)", true, true,
                       {{"modified VV (dt sweep, rtol 1e-12)", mod.seconds, mod.max, "o-"},
                        {"plain VV (dt sweep, rtol 1e-12)", pla.seconds, pla.max, "s--"},
                        {fmt::format("modified VV (dt sweep, default rtol {:.0e})", rtol_default), dfl.seconds, dfl.max, "d-."},
                        {"cvode-bdf whole system (rtol sweep)", i_sec, i_max, "^-"}}});
    r.plots.push_back({"timestep_work_precision_wall.png", fmt::format("Work-precision: wall s at t = {:.3g} ms", 1e3 * t_h),
                       "wall-clock seconds", "|s - s_ref| (m)", true, true,
                       {{"modified VV (dt sweep, rtol 1e-12)", mod.seconds, mod.s, "o-"},
                        {"plain VV (dt sweep, rtol 1e-12)", pla.seconds, pla.s, "s--"},
                        {fmt::format("modified VV (dt sweep, default rtol {:.0e})", rtol_default), dfl.seconds, dfl.s, "d-."},
                        {"CVODE rtol 1e-3..1e-10 at dt0 (vs rtol 1e-12)", w_sec, w_s, "^-"},
                        {"cvode-bdf whole system (rtol sweep)", i_sec, i_s, "v-"}}});
    r.plots.push_back({"timestep_cvode.png", "CVODE wall at dt0: error of s against its work (rtol 1e-3 left ... 1e-10 right)",
                       "right-hand-side evaluations to t_h", "|s - s_ref| (m)", true, true, {{"", w_rhs, w_s, "o-"}}});

    Json j = Json::object();
    j.set("edge_d", edge).set("free_grains", static_cast<std::int64_t>(ids.size())).set("dt0", plan.dt0);
    j.set("horizon_s", t_h).set("kmax", kmax).set("kref", kref);
    j.set("dt", mod.dt).set("modified_max", mod.max).set("modified_rms", mod.rms).set("modified_s", mod.s);
    j.set("modified_residual", mod.residual).set("modified_seconds", mod.seconds).set("contacts_differing", mod.contacts_differ);
    j.set("plain_max", pla.max).set("plain_rms", pla.rms).set("plain_s", pla.s).set("plain_residual", pla.residual);
    j.set("plain_seconds", pla.seconds);
    j.set("default_rtol_max", dfl.max).set("default_rtol_s", dfl.s).set("default_rtol_seconds", dfl.seconds);
    j.set("order_modified", Json::object().set("max", p_max).set("rms", p_rms).set("s", p_s).set("residual", p_res));
    j.set("order_plain", Json::object().set("max", x_max).set("rms", x_rms).set("s", x_s).set("residual", x_res));
    j.set("horizon_ms", t_ms).set("order_max_vs_horizon", o_max).set("order_s_vs_horizon", o_s).set("order_residual_vs_horizon", o_res);
    j.set("lyapunov_rate", lam).set("divergence_ms", t_div);
    j.set("cvode_rtol", rtols).set("cvode_s_error", w_s).set("cvode_max_error", w_x).set("cvode_seconds", w_sec);
    j.set("cvode_steps", w_steps).set("cvode_rhs", w_rhs);
    j.set("implicit_rtol", imp_rtols).set("implicit_max", i_max).set("implicit_rms", i_rms).set("implicit_s", i_s);
    j.set("implicit_residual", i_res).set("implicit_seconds", i_sec).set("implicit_steps", i_steps);
    j.set("implicit_rhs", i_rhs).set("implicit_factorizations", i_fact).set("implicit_order_in_rtol", p_imp);
    r.json = std::move(j);
    return r;
}

}  // namespace shearcell::validation
