#pragma once
// Probability density functions of per-grain values (phi_local, q6) on a
// uniform binning, with Gaussian parameters, as in the paper's Figs. 2 and 3.
//
//   density_b = count_b / (n_in_range * width),  width = (hi - lo) / bins
//   so that sum_b density_b * width = 1 over the grains inside [lo, hi).
//   mean, sigma: sample moments of all finite values (sigma with 1/(n-1));
//   fit: least squares of  a exp(-(x - mu)^2 / (2 s^2))  to (centre_b, density_b)
//   (Levenberg-Marquardt from the moments), a in 1/(unit of x).
// NaN values (undefined q6) are skipped and counted.
#include <cstddef>
#include <span>
#include <vector>

namespace shearcell::analysis {

struct Bins {
    double lo = 0.0, hi = 1.0;  // in the unit of the value
    std::size_t count = 100;

    // InputError unless lo < hi (finite) and count >= 1.
    void validate() const;
    [[nodiscard]] double width() const { return (hi - lo) / static_cast<double>(count); }
    [[nodiscard]] double centre(std::size_t b) const { return lo + (static_cast<double>(b) + 0.5) * width(); }
};

struct GaussianFit {
    double amplitude = 0.0, mean = 0.0, sigma = 0.0;
    double rms_residual = 0.0;  // sqrt(mean over bins of (fit - density)^2)
    bool converged = false;     // false: too few filled bins, or no decrease
};

struct Distribution {
    Bins bins;
    std::vector<double> density;   // one per bin, 1/(unit of x)
    std::vector<std::size_t> counts;
    std::size_t n_values = 0;      // finite values
    std::size_t n_below = 0, n_above = 0, n_nan = 0;
    double mean = 0.0, sigma = 0.0;  // of the finite values (NaN when n_values < 1, < 2)
    GaussianFit fit;
};

[[nodiscard]] Distribution distribution(std::span<const double> values, const Bins& bins);

// Fit a exp(-(x - mu)^2 / (2 s^2)) to y(x) by least squares, from `start`.
[[nodiscard]] GaussianFit fit_gaussian(std::span<const double> x, std::span<const double> y, GaussianFit start);

}  // namespace shearcell::analysis
