// Every guard stops the run with an error that names the step, the grain(s) and
// the quantity; bad scenes are refused before the first step.
#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/core/packing.hpp"
#include "support/scenes.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <string>
#include <utility>

using namespace shearcell;
using namespace shearcell::test;
using Catch::Matchers::Contains;

namespace {

// Runs up to `steps` and returns the BlowUpError message ("" when none) and the
// step the engine stopped at.
struct Stop {
    std::string message;
    std::int64_t step;
};
Stop run_until_error(Engine& e, std::int64_t steps) {
    try {
        e.run(steps);
    } catch (const BlowUpError& err) {
        return {err.what(), e.step_index()};
    }
    return {"", e.step_index()};
}

std::string step_text(std::int64_t step) { return "step " + std::to_string(step) + " "; }

// `n` free grains in a row along x, 3 d apart, in an open box: far from each other.
Scene row(std::size_t n, const Material& mat) {
    const double d = mat.diameter;
    Scene s = empty_scene(n, open_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(3.0 * d * static_cast<double>(n), 4 * d, 4 * d)), mat);
    for (Eigen::Index i = 0; i < s.grains.cols(); ++i)
        s.grains.x.col(i) = Eigen::Vector3d((1.5 + 3.0 * static_cast<double>(i)) * d, 2 * d, 2 * d);
    return s;
}

}  // namespace

TEST_CASE("bad scenes are refused before the first step with InputError", "[guards]") {
    const Material mat = paper_material();
    const double d = mat.diameter;
    const EngineSettings set = settings(1e-5, 0.2 * d);
    SECTION("a NaN velocity names the grain") {
        Scene s = row(5, mat);
        s.grains.v(1, 3) = std::numeric_limits<double>::quiet_NaN();
        CHECK_THROWS_AS(Engine(s, set), InputError);
        CHECK_THROWS_WITH(Engine(s, set), Contains("grain 3") && Contains("non-finite"));
    }
    SECTION("an infinite position names the grain") {
        Scene s = row(5, mat);
        s.grains.x(2, 1) = std::numeric_limits<double>::infinity();
        CHECK_THROWS_WITH(Engine(s, set), Contains("grain 1") && Contains("non-finite"));
    }
    SECTION("a grain outside a closed box names the grain and the axis") {
        Scene s = row(5, mat);
        s.grains.x(1, 4) = -d;
        CHECK_THROWS_AS(Engine(s, set), InputError);
        CHECK_THROWS_WITH(Engine(s, set), Contains("grain 4") && Contains("outside the box") && Contains("axis y"));
    }
    SECTION("a periodic axis shorter than two list radii") {
        Scene s = row(2, mat);
        s.box.periodic[2] = true;  // the box is 4 d along z, list radius 1.2 d: fine
        CHECK_NOTHROW(Engine(s, set));
        s.box.hi.z() = 2.3 * d;  // < 2 * 1.2 d
        s.grains.x(2, 0) = s.grains.x(2, 1) = d;
        CHECK_THROWS_WITH(Engine(s, set), Contains("along z") && Contains("neighbour-list radii"));
    }
    SECTION("no free grain") {
        Scene s = row(3, mat);
        for (auto& r : s.grains.role) r = Role::fixed;
        CHECK_THROWS_WITH(Engine(s, set), Contains("no free grains"));
    }
}

// A step so large that x + v dt overflows: the drift makes the position inf
// and the run stops at step 1 naming the grain and the position. (dt^2 = 1e300
// stays finite, so the grains at rest keep finite positions: 0 * dt^2 = 0.)
TEST_CASE("non-finite position (absurd dt) stops the run naming step, grain and quantity", "[guards]") {
    Material mat = paper_material();
    mat.drag = 0.0;  // with drag, a = -b v / m overflows too and x becomes inf - inf = NaN
    Scene s = row(4, mat);
    s.grains.v(0, 2) = 1e160;  // m/s; 1e160 m/s * 1e150 s overflows to inf
    const EngineSettings set = settings(1e150, 0.2 * mat.diameter);
    auto run = [&] {
        Engine e(s, set);
        e.run(3);
    };
    CHECK_THROWS_AS(run(), BlowUpError);
    CHECK_THROWS_WITH(run(), Contains("step 1 ") && Contains("grain 2 (free)") &&
                                 Contains("non-finite position") && Contains("x = inf"));
}

// A velocity that overflows while positions stay finite: k = 1e308 N/m and a
// first step that drives two grains to an overlap of 0.5 give a force
// k d delta = 1.5e305 N and an acceleration F/m = 7.5e309 m/s^2 = inf, so the
// kick makes the velocity inf (the hard overlap bound 0.9 does not fire first).
TEST_CASE("non-finite velocity stops the run naming step, grain and quantity", "[guards]") {
    Material mat = paper_material();
    mat.stiffness = 1e308;
    const double d = mat.diameter, dt = 1e-3;
    Scene s = row(3, mat);
    // Ids 0 and 1 start 1.001 d apart and close by 0.5 d in the first step.
    s.grains.x(0, 1) = s.grains.x(0, 0) + 1.001 * d;
    s.grains.v(0, 0) = 0.25 * d / dt;
    s.grains.v(0, 1) = -0.25 * d / dt;
    const EngineSettings set = settings(dt, 0.2 * d, 0.9);
    auto run = [&] {
        Engine e(s, set);
        e.run(3);
    };
    CHECK_THROWS_AS(run(), BlowUpError);
    CHECK_THROWS_WITH(run(), Contains("step 1 ") && (Contains("grain 0 (free)") || Contains("grain 1 (free)")) &&
                                 Contains("non-finite velocity"));
}

// Two grains (ids 2 and 5 of six, so ids and indices differ after reordering)
// meet head-on at 4 m/s: the peak overlap of a binary contact is
// v / (omega0 d) = 4 / (8087 * 3e-3) = 0.165 > the hard bound 0.05.
TEST_CASE("overlap past the hard bound stops the run naming step, grains and overlap", "[guards]") {
    const Material mat = paper_material();
    const double d = mat.diameter;
    Scene s = row(6, mat);
    s.grains.x.col(5) = s.grains.x.col(2) + Eigen::Vector3d(1.05 * d, 0.0, 0.0);
    s.grains.v(0, 2) = 2.0;
    s.grains.v(0, 5) = -2.0;
    const EngineSettings set = settings(4.386e-5 / 8.0, 0.2 * d, 0.05);
    auto run = [&] {
        Engine e(s, set);
        e.run(200);
    };
    CHECK_THROWS_AS(run(), BlowUpError);
    CHECK_THROWS_WITH(run(), (Contains("between grains 2 and 5") || Contains("between grains 5 and 2")) &&
                                 Contains("exceeds the hard bound 0.05 d") && Contains("guard.hard_overlap"));
    // It stops at the first step past the bound, and says which.
    Engine e(s, set);
    const Stop stop = run_until_error(e, 200);
    CHECK_THAT(stop.message, Contains(step_text(stop.step)));
    REQUIRE(stop.step > 1);
    Engine before(s, set);
    REQUIRE_NOTHROW(before.run(stop.step - 1));
    CHECK(before.contacts().max_overlap > 0.0);
    CHECK(before.contacts().max_overlap <= 0.05);
    const double overlap = 1.0 - (e.grains().x.col(index_of(e.grains(), 5)) -
                                  e.grains().x.col(index_of(e.grains(), 2))).norm() / d;
    CHECK(overlap > 0.05);
    CHECK(overlap < 0.165);
    // The overlap it prints is the one the grains have.
    CHECK_THAT(stop.message, Contains(fmt::format("overlap {:.4g} d", overlap)));
}

// b = g = 0 on a dense random packing: nothing may create energy. With dt above
// the pair stability limit 2 / sqrt(2k/m) (velocity-Verlet's oscillations in
// contact grow by |lambda| = 2.4 per step at 1.1x the limit, more at 2x, and the
// stiffest modes of a packing are stiffer than a pair), the first step already
// multiplies the energy several times over and the ledger residual (E - E0)
// exceeds energy_growth = 0.1 of the energy scale. The hard overlap bound is set
// to 0.99 so that it cannot pre-empt the energy guard (a one-step overlap here is
// ~ v dt / d ~ 1e-2).
namespace {
Scene hot_packing() {
    Scene s = dense_packing(128, 0.62, 1e-3, 3);
    random_velocities(s.grains, 0.05, 3);
    return s;
}
}  // namespace

TEST_CASE("energy rising without a source stops the run naming step and energies", "[guards]") {
    const Scene s = hot_packing();
    const double d = s.material.diameter;
    const double limit = 2.0 / pair_omega(s.material);
    const double factor = GENERATE(2.0, 1.1);
    INFO("dt = " << factor << " x the pair stability limit");
    const EngineSettings set = settings(factor * limit, 0.3 * d, 0.99, 0.1);
    Engine e(s, set);
    const Stop stop = run_until_error(e, 2000);
    INFO("stopped at step " << stop.step << ": " << stop.message);
    CHECK_THAT(stop.message, Contains("kinetic energy is rising without a source") &&
                                 Contains(step_text(stop.step)) && Contains("guard.energy_growth") &&
                                 Contains("stability limit"));
    // It fired at once, before anything non-finite or a hard overlap appeared.
    CHECK(stop.step < 10);
    CHECK(e.ledger().residual() > 0.1 * e.energy_scale());
    CHECK(e.contacts().max_overlap < 0.99);
    auto run = [&] {
        Engine again(s, set);
        again.run(2000);
    };
    CHECK_THROWS_AS(run(), BlowUpError);
    CHECK_THROWS_WITH(run(), Contains("energy ledger residual"));
}

// The other side of the guard: sound runs are never stopped by it.
TEST_CASE("the energy guard lets stable steps run: t_c/20 with growth 0.1, the paper's dt with 0.5", "[guards]") {
    const Scene s = hot_packing();
    const double d = s.material.diameter;
    for (const auto& [dt, growth] : {std::pair{collision_time(s.material) / 20.0, 0.1}, std::pair{4.386e-5, 0.5}}) {
        Engine e(s, settings(dt, 0.3 * d, 0.99, growth));
        double worst = 0.0;
        auto go = [&] {
            for (int step = 0; step < 2000; ++step) {
                e.step();
                worst = std::max(worst, std::abs(e.ledger().residual()) / e.energy_scale());
            }
        };
        REQUIRE_NOTHROW(go());
        INFO("dt = " << dt << " s: largest |residual| / energy scale " << worst);
        // Velocity-Verlet keeps |E - E0| / E ~ (omega0 dt)^2 / 4 (measured
        // 4.8e-3 at t_c/20, 3.3e-2 at the paper's t_c/8.9): at least a factor
        // 4 below the guard.
        CHECK(worst < growth / 4);
    }
}

// r = 0 has no contact normal: coincident grains are bad input, named as such,
// not a blow-up at step 1.
TEST_CASE("coincident grains are refused with InputError naming both ids", "[guards]") {
    using namespace shearcell;
    Scene s;
    s.gravity = 0.0;
    s.grains.resize(3);
    const double d = s.material.diameter;
    s.box = test::cube(10.0 * d, {true, true, true});
    s.grains.x.col(0) = Eigen::Vector3d(2 * d, 2 * d, 2 * d);
    s.grains.x.col(1) = Eigen::Vector3d(5 * d, 5 * d, 5 * d);
    s.grains.x.col(2) = Eigen::Vector3d(5 * d, 5 * d, 5 * d);
    CHECK_THROWS_AS(Engine(s, EngineSettings{1e-5, 0.1 * d, 0.2, 0.5}), InputError);
    CHECK_THROWS_WITH(Engine(s, EngineSettings{1e-5, 0.1 * d, 0.2, 0.5}),
                      Catch::Matchers::Contains("grains") && Catch::Matchers::Contains("same position"));
}
