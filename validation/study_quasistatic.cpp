// Study 5: quasistatic convergence. At a fixed amplitude A the compaction per
// cycle is measured on a ladder of rates, 4 omega down to omega/4 (quick) or
// omega/16 (full), steps per cycle scaled so dt is the same, and continuous
// dissipation is compared with relax-after-each-cycle
// (scene.cell.relax_each_cycle, the paper's SM Fig. S4) at omega.
//
// Compaction per cycle of one run, three measures: `voronoi` = (phi after C
// cycles, at rest - phi after compress) / C, with phi the Voronoi phi (the
// paper's); both ends are at rest, since every run ends with a relax phase;
// `occupied`, the same for phi_occupied (the free grains' volume over the
// volume between the bottom and top walls: the wall coordinate s), a
// cross-check; `steady` = (Voronoi phi at the end of cycle C - at the end of
// cycle 1) / (C - 1), both on the moving packing at the same phase and rate, so
// the one-off start and end transients (set in motion, brought to rest), which
// enter the rest-to-rest measures divided by C, are left out.
//
// Criteria: the fastest difference D(4 omega - 2 omega) must be resolved (> 2
// paired s.e.), each slower difference must be smaller than it by > 2 s.e. of
// that comparison, and so must the slow half c(omega) - c(slowest) against the
// fast half c(4 omega) - c(omega); continuous and relax-each-cycle must agree
// within 2 s.e.
//
// The omega -> 0 end is also run directly: quasistatic shear by minimization
// (affine tilt steps, each relaxed to rest by FIRE; `quasistatic_step`) at 32
// and 64 steps per cycle, and 128 in full mode. Criteria on it
// (quasistatic_limit.cpp): the fastest rung's distance from the finest limit
// must be resolved, the slowest rung's must be smaller by > 2 s.e., and the
// two finest step sizes (64 and 128 in full mode) must agree within 2 s.e.
//
// Staged: quasistatic_runs runs the seeds (the runs file DIR/quasistatic.runs.json),
// quasistatic_analysis pairs them and writes the section.
//
// Seeds: each seed is deposited, cut and compressed once (`compressed_cell`);
// its variants continue from that one compressed state through the protocol's
// own code (`continue_protocol`; the quasistatic ones through the fixture), in
// this process or in child processes (`--jobs`, quasistatic_runs.cpp). So the differences between the variants of a
// seed are paired: the noise level of a difference is the standard error of
// its mean over seeds, from the spread of the per-seed differences (not the
// spread of the absolute values, which holds the seed-to-seed differences of
// the compressed states).
#include "study.hpp"

#include "cell_fixture.hpp"
#include "quasistatic_parts.hpp"

#include "shearcell/core/error.hpp"

#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

namespace shearcell::validation {

// The runs: the sizes and variants of the mode, and every seed's runs (no judgement).
Json quasistatic_runs(const StudyContext& ctx) {
    QuasistaticSizes sz;
    if (!ctx.quick()) {
        sz.edge = 8.0;
        sz.cycles = 16;
        // 24 seeds: the slow rungs' per-seed spread (3e-4 per cycle at omega/4 and omega/8, 3 times the
        // fast rungs') needs them for a standard error near 6e-5.
        sz.seeds.clear();
        for (std::uint64_t s = 1; s <= 24; ++s) sz.seeds.push_back(s);
    }
    // omega x 4, 2, 1, 1/2, 1/4, and in full mode 1/8 and 1/16 (1.25 and 0.625 times the paper's rate: the
    // paper's lies between them). At 1/16 the compaction per cycle reaches the quasistatic limit (published
    // report: -1.0e-5 +- 6.2e-5 per cycle from it, against -9.9e-5 at 1/8).
    std::vector<int> ladder{2, 1, 0, -1, -2};
    if (!ctx.quick()) ladder.insert(ladder.end(), {-3, -4});
    const int relax_shift = 0;  // relax-each-cycle at omega
    std::vector<Variant> variants;
    for (const int s : ladder) variants.push_back({"continuous, " + rate_name(s), s, false});
    variants.push_back({"relax after each cycle, " + rate_name(relax_shift), relax_shift, true});
    // Quasistatic shear by minimization, the omega -> 0 end: tilt steps relaxed by FIRE, from coarse to
    // fine, so the limit's own convergence in the step shows; the finest is the limit the rungs are
    // measured against (full mode: 128 steps, issue 21).
    std::vector<int> qs_steps{32, 64};
    if (!ctx.quick()) qs_steps.push_back(128);
    for (const int n : qs_steps)
        variants.push_back({fmt::format("quasistatic, {} steps per cycle (FIRE)", n), 0, false, n, true});
    Json out = Json::object(), seeds = Json::array();
    out.set("setup", quasistatic_setup_json(sz, variants));
    for (const SeedRuns& sr : run_seeds(sz, variants, ctx.work, ctx.jobs, ctx.resume)) seeds.push(seed_runs_json(sr));
    out.set("seeds", std::move(seeds));
    return out;
}

// The analysis: the paired statistics, the report and the criteria from the runs alone.
StudyResult quasistatic_analysis(const Json& in, const StudyContext& ctx) {
    StudyResult r;
    QuasistaticSizes sz;
    std::vector<Variant> variants;
    quasistatic_setup_from_json(in.at("setup"), sz, variants);
    const auto nv = variants.size();
    std::size_t nl = 0;  // the continuous ladder, fastest first
    while (nl < nv && !variants[nl].relax && variants[nl].quasistatic_steps == 0) ++nl;
    const int relax_shift = variants.at(nl).shift;
    std::size_t relax_partner = 0;  // the continuous run at the relax variant's rate
    for (std::size_t v = 0; v < nl; ++v)
        if (variants[v].shift == relax_shift) relax_partner = v;
    std::size_t first_qs = nl;  // the quasistatic variants (nv: none), coarse to fine
    while (first_qs < nv && variants[first_qs].quasistatic_steps == 0) ++first_qs;
    const auto omega_of = [&](const Variant& v) { return validation::omega_of(sz, v); };
    const auto steps_of = [&](const Variant& v) { return validation::steps_of(sz, v); };
    std::vector<std::vector<RunResult>> res(nv);  // [variant][seed], the seeds whose runs all completed
    std::vector<std::uint64_t> seeds;             // those seeds
    std::vector<std::vector<std::string>> stopped;  // seed, variant, the guard's message
    std::size_t n_free = 0;
    double deposit_seconds = 0.0;
    for (std::size_t i = 0; i < in.at("seeds").size(); ++i) {
        SeedRuns sr = seed_runs_from_json(in.at("seeds")[i], nv);
        deposit_seconds += sr.deposit_seconds;
        for (auto& row : sr.stopped) stopped.push_back(std::move(row));
        if (!sr.complete) continue;
        seeds.push_back(sr.seed);
        n_free += sr.free;
        for (std::size_t v = 0; v < nv; ++v) res[v].push_back(std::move(sr.per[v]));
    }
    const std::size_t ns = seeds.size();
    if (ns < 2) throw BlowUpError("quasistatic: fewer than two seeds completed, no spread to compare with");
    n_free /= ns;

    // ---- statistics ------------------------------------------------------------------
    const auto column = [&](std::size_t v, double RunResult::*m) {
        std::vector<double> out;
        for (const RunResult& o : res[v]) out.push_back(o.*m);
        return out;
    };
    // Per seed: variant a minus variant b.
    const auto paired = [&](std::size_t a, std::size_t b, double RunResult::*m) {
        std::vector<double> out;
        for (std::size_t s = 0; s < ns; ++s) out.push_back(res[a][s].*m - res[b][s].*m);
        return out;
    };
    std::vector<Stats> ke(nv), dil(nv), st_start(nv);
    for (std::size_t v = 0; v < nv; ++v) {
        ke[v] = stats(column(v, &RunResult::kinetic_end));
        dil[v] = stats(column(v, &RunResult::dilation_end));
        st_start[v] = stats(column(v, &RunResult::start));
    }

    // The two measures of compaction, each with its ladder of paired differences
    // D_k = c(rung k) - c(rung k+1) (fastest first) and the shrink test of each
    // slower D_k against the fastest D_0: per seed g = sgn(mean D_0) D_0 -
    // sgn(mean D_k) D_k, whose mean is |mean D_0| - |mean D_k| and whose spread
    // over seeds carries the correlation of the two (a variant can be in both).
    // Taking the sign of an unresolved mean D_k from the data biases |mean D_k|
    // upward, so the test errs on the side of "not shrunk".
    std::vector<Measure> measures(3);
    measures[0].name = "Voronoi phi, at rest to at rest";
    measures[0].key = "voronoi";
    measures[0].member = &RunResult::compaction;
    measures[1].name = "phi_occupied (wall coordinate s), at rest to at rest";
    measures[1].key = "occupied";
    measures[1].member = &RunResult::compaction_occupied;
    measures[1].criteria = false;
    measures[2].name = "Voronoi phi, steady (cycle 1 to cycle C, at the cycle ends)";
    measures[2].key = "steady";
    measures[2].member = &RunResult::steady;
    std::size_t mid = 0;  // omega, the rung that splits the ladder into its fast and slow halves
    while (variants[mid].shift != 0) ++mid;
    // Linear convergence in omega (c = c_0 + c_1 omega) makes the slow half
    // c(omega) - c(slowest) this fraction of the fast half c(fastest) - c(omega).
    const double linear_ratio = (1.0 - std::ldexp(1.0, variants[nl - 1].shift)) / (std::ldexp(1.0, variants[0].shift) - 1.0);
    for (Measure& me : measures) {
        for (std::size_t v = 0; v < nv; ++v) me.comp.push_back(stats(column(v, me.member)));
        std::vector<std::vector<double>> d;
        for (std::size_t k = 0; k + 1 < nl; ++k) {
            d.push_back(paired(k, k + 1, me.member));
            me.diff.push_back(stats(d.back()));
        }
        for (std::size_t k = 1; k < d.size(); ++k) {
            const double s0 = me.diff[0].mean >= 0.0 ? 1.0 : -1.0, sk = me.diff[k].mean >= 0.0 ? 1.0 : -1.0;
            std::vector<double> g;
            for (std::size_t s = 0; s < ns; ++s) g.push_back(s0 * d[0][s] - sk * d[k][s]);
            me.shrink.push_back(stats(g));
        }
        me.relax = stats(paired(relax_partner, nl, me.member));
        const std::vector<double> f2 = paired(0, mid, me.member), s2 = paired(mid, nl - 1, me.member);
        me.fast2 = stats(f2);
        me.slow2 = stats(s2);
        const double sf = me.fast2.mean >= 0.0 ? 1.0 : -1.0, ss = me.slow2.mean >= 0.0 ? 1.0 : -1.0;
        std::vector<double> g;
        for (std::size_t s = 0; s < ns; ++s) g.push_back(sf * f2[s] - ss * s2[s]);
        me.shrink2 = stats(g);
        std::size_t top = 0;
        for (std::size_t s = 1; s < ns; ++s)
            if (std::abs(s2[s]) > std::abs(s2[top])) top = s;
        std::vector<double> rest;
        for (std::size_t s = 0; s < ns; ++s)
            if (s != top) rest.push_back(s2[s]);
        me.slow2_top_seed = seeds[top];
        me.slow2_without = stats(rest);
        if (first_qs < nv) {
            std::vector<std::vector<double>> lim;
            for (std::size_t k = 0; k < nl; ++k) {
                lim.push_back(paired(k, nv - 1, me.member));
                me.limit.push_back(stats(lim.back()));
            }
            const double s0 = me.limit.front().mean >= 0.0 ? 1.0 : -1.0, s1 = me.limit.back().mean >= 0.0 ? 1.0 : -1.0;
            std::vector<double> gl;
            for (std::size_t s = 0; s < ns; ++s) gl.push_back(s0 * lim.front()[s] - s1 * lim.back()[s]);
            me.limit_shrink = stats(gl);
            me.step = stats(paired(nv - 2, nv - 1, me.member));  // the two finest tilt steps
        }
    }
    const auto pair_name = [&](std::size_t k) {
        return fmt::format("D({} - {})", rate_name(variants[k].shift), rate_name(variants[k + 1].shift));
    };

    // ---- report ----------------------------------------------------------------------
    const Material mat{};
    const double mgd = mat.mass * 9.81 * mat.diameter;  // J, the energy unit of the tables
    const double rho = mat.mass / (std::numbers::pi * std::pow(mat.diameter, 3) / 6.0);
    const double pressure = CellSceneConfig{}.pressure;
    const auto inertial = [&](double omega) { return sz.amplitude * omega * mat.diameter * std::sqrt(rho / pressure); };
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
    for (std::size_t v = 0; v < nv; ++v) {
        const Measure &a = measures[0], &b = measures[1];
        var_rows.push_back({variants[v].name,
                            variants[v].quasistatic_steps > 0 ? std::string("-") : fmt::format("{:.4g}", omega_of(variants[v])),
                            fmt::format("{}", steps_of(variants[v])), fmt::format("{:.2g}", inertial(omega_of(variants[v]))),
                            e3(a.comp[v].mean), e3(a.comp[v].sd), e3(a.comp[v].se), e3(b.comp[v].mean), e3(b.comp[v].sd),
                            e3(b.comp[v].se), e3(ke[v].mean / mgd), e3(dil[v].mean)});
    }
    std::vector<std::string> header{"seed"};
    for (const Variant& v : variants) header.push_back(v.name);

    r.markdown = fmt::format(
        "{} mode: L = {} d ({} free grains), A = {} rad, a ladder of rates {} "
        "with omega = {:.4g} rad/s ({} steps per cycle at the paper's dt = {:.4g} s; the steps per cycle scale as "
        "1/omega, so dt is the same on every rung, and the slowest rung, {} = {:.4g} rad/s, is {:.3g} times the "
        "paper's rate, pi rad/s), {} cycles, seeds {}. Compaction per cycle, three measures: (1) `voronoi`: (Voronoi phi at rest after the {} cycles - "
        "phi after compress) / {}, the Voronoi phi being the paper's (mean phi_local over free grains); every run "
        "ends with a relax phase (walls at theta = 0, load on, until at rest), so both ends are packings at rest; "
        "(2) `occupied`: the same for phi_occupied (the free grains' volume over the volume between the bottom and "
        "top walls, i.e. the wall coordinate s after relaxing), a cross-check; (3) `steady`: (Voronoi phi at the "
        "end of cycle C - at the end of cycle 1) / (C - 1), both read on the moving packing at the same phase "
        "(theta = 0, walls at their fastest) and the same rate, so the rate's dilation of the moving packing "
        "cancels to the extent it is steady, and the one-off transients of the run (set in motion from rest in "
        "cycle 1, brought to rest from motion at the end) are left out; they enter (1) and (2) divided by C, "
        "which is a rate dependence but not one per cycle (decomposition below). All variants of a seed continue from the same compressed state, through the "
        "protocol's own code (run_cell resumed from the compress checkpoint with the variant's omega, steps per "
        "cycle and scene.cell.relax_each_cycle), so differences between variants are paired per seed.\n\n"
        "Why the ladder reaches above omega: at omega, omega/2, omega/4 the omega dependence of the "
        "compaction was below what the seeds could resolve in an earlier version of this study (rungs omega, "
        "omega/2, omega/4 only; the table below shows it again). A convergence study must show a difference where it is large "
        "and then show it shrink; asking that the difference between two slow rates be resolved would ask the "
        "compaction *not* to have converged there. The fast rungs (inertial number I = A omega d sqrt(rho/P) up "
        "to {:.2g}) are also the cheap ones: a cycle costs 1/omega. The ladder stops at 4 omega: at 8 omega "
        "(L = 8 d, A = 0.1) the packing fluidizes (Voronoi phi 0.557 at the first cycle end), grains go through the "
        "random walls and the hard-overlap guard stops the run at a backstop plane (0.21 d past the plane, bound "
        "0.2 d) within two cycles. Run time {:.1f} s.\n\n"
        "Compaction per cycle (Voronoi phi) by seed:\n\n{}\n",
        ctx.quick() ? "Quick" : "Full", sz.edge, n_free, sz.amplitude,
        [&] {
            std::string s;
            for (std::size_t v = 0; v < nl; ++v) s += (v ? ", " : "") + rate_name(variants[v].shift);
            return s;
        }(),
        sz.omega, sz.steps, 2.0 * std::numbers::pi / sz.omega / static_cast<double>(sz.steps),
        rate_name(variants[nl - 1].shift), omega_of(variants[nl - 1]), omega_of(variants[nl - 1]) / std::numbers::pi,
        sz.cycles, fmt::join(sz.seeds, ", "),
        sz.cycles, sz.cycles, inertial(omega_of(variants.front())), seconds, md_table(header, runs_rows));
    if (!stopped.empty())
        r.markdown += "\nRuns stopped by a guard (their seeds are left out of every statistic below):\n\n" +
                      md_table({"seed", "variant", "message"}, stopped);
    r.markdown += "\nBy variant: mean over seeds, the seed-to-seed spread (standard deviation, sd) and the standard "
                  "error of the mean (s.e.), for both measures; the kinetic energy per grain at the cycle ends (in "
                  "m g d; the walls move at their fastest there) and the dilation of the moving packing there "
                  "(Voronoi phi at rest after the last cycle minus phi at its end):\n\n";
    r.markdown += md_table({"variant", "omega (rad/s)", "steps/cycle", "I", "Voronoi: compaction/cycle", "sd", "s.e.",
                            "occupied: compaction/cycle", "sd", "s.e.", "E_kin at cycle ends", "dilation at the end"},
                           var_rows);
    std::vector<std::vector<std::string>> parts_rows;
    for (std::size_t v = 0; v < nv; ++v) {
        const double total = measures[0].comp[v].mean * sz.cycles;
        const double steady = measures[2].comp[v].mean * (sz.cycles - 1);
        parts_rows.push_back({variants[v].name, e3(total), e3(st_start[v].mean), e3(st_start[v].se), e3(steady),
                              e3(measures[2].comp[v].se * (sz.cycles - 1)), e3(dil[v].mean), e3(dil[v].se)});
    }
    r.markdown += fmt::format(
        "\nWhere the change of the Voronoi phi over a run comes from (means over seeds, with s.e.): the total "
        "(at rest after {} cycles minus after compress) is the start (end of cycle 1, moving, minus after "
        "compress: cycle 1's compaction less the dilation of setting the packing in motion) plus the steady part "
        "(cycles 1 to {}, moving) plus the recovery when the packing is brought to rest at the end (the dilation "
        "at the end, which a relax-each-cycle run, at rest at every cycle end, does not have):\n\n",
        sz.cycles, sz.cycles);
    r.markdown += md_table({"variant", "total", "start", "s.e.", "steady", "s.e.", "end recovery", "s.e."}, parts_rows);
    r.markdown += "\nPaired differences between successive rungs, D = c(faster) - c(slower), per cycle: mean, the "
                  "spread of the per-seed differences and its standard error; a difference is resolved when "
                  "abs(mean) > 2 s.e. The shrink test compares each slower D with the fastest one, D_0: the mean of "
                  "the per-seed sgn(D_0) D_0 - sgn(D) D, which is abs(D_0) - abs(D), in units of its own s.e. "
                  "(>= 2: the difference has shrunk by more than its noise). Bound: abs(D) + 2 s.e., the largest "
                  "omega dependence the data leave open between the two rungs.\n\n";
    std::vector<std::vector<std::string>> diff_rows;
    for (const Measure& me : measures)
        for (std::size_t k = 0; k < me.diff.size(); ++k) {
            const Stats& d = me.diff[k];
            diff_rows.push_back({me.key, pair_name(k), e3(d.mean), e3(d.sd), e3(d.se),
                                 fmt::format("{:.2f}", std::abs(d.mean) / d.se), resolved(d) ? "yes" : "**no**",
                                 e3(std::abs(d.mean) + 2.0 * d.se),
                                 k == 0 ? "-" : fmt::format("{:.2e} +- {:.2e} ({:.2f} s.e.)", me.shrink[k - 1].mean,
                                                            me.shrink[k - 1].se, me.shrink[k - 1].mean / me.shrink[k - 1].se)});
        }
    r.markdown += md_table({"measure", "difference", "mean", "spread (sd)", "s.e.", "abs(mean)/s.e.", "resolved",
                            "bound abs(D) + 2 s.e.", "shrink: abs(D_0) - abs(D)"},
                           diff_rows);
    std::vector<std::vector<std::string>> half_rows;
    const std::string fast_name = fmt::format("c({}) - c({})", rate_name(variants[0].shift), rate_name(variants[mid].shift));
    const std::string slow_name = fmt::format("c({}) - c({})", rate_name(variants[mid].shift), rate_name(variants[nl - 1].shift));
    for (const Measure& me : measures)
        half_rows.push_back({me.key, fmt::format("{:.2e} +- {:.2e} ({:.2f} s.e.)", me.fast2.mean, me.fast2.se, std::abs(me.fast2.mean) / me.fast2.se),
                             fmt::format("{:.2e} +- {:.2e} ({:.2f} s.e.)", me.slow2.mean, me.slow2.se, std::abs(me.slow2.mean) / me.slow2.se),
                             resolved(me.fast2) ? fmt::format("{:.2f}", me.slow2.mean / me.fast2.mean) : std::string("- (fast half not resolved)"),
                             fmt::format("{:.2e} +- {:.2e} ({:.2f} s.e.)", me.shrink2.mean, me.shrink2.se, me.shrink2.mean / me.shrink2.se)});
    r.markdown += fmt::format(
        "\nThe same over the halvings above and below omega, which pools rungs and so has less noise per halving: "
        "the fast half {} against the slow half {}, paired per seed. If the compaction approached its quasistatic "
        "limit linearly in omega (the leading correction in the inertial number I), the slow half would be {:.3g} "
        "of the fast half; a change by the same amount at every halving (no convergence on this ladder) gives "
        "{:.3g}.\n\n",
        fast_name, slow_name, linear_ratio,
        static_cast<double>(-variants[nl - 1].shift) / static_cast<double>(variants[0].shift));
    r.markdown += md_table({"measure", fast_name, slow_name, "ratio slow / fast", "shrink: abs(fast) - abs(slow)"}, half_rows);
    std::vector<std::vector<std::string>> relax_rows;
    for (const Measure& me : measures)
        relax_rows.push_back({me.key, e3(me.comp[relax_partner].mean), e3(me.comp[nl].mean), e3(me.relax.mean),
                              e3(me.relax.sd), e3(me.relax.se), fmt::format("{:.2f}", std::abs(me.relax.mean) / me.relax.se),
                              e3(std::abs(me.relax.mean) + 2.0 * me.relax.se)});
    r.markdown += fmt::format("\nContinuous dissipation against relax-after-each-cycle, both at {} (the paper's SM "
                              "Fig. S4 compares the two at A = 0.05 and finds them similar up to phi = 0.646), paired "
                              "per seed:\n\n",
                              rate_name(relax_shift));
    r.markdown += md_table({"measure", "continuous", "relax each cycle", "difference", "spread (sd)", "s.e.",
                            "abs(mean)/s.e.", "bound abs + 2 s.e."},
                           relax_rows);
    // The relax runs are at rest at every cycle end, so their cycle-to-cycle
    // changes are compaction alone: how intermittent is it?
    int quiet = 0, counted = 0;
    double largest = 0.0, mean_step = 0.0;
    for (const RunResult& o : res[nl])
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
        "alone) {} of {} cycles changed the Voronoi phi by less than 1e-4; the mean absolute change per cycle was "
        "{:.2e} and the largest {:.2e}, {:.1f} times the mean: a few large rearrangements carry much of the "
        "change, which is why the compaction per cycle of one run is so noisy and why the paired differences "
        "do not cancel it (the variants of a seed start from the same grains, but a sheared packing is chaotic, "
        "so their rearrangements differ after a fraction of a cycle).\n",
        quiet, counted, mean_step, largest, largest / mean_step);

    if (first_qs < nv) r.markdown += quasistatic_limit_section(sz, variants, nl, first_qs, res, measures);

    // The finding, from the numbers above.
    for (const Measure& me : measures) {
        const Stats& d0 = me.diff[0];
        std::string lower;
        for (std::size_t k = 1; k < me.diff.size(); ++k)
            lower += fmt::format("{}{} = {:.2e} +- {:.2e} (bound {:.2e}{})", k == 1 ? "" : k + 1 == me.diff.size() ? " and " : ", ",
                                 pair_name(k), me.diff[k].mean, me.diff[k].se, std::abs(me.diff[k].mean) + 2.0 * me.diff[k].se,
                                 resolved(me.diff[k]) ? ", resolved" : "");
        int shrunk = 0;
        for (const Stats& g : me.shrink) shrunk += g.mean > 2.0 * g.se ? 1 : 0;
        // Is the mean compaction ordered along the ladder (rising or falling at every halving)?
        bool rising = true, falling = true;
        for (std::size_t k = 0; k < me.diff.size(); ++k) {
            rising = rising && me.diff[k].mean < 0.0;
            falling = falling && me.diff[k].mean > 0.0;
        }
        std::string means;
        for (std::size_t v = 0; v < nl; ++v) means += fmt::format("{}{:.2e}", v ? ", " : "", me.comp[v].mean);
        r.markdown += fmt::format(
            "\n**{}**: the mean compaction per cycle down the ladder is {}{}. The fastest difference {} = {:.2e} +- "
            "{:.2e} per cycle (s.e.) is {}; the slower ones are {}. {} of the {} slower differences are smaller than "
            "the fastest by more than 2 s.e. of that comparison. Over the halves above and below omega, {} = {:.2e} +- {:.2e} and {} = "
            "{:.2e} +- {:.2e} ({}; ratio {}, where linear convergence in omega would give {:.3g}); the slow half "
            "is {} smaller than the fast half by more than 2 s.e. ",
            me.name, means,
            rising ? " (it rises at every halving of omega)" : falling ? " (it falls at every halving of omega)" : "",
            pair_name(0), d0.mean, d0.se, resolved(d0) ? "resolved" : "**not resolved**", lower, shrunk,
            me.shrink.size(), fast_name, me.fast2.mean, me.fast2.se, slow_name, me.slow2.mean, me.slow2.se,
            resolved(me.slow2)
                ? fmt::format("resolved at {:.2f} s.e.; without seed {}, whose slow-half difference is the largest, it is "
                              "{:.2e} +- {:.2e}, {}",
                              std::abs(me.slow2.mean) / me.slow2.se, me.slow2_top_seed, me.slow2_without.mean,
                              me.slow2_without.se, resolved(me.slow2_without) ? "still resolved" : "no longer resolved")
                : fmt::format("not resolved: bounded by {:.2e}", std::abs(me.slow2.mean) + 2.0 * me.slow2.se),
            resolved(me.fast2) ? fmt::format("{:.2f}", me.slow2.mean / me.fast2.mean) : std::string("undefined: the fast half is not resolved"),
            linear_ratio, me.shrink2.mean > 2.0 * me.shrink2.se ? "" : "**not**");
        const bool all_shrunk = shrunk == static_cast<int>(me.shrink.size()) && me.shrink2.mean > 2.0 * me.shrink2.se;
        if (resolved(d0) && all_shrunk)
            r.markdown += "So the compaction per cycle converges as omega falls: the differences shrink below the "
                          "resolved fast-end difference, and below omega no omega dependence is left above the "
                          "bounds given.\n";
        else if (resolved(d0))
            r.markdown += "So the fast end resolves an omega dependence, but its shrinking as omega falls is not "
                          "established at these sizes: the slower differences are within their noise, and their "
                          "noise is as large as the fast-end difference. Convergence in omega is neither shown nor "
                          "ruled out; the bounds above are what the data give.\n";
        else if (resolved(me.slow2))
            r.markdown += "So the fastest pair resolves no omega dependence (the bounds above), while over the slow "
                          "half the compaction per cycle rises as omega falls: on this ladder the differences do not "
                          "shrink towards small omega. The slowest rungs have the largest seed spread of the ladder "
                          "(a few large rearrangements), so read the s.e. above before the sign; convergence in "
                          "omega is not shown.\n";
        else
            r.markdown += "Not even the fastest pair resolves an omega dependence at these sizes: the compaction is "
                          "rate-independent within the bounds given, and that the differences shrink cannot be "
                          "shown from differences that are all within noise.\n";
    }
    {
        // The fast-end difference split into its steady part and the transients (start + end recovery).
        std::vector<double> tr;
        for (std::size_t s = 0; s < ns; ++s)
            tr.push_back((res[0][s].start + res[0][s].dilation_end - res[1][s].start - res[1][s].dilation_end) / sz.cycles);
        const Stats t = stats(tr);
        const Stats &dv = measures[0].diff[0], &ds = measures[2].diff[0];
        r.markdown += fmt::format(
            "\n**Where the fast-end difference sits.** {} of the rest-to-rest measure is {:.2e} +- {:.2e} per cycle "
            "({}); the steady part's is {:.2e} +- {:.2e} ({}), and the transients' (start + end recovery, divided by "
            "C) {:.2e} +- {:.2e} ({}). {}\n",
            pair_name(0), dv.mean, dv.se, resolved(dv) ? "resolved" : "not resolved", ds.mean, ds.se,
            resolved(ds) ? "resolved" : "not resolved", t.mean, t.se, resolved(t) ? "resolved" : "not resolved",
            resolved(dv) && !resolved(ds)
                ? "So the omega dependence that the rest-to-rest compaction resolves at the fast end is a property "
                  "of the run's beginning and end (how much of the dilation of a fast-moving packing is recovered "
                  "when it is brought to rest), which shrinks as 1/C with more cycles, not a dependence of the "
                  "compaction per cycle during shear."
                : "");
    }
    std::vector<double> wl, kel;
    for (std::size_t v = 0; v < nl; ++v) {
        wl.push_back(omega_of(variants[v]));
        kel.push_back(ke[v].mean);
    }
    r.markdown += fmt::format(
        "\nWhat converges visibly at any size is the moving state itself: the kinetic energy per grain at the "
        "cycle ends is {} m g d down the ladder (log-log slope {:.2f} against omega; an affine motion at the "
        "walls' rate would give 2), and the dilation of the moving packing at the cycle end (phi at rest minus "
        "phi moving) is {}. The relax-each-cycle runs end every cycle at rest (E_kin {:.2g} m g d).\n",
        [&] {
            std::string s;
            for (std::size_t v = 0; v < nl; ++v) s += fmt::format("{}{:.3g}", v ? ", " : "", ke[v].mean / mgd);
            return s;
        }(),
        loglog_slope(wl, kel),
        [&] {
            std::string s;
            for (std::size_t v = 0; v < nl; ++v) s += fmt::format("{}{:.3g}", v ? ", " : "", dil[v].mean);
            return s;
        }(),
        ke[nl].mean / mgd);

    for (Plot& p : quasistatic_plots({sz, variants, nl, ns, nv, res, measures, wl, kel, relax_shift, first_qs}))
        r.plots.push_back(std::move(p));

    // ---- criteria --------------------------------------------------------------------
    for (const Measure& me : measures) {
        if (!me.criteria) continue;
        r.check(me.key + ".fastest_difference", fmt::format("{}: {} = compaction per cycle at {} minus at {}, in units of its paired s.e.", me.key,
                            pair_name(0), rate_name(variants[0].shift), rate_name(variants[1].shift)),
                std::abs(me.diff[0].mean) / me.diff[0].se, 2.0, std::numeric_limits<double>::infinity(), ">= 2 (resolved)",
                "a convergence study must first see the omega dependence where it is largest (the fastest pair); a "
                "difference below twice its standard error (from the spread of the per-seed paired differences) "
                "cannot be told from seed noise");
        for (std::size_t k = 1; k < me.diff.size(); ++k)
            r.check(fmt::format("{}.differences_shrink_{}", me.key, k), fmt::format("{}: abs({}) - abs({}) in units of its paired s.e. (the differences shrink as omega falls)",
                                me.key, pair_name(0), pair_name(k)),
                    me.shrink[k - 1].mean / me.shrink[k - 1].se, 2.0, std::numeric_limits<double>::infinity(),
                    ">= 2 (shrunk)",
                    "convergence as omega -> 0: each slower difference must be smaller than the fastest one by more "
                    "than twice the standard error of that comparison (per-seed, so the correlation of the two "
                    "differences is in it); with an unresolved fastest difference this compares noise and fails");
        r.check(me.key + ".halves_shrink", fmt::format("{}: abs({}) - abs({}) in units of its paired s.e. (the halves above and below omega: the differences shrink)",
                            me.key, fast_name, slow_name),
                me.shrink2.mean / me.shrink2.se, 2.0, std::numeric_limits<double>::infinity(), ">= 2 (shrunk)",
                "the same convergence test on the differences over the halvings above and below omega, which pool "
                "rungs and so resolve a smaller shrinking; linear convergence in omega predicts the slow half to be "
                "(1 - omega_slowest/omega) / (omega_fastest/omega - 1) of the fast half");
        if (first_qs < nv) quasistatic_limit_criteria(r, me, variants, nl);
        r.check(me.key + ".relax_agrees", fmt::format("{}: continuous minus relax-each-cycle at {}, in units of its paired s.e. (a difference "
                            "above 2 s.e. = {:.2e} per cycle would be detected)",
                            me.key, rate_name(relax_shift), 2.0 * me.relax.se),
                std::abs(me.relax.mean) / me.relax.se, 0.0, 2.0, "<= 2 (agree)",
                "the paper's SM Fig. S4 finds the two relaxation methods similar; agreement within 2 s.e. says only "
                "that no difference larger than 2 s.e. is present");
    }

    Json jv = Json::array();
    for (std::size_t v = 0; v < nv; ++v) {
        Json j = Json::object();
        j.set("variant", variants[v].name).set("omega", omega_of(variants[v]));
        j.set("steps_per_cycle", steps_of(variants[v])).set("relax_each_cycle", variants[v].relax);
        j.set("quasistatic_steps", variants[v].quasistatic_steps).set("fire", variants[v].fire);
        j.set("engine_steps", column(v, &RunResult::steps));
        j.set("inertial_number", inertial(omega_of(variants[v])));
        j.set("compaction_per_cycle", column(v, &RunResult::compaction));
        j.set("compaction_occupied_per_cycle", column(v, &RunResult::compaction_occupied));
        j.set("kinetic_end_per_grain", column(v, &RunResult::kinetic_end));
        j.set("dilation_end", column(v, &RunResult::dilation_end));
        j.set("seconds", column(v, &RunResult::seconds));
        j.set("mean", measures[0].comp[v].mean).set("spread", measures[0].comp[v].sd).set("se", measures[0].comp[v].se);
        j.set("occupied_mean", measures[1].comp[v].mean).set("occupied_spread", measures[1].comp[v].sd);
        j.set("occupied_se", measures[1].comp[v].se);
        jv.push(std::move(j));
    }
    r.json.set("edge", sz.edge).set("amplitude", sz.amplitude).set("cycles", sz.cycles).set("omega", sz.omega);
    std::vector<double> seeds_d(seeds.begin(), seeds.end());
    r.json.set("seeds", seeds_d).set("variants", std::move(jv));
    for (const Measure& me : measures) {
        Json jd = Json::array();
        for (std::size_t k = 0; k < me.diff.size(); ++k) {
            Json j = Json::object();
            j.set("pair", pair_name(k)).set("mean", me.diff[k].mean).set("spread", me.diff[k].sd).set("se", me.diff[k].se);
            if (k > 0) j.set("shrink_mean", me.shrink[k - 1].mean).set("shrink_se", me.shrink[k - 1].se);
            jd.push(std::move(j));
        }
        Json jm = Json::object();
        jm.set("differences", std::move(jd)).set("relax_diff_mean", me.relax.mean).set("relax_diff_se", me.relax.se);
        jm.set("fast_half_mean", me.fast2.mean).set("fast_half_se", me.fast2.se);
        jm.set("slow_half_mean", me.slow2.mean).set("slow_half_se", me.slow2.se);
        jm.set("half_shrink_mean", me.shrink2.mean).set("half_shrink_se", me.shrink2.se);
        if (!me.limit.empty()) {
            Json jl = Json::array();
            for (std::size_t k = 0; k < me.limit.size(); ++k) {
                Json j = Json::object();
                j.set("rung", rate_name(variants[k].shift)).set("mean", me.limit[k].mean).set("spread", me.limit[k].sd);
                j.set("se", me.limit[k].se);
                jl.push(std::move(j));
            }
            jm.set("limit", std::move(jl)).set("limit_shrink_mean", me.limit_shrink.mean);
            jm.set("limit_shrink_se", me.limit_shrink.se).set("step_mean", me.step.mean).set("step_se", me.step.se);
        }
        r.json.set(me.key, std::move(jm));
    }
    r.json.set("seconds", seconds);
    return r;
}

}  // namespace shearcell::validation
