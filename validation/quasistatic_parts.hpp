#pragma once
// The quasistatic study's data (validation/study_quasistatic.cpp): sizes, the
// rate ladder's variants, one run's result, seed statistics and the compaction
// measures; and its figures (quasistatic_plots.cpp).
#include "study.hpp"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fmt/format.h>
#include <numbers>
#include <string>
#include <vector>

namespace shearcell::validation {

struct QuasistaticSizes {
    double edge = 5.0;        // L in d
    double amplitude = 0.1;   // A, rad
    double omega = 10.0 * std::numbers::pi;  // rad/s, the ladder's middle rung
    std::int64_t steps = 4560;  // steps per cycle at omega (the paper's dt)
    int cycles = 4;
    std::vector<std::uint64_t> seeds{1, 2, 3, 4};
};

struct Variant {
    std::string name;
    int shift = 0;  // omega x 2^shift, steps per cycle x 2^-shift
    bool relax = false;
    // > 0: quasistatic shear by steps instead (quasistatic_step, cell_fixture.hpp):
    // this many tilt steps per cycle, theta_k = A sin(2 pi k / steps), each relaxed
    // to rest, by FIRE (`fire`) or the drag alone. No rate: shift is unused.
    int quasistatic_steps = 0;
    bool fire = true;
};
[[nodiscard]] inline double omega_of(const QuasistaticSizes& sz, const Variant& v) {
    return v.quasistatic_steps > 0 ? 0.0 : std::ldexp(sz.omega, v.shift);
}
[[nodiscard]] inline std::int64_t steps_of(const QuasistaticSizes& sz, const Variant& v) {
    if (v.quasistatic_steps > 0) return v.quasistatic_steps;
    return v.shift >= 0 ? sz.steps >> v.shift : sz.steps << -v.shift;
}

struct RunResult {
    double compaction = 0.0;           // Voronoi phi per cycle, at rest to at rest
    double compaction_occupied = 0.0;  // phi_occupied per cycle
    double steady = 0.0;               // Voronoi phi per cycle from the end of cycle 1 to the end of cycle C
    double start = 0.0;                // Voronoi phi at the end of cycle 1 minus after compress
    double kinetic_end = 0.0;          // J per free grain, mean over the cycle ends
    double steps = 0.0;                // engine steps of the shear (the relaxations of a quasistatic run included)
    double dilation_end = 0.0;         // phi at rest after the last cycle minus phi at its end
    std::vector<double> phi_by_cycle;  // cycle 0 (after compress) .. C, at the cycle ends
    double phi_final = 0.0;            // at rest after C cycles
    double seconds = 0.0;
};

// One seed's runs: deposited, cut and compressed once, then every variant
// continued from that state (protocol variants through run_cell itself,
// quasistatic ones through the fixture). Incomplete when a guard stopped a
// run: `stopped` holds seed, variant and the guard's message, and the seed's
// differences can no longer be paired.
struct SeedRuns {
    std::uint64_t seed = 0;
    bool complete = false;
    std::size_t free = 0;             // free grains
    double deposit_seconds = 0.0;
    std::vector<RunResult> per;       // by variant
    std::vector<std::vector<std::string>> stopped;
};
[[nodiscard]] SeedRuns run_seed(const QuasistaticSizes& sz, const std::vector<Variant>& variants, std::uint64_t seed,
                                const std::filesystem::path& work);
// Every seed of sz, in order: in this process with jobs = 1, else in up to
// `jobs` child processes at a time (fork). Each seed's runs go to
// work/seedN/runs.json with the setup (sz and the variants), and are read back
// from there. The runs are the same either way: a seed's runs depend on
// nothing but the seed. With `resume`, a seed whose file exists is read, not
// run (an interrupted full run goes on from its finished seeds); a file of
// another setup is an InputError naming it, raised before anything runs.
[[nodiscard]] std::vector<SeedRuns> run_seeds(const QuasistaticSizes& sz, const std::vector<Variant>& variants,
                                              const std::filesystem::path& work, int jobs, bool resume = false);

// The runs file (DIR/quasistatic.runs.json; a child process's seed file): a
// seed's runs, and the study's sizes with its variants, as JSON and back.
[[nodiscard]] Json seed_runs_json(const SeedRuns& s);
[[nodiscard]] SeedRuns seed_runs_from_json(const Json& j, std::size_t variants);  // InputError: another variant count
[[nodiscard]] Json quasistatic_setup_json(const QuasistaticSizes& sz, const std::vector<Variant>& variants);
void quasistatic_setup_from_json(const Json& j, QuasistaticSizes& sz, std::vector<Variant>& variants);

struct Stats {
    double mean = 0.0, sd = 0.0, se = 0.0;  // sd: the seed-to-seed spread; se = sd / sqrt(n)
};
inline Stats stats(const std::vector<double>& v) {
    Stats s;
    const auto n = static_cast<double>(v.size());
    for (const double x : v) s.mean += x / n;
    for (const double x : v) s.sd += (x - s.mean) * (x - s.mean);
    s.sd = v.size() > 1 ? std::sqrt(s.sd / (n - 1.0)) : std::nan("");
    s.se = s.sd / std::sqrt(n);
    return s;
}

inline std::string rate_name(int shift) {
    if (shift == 0) return "omega";
    if (shift > 0) return fmt::format("{} omega", 1 << shift);
    return fmt::format("omega/{}", 1 << -shift);
}

// Report formatting and the resolution test shared by the study's files.
[[nodiscard]] inline std::string e3(double v) { return fmt::format("{:.3e}", v); }
// "mean +- s.e. (abs(mean)/s.e. s.e.)"
[[nodiscard]] inline std::string pm(const Stats& s) {
    return fmt::format("{:.2e} +- {:.2e} ({:.2f} s.e.)", s.mean, s.se, std::abs(s.mean) / s.se);
}
// A mean is resolved when it exceeds twice its standard error.
[[nodiscard]] inline bool resolved(const Stats& s) { return std::abs(s.mean) > 2.0 * s.se; }

// A measure of compaction per cycle, with its statistics over seeds: each
// rung, the paired differences of successive rungs and the shrink tests.
struct Measure {
    std::string name, key;
    double RunResult::*member = nullptr;
    bool criteria = true;        // false: reported as a cross-check only
    std::vector<Stats> comp;     // by variant
    std::vector<Stats> diff;     // D_k, k = 0 .. nl-2
    std::vector<Stats> shrink;   // g_k, k = 1 .. nl-2 (index k-1)
    Stats relax;                 // continuous minus relax-each-cycle at the relax variant's rate
    // The halves above and below omega: the fast half c(fastest) - c(omega), the slow
    // half c(omega) - c(slowest), and the shrink test of the slow half against the fast one.
    Stats fast2, slow2, shrink2;
    // The slow half without the seed whose slow-half difference is largest in size (a
    // heavy-tailed seed can carry a mean): that seed, and the mean and s.e. without it.
    std::uint64_t slow2_top_seed = 0;
    Stats slow2_without;
    // Against quasistatic shear by minimization (the quasistatic variants, when
    // any): limit[k] = c(rung k) - c(finest quasistatic), fastest rung first; the
    // shrink test of the slowest rung's distance against the fastest's; and the
    // step-size check c(second finest quasistatic) - c(finest), each step half the last.
    std::vector<Stats> limit;
    Stats limit_shrink, step;
};

// The report's section on the quasistatic variants and their criteria
// (quasistatic_limit.cpp): the limit's step-size check and the distance of each
// rung from it, with the test that the distance shrinks down the ladder.
[[nodiscard]] std::string quasistatic_limit_section(const QuasistaticSizes& sz, const std::vector<Variant>& variants,
                                                    std::size_t nl, std::size_t first_qs,
                                                    const std::vector<std::vector<RunResult>>& res,
                                                    const std::vector<Measure>& measures);
void quasistatic_limit_criteria(StudyResult& r, const Measure& me, const std::vector<Variant>& variants,
                                std::size_t nl);

// What the figures are drawn from (the study's own variables).
struct QuasistaticPlotData {
    const QuasistaticSizes& sz;
    const std::vector<Variant>& variants;
    std::size_t nl, ns, nv;                           // rungs, seeds, variants
    const std::vector<std::vector<RunResult>>& res;   // [variant][seed]
    const std::vector<Measure>& measures;
    const std::vector<double>& wl;                    // rad/s, omega of each rung
    const std::vector<double>& kel;                   // J, kinetic energy per grain at the cycle ends, by rung
    int relax_shift;
    std::size_t first_qs;  // the first quasistatic variant (nv: none); they run from coarse to fine
};
[[nodiscard]] std::vector<Plot> quasistatic_plots(const QuasistaticPlotData& d);

}  // namespace shearcell::validation
