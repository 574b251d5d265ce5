// time.dt = "auto" (core/auto_dt.hpp): the contact network's fastest mode
// against analytic spectra, and the step chosen from an error target, which
// never passes the stability limit.
#include "shearcell/core/auto_dt.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

using namespace shearcell;
using namespace shearcell::test;

namespace {

// n free grains in a row along x between two fixed grains, each pair
// overlapping by `delta` (in d), no gravity: a chain of springs with fixed
// ends, whose longitudinal modes are omega_j = 2 sqrt(k/m) sin(j pi / (2 (n + 1))).
Engine chain(std::size_t n, double delta) {
    const Material mat = paper_material();
    const double d = mat.diameter, a = d * (1.0 - delta);
    Scene s = empty_scene(n + 2, cube(static_cast<double>(n + 4) * d, {false, true, true}), mat, 0.0);
    for (std::size_t k = 0; k < n + 2; ++k) {
        s.grains.x.col(static_cast<Eigen::Index>(k)) = Eigen::Vector3d(1.5 * d + static_cast<double>(k) * a, 2 * d, 2 * d);
        s.grains.role[k] = k == 0 || k == n + 1 ? Role::fixed : Role::free;
    }
    return Engine(s, settings(1e-6, 0.2 * d, 0.2, 0.5));
}

}  // namespace

TEST_CASE("the network's omega_max is a chain's highest mode and a pair's sqrt(2k/m)", "[auto_dt]") {
    const Material mat = paper_material();
    const double w = std::sqrt(mat.stiffness / mat.mass);
    for (const std::size_t n : {1U, 2U, 5U, 12U}) {
        const NetworkFrequency net = network_frequency(chain(n, 1e-3));
        INFO("n = " << n << ", iterations " << net.iterations);
        CHECK(net.contacts == n + 1);
        CHECK(net.mean_overlap == Approx(1e-3).epsilon(1e-9));
        // The transverse blocks (-F/r, 1e-3 of k here) are soft and do not reach the top.
        const double exact = 2.0 * w * std::sin(static_cast<double>(n) * std::numbers::pi / (2.0 * static_cast<double>(n + 1)));
        CHECK(net.omega_max == Approx(exact).epsilon(1e-4));
        CHECK(net.omega_0 == Approx(std::sqrt(2.0) * w).epsilon(1e-12));
    }
    // Two free grains in contact, no walls: the relative mode, sqrt(2k/m).
    {
        const double d = mat.diameter;
        Scene s = empty_scene(2, cube(6 * d, {true, true, true}), mat, 0.0);
        s.grains.x.col(0) = Eigen::Vector3d(2 * d, 2 * d, 2 * d);
        s.grains.x.col(1) = Eigen::Vector3d(2 * d + 0.999 * d, 2 * d, 2 * d);
        const NetworkFrequency net = network_frequency(Engine(s, settings(1e-6, 0.2 * d, 0.2, 0.5)));
        CHECK(net.contacts == 1);
        CHECK(net.omega_max == Approx(std::sqrt(2.0) * w).epsilon(1e-6));
    }
}

TEST_CASE("the chosen dt meets its error target or the stability limit, whichever is smaller", "[auto_dt]") {
    const NetworkFrequency net = network_frequency(chain(12, 4e-3));
    const double horizon = 3.33e-3;
    const double limit = stability_margin * 2.0 / net.omega_max;
    // A fine target: the error model's dt, below the stability limit, with the target's error.
    const AutoDt fine = choose_dt(net, 1e-7, horizon);
    CHECK_FALSE(fine.stability_limited);
    CHECK(fine.dt < limit);
    CHECK(fine.predicted_error == Approx(1e-7).epsilon(1e-12));
    CHECK(predicted_error(net, fine.dt / 2.0, horizon) == Approx(0.25e-7).epsilon(1e-12));  // order 2
    // A coarse target would allow more than stability does: the stability limit, not an unstable dt.
    const AutoDt coarse = choose_dt(net, 1.0, horizon);
    CHECK(coarse.stability_limited);
    CHECK(coarse.dt == limit);
    CHECK(coarse.omega_dt == Approx(2.0 * stability_margin));
    CHECK(coarse.predicted_error < 1.0);
    // And it is stable: the chain rings at that dt without its energy growing.
    Engine e = chain(12, 4e-3);
    Engine at = Engine(e.scene(), settings(coarse.dt, 0.2 * paper_material().diameter, 0.2, 0.5));
    const double e0 = at.ledger().spring;
    at.run(2000);
    CHECK(at.ledger().kinetic + at.ledger().spring <= 1.01 * e0);
    // No contact: only a binary contact's omega_0 bounds it.
    NetworkFrequency dilute = net;
    dilute.omega_max = 0.0;
    dilute.mean_overlap = 0.0;
    const AutoDt free_flight = choose_dt(dilute, 1e-7, horizon);
    CHECK(free_flight.stability_limited);
    CHECK(free_flight.dt == Approx(stability_margin * 2.0 / net.omega_0));
}
