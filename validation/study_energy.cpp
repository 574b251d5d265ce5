// Study 3: the energy ledger on a shear run (issue 6). The ledger's system is
// the free grains:
//     dE_kin + dE_spring + dE_grav = W_walls - D_drag (+ W_fluid),
// W_walls the work of every wall grain and backstop on them (it includes the
// load's work, which reaches the grains through the bottom wall), D_drag the
// grains' drag dissipation. The residual (EnergyLedger::residual) is the
// balance error; it is measured over one shear cycle against dt, with the
// paper's drag b and with b = 0 for the grains (the wall keeps its drag N_b b),
// and for the plain velocity-Verlet scheme for comparison.
#include "cell_fixture.hpp"
#include "study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

namespace shearcell::validation {

namespace {

// Ledger terms at one sample, J, relative to t = 0.
struct Terms {
    double t = 0.0;  // s
    double kinetic = 0.0, spring = 0.0, gravity = 0.0, walls = 0.0, drag = 0.0, fluid = 0.0, residual = 0.0;
};

struct CycleRun {
    std::vector<Terms> at;        // every `every` steps of dt0, and at the cycle's end
    double max_residual = 0.0;    // J: max |residual| over every step of the cycle
    double seconds = 0.0;         // s of stepping
};

CycleRun cycle_run(const CompressedCell& c, CellSimOptions opt, double dt0, std::int64_t steps0, std::int64_t every, int k) {
    opt.dt = dt0 / std::ldexp(1.0, k);
    CellSim sim = shear_from(c, opt);
    const EnergyLedger l0 = sim.engine->ledger();
    CycleRun run;
    auto sample = [&] {
        const EnergyLedger& l = sim.engine->ledger();
        run.at.push_back({sim.engine->time(), l.kinetic - l0.kinetic, l.spring - l0.spring, l.gravity - l0.gravity,
                          l.work_driven + l.work_load, l.drag_dissipated, l.fluid_work, l.residual()});
    };
    sample();
    const std::int64_t steps = steps0 << k, per = every << k;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::int64_t s = 1; s <= steps; ++s) {
        sim.engine->step();
        run.max_residual = std::max(run.max_residual, std::abs(sim.engine->ledger().residual()));
        if (s % per == 0) sample();
    }
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return run;
}

struct Sweep {
    std::string label;
    std::vector<CycleRun> runs;
    std::vector<double> dt, max_res, end_res, rel_walls, rel_drag;
    double order_max = 0.0, order_end = 0.0;
};

Sweep sweep(const std::string& label, const CompressedCell& c, const CellSimOptions& opt, double dt0, std::int64_t steps0,
            std::int64_t every, int kmax) {
    Sweep s;
    s.label = label;
    for (int k = 0; k <= kmax; ++k) {
        s.runs.push_back(cycle_run(c, opt, dt0, steps0, every, k));
        const Terms& e = s.runs.back().at.back();
        s.dt.push_back(dt0 / std::ldexp(1.0, k));
        s.max_res.push_back(s.runs.back().max_residual);
        s.end_res.push_back(std::abs(e.residual));
        s.rel_walls.push_back(std::abs(e.residual) / std::abs(e.walls));
        s.rel_drag.push_back(e.drag > 0.0 ? std::abs(e.residual) / e.drag : std::nan(""));
    }
    s.order_max = loglog_slope(s.dt, s.max_res);
    s.order_end = loglog_slope(s.dt, s.end_res);
    return s;
}

std::string ratios(const std::vector<double>& y) {
    std::string out;
    for (std::size_t i = 0; i + 1 < y.size(); ++i) out += fmt::format("{}{:.2f}", i ? ", " : "", y[i] / y[i + 1]);
    return out;
}

double rmin(const std::vector<double>& y) {
    double m = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i + 1 < y.size(); ++i) m = std::min(m, y[i] / y[i + 1]);
    return m;
}
double rmax(const std::vector<double>& y) {
    double m = 0.0;
    for (std::size_t i = 0; i + 1 < y.size(); ++i) m = std::max(m, y[i] / y[i + 1]);
    return m;
}

std::string g3(double v) { return std::isfinite(v) ? fmt::format("{:.3g}", v) : "-"; }

}  // namespace

StudyResult study_energy(const StudyContext& ctx) {
    StudyResult r;
    const auto started = std::chrono::steady_clock::now();
    const bool q = ctx.quick();
    const double omega = 10.0 * std::numbers::pi;  // rad/s: one cycle is 0.2 s
    const std::int64_t per_cycle = 4560;            // the paper's dt, 4.386e-5 s
    const double edge = q ? 5.0 : 8.0, amplitude = 0.1;
    const CompressedCell cell = compressed_cell(cell_config(edge, amplitude, omega, per_cycle, 2), ctx.work / "compress");
    const double dt0 = 2.0 * std::numbers::pi / omega / static_cast<double>(per_cycle);
    const std::int64_t every = 95;  // steps of dt0 between samples: 48 per cycle
    const int kmax = q ? 4 : 5;

    CellSimOptions with_drag;  // the config's wall rtol (1e-7): the ledger books the wall's actual moves
    CellSimOptions no_drag;
    no_drag.drag = false;
    CellSimOptions plain;
    plain.drag_scheme = DragScheme::explicit_half_step;
    const Sweep b = sweep("modified VV, b = paper's", cell, with_drag, dt0, per_cycle, every, kmax);
    const Sweep b0 = sweep("modified VV, b = 0", cell, no_drag, dt0, per_cycle, every, kmax);
    const Sweep pl = sweep("plain VV, b = paper's", cell, plain, dt0, per_cycle, every, kmax);

    std::vector<std::vector<std::string>> rows;
    for (const Sweep* s : {&b, &b0, &pl})
        for (std::size_t k = 0; k < s->dt.size(); ++k) {
            const Terms& e = s->runs[k].at.back();
            rows.push_back({s->label, fmt::format("{}", k), fmt::format("{:.4g}", s->dt[k]), g3(e.walls), g3(e.drag),
                            g3(e.kinetic + e.spring + e.gravity), g3(e.residual), g3(s->max_res[k]), g3(s->rel_walls[k]),
                            g3(s->rel_drag[k]), fmt::format("{:.2f}", s->runs[k].seconds)});
        }
    const Terms& e0 = b.runs[0].at.back();
    int positive = 0;
    for (const CycleRun& run : b.runs) positive += run.at.back().residual > 0.0 ? 1 : 0;
    const auto n_runs = static_cast<int>(b.runs.size());
    const std::string sign_text = positive == n_runs ? "positive" : positive == 0 ? "negative" : "of either sign";
    const std::string sign_more = positive == n_runs ? "more" : positive == 0 ? "less" : "more or less";
    r.markdown = fmt::format(
        "One shear cycle (A = {}, omega = 10 pi rad/s, 0.2 s) of a cell of L = {} d (seed 2, the paper's material "
        "and P, compressed once), from the same state at dt = dt0 2^-k, k = 0..{}, dt0 = {:.4g} s (the paper's). "
        "The ledger's system is the free grains: W_walls is the work of all wall grains and backstops on them, "
        "which includes the load's work reaching them through the bottom wall; D_drag is their drag "
        "dissipation (0 with b = 0: the grains then have no drag, the bottom wall keeps its N_b b). The residual "
        "(E - E0) - (W_walls - D_drag) is exact at the step ends for the state energies and trapezoidal for the "
        "path integrals. It is tracked at every step; the table gives it at the cycle's end and its maximum over "
        "the cycle, and relative to W_walls and D_drag at the end. The wall's CVODE runs at the config's rtol "
        "{:.0e} (the ledger books the wall grains' actual moves, so the wall's tolerance does not enter the "
        "residual).\n\n{}\n",
        amplitude, edge, kmax, dt0, cell.cfg.scene.cell.wall_rtol,
        md_table({"run", "k", "dt (s)", "W_walls (J)", "D_drag (J)", "dE (J)", "residual at the end (J)", "max |residual| (J)",
                  "/ W_walls", "/ D_drag", "seconds"},
                 rows));
    r.markdown += fmt::format(
        "\nObserved order of the residual (least-squares slope over k = 0..{}):\n\n{}\n"
        "Pairwise ratios of max |residual|, e(dt)/e(dt/2): {} {}; {} {}; {} {}.\n\n",
        kmax,
        md_table({"run", "max |residual| over the cycle", "|residual| at the cycle's end"},
                 {{b.label, g3(b.order_max), g3(b.order_end)},
                  {b0.label, g3(b0.order_max), g3(b0.order_end)},
                  {pl.label, g3(pl.order_max), g3(pl.order_end)}}),
        b.label, ratios(b.max_res), b0.label, ratios(b0.max_res), pl.label, ratios(pl.max_res));
    r.markdown += fmt::format(
        "At the paper's dt the residual after one cycle is {:.2g} of the walls' work and {:.2g} of the dissipated "
        "energy with the paper's drag. Over a full cycle the runs at different dt have diverged (the packing is "
        "chaotic: study timestep), so each dt follows its own trajectory; the residual is a sum over all grains "
        "and contacts and its coefficient of dt^2 differs from run to run: the pairwise ratios range from {:.3g} to "
        "{:.3g} with the paper's b and from {:.3g} to {:.3g} with b = 0 (4 for an exact dt^2). That is why the "
        "maximum over the cycle (a norm over the run) is asserted rather than the value at one instant, which can "
        "pass through zero. The residual at the cycle's end is {} for every dt of the b = paper's sweep (energy "
        "{} than the sources account for).\n\nThe plain scheme's residual over the cycle has order {:.2g}, and at "
        "k = {} it is {:.3g} times the modified scheme's: its half-step lag of the drag changes the trajectory at "
        "first order (study timestep shows it in s), but over a cycle its ledger's balance error is as large as "
        "the modified scheme's, so the O(dt^2) terms the two schemes share dominate it. The drag is not the "
        "main source either: with b = 0 the maximum residual at dt0 is {:.3g} times the one with the paper's b.\n",
        b.rel_walls[0], b.rel_drag[0], rmin(b.max_res), rmax(b.max_res), rmin(b0.max_res), rmax(b0.max_res), sign_text, sign_more, pl.order_max, kmax, pl.max_res.back() / b.max_res.back(),
        b0.max_res[0] / b.max_res[0]);

    // A failing order is said in the text, with what the data show about it.
    for (const Sweep* sw : {&b, &b0}) {
        if (std::abs(sw->order_max - 2.0) <= 0.3) continue;
        int pos = 0;
        for (const CycleRun& run : sw->runs) pos += run.at.back().residual > 0.0 ? 1 : 0;
        r.markdown += fmt::format(
            "\n**The order for {} is {:.3g}, outside 2 +- 0.3, and the criterion fails.** The pairwise ratios are {}; "
            "the residual at the cycle's end is positive in {} of {} runs and negative in the others, so the "
            "maximum over the cycle comes from different episodes of the diverged runs. This study does not "
            "explain the departure from dt^2; it is reported, not corrected.\n",
            sw->label, sw->order_max, ratios(sw->max_res), pos, sw->runs.size());
    }
    const std::string why = "the state energies are exact at the step ends, the path integrals (drag, the walls' "
                            "work as the trapezoid in space of the wall grains' forces) are trapezoidal, O(dt^2), and "
                            "the integrator's energy error is O(dt^2); 0.3 allows the run-to-run scatter of the "
                            "coefficient over a full cycle of diverged trajectories";
    r.check("observed order of max |residual| over a cycle, modified VV, b = paper's", b.order_max, 1.7, 2.3, "2 +- 0.3", why);
    r.check("observed order of max |residual| over a cycle, modified VV, b = 0", b0.order_max, 1.7, 2.3, "2 +- 0.3", why);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (q)
        r.check("quick-mode run time of this study (s)", secs, 0.0, 120.0, "< 120",
                "the whole quick harness must run in under 5 minutes on one core");

    std::vector<double> dt2;
    for (const double h : b.dt) dt2.push_back(b.max_res[0] * (h / b.dt[0]) * (h / b.dt[0]));
    r.plots.push_back({"energy_residual_dt.png", "Ledger residual over one cycle against dt", "dt (s)", "|residual| (J)", true, true,
                       {{b.label + ", max over cycle", b.dt, b.max_res, "o-"},
                        {b.label + ", at the end", b.dt, b.end_res, "o:"},
                        {b0.label + ", max over cycle", b0.dt, b0.max_res, "s-"},
                        {b0.label + ", at the end", b0.dt, b0.end_res, "s:"},
                        {pl.label + ", max over cycle", pl.dt, pl.max_res, "^--"},
                        {"dt^2", b.dt, dt2, "k-"}}});
    auto column = [](const CycleRun& run, double Terms::*m) {
        std::vector<double> v;
        for (const Terms& t : run.at) v.push_back(t.*m);
        return v;
    };
    std::vector<double> t_s = column(b.runs[0], &Terms::t);
    r.plots.push_back({"energy_terms.png", fmt::format("Ledger terms over one cycle, b = paper's, dt = {:.4g} s", dt0), "t (s)",
                       "energy (J, from t = 0)", false, false,
                       {{"dE_kin", t_s, column(b.runs[0], &Terms::kinetic), "-"},
                        {"dE_spring", t_s, column(b.runs[0], &Terms::spring), "-"},
                        {"dE_grav", t_s, column(b.runs[0], &Terms::gravity), "-"},
                        {"W_walls", t_s, column(b.runs[0], &Terms::walls), "-"},
                        {"D_drag", t_s, column(b.runs[0], &Terms::drag), "-"},
                        {"residual", t_s, column(b.runs[0], &Terms::residual), "k--"}}});
    std::vector<validation::Series> rt;
    for (std::size_t k = 0; k < b.runs.size(); ++k) {
        std::vector<double> a;
        for (const Terms& t : b.runs[k].at) a.push_back(std::abs(t.residual));
        rt.push_back({fmt::format("k = {}", k), column(b.runs[k], &Terms::t), a, "-"});
    }
    r.plots.push_back({"energy_residual_time.png", "|residual| along the cycle, b = paper's", "t (s)", "|residual| (J)", false, true, rt});

    Json j = Json::object();
    j.set("edge_d", edge).set("amplitude", amplitude).set("dt", b.dt);
    for (const Sweep* s : {&b, &b0, &pl}) {
        Json o = Json::object();
        o.set("max_residual", s->max_res).set("end_residual", s->end_res).set("relative_to_walls", s->rel_walls);
        o.set("relative_to_drag", s->rel_drag).set("order_max", s->order_max).set("order_end", s->order_end);
        j.set(s->label, std::move(o));
    }
    j.set("walls_work_end_k0", e0.walls).set("drag_end_k0", e0.drag);
    r.json = std::move(j);
    return r;
}

}  // namespace shearcell::validation
