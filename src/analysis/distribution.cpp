#include "shearcell/analysis/distribution.hpp"

#include "shearcell/core/error.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

namespace shearcell::analysis {

void Bins::validate() const {
    if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi))
        throw InputError(fmt::format("analysis: histogram range [{}, {}) must be finite with lo < hi", lo, hi));
    if (count < 1) throw InputError("analysis: a histogram needs at least one bin");
}

namespace {

double sum_squares(std::span<const double> x, std::span<const double> y, double a, double mu, double s) {
    double r = 0.0;
    for (std::size_t k = 0; k < x.size(); ++k) {
        const double e = a * std::exp(-0.5 * (x[k] - mu) * (x[k] - mu) / (s * s)) - y[k];
        r += e * e;
    }
    return r;
}

}  // namespace

GaussianFit fit_gaussian(std::span<const double> x, std::span<const double> y, GaussianFit start) {
    GaussianFit fit = start;
    fit.converged = false;
    std::size_t filled = 0;
    for (const double v : y) filled += v > 0.0 ? 1 : 0;
    if (filled < 3 || !(start.sigma > 0.0)) return fit;
    Eigen::Vector3d p(start.amplitude, start.mean, start.sigma);
    double cost = sum_squares(x, y, p[0], p[1], p[2]);
    double lambda = 1e-3;
    bool done = false;
    for (int it = 0; it < 200 && !done; ++it) {
        Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
        Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
        for (std::size_t k = 0; k < x.size(); ++k) {
            const double u = (x[k] - p[1]) / p[2];
            const double g = std::exp(-0.5 * u * u);
            const Eigen::Vector3d jac(g, p[0] * g * u / p[2], p[0] * g * u * u / p[2]);
            jtj += jac * jac.transpose();
            jtr += jac * (p[0] * g - y[k]);
        }
        bool stepped = false;
        for (int tries = 0; tries < 30 && !stepped; ++tries) {
            Eigen::Matrix3d a = jtj;
            a.diagonal() *= 1.0 + lambda;
            const Eigen::Vector3d step = a.ldlt().solve(-jtr);
            const Eigen::Vector3d q = p + step;
            const double c = q[2] > 0.0 ? sum_squares(x, y, q[0], q[1], q[2]) : std::numeric_limits<double>::infinity();
            if (c < cost) {
                const bool small = step.cwiseAbs().cwiseQuotient(q.cwiseAbs().cwiseMax(1e-300)).maxCoeff() < 1e-10;
                p = q;
                const double drop = cost - c;
                cost = c;
                lambda = std::max(lambda / 10.0, 1e-12);
                stepped = true;
                done = small || drop <= 1e-14 * cost;
            } else {
                lambda *= 10.0;
            }
        }
        done = done || !stepped;  // no decrease possible: at the minimum to rounding
    }
    fit.amplitude = p[0];
    fit.mean = p[1];
    fit.sigma = std::abs(p[2]);
    fit.rms_residual = std::sqrt(cost / static_cast<double>(x.size()));
    fit.converged = std::isfinite(cost);
    return fit;
}

Distribution distribution(std::span<const double> values, const Bins& bins) {
    bins.validate();
    Distribution d;
    d.bins = bins;
    d.counts.assign(bins.count, 0);
    double sum = 0.0;
    for (const double v : values) {
        if (std::isnan(v)) {
            ++d.n_nan;
            continue;
        }
        ++d.n_values;
        sum += v;
        if (v < bins.lo) {
            ++d.n_below;
        } else if (v >= bins.hi) {
            ++d.n_above;
        } else {
            const auto b = std::min(bins.count - 1, static_cast<std::size_t>((v - bins.lo) / bins.width()));
            ++d.counts[b];
        }
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    d.mean = d.n_values > 0 ? sum / static_cast<double>(d.n_values) : nan;
    double ss = 0.0;
    for (const double v : values)
        if (!std::isnan(v)) ss += (v - d.mean) * (v - d.mean);
    d.sigma = d.n_values > 1 ? std::sqrt(ss / static_cast<double>(d.n_values - 1)) : nan;
    const std::size_t inside = d.n_values - d.n_below - d.n_above;
    d.density.assign(bins.count, 0.0);
    std::vector<double> centres(bins.count);
    for (std::size_t b = 0; b < bins.count; ++b) {
        centres[b] = bins.centre(b);
        if (inside > 0) d.density[b] = static_cast<double>(d.counts[b]) / (static_cast<double>(inside) * bins.width());
    }
    if (d.n_values > 1 && d.sigma > 0.0) {
        GaussianFit start;
        start.mean = d.mean;
        start.sigma = d.sigma;
        start.amplitude = 1.0 / (std::sqrt(2.0 * std::numbers::pi) * d.sigma);
        d.fit = fit_gaussian(centres, d.density, start);
    } else {
        d.fit.amplitude = d.fit.mean = d.fit.sigma = d.fit.rms_residual = nan;
    }
    return d;
}

}  // namespace shearcell::analysis
