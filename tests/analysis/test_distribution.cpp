// PDFs and the Gaussian fit: normalization, moments and a fit that recovers
// the parameters of a sampled normal distribution within its sampling error.
#include "support/tolerance.hpp"

#include "shearcell/analysis/distribution.hpp"
#include "shearcell/core/packing.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <numbers>

using namespace shearcell;
using namespace shearcell::analysis;

TEST_CASE("A PDF integrates to one over its range and counts what falls outside", "[analysis]") {
    const std::vector<double> v{0.05, 0.15, 0.15, 0.95, -1.0, 2.0, std::numeric_limits<double>::quiet_NaN()};
    const auto p = distribution(v, Bins{0.0, 1.0, 10});
    CHECK(p.n_values == 6);
    CHECK(p.n_nan == 1);
    CHECK(p.n_below == 1);
    CHECK(p.n_above == 1);
    CHECK(p.counts[1] == 2);
    double integral = 0.0;
    for (const double x : p.density) integral += x * p.bins.width();
    SHEARCELL_CHECK_CLOSE(integral, 1.0, 1e-14);
    SHEARCELL_CHECK_CLOSE(p.density[1], 2.0 / (4.0 * 0.1), 1e-14);
    SHEARCELL_CHECK_CLOSE(p.mean, (0.05 + 0.15 + 0.15 + 0.95 - 1.0 + 2.0) / 6.0, 1e-14);
}

TEST_CASE("The Gaussian fit recovers an exact Gaussian and a sampled one", "[analysis]") {
    // Exact curve: the fit must return its parameters to rounding.
    std::vector<double> x, y;
    for (int k = 0; k < 60; ++k) {
        x.push_back(0.55 + 0.005 * k);
        y.push_back(40.0 * std::exp(-0.5 * std::pow((x.back() - 0.64) / 0.02, 2)));
    }
    const auto f = fit_gaussian(x, y, GaussianFit{30.0, 0.63, 0.03, 0.0, false});
    CHECK(f.converged);
    SHEARCELL_CHECK_CLOSE(f.amplitude, 40.0, 1e-8);
    SHEARCELL_CHECK_CLOSE(f.mean, 0.64, 1e-8, 1e-12);
    SHEARCELL_CHECK_CLOSE(f.sigma, 0.02, 1e-8, 1e-12);

    // 20000 normal deviates, mean 0.64, sigma 0.02: the sample mean has a
    // standard error sigma / sqrt(n) = 1.4e-4, the sample sigma sigma / sqrt(2n)
    // = 1e-4; the fit of Poisson bin counts a little more. Tolerances: 1e-3
    // absolute on means (7 standard errors), 3 % relative on sigma (6) and on
    // the amplitude 1 / (sqrt(2 pi) sigma).
    Random rng(42);
    std::vector<double> v(20000);
    for (double& s : v) s = 0.64 + 0.02 * rng.normal();
    const auto p = distribution(v, Bins{0.5, 0.8, 120});
    SHEARCELL_CHECK_CLOSE(p.mean, 0.64, 1e-3);
    SHEARCELL_CHECK_CLOSE(p.sigma, 0.02, 0.03, 1e-12);
    CHECK(p.fit.converged);
    SHEARCELL_CHECK_CLOSE(p.fit.mean, 0.64, 1e-3);
    SHEARCELL_CHECK_CLOSE(p.fit.sigma, 0.02, 0.03, 1e-12);
    SHEARCELL_CHECK_CLOSE(p.fit.amplitude, 1.0 / (std::sqrt(2.0 * std::numbers::pi) * 0.02), 0.03);
}
