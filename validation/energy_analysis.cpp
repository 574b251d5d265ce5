// Study 3, its analysis (study_energy.cpp has the runs and the design): the
// residual's order with and without drag, the b = 0 ensemble, the
// contact-event model and the gas, from the runs file alone.
#include "energy_parts.hpp"

#include "cell_fixture.hpp"
#include "study.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

namespace shearcell::validation {

namespace {

struct Sweep {
    std::string label;
    std::vector<CycleRun> runs;
    std::vector<double> dt, max_res, end_res, rms_res, rel_walls, rel_drag;
    double order_max = 0.0, order_end = 0.0;
};

// A sweep's runs at dt0 2^-k, k = 0, 1, ..., and what the report reads off them.
Sweep summarize(const std::string& label, std::vector<CycleRun> runs, double dt0) {
    Sweep s;
    s.label = label;
    s.runs = std::move(runs);
    for (std::size_t k = 0; k < s.runs.size(); ++k) {
        const Terms& e = s.runs[k].at.back();
        s.dt.push_back(dt0 / std::ldexp(1.0, static_cast<int>(k)));
        s.max_res.push_back(s.runs[k].max_residual);
        s.end_res.push_back(std::abs(e.residual));
        s.rms_res.push_back(s.runs[k].rms_residual);
        s.rel_walls.push_back(std::abs(e.residual) / std::abs(e.walls));
        s.rel_drag.push_back(e.drag > 0.0 ? std::abs(e.residual) / e.drag : std::nan(""));
    }
    s.order_max = loglog_slope(s.dt, s.max_res);
    s.order_end = loglog_slope(s.dt, s.end_res);
    return s;
}

// The b = 0 sweep over independently deposited packings: per dt, statistics
// over the seeds of each run's max |residual| and time-RMS residual.
struct Ensemble {
    std::vector<std::uint64_t> seeds;
    std::vector<Sweep> sweeps;                 // one per seed
    std::vector<double> rms_max, median_max, min_max, max_max, rms_rms;  // per dt, J
    std::vector<double> seed_orders;           // order of max |residual| of each seed's sweep
    double order_rms_max = 0.0, order_median_max = 0.0, order_rms_rms = 0.0;
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Ensemble ensemble(std::vector<std::uint64_t> seeds, std::vector<Sweep> sweeps) {
    Ensemble e;
    e.seeds = std::move(seeds);
    e.sweeps = std::move(sweeps);
    const std::vector<double>& dt = e.sweeps.front().dt;
    for (std::size_t k = 0; k < dt.size(); ++k) {
        std::vector<double> m, t;
        for (const Sweep& s : e.sweeps) {
            m.push_back(s.max_res[k]);
            t.push_back(s.rms_res[k]);
        }
        const auto rms = [](const std::vector<double>& v) {
            double a = 0.0;
            for (const double x : v) a += x * x;
            return std::sqrt(a / static_cast<double>(v.size()));
        };
        e.rms_max.push_back(rms(m));
        e.median_max.push_back(median(m));
        e.min_max.push_back(*std::min_element(m.begin(), m.end()));
        e.max_max.push_back(*std::max_element(m.begin(), m.end()));
        e.rms_rms.push_back(rms(t));
    }
    for (const Sweep& s : e.sweeps) e.seed_orders.push_back(s.order_max);
    e.order_rms_max = loglog_slope(dt, e.rms_max);
    e.order_median_max = loglog_slope(dt, e.median_max);
    e.order_rms_rms = loglog_slope(dt, e.rms_rms);
    return e;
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

}  // namespace

// The analysis: the orders, the ensemble, the contact-event model and the gas
// from the runs alone.
StudyResult energy_analysis(const Json& in, const StudyContext& ctx) {
    StudyResult r;
    const bool q = ctx.quick();
    const double edge = in.at("edge").num(), amplitude = in.at("amplitude").num(), dt0 = in.at("dt0").num();
    const int kmax = static_cast<int>(in.at("kmax").num());
    const Sweep b = summarize("modified VV, b = paper's", runs_from(in.at("drag")), dt0);
    const Sweep b0 = summarize("modified VV, b = 0", runs_from(in.at("no_drag")), dt0);
    const Sweep pl = summarize("plain VV, b = paper's", runs_from(in.at("plain")), dt0);
    std::vector<std::uint64_t> seeds;
    std::vector<Sweep> seed_sweeps;
    for (std::size_t i = 0; i < in.at("b0_seeds").size(); ++i) {
        const Json& j = in.at("b0_seeds")[i];
        const auto seed = static_cast<std::uint64_t>(j.at("seed").num());
        seeds.push_back(seed);
        seed_sweeps.push_back(summarize(seed == 2 ? b0.label : fmt::format("modified VV, b = 0, seed {}", seed),
                                        runs_from(j.at("runs")), dt0));
    }
    const Ensemble ens = ensemble(seeds, std::move(seed_sweeps));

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
        amplitude, edge, kmax, dt0, in.at("wall_rtol").num(),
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
        b.label, pairwise_ratios(b.max_res), b0.label, pairwise_ratios(b0.max_res), pl.label, pairwise_ratios(pl.max_res));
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
    if (std::abs(b.order_max - 2.0) > 0.3) {
        int pos = 0;
        for (const CycleRun& run : b.runs) pos += run.at.back().residual > 0.0 ? 1 : 0;
        r.markdown += fmt::format(
            "\n**The order for {} is {:.3g}, outside 2 +- 0.3, and the criterion fails.** The pairwise ratios are {}; "
            "the residual at the cycle's end is positive in {} of {} runs and negative in the others. This study "
            "does not explain the departure from dt^2; it is reported, not corrected.\n",
            b.label, b.order_max, pairwise_ratios(b.max_res), pos, b.runs.size());
    }

    // ---- b = 0: the ensemble over seeds -------------------------------------------------
    std::vector<std::vector<std::string>> erows;
    for (std::size_t k = 0; k < ens.rms_max.size(); ++k)
        erows.push_back({fmt::format("{}", k), fmt::format("{:.4g}", b0.dt[k]), g3(ens.rms_max[k]), g3(ens.median_max[k]),
                         g3(ens.min_max[k]), g3(ens.max_max[k]), fmt::format("{:.3g}", ens.max_max[k] / ens.min_max[k]),
                         g3(ens.rms_rms[k]), g3(b0.max_res[k])});
    std::vector<std::vector<std::string>> srows;
    double mean_order = 0.0, var_order = 0.0;
    for (const double o : ens.seed_orders) mean_order += o / static_cast<double>(ens.seed_orders.size());
    for (const double o : ens.seed_orders) var_order += (o - mean_order) * (o - mean_order) / static_cast<double>(ens.seed_orders.size() - 1);
    const double sd_order = std::sqrt(var_order);
    for (std::size_t i = 0; i < ens.seeds.size(); ++i) {
        const Sweep& sw = ens.sweeps[i];
        srows.push_back({fmt::format("{}", ens.seeds[i]), fmt::format("{:.3g}", sw.order_max), fmt::format("{:.3g}", sw.order_end),
                         fmt::format("{:.3g}", loglog_slope(sw.dt, sw.rms_res)), pairwise_ratios(sw.max_res)});
    }
    int ens_positive = 0, ens_runs = 0;
    for (const Sweep& sw : ens.sweeps)
        for (const CycleRun& run : sw.runs) {
            ens_positive += run.at.back().residual > 0.0 ? 1 : 0;
            ++ens_runs;
        }
    double first_lo = 1e300, first_hi = 0.0;  // each seed's e(dt0)/e(dt0/2)
    for (const Sweep& sw : ens.sweeps) {
        first_lo = std::min(first_lo, sw.max_res[0] / sw.max_res[1]);
        first_hi = std::max(first_hi, sw.max_res[0] / sw.max_res[1]);
    }
    int first_above = 0;
    for (const Sweep& sw : ens.sweeps) first_above += sw.max_res[0] / sw.max_res[1] > 6.0 ? 1 : 0;
    const double order_tail = loglog_slope(std::vector<double>(b0.dt.begin() + 1, b0.dt.end()),
                                           std::vector<double>(ens.rms_max.begin() + 1, ens.rms_max.end()));
    const auto [omin, omax] = std::minmax_element(ens.seed_orders.begin(), ens.seed_orders.end());
    r.markdown += fmt::format(
        "\n**b = 0 over {} packings.** Without drag nothing dissipates, and the residual of a run is the "
        "integrator's energy error: the shadow energy of velocity-Verlet is conserved for a smooth force, but the "
        "linear spring's force has a kink at delta = 0, so each contact onset and release changes the energy by "
        "O(dt^2) with a sign and size set by where in the step the event falls, a random phase. Over a cycle the "
        "residual is a sum of such events, and as the runs at different dt diverge each dt has its own events: "
        "one run per dt is one draw per dt from a distribution whose scale goes as dt^2. The signs show it: with "
        "the paper's b the residual at the cycle's end has the same sign in {} of {} runs (a coherent error that "
        "grows along the cycle, pairwise ratios near 4), with b = 0 it is positive in {} of the {} runs of the "
        "ensemble. So the b = 0 order is measured on an ensemble: the same cycle on {} "
        "independently deposited and compressed packings (seeds {}; seed 2 is the sweep above), and at each dt the "
        "RMS over the seeds of each run's max |residual| over the cycle, an estimate of the distribution's scale. "
        "The median and the spread (smallest and largest run) are shown, and the RMS over time of the residual "
        "(every step of the cycle) as a second norm:\n\n{}\n",
        ens.seeds.size(), std::max(positive, n_runs - positive), n_runs, ens_positive, ens_runs, ens.seeds.size(),
        fmt::join(ens.seeds, ", "),
        md_table({"k", "dt (s)", "RMS over seeds of max |residual| (J)", "median (J)", "smallest (J)", "largest (J)",
                  "largest / smallest", "RMS over seeds of the time-RMS residual (J)", "seed 2 alone: max |residual| (J)"},
                 erows));
    r.markdown += fmt::format(
        "\nObserved orders (least-squares slope over k = 0..{}): RMS over seeds of max |residual| {:.3g}, median "
        "over seeds {:.3g}, RMS over seeds of the time-RMS residual {:.3g}. Each seed's own order (a single run "
        "per dt, as the single-run figure above):\n\n{}\n"
        "The seeds' own orders of max |residual| range from {:.3g} to {:.3g} (mean {:.3g}, standard deviation "
        "{:.2g}): a single run's order is uncertain by that much, which is why seed 2's {:.3g} is reported but "
        "not asserted. With {} seeds the ensemble's scale at each dt has a relative uncertainty of about "
        "1/sqrt(2 x {}) = {:.2g} if the runs' values were Gaussian draws.\n\n"
        "Pairwise ratios of the RMS over seeds, e(dt)/e(dt/2): {} (4 for an exact dt^2); the first, from the "
        "paper's dt to half of it, ranges from {:.3g} to {:.3g} in the single seeds. Without the "
        "paper's dt (k = 1..{}) the ensemble's order is {:.3g}. {}\n",
        kmax, ens.order_rms_max, ens.order_median_max, ens.order_rms_rms,
        md_table({"seed", "order of max |residual|", "order of |residual| at the end", "order of the time-RMS residual",
                  "pairwise ratios of max |residual|"},
                 srows),
        *omin, *omax, mean_order, sd_order, b0.order_max, ens.seeds.size(), ens.seeds.size(),
        1.0 / std::sqrt(2.0 * static_cast<double>(ens.seeds.size())), pairwise_ratios(ens.rms_max), first_lo, first_hi,
        kmax, order_tail,
        ens.rms_max[0] / ens.rms_max[1] > 6.0
            ? fmt::format("So at the paper's dt the b = 0 residual carries a part that falls faster than dt^2 ({} "
                          "seeds of {} have a first ratio above 6); the next paragraph measures where it comes from.",
                          first_above, ens.seeds.size())
            : std::string());
    if (std::abs(ens.order_rms_max - 2.0) > 0.3)
        r.markdown += fmt::format("\n**The ensemble order for b = 0 is {:.3g}, outside 2 +- 0.3, and the criterion fails.**\n",
                                  ens.order_rms_max);

    // ---- b = 0 at the paper's dt: the mean energy error of contact events -------------------
    std::vector<EventSeed> event_seeds;
    for (std::size_t i = 0; i < ens.seeds.size(); ++i) {
        EventSeed es{ens.seeds[i], {}, ens.sweeps[i].runs[0].onsets, ens.sweeps[i].runs[1].onsets};
        for (const CycleRun& run : ens.sweeps[i].runs) es.end_residual.push_back(run.at.back().residual);
        event_seeds.push_back(std::move(es));
    }
    EventAnalysis events = contact_event_analysis(event_seeds, b0.dt, material_from_json(in.at("material")));
    r.markdown += events.markdown;

    // The model's exact case: a gas, where nearly every contact is one binary free-free collision.
    const double gas_time = in.at("gas")[0].at("time").num(), gas_phi = in.at("gas")[0].at("phi").num();
    const auto gas_grains = static_cast<std::size_t>(in.at("gas_grains").num());
    std::vector<std::vector<std::string>> grows;
    double z_max = 0.0;
    Json gas_json = Json::array();
    for (std::size_t i = 0; i < in.at("gas").size(); ++i) {
        const Json& x = in.at("gas")[i];
        GasCheck g;
        g.steps_per_collision = x.at("steps_per_collision").num();
        g.onsets = onsets_from(x.at("onsets"));
        g.energy_change = x.at("energy_change").num();
        g.model = CollisionError{x.at("model_mean").num(), x.at("model_rms").num()};
        g.coherent = x.at("coherent").num();
        g.random = x.at("random").num();
        const double n = g.steps_per_collision;
        z_max = std::max(z_max, std::abs(g.z()));
        grows.push_back({fmt::format("{:.4g}", n), fmt::format("{}", g.onsets.onsets), g3(g.onsets.energy),
                         fmt::format("{:+.3g}", g.energy_change), fmt::format("{:+.3g}", g.model.mean),
                         fmt::format("{:+.3g}", g.coherent), g3(g.random), fmt::format("{:.3g}", g.energy_change / g.coherent),
                         fmt::format("{:+.2f}", g.z())});
        Json o = Json::object();
        o.set("steps_per_collision", n).set("onsets", static_cast<double>(g.onsets.onsets)).set("onset_energy", g.onsets.energy);
        o.set("energy_change", g.energy_change).set("model_mean", g.model.mean).set("model_rms", g.model.rms);
        o.set("coherent", g.coherent).set("random", g.random).set("z", g.z());
        gas_json.push(std::move(o));
    }
    events.json.set("gas", std::move(gas_json));
    r.markdown += fmt::format(
        "\n**The model's exact case: a gas.** {} free grains in a periodic box at phi = {} (b = g = 0, Gaussian "
        "velocities of rms 0.05 m/s), {} s at each n, the onsets counted as above. There nearly every contact is "
        "one binary free-free collision at n steps, so the energy change should be the model's coherent part "
        "within its random part (z = (change - coherent) / random):\n\n{}\n",
        gas_grains, gas_phi, gas_time,
        md_table({"n = t_c / dt", "onsets", "sum E_n (J)", "energy change (J)", "model mean", "model coherent (J)",
                  "model random (J)", "change / coherent", "z"},
                 grows));

    const std::string why = "the state energies are exact at the step ends, the path integrals (drag, the walls' "
                            "work as the trapezoid in space of the wall grains' forces) are trapezoidal, O(dt^2), and "
                            "the integrator's energy error is O(dt^2); 0.3 allows the run-to-run scatter of the "
                            "coefficient over a full cycle of diverged trajectories";
    r.check("order_residual_drag", "observed order of max |residual| over a cycle, modified VV, b = paper's", b.order_max, 1.7, 2.3, "2 +- 0.3", why);
    r.check("order_residual_b0", fmt::format("observed order of the RMS over {} seeds of max |residual| over a cycle, modified VV, b = 0",
                        ens.seeds.size()),
            ens.order_rms_max, 1.7, 2.3, "2 +- 0.3",
            "as with the drag the residual is O(dt^2); without drag it is a sum of single contact events with a random "
            "phase (the linear spring's kink at delta = 0), so one run per dt is one draw from a distribution whose "
            "scale goes as dt^2, and the order is fitted to that scale estimated over independently deposited "
            "packings; 0.3 covers the ensemble's remaining sampling error (table)");
    r.check("b0_residual_model", "b = 0 at the paper's dt: residual at the cycle's end over the contact-event model's coherent part, mean over seeds",
            events.ratio_mean, 0.5, 2.0, "[0.5, 2]",
            "the model treats every onset as an isolated binary collision at the binary contact time; in the packing "
            "the other contacts shift a contact's frequency, and spreading the contact time by +-25 % changes the "
            "model's mean by the factor the table shows (about 1.8 at the paper's dt), so a factor 2 either way is "
            "the model's own uncertainty; a wrong mechanism (a sign or an order of magnitude) falls outside it");
    r.check("gas_model", "gas (the model's exact case): largest |energy change - model coherent part| over the n, in units of the model's random part",
            z_max, 0.0, 3.0, "<= 3",
            "in a gas nearly every contact is one binary free-free collision at n = t_c / dt steps, which the model "
            "integrates exactly as the engine does (the unit test checks that collision by collision), so the "
            "change differs from the coherent part only by the random phases of the collisions, whose spread is "
            "the random part; 3 of those standard deviations. Oblique collisions turn the normal during contact "
            "and a few contacts are not binary, which the model ignores; a systematic effect of that size would "
            "show as |z| > 3");
    if (q)
        r.check("cpu_time", "quick-mode CPU time of this study (s)", in.at("cpu_seconds").num(), 0.0, 120.0, "< 120",
                "the whole quick harness must run in under 5 minutes on one core; CPU time, so that a loaded "
                "machine does not fail it");

    std::vector<double> dt2;
    for (const double h : b.dt) dt2.push_back(b.max_res[0] * (h / b.dt[0]) * (h / b.dt[0]));
    r.plots.push_back({"energy_residual_dt.png", "Ledger residual over one cycle against dt", "dt (s)", "|residual| (J)", true, true,
                       {{b.label + ", max over cycle", b.dt, b.max_res, "o-"},
                        {b.label + ", at the end", b.dt, b.end_res, "o:"},
                        {b0.label + ", max over cycle", b0.dt, b0.max_res, "s-"},
                        {b0.label + ", at the end", b0.dt, b0.end_res, "s:"},
                        {pl.label + ", max over cycle", pl.dt, pl.max_res, "^--"},
                        {"dt^2", b.dt, dt2, "k-"}}});
    {
        std::vector<double> ens2;
        for (const double h : b0.dt) ens2.push_back(ens.rms_max[0] * (h / b0.dt[0]) * (h / b0.dt[0]));
        r.plots.push_back({"energy_b0_ensemble.png",
                           fmt::format("b = 0: max |residual| over a cycle, {} packings", ens.seeds.size()), "dt (s)",
                           "max |residual| (J)", true, true,
                           {{"RMS over seeds", b0.dt, ens.rms_max, "o-"},
                            {"median over seeds", b0.dt, ens.median_max, "s--"},
                            {"smallest run", b0.dt, ens.min_max, "v:"},
                            {"largest run", b0.dt, ens.max_max, "^:"},
                            {"seed 2 alone", b0.dt, b0.max_res, "x-"},
                            {"dt^2", b0.dt, ens2, "k-"}}});
    }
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
        rt.push_back({fmt::format("dt = {:.3g} s", b.dt[k]), column(b.runs[k], &Terms::t), a, "-"});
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
    {
        Json o = Json::object();
        std::vector<double> sd;
        for (const std::uint64_t v : ens.seeds) sd.push_back(static_cast<double>(v));
        Json per = Json::array();
        for (const Sweep& sw : ens.sweeps) {
            Json x = Json::object();
            x.set("max_residual", sw.max_res).set("end_residual", sw.end_res).set("rms_residual", sw.rms_res);
            x.set("order_max", sw.order_max);
            per.push(std::move(x));
        }
        o.set("seeds", sd).set("rms_over_seeds_of_max", ens.rms_max).set("median_over_seeds_of_max", ens.median_max);
        o.set("smallest_max", ens.min_max).set("largest_max", ens.max_max).set("rms_over_seeds_of_time_rms", ens.rms_rms);
        o.set("order_rms_max", ens.order_rms_max).set("order_median_max", ens.order_median_max);
        o.set("order_rms_max_without_dt0", order_tail);
        o.set("order_rms_time_rms", ens.order_rms_rms).set("seed_orders_max", ens.seed_orders).set("per_seed", std::move(per));
        j.set("b0_ensemble", std::move(o));
    }
    j.set("contact_events", std::move(events.json));
    r.json = std::move(j);
    return r;
}

}  // namespace shearcell::validation
