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
//
// Staged: timestep_runs (here) measures every error and cost into the runs
// file DIR/timestep.runs.json; timestep_analysis (timestep_analysis.cpp) fits
// the orders and writes the section and the criteria from it.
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

}  // namespace

Json timestep_runs(const StudyContext& ctx) {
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

    // The errors along the run (every sample, every k) and the coarsest run's
    // contact set against the reference's.
    Json along = Json::object(), a_max = Json::array(), a_s = Json::array(), a_res = Json::array();
    std::vector<double> t_ms, c0;
    for (int j = 1; j <= plan.samples; ++j) {
        t_ms.push_back(1e3 * t_of(j));
        c0.push_back(static_cast<double>(set_difference_size(mod.runs[0].at[static_cast<std::size_t>(j)].contacts,
                                                             ref.at[static_cast<std::size_t>(j)].contacts)));
    }
    for (int k = 0; k <= kmax; ++k) {
        const Run& run = mod.runs[static_cast<std::size_t>(k)];
        std::vector<double> mx, ss, rs;
        for (int j = 1; j <= plan.samples; ++j) {
            const Errors e = errors(run, ref, j, ids, d, plan.every);
            mx.push_back(e.max);
            ss.push_back(e.s);
            rs.push_back(std::abs(run.at[static_cast<std::size_t>(j)].residual));
        }
        a_max.push(Json::numbers(mx));
        a_s.push(Json::numbers(ss));
        a_res.push(Json::numbers(rs));
    }
    along.set("t_ms", t_ms).set("max", std::move(a_max)).set("s", std::move(a_s)).set("residual", std::move(a_res));
    along.set("contacts_differing_k0", c0);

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

    // CVODE tolerance sweep of the wall law at dt0, against rtol 1e-12 at dt0
    // (the dt series' k = 0 run: the same dt, so the grains' discretisation error cancels).
    const std::vector<double> rtols{1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
    const Run& wref = mod.runs[0];  // rtol 1e-12 at dt0
    std::vector<double> w_s, w_x, w_sec, w_steps, w_rhs, w_jac;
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
        w_jac.push_back(static_cast<double>(run.wall.jac_evals));
    }

    // The implicit whole-system integrator (CVODE BDF + KLU: grains and the
    // bottom wall in one system, no splitting), a tolerance sweep sampled at
    // every dt0 up to t_h, against the same Verlet reference.
    // (rtol 1e-9 and 1e-10 at L = 8 d took over 20 minutes together: left out.)
    const std::vector<double> imp_rtols{1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
    Plan short_plan = plan;
    short_plan.samples = plan.horizon;
    std::vector<double> i_max, i_rms, i_s, i_res, i_sec, i_steps, i_rhs, i_jac, i_fact, i_etf;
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
        i_jac.push_back(static_cast<double>(st.jac_evals));
        i_etf.push_back(static_cast<double>(st.error_test_failures));
    }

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
        Json j = Json::object();
        j.set("target", target).set("dt", a.dt).set("steps", steps).set("predicted", a.predicted_error).set("error", err);
        j.set("omega_dt", a.omega_dt).set("stability_limited", a.stability_limited);
        auto_runs.push(std::move(j));
    }

    const auto series_json = [](const DtSeries& x) {
        std::vector<double> steps;
        for (const Run& run : x.runs) steps.push_back(static_cast<double>(run.wall.steps));
        Json j = Json::object();
        j.set("dt", x.dt).set("max", x.max).set("rms", x.rms).set("s", x.s).set("residual", x.residual);
        j.set("seconds", x.seconds).set("contacts_differing", x.contacts_differ).set("wall_steps", steps);
        return j;
    };
    Json out = Json::object();
    out.set("edge", edge).set("free_grains", static_cast<std::int64_t>(ids.size())).set("dt0", plan.dt0);
    out.set("per_cycle", per_cycle).set("every", plan.every).set("horizon", plan.horizon).set("samples", plan.samples);
    out.set("kmax", kmax).set("kref", kref).set("horizon_s", t_h).set("wall_atol_s", cell.cfg.scene.cell.wall_atol_s);
    out.set("material", material_json(mat)).set("wall_rtol_default", rtol_default).set("overlap_scale", overlap_scale).set("s_floor", s_floor);
    out.set("reference_contacts", static_cast<std::int64_t>(href.contacts.size()));
    out.set("modified", series_json(mod)).set("plain", series_json(pla)).set("default_rtol", series_json(dfl));
    out.set("wall_advances", static_cast<std::int64_t>(mod.runs[0].wall.advances)).set("along", std::move(along));
    out.set("perturbation", eps).set("perturbed_growth", growth).set("lyapunov_rate", lam);
    Json ws = Json::object();
    ws.set("rtol", rtols).set("s", w_s).set("max", w_x).set("seconds", w_sec).set("steps", w_steps).set("rhs", w_rhs);
    ws.set("jacobians", w_jac);
    Json im = Json::object();
    im.set("rtol", imp_rtols).set("max", i_max).set("rms", i_rms).set("s", i_s).set("residual", i_res);
    im.set("seconds", i_sec).set("steps", i_steps).set("rhs", i_rhs).set("jacobians", i_jac);
    im.set("factorizations", i_fact).set("error_test_failures", i_etf);
    out.set("wall_sweep", std::move(ws)).set("implicit", std::move(im));
    Json nj = Json::object();
    nj.set("omega_max", net.omega_max).set("omega_0", net.omega_0).set("mean_overlap", net.mean_overlap);
    nj.set("contacts", static_cast<std::int64_t>(net.contacts)).set("iterations", net.iterations);
    out.set("network", std::move(nj)).set("auto_dt", std::move(auto_runs));
    out.set("cpu_seconds", cpu_seconds() - cpu_started);
    return out;
}

}  // namespace shearcell::validation
