#pragma once
// The quasistatic study's data (validation/study_quasistatic.cpp): sizes, the
// rate ladder's variants, one run's result, seed statistics and the compaction
// measures; and its figures (quasistatic_plots.cpp).
#include "study.hpp"

#include <cmath>
#include <cstdint>
#include <fmt/format.h>
#include <numbers>
#include <string>
#include <vector>

namespace shearcell::validation {

struct Sizes {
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
};

struct RunResult {
    double compaction = 0.0;           // Voronoi phi per cycle, at rest to at rest
    double compaction_occupied = 0.0;  // phi_occupied per cycle
    double steady = 0.0;               // Voronoi phi per cycle from the end of cycle 1 to the end of cycle C
    double start = 0.0;                // Voronoi phi at the end of cycle 1 minus after compress
    double kinetic_end = 0.0;          // J per free grain, mean over the cycle ends
    double dilation_end = 0.0;         // phi at rest after the last cycle minus phi at its end
    std::vector<double> phi_by_cycle;  // cycle 0 (after compress) .. C, at the cycle ends
    double phi_final = 0.0;            // at rest after C cycles
    double seconds = 0.0;
};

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
};

// What the figures are drawn from (the study's own variables).
struct QuasistaticPlotData {
    const Sizes& sz;
    const std::vector<Variant>& variants;
    std::size_t nl, ns, nv;                           // rungs, seeds, variants
    const std::vector<std::vector<RunResult>>& res;   // [variant][seed]
    const std::vector<Measure>& measures;
    const std::vector<double>& wl;                    // rad/s, omega of each rung
    const std::vector<double>& kel;                   // J, kinetic energy per grain at the cycle ends, by rung
    int relax_shift;
};
[[nodiscard]] std::vector<Plot> quasistatic_plots(const QuasistaticPlotData& d);

}  // namespace shearcell::validation
