#include "shearcell/core/packing.hpp"

#include "shearcell/core/contact_model.hpp"
#include "shearcell/integrate/fire.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/core/threads.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

namespace shearcell {

double Random::normal() {
    // Box-Muller; 1 - u keeps the logarithm finite.
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

Box cubic_box(std::size_t n, double diameter, double phi) {
    const double grain_volume = std::numbers::pi * diameter * diameter * diameter / 6.0;
    const double side = std::cbrt(static_cast<double>(n) * grain_volume / phi);
    Box box;
    box.lo.setZero();
    box.hi = Eigen::Vector3d::Constant(side);
    box.periodic = {true, true, true};
    return box;
}

PackingResult random_packing(Grains& g, const Box& box, const Material& mat, double max_overlap,
                             std::uint64_t seed, double force_tolerance) {
    Random rng(seed);
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
        for (int a = 0; a < 3; ++a) g.x(a, i) = box.lo[a] + rng.uniform() * box.length()[a];
    }
    const double d = mat.diameter;
    const ContactModel law = make_contact_model(mat);
    const double k = scale_stiffness(law);
    // A generous skin for the large moves of the relaxation, but small enough
    // that a small periodic box still holds two list radii.
    const double skin = std::min(0.2 * d, 0.9 * (0.5 * box.length().minCoeff() - d));
    if (!(skin > 0.0))
        throw InputError(fmt::format("random packing: the box ({:.4g} m) is too small for grains of {:.4g} m",
                                     box.length().minCoeff(), d));
    VerletList nl(d, skin);
    const double period = 2.0 * std::numbers::pi / std::sqrt(2.0 * k / mat.mass);
    FireSettings fs{};
    fs.mass = mat.mass;
    fs.dt_start = 0.02 * period;
    fs.dt_max = 0.1 * period;
    fs.max_step = 0.05 * d;
    fs.overlap_tolerance = max_overlap;
    fs.force_tolerance = force_tolerance * k * d;
    fs.threads = default_threads();
    nl.set_threads(fs.threads);
    const FireResult r = fire_minimize(g, box, law, nl, fs);
    return {r.iterations, r.max_overlap};
}

void random_velocities(Grains& g, double rms, std::uint64_t seed) {
    Random rng(seed ^ 0x9e3779b97f4a7c15ULL);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    std::size_t nfree = 0;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
        for (int a = 0; a < 3; ++a) g.v(a, i) = rng.normal();
        mean += g.v.col(i);
        ++nfree;
    }
    if (nfree == 0) return;
    mean /= static_cast<double>(nfree);
    double sum2 = 0.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
        g.v.col(i) -= mean;
        sum2 += g.v.col(i).squaredNorm();
    }
    const double scale = sum2 > 0.0 ? rms / std::sqrt(sum2 / static_cast<double>(nfree)) : 0.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        if (g.role[static_cast<std::size_t>(i)] == Role::free) g.v.col(i) *= scale;
}

}  // namespace shearcell
