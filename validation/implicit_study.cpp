// implicit_study: cost of the explicit and the implicit integrator at equal
// accuracy across the contact stiffness k (issue 5, notes/performance.md).
//
// Scene: N grains relaxed (FIRE) to overlaps below 1e-2 d in a periodic cube at
// phi = 0.64, the paper's m, d, b, g = 0; inertial grains get random velocities
// (rms 2 cm/s), overdamped ones relax the stored overlaps. For each k = 654 N/m x f:
//   inertial:   explicit = modified velocity-Verlet, dt = (2/omega_max) 2^-j,
//               omega_max = sqrt(2 k z_max / m) (Gershgorin bound)
//   overdamped: explicit = forward Euler, dt = b/(k z_max) 2^-j
//   both:       implicit = CVODE BDF + KLU, rtol = 10^-4 .. 10^-10, atol = rtol / 100 (d)
// Error: the largest |x - x_ref| over grains at the horizon T (in d), x_ref from
// CVODE at rtol 1e-11 (checked against the finest explicit run: the table prints
// their difference). Each method's cost is that of its cheapest run with error
// below the target, in CPU seconds per grain per simulated second.
//
//   implicit_study [--grains N] [--target ERR_IN_D] [--quick]
#include "shearcell/core/engine.hpp"
#include "shearcell/core/packing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fmt/format.h>
#include <string>
#include <vector>

using namespace shearcell;

namespace {

struct Run {
    double error;     // d
    double seconds;   // CPU (wall) seconds of the stepping
    long steps;       // explicit steps or CVODE internal steps
};

Scene make_scene(std::size_t n, double stiffness_factor, Dynamics dyn) {
    Scene s;
    s.material = Material{};
    s.gravity = 0.0;
    s.grains.resize(n);
    s.box = cubic_box(n, s.material.diameter, 0.64);
    (void)random_packing(s.grains, s.box, s.material, 1e-2, 11, 1e-7);
    // Inertial grains move (rms 2 cm/s: a dense flow of collisions and
    // rearrangements); overdamped grains relax the stored overlaps.
    if (dyn == Dynamics::inertial) random_velocities(s.grains, 0.02, 12);
    s.material.stiffness *= stiffness_factor;
    s.description = "study";
    return s;
}

Eigen::Matrix3Xd unwrapped_by_id(const Engine& e) {
    const Grains& g = e.grains();
    Eigen::Matrix3Xd out(3, g.cols());
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        out.col(g.id[static_cast<std::size_t>(i)]) =
            g.x.col(i) + g.image.col(i).cast<double>().cwiseProduct(e.box().length());
    return out;
}

// The largest contact count of a grain (z_max) in the scene.
double max_contacts(const Scene& s) {
    const Engine e(s, EngineSettings{1e-9, 0.1 * s.material.diameter, 0.9, 1e9});
    std::vector<int> z(s.grains.size(), 0);
    const VerletList& nl = e.neighbors();
    const Grains& g = e.grains();
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::uint32_t j = nl.neighbors()[k];
            const Eigen::Vector3d dr = e.box().min_image(Eigen::Vector3d(g.x.col(static_cast<Eigen::Index>(i)) - g.x.col(j)));
            if (dr.norm() < s.material.diameter) {
                ++z[i];
                ++z[j];
            }
        }
    return std::max(1, *std::max_element(z.begin(), z.end()));
}

Run run(const Scene& s, Dynamics dyn, IntegratorMethod method, double dt, double horizon, double rtol,
        const Eigen::Matrix3Xd* ref, Eigen::Matrix3Xd* out) {
    EngineSettings st{dt, 0.1 * s.material.diameter, 0.9, 1e9};
    st.method = method;
    st.dynamics = dyn;
    st.tolerances = {rtol, rtol * 1e-2, 10000000};
    Engine e(s, st);
    const auto steps = static_cast<std::int64_t>(std::llround(horizon / dt));
    const auto t0 = std::chrono::steady_clock::now();
    e.run(steps);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Eigen::Matrix3Xd x = unwrapped_by_id(e);
    if (out != nullptr) *out = x;
    const double err = ref != nullptr ? (x - *ref).colwise().norm().maxCoeff() / s.material.diameter : 0.0;
    const long n = e.implicit() != nullptr ? e.implicit()->stats().steps : static_cast<long>(steps);
    return {err, secs, n};
}

}  // namespace

int main(int argc, char** argv) {
    std::size_t grains = 100;
    double target = 1e-6;  // d
    bool quick = false;
    for (int a = 1; a < argc; ++a) {
        if (std::strcmp(argv[a], "--grains") == 0 && a + 1 < argc) grains = std::strtoul(argv[++a], nullptr, 10);
        else if (std::strcmp(argv[a], "--target") == 0 && a + 1 < argc) target = std::strtod(argv[++a], nullptr);
        else if (std::strcmp(argv[a], "--quick") == 0) quick = true;
        else {
            fmt::print(stderr, "usage: implicit_study [--grains N] [--target ERR_IN_D] [--quick]\n");
            return 2;
        }
    }
    const std::vector<double> factors = quick ? std::vector<double>{1.0, 1e4} : std::vector<double>{1, 10, 100, 1e3, 1e4};
    fmt::print("implicit_study: {} grains, phi = 0.64, target error {:.1e} d\n", grains, target);
    fmt::print("| dynamics | k (N/m) | T (s) | explicit dt (s) | explicit steps | explicit cost (s/grain/s) "
               "| cvode rtol | cvode steps | cvode cost (s/grain/s) | cvode/explicit | ref check (d) |\n");
    fmt::print("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Dynamics dyn : {Dynamics::inertial, Dynamics::overdamped}) {
        for (const double f : factors) {
            const Scene s = make_scene(grains, f, dyn);
            const Material& m = s.material;
            const double z = max_contacts(s);
            // Horizons: inertial 0.2 ms (half a paper collision; 50 at k x 1e4);
            // overdamped 10 relaxation times b/k of the paper's k.
            const double horizon = dyn == Dynamics::inertial ? 2e-4 : 10.0 * m.drag / 654.0;
            const double dt_stable = dyn == Dynamics::inertial ? 2.0 / std::sqrt(2.0 * m.stiffness * z / m.mass)
                                                               : m.drag / (m.stiffness * z);
            Eigen::Matrix3Xd ref;
            (void)run(s, dyn, IntegratorMethod::cvode_bdf, horizon / 4.0, horizon, 1e-11, nullptr, &ref);
            // Explicit: halve dt from the stability bound until the error meets the target.
            Run ex{};
            double dt_ex = 0.0;
            Run finest{};
            for (int j = 1; j <= (quick ? 8 : 12); ++j) {
                dt_ex = dt_stable * std::pow(0.5, j);
                ex = run(s, dyn, IntegratorMethod::verlet, dt_ex, horizon, 0.0, &ref, nullptr);
                finest = ex;
                if (ex.error <= target) break;
            }
            Run im{};
            double rtol = 1e-4;
            for (; rtol >= 1e-10; rtol *= 0.1) {
                im = run(s, dyn, IntegratorMethod::cvode_bdf, horizon / 4.0, horizon, rtol, &ref, nullptr);
                if (im.error <= target) break;
            }
            const double per = static_cast<double>(grains) * horizon;
            const double c_ex = ex.seconds / per, c_im = im.seconds / per;
            fmt::print("| {} | {:.4g} | {:.3g} | {:.3g}{} | {} | {:.3g} | {:.0e}{} | {} | {:.3g} | {:.3g} | {:.1e} |\n",
                       to_string(dyn), m.stiffness, horizon, dt_ex, ex.error <= target ? "" : " (target not met)",
                       ex.steps, c_ex, rtol, im.error <= target ? "" : " (target not met)", im.steps, c_im,
                       c_im / c_ex, finest.error);
            std::fflush(stdout);
        }
    }
    return 0;
}
