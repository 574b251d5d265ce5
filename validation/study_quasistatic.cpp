// Study 5: quasistatic convergence. At a fixed amplitude A the compaction per
// cycle is measured at omega, omega/2, omega/4 (steps per cycle doubling as
// omega halves, so dt is the same), and continuous dissipation is compared
// with relax-after-each-cycle (scene.cell.relax_each_cycle, the paper's SM
// Fig. S4) at omega.
//
// Compaction per cycle of one run = (phi after C cycles, at rest - phi after
// compress) / C, with phi the Voronoi phi (the paper's). Both ends are at rest:
// every run ends with a relax phase, so a continuous run's end is not read off
// a moving packing (at a cycle end the walls move at their fastest, and the
// packing is dilated by its motion, more so the faster the shear).
//
// Seeds: each seed is deposited, cut and compressed once (`compressed_cell`);
// its four variants continue from that one compressed state through the
// protocol's own code (`continue_protocol`: run_cell resumed from the
// checkpoint with the variant's omega, steps per cycle and relax setting). So
// the variants of a seed start from the same grains, and the differences
// between variants are paired: their spread over seeds is what a difference is
// compared against (twice the standard error of the mean paired difference).
#include "study.hpp"

#include "cell_fixture.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

namespace shearcell::validation {

namespace {

struct Sizes {
    double edge = 5.0;        // L in d
    double amplitude = 0.1;   // A, rad
    double omega = 10.0 * std::numbers::pi;  // rad/s, the fastest
    std::int64_t steps = 4560;  // steps per cycle at omega (the paper's dt)
    int cycles = 4;
    std::vector<std::uint64_t> seeds{1, 2, 3, 4};
};

struct Variant {
    std::string name;
    int divide = 1;  // omega / divide, steps x divide
    bool relax = false;
};

// One run's time series (the columns used here).
struct TimeSeries {
    std::vector<double> cycle, phi, phi_occupied, kinetic;
};
TimeSeries read_series(const std::filesystem::path& file) {
    const h5::File f(file, h5::File::Mode::read_only);
    const h5::Group ts = f.root().open_group("timeseries");
    return {ts.read_doubles("cycle"), ts.read_doubles("phi"), ts.read_doubles("phi_occupied"), ts.read_doubles("kinetic")};
}

struct RunResult {
    double compaction = 0.0;           // Voronoi phi per cycle, at rest to at rest
    double compaction_occupied = 0.0;  // phi_occupied per cycle
    double kinetic_end = 0.0;          // J per free grain, mean over the cycle ends
    double dilation_end = 0.0;         // phi at rest after the last cycle minus phi at its end
    std::vector<double> phi_by_cycle;  // cycle 0 (after compress) .. C, at the cycle ends
    double phi_final = 0.0;            // at rest after C cycles
    double seconds = 0.0;
};

struct Stats {
    double mean = 0.0, sd = 0.0, se = 0.0;  // sd: the seed-to-seed spread; se = sd / sqrt(n)
};
Stats stats(const std::vector<double>& v) {
    Stats s;
    const auto n = static_cast<double>(v.size());
    for (const double x : v) s.mean += x / n;
    for (const double x : v) s.sd += (x - s.mean) * (x - s.mean);
    s.sd = v.size() > 1 ? std::sqrt(s.sd / (n - 1.0)) : std::nan("");
    s.se = s.sd / std::sqrt(n);
    return s;
}

std::string e3(double v) { return fmt::format("{:.3e}", v); }

}  // namespace

StudyResult study_quasistatic(const StudyContext& ctx) {
    StudyResult r;
    Sizes sz;
    if (!ctx.quick()) {
        sz.edge = 8.0;
        sz.cycles = 16;
        sz.seeds = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    }
    const std::vector<Variant> variants{{"continuous, omega", 1, false},
                                        {"continuous, omega/2", 2, false},
                                        {"continuous, omega/4", 4, false},
                                        {"relax after each cycle, omega", 1, true}};
    const auto nv = variants.size();
    std::vector<std::vector<RunResult>> res(nv);  // [variant][seed], the seeds whose runs all completed
    std::vector<std::uint64_t> seeds;             // those seeds
    std::vector<std::vector<std::string>> stopped;  // seed, variant, the guard's message
    std::size_t n_free = 0;
    double deposit_seconds = 0.0;

    for (const std::uint64_t seed : sz.seeds) {
        const auto t0 = std::chrono::steady_clock::now();
        Config base = cell_config(sz.edge, sz.amplitude, sz.omega, sz.steps, seed);
        base.analysis.enabled = true;  // the Voronoi phi after compress (row 0)
        const std::filesystem::path seed_dir = ctx.work / fmt::format("seed{}", seed);
        const CompressedCell c = compressed_cell(base, seed_dir / "compress");
        deposit_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const TimeSeries start = read_series(seed_dir / "compress" / "run.h5");
        std::size_t free = 0;
        for (const Role role : c.state.grains.role) free += role == Role::free ? 1 : 0;
        std::vector<RunResult> per(nv);
        bool complete = true;
        for (std::size_t v = 0; v < nv && complete; ++v) {
            const auto t1 = std::chrono::steady_clock::now();
            Config cfg = c.cfg;
            CellSceneConfig& cc = cfg.scene.cell;
            cc.omega = sz.omega / variants[v].divide;
            cc.steps_per_cycle = sz.steps * variants[v].divide;
            cc.relax_each_cycle = variants[v].relax;
            cc.checkpoint_every = 0;
            cc.sample_every = 1;
            cc.phases = {{PhaseKind::deposit, -1}, {PhaseKind::cut, -1}, {PhaseKind::compress, -1},
                         {PhaseKind::shear, sz.cycles}, {PhaseKind::relax, -1}};
            TimeSeries run;
            try {
                run = read_series(continue_protocol(c, cfg, seed_dir / fmt::format("variant{}", v)));
            } catch (const BlowUpError& err) {
                // A guard stopped it (containment, overlap): reported; the seed is left out, since
                // its differences can no longer be paired.
                std::string msg = err.what();
                for (char& ch : msg)
                    if (ch == '|' || ch == '\n') ch = ' ';
                stopped.push_back({fmt::format("{}", seed), variants[v].name, msg});
                complete = false;
                continue;
            }
            // Rows: cycles 1..C at the cycle ends, then the final relax (at rest).
            RunResult& o = per[v];
            o.phi_by_cycle.push_back(start.phi.front());
            for (int i = 0; i < sz.cycles; ++i) {
                o.phi_by_cycle.push_back(run.phi[static_cast<std::size_t>(i)]);
                o.kinetic_end += run.kinetic[static_cast<std::size_t>(i)] / static_cast<double>(sz.cycles);
            }
            o.phi_final = run.phi.back();
            o.compaction = (run.phi.back() - start.phi.front()) / sz.cycles;
            o.compaction_occupied = (run.phi_occupied.back() - start.phi_occupied.front()) / sz.cycles;
            o.dilation_end = run.phi.back() - run.phi[static_cast<std::size_t>(sz.cycles - 1)];
            o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
            fmt::print("quasistatic: seed {} {}: compaction {:.3e} per cycle, {:.1f} s\n", seed, variants[v].name,
                       o.compaction, o.seconds);
            std::fflush(stdout);
        }
        if (!complete) continue;
        seeds.push_back(seed);
        n_free += free;
        for (std::size_t v = 0; v < nv; ++v) res[v].push_back(std::move(per[v]));
    }
    const std::size_t ns = seeds.size();
    if (ns < 2) throw BlowUpError("quasistatic: fewer than two seeds completed, no spread to compare with");
    n_free /= ns;
    for (auto& row : res)
        for (RunResult& o : row) o.kinetic_end /= static_cast<double>(n_free);

    // ---- statistics ------------------------------------------------------------------
    const auto column = [&](std::size_t v, double RunResult::*m) {
        std::vector<double> out;
        for (const RunResult& o : res[v]) out.push_back(o.*m);
        return out;
    };
    const auto paired = [&](std::size_t a, std::size_t b) {
        std::vector<double> out;
        for (std::size_t s = 0; s < ns; ++s) out.push_back(res[a][s].compaction - res[b][s].compaction);
        return stats(out);
    };
    std::vector<Stats> comp(nv), comp_occ(nv), ke(nv), dil(nv);
    for (std::size_t v = 0; v < nv; ++v) {
        comp[v] = stats(column(v, &RunResult::compaction));
        comp_occ[v] = stats(column(v, &RunResult::compaction_occupied));
        ke[v] = stats(column(v, &RunResult::kinetic_end));
        dil[v] = stats(column(v, &RunResult::dilation_end));
    }
    const Stats d1 = paired(0, 1), d2 = paired(1, 2), dr = paired(0, 3);
    std::vector<double> dil_diff;  // the moving packing's dilation at the cycle end, omega minus omega/4
    for (std::size_t s = 0; s < ns; ++s) dil_diff.push_back(res[0][s].dilation_end - res[2][s].dilation_end);
    const Stats ddil = stats(dil_diff);
    const bool resolved1 = std::abs(d1.mean) > 2.0 * d1.se;
    const bool resolved2 = std::abs(d2.mean) > 2.0 * d2.se;
    const bool resolved_r = std::abs(dr.mean) > 2.0 * dr.se;

    // ---- report ----------------------------------------------------------------------
    const double mgd = Material{}.mass * 9.81 * Material{}.diameter;  // J, the energy unit of the tables
    double seconds = deposit_seconds;
    std::vector<std::vector<std::string>> runs_rows;
    for (std::size_t s = 0; s < ns; ++s) {
        std::vector<std::string> row{fmt::format("{}", seeds[s])};
        for (std::size_t v = 0; v < nv; ++v) {
            row.push_back(e3(res[v][s].compaction));
            seconds += res[v][s].seconds;
        }
        runs_rows.push_back(std::move(row));
    }
    std::vector<std::vector<std::string>> var_rows;
    for (std::size_t v = 0; v < nv; ++v)
        var_rows.push_back({variants[v].name, fmt::format("{:.4g}", sz.omega / variants[v].divide),
                            fmt::format("{}", sz.steps * variants[v].divide), e3(comp[v].mean), e3(comp[v].sd),
                            e3(comp[v].se), e3(comp_occ[v].mean), e3(comp_occ[v].sd), e3(ke[v].mean / mgd),
                            e3(dil[v].mean)});
    const auto diff_row = [&](const std::string& what, const Stats& st, bool resolved) {
        return std::vector<std::string>{what, e3(st.mean), e3(st.sd), e3(st.se), fmt::format("{:.2f}", std::abs(st.mean) / st.se),
                                        resolved ? "yes" : "**not resolved**"};
    };
    const std::vector<std::vector<std::string>> diff_rows{
        diff_row("D1 = omega - omega/2", d1, resolved1), diff_row("D2 = omega/2 - omega/4", d2, resolved2),
        diff_row("continuous - relax-each-cycle, at omega", dr, resolved_r),
        diff_row("dilation at the cycle end (not compaction): omega - omega/4", ddil, std::abs(ddil.mean) > 2.0 * ddil.se)};
    std::vector<std::string> header{"seed"};
    for (const Variant& v : variants) header.push_back(v.name);

    r.markdown = fmt::format(
        "{} mode: L = {} d ({} free grains), A = {} rad, omega = {:.4g} rad/s ({} steps per cycle, the paper's dt "
        "= {:.4g} s), omega/2 and omega/4 at the same dt, {} cycles, seeds {}. Compaction per cycle = (Voronoi phi "
        "at rest after the {} cycles - phi after compress) / {}: every run ends with a relax phase (walls at "
        "theta = 0, load on, until at rest), so both ends are packings at rest. All variants of a seed continue "
        "from the same compressed state, through the protocol's own code (run_cell resumed from the compress "
        "checkpoint with the variant's omega, steps per cycle and scene.cell.relax_each_cycle). Run time {:.1f} s.\n\n"
        "Compaction per cycle (Voronoi phi) by seed:\n\n{}\n",
        ctx.quick() ? "Quick" : "Full", sz.edge, n_free, sz.amplitude, sz.omega, sz.steps,
        2.0 * std::numbers::pi / sz.omega / static_cast<double>(sz.steps), sz.cycles, fmt::join(sz.seeds, ", "),
        sz.cycles, sz.cycles, seconds, md_table(header, runs_rows));
    if (!stopped.empty())
        r.markdown += "\nRuns stopped by a guard (their seeds are left out of every statistic below):\n\n" +
                      md_table({"seed", "variant", "message"}, stopped);
    r.markdown += "\nBy variant: mean over seeds, the seed-to-seed spread (standard deviation) and the standard error "
                  "of the mean; phi_occupied likewise; the kinetic energy per grain at the cycle ends (in m g d; the "
                  "walls move at their fastest there) and the dilation of the moving packing there (phi at rest "
                  "after the last cycle minus phi at its end):\n\n";
    r.markdown += md_table({"variant", "omega (rad/s)", "steps/cycle", "compaction/cycle", "spread (sd)", "s.e.",
                            "phi_occupied/cycle", "spread", "E_kin at cycle ends", "dilation at the end"},
                           var_rows);
    r.markdown += "\nPaired differences of the compaction per cycle (each seed's variants start from the same "
                  "grains): mean, spread and standard error over seeds, and abs(mean) / s.e.; a difference is resolved "
                  "when abs(mean) > 2 s.e.\n\n";
    r.markdown += md_table({"difference", "mean", "spread (sd)", "s.e.", "abs(mean)/s.e.", "resolved"}, diff_rows);
    // The relax runs are at rest at every cycle end, so their cycle-to-cycle
    // changes are compaction alone: how intermittent is it?
    int quiet = 0, counted = 0;
    double largest = 0.0, mean_step = 0.0;
    for (const RunResult& o : res[3])
        for (std::size_t i = 1; i < o.phi_by_cycle.size(); ++i) {
            const double step = std::abs(o.phi_by_cycle[i] - o.phi_by_cycle[i - 1]);
            quiet += step < 1e-4 ? 1 : 0;
            largest = std::max(largest, step);
            mean_step += step;
            ++counted;
        }
    mean_step /= counted;
    r.markdown += fmt::format(
        "\nIn the relax-each-cycle runs (at rest at every cycle end, so each cycle's change of phi is compaction "
        "alone) {} of {} cycles changed phi by less than 1e-4; the mean absolute change per cycle was {:.2e} and "
        "the largest {:.2e}, {:.1f} times the mean: a few large rearrangements carry much of the change.\n",
        quiet, counted, mean_step, largest, largest / mean_step);
    r.markdown += fmt::format(
        "\n{}",
        resolved1 && resolved2
            ? std::string("Both omega differences are resolved above their paired standard errors.\n")
            : fmt::format("**Not resolved at these sizes**: D1 = {:.2e} +- {:.2e} and D2 = {:.2e} +- {:.2e} per "
                          "cycle (s.e.) against a mean compaction of {:.2e} per cycle at omega, whose seed-to-seed "
                          "spread over {} cycles is {:.2e}. The data show no omega dependence of the compaction per cycle "
                          "above 2 s.e. ({:.2e} and {:.2e} per cycle); whether the differences shrink cannot be "
                          "judged from differences that are not resolved. The full mode runs L = 8 d (about 4x the "
                          "grains), 16 cycles and 10 seeds.\n",
                          d1.mean, d1.se, d2.mean, d2.se, comp[0].mean, sz.cycles, comp[0].sd, 2.0 * d1.se, 2.0 * d2.se));
    r.markdown += fmt::format(
        "\nWhat does converge visibly at these sizes is the moving state itself: the kinetic energy per grain at "
        "the cycle ends falls from {:.3g} to {:.3g} to {:.3g} m g d as omega halves twice (log-log slope {:.2f} "
        "against omega; an affine motion at the walls' rate would give 2), and the dilation of the moving packing "
        "at the cycle end (phi at rest minus phi moving) from {:.3g} to {:.3g} to {:.3g} (paired difference omega - "
        "omega/4 in the table). The relax-each-cycle runs end every cycle at rest (E_kin {:.2g} m g d).\n",
        ke[0].mean / mgd, ke[1].mean / mgd, ke[2].mean / mgd,
        loglog_slope({sz.omega, sz.omega / 2.0, sz.omega / 4.0}, {ke[0].mean, ke[1].mean, ke[2].mean}), dil[0].mean,
        dil[1].mean, dil[2].mean, ke[3].mean / mgd);

    // ---- plots -----------------------------------------------------------------------
    Plot pc{"quasistatic_compaction.png", fmt::format("Compaction per cycle, A = {}: seeds, mean and mean +- spread", sz.amplitude),
            "omega (rad/s)", "Voronoi phi per cycle (rest to rest)", true, false, {}};
    std::vector<double> w, m, lo, hi;
    for (std::size_t v = 0; v < 3; ++v) {
        w.push_back(sz.omega / variants[v].divide);
        m.push_back(comp[v].mean);
        lo.push_back(comp[v].mean - comp[v].sd);
        hi.push_back(comp[v].mean + comp[v].sd);
    }
    for (std::size_t s = 0; s < ns; ++s) {
        std::vector<double> y;
        for (std::size_t v = 0; v < 3; ++v) y.push_back(res[v][s].compaction);
        pc.series.push_back({fmt::format("seed {}", seeds[s]), w, y, "o"});
    }
    pc.series.push_back({"continuous: mean", w, m, "k-"});
    pc.series.push_back({"mean - spread", w, lo, "k:"});
    pc.series.push_back({"mean + spread", w, hi, "k:"});
    std::vector<double> wr(ns, sz.omega * 1.08), yr;  // drawn beside omega so the markers do not hide each other
    for (std::size_t s = 0; s < ns; ++s) yr.push_back(res[3][s].compaction);
    pc.series.push_back({"relax each cycle (seeds), at omega", wr, yr, "rx"});
    pc.series.push_back({"relax each cycle: mean +- spread", {sz.omega * 1.08, sz.omega * 1.08, sz.omega * 1.08},
                         {comp[3].mean - comp[3].sd, comp[3].mean, comp[3].mean + comp[3].sd}, "r_-"});
    r.plots.push_back(std::move(pc));

    Plot pp{"quasistatic_phi.png", "Voronoi phi at the cycle ends, mean over seeds (cycle 0: after compress)", "cycle",
            "phi (Voronoi)", false, false, {}};
    std::vector<double> cyc;
    for (int i = 0; i <= sz.cycles; ++i) cyc.push_back(i);
    for (std::size_t v = 0; v < nv; ++v) {
        std::vector<double> y(cyc.size(), 0.0);
        double fin = 0.0;
        for (std::size_t s = 0; s < ns; ++s) {
            for (std::size_t i = 0; i < cyc.size(); ++i) y[i] += res[v][s].phi_by_cycle[i] / static_cast<double>(ns);
            fin += res[v][s].phi_final / static_cast<double>(ns);
        }
        pp.series.push_back({variants[v].name, cyc, y, fmt::format("C{}o-", v)});
        pp.series.push_back({v + 1 == nv ? "stars: at rest after the last cycle" : "",
                             {static_cast<double>(sz.cycles) + 0.15}, {fin}, fmt::format("C{}*", v)});
    }
    r.plots.push_back(std::move(pp));

    std::vector<double> kem;
    for (std::size_t v = 0; v < 3; ++v) kem.push_back(ke[v].mean);
    r.plots.push_back({"quasistatic_kinetic.png", "Kinetic energy per grain at the cycle ends (mean over seeds)",
                       "omega (rad/s)", "E_kin per grain (J)", true, true,
                       {{"continuous", w, kem, "o-"},
                        {"slope 2", {w.front(), w.back()}, {kem.front(), kem.front() * std::pow(w.back() / w.front(), 2.0)}, "k--"}}});

    // ---- criteria --------------------------------------------------------------------
    r.check("D1 = compaction per cycle at omega minus at omega/2, in units of its paired s.e.",
            std::abs(d1.mean) / d1.se, 2.0, std::numeric_limits<double>::infinity(), ">= 2 (resolved)",
            "a difference below twice its standard error (from the seed-to-seed spread of the paired differences) "
            "cannot be told from seed noise, and whether the differences shrink can only be judged on resolved ones");
    const double ratio = std::abs(d2.mean) / std::abs(d1.mean);
    r.criteria.push_back({"abs(D2) / abs(D1), D2 = compaction at omega/2 minus at omega/4 (differences shrink as omega -> 0)",
                          ratio, "< 1, with D1 resolved", resolved1 && std::isfinite(ratio) && ratio < 1.0,
                          resolved1 ? "convergence: the slower pair differs less"
                                    : "not resolved: D1 is within 2 s.e. of zero, so the ratio compares noise"});
    r.check(fmt::format("continuous minus relax-each-cycle at omega, in units of its paired s.e. (a difference "
                        "above 2 s.e. = {:.2e} per cycle would be detected)", 2.0 * dr.se),
            std::abs(dr.mean) / dr.se, 0.0, 2.0, "<= 2 (agree)",
            "the paper's SM Fig. S4 finds the two relaxation methods similar; agreement within 2 s.e. says only "
            "that no difference larger than 2 s.e. is present");

    Json jv = Json::array();
    for (std::size_t v = 0; v < nv; ++v) {
        Json j = Json::object();
        j.set("variant", variants[v].name).set("omega", sz.omega / variants[v].divide);
        j.set("steps_per_cycle", sz.steps * variants[v].divide).set("relax_each_cycle", variants[v].relax);
        j.set("compaction_per_cycle", column(v, &RunResult::compaction));
        j.set("compaction_occupied_per_cycle", column(v, &RunResult::compaction_occupied));
        j.set("kinetic_end_per_grain", column(v, &RunResult::kinetic_end));
        j.set("mean", comp[v].mean).set("spread", comp[v].sd).set("se", comp[v].se);
        jv.push(std::move(j));
    }
    r.json.set("edge", sz.edge).set("amplitude", sz.amplitude).set("cycles", sz.cycles);
    std::vector<double> seeds_d(seeds.begin(), seeds.end());
    r.json.set("seeds", seeds_d).set("variants", std::move(jv));
    r.json.set("d1_mean", d1.mean).set("d1_se", d1.se).set("d2_mean", d2.mean).set("d2_se", d2.se);
    r.json.set("relax_diff_mean", dr.mean).set("relax_diff_se", dr.se);
    return r;
}

}  // namespace shearcell::validation
