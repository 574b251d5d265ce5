#pragma once
// The stiffness study's data (study_stiffness.cpp) and the parts of its
// report that take the overlap apart (stiffness_parts.cpp).
#include "cell_fixture.hpp"
#include "json.hpp"

#include <cstdint>
#include <fmt/format.h>
#include <numbers>
#include <string>
#include <vector>

namespace shearcell::validation {

struct StiffnessSizes {
    double edge = 5.0;        // L in d
    double amplitude = 0.05;  // A, rad
    // The paper's omega and dt: at 10 pi the grains move fast enough during shear
    // that collisions (delta ∝ k^-1/2) are a large part of the overlap.
    double omega = std::numbers::pi;  // rad/s
    std::int64_t base_steps = 45600;  // steps per cycle at the paper's k (the paper's dt)
    int cycles = 1;
    std::vector<double> factors{0.1, 0.3, 1.0, 3.0, 10.0, 30.0};  // k / k_paper
    std::vector<std::uint64_t> seeds{1};
    // The omega scan of the moving packing's overlap: the first `omega_seeds`
    // seeds at these k / k_paper, at omega times each of omega_factors (dt kept:
    // steps per cycle / factor).
    std::vector<double> omega_k{1.0, 3.0};
    std::vector<double> omega_factors{0.5, 2.0};
    std::size_t omega_seeds = 1;
};
[[nodiscard]] StiffnessSizes stiffness_sizes(bool quick);

// One k, one seed.
struct KRun {
    std::uint64_t seed = 1;
    double factor = 1.0;  // k / k_paper
    double omega = 0.0;   // rad/s
    std::int64_t steps_per_cycle = 0;
    double dt = 0.0;                // s
    double steps_per_collision = 0.0;
    CellSample rest0, end_cycles, rest_cycles;       // after compress (at rest); at the last cycle's end; relaxed after it
    VoronoiPhi phi0, phi_end, phi_rest;  // Voronoi phi at those three moments
    double shear_mean_overlap = 0.0;  // d: time average of the mean overlap over the cycles (8 samples per cycle)
    double shear_max_overlap = 0.0;   // d: largest max overlap of those samples
    CellSample shear_max;             // the sample that holds it
    double shear_kinetic = 0.0;       // J per grain, time average over the samples
    // The samples by the phase of the cycle, averaged over the cycles: at theta = 0 (omega t = pi, 2 pi:
    // the walls in the rest geometry, moving at their fastest) and at the turning points theta = +A, -A
    // (omega t = pi/2, 3 pi/2: the walls at rest, the tilt largest).
    double zero_mean_overlap = 0.0, zero_kinetic = 0.0;  // d; J per grain
    double turn_mean_overlap[2] = {0.0, 0.0}, turn_kinetic[2] = {0.0, 0.0};
    // After the relaxed state: a quarter cycle to theta = +A (`arrive[0]`), the walls held there and the
    // packing brought to rest (`quenched[0]`), then half a cycle on to -A, held, at rest (index 1).
    CellSample arrive[2], quenched[2];
    std::int64_t quench_steps[2] = {0, 0};
    std::int64_t settle0 = 0, settle1 = 0;  // steps to rest
    double seconds = 0.0;
    // The mean overlap of the two quenched turning points, and over the rest value.
    [[nodiscard]] double quenched_mean() const { return 0.5 * (quenched[0].mean_overlap + quenched[1].mean_overlap); }
    [[nodiscard]] double quenched_ratio() const { return quenched_mean() / rest0.mean_overlap; }
};

// The runs file (DIR/stiffness.runs.json): the sizes and a run with every
// sample as JSON and back, each number to the bit (Json writes 17 digits).
[[nodiscard]] Json sizes_json(const StiffnessSizes& sz);
[[nodiscard]] StiffnessSizes sizes_from_json(const Json& j);
[[nodiscard]] Json krun_json(const KRun& k);
[[nodiscard]] KRun krun_from_json(const Json& j);

inline std::string g4(double v) { return fmt::format("{:.4g}", v); }

// Where the overlap sits at rest before and after the cycles: contacts and
// mean overlap free-free and free-wall, the contact stress by axis, and the
// largest overlap over the cycles with its partner and its distance from a hinge.
[[nodiscard]] std::string where_the_overlap_sits(const std::vector<std::vector<KRun>>& runs,
                                                 const std::vector<std::uint64_t>& seeds);

// The moving packing at theta = 0 against the static one at the same geometry:
// the excess of the mean overlap at theta = 0 (walls fastest) over the packing
// relaxed after the cycles (theta = 0, at rest), against the overlap of a
// binary collision at the grains' rms speed, v_rms / (d sqrt(2k/m)) ∝ k^-1/2.
// (A k-independent overlap, a grain caught next to a hinge, adds to it too.)
struct CollisionalPart {
    std::string markdown;
    double slope = 0.0;        // log-log slope of the excess against k, k >= k_paper, every seed
    double ratio_lo = 0.0, ratio_hi = 0.0;  // excess / collision scale over those runs
};
[[nodiscard]] CollisionalPart collisional_part(const std::vector<std::vector<KRun>>& runs,
                                               const std::vector<std::uint64_t>& seeds, double k_paper);

// The quenched turning points over the stiff range, where their ratio to the
// rest value has levelled off. The window is read from the first seed (the
// smallest k of the scan from which its ratio stays within 10 % of its value at
// the stiffest k `f_top`, and at least from `f_next`, the second stiffest) and
// the slopes of the mean and the max overlap are taken over the other seeds,
// so the window is not tested on the seed it was read from (with one seed, the
// quick mode, over that seed itself: `held_out` false, and `seeds_text` says so).
// `rows`: where every quenched state's largest overlap sits.
struct QuenchedWindow {
    double k_from = 0.0;  // k / k_paper
    bool held_out = false;
    double slope_mean = 0.0, slope_max = 0.0;
    std::string seeds_text;
    std::vector<std::vector<std::string>> rows;
};
[[nodiscard]] QuenchedWindow quenched_window(const std::vector<std::vector<KRun>>& runs,
                                             const std::vector<std::uint64_t>& seeds, double f_next, double f_top);

// The moving packing against omega and k, seed by seed (the first
// sz.omega_seeds seeds): the excess of the mean overlap at theta = 0 over the
// relaxed packing, against the binary-collision overlap at the grains' rms
// speed there (∝ v k^-1/2), and the largest overlap over the cycles, where it
// sits (its partner, its distance from the nearer hinge line) and how it
// changes with k and omega. `runs`: the main scan at the study's omega, by
// seed; `scan`: the runs at the other omegas (KRun::seed says whose).
struct OmegaPart {
    std::string markdown;
    // Per k of sz.omega_k: the log-log slope of the excess against omega, mean
    // over the seeds and its standard deviation (NaN with one seed).
    std::vector<double> excess_omega_slope, excess_omega_slope_sd;
    double pinch_k_slope = 0.0, pinch_omega_slope = 0.0;  // of the largest overlap near a hinge (within 1.5 d)
    // The same grain by grain: against omega per (seed, k) with two near-hinge
    // runs or more; against k per seed over the main scan (k >= k_paper).
    std::vector<double> pinch_omega_slopes, pinch_k_slopes;
    int pinch_runs = 0, runs = 0;                         // runs whose largest overlap is near a hinge, of all
};
[[nodiscard]] OmegaPart omega_part(const std::vector<std::vector<KRun>>& runs, const std::vector<KRun>& scan,
                                   const StiffnessSizes& sz, double k_paper);

// Least squares y = sum_j c_j x^j (j <= degree); returns c_0 and its standard
// error from the residuals (NaN without a degree of freedom left).
struct Intercept {
    double value = 0.0, error = 0.0;
    std::vector<double> coeffs;
};
[[nodiscard]] Intercept fit_intercept(const std::vector<double>& x, const std::vector<double>& y, int degree);

}  // namespace shearcell::validation
