// The energy error of one binary collision under velocity-Verlet (b = g = 0),
// against the scheme in exact form in the pair's normal coordinate
// (validation/contact_events.hpp, which the energy study uses to account for
// the b = 0 ledger residual at the paper's dt).
#include "shearcell/core/engine.hpp"
#include "support/scenes.hpp"
#include "validation/contact_events.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

using namespace shearcell;
using namespace shearcell::test;

namespace {

// Two free grains head-on along x, approaching at relative speed 2 v0, the
// gap's excess over d equal to `phase` of one step's approach: (E_out - E_in) / E_in.
double engine_collision(double steps_per_collision, double phase) {
    Material mat = paper_material();
    mat.drag = 0.0;
    const double d = mat.diameter, v0 = 0.05;  // m/s: peak overlap v0 / (omega d) = 2e-3 d
    const double dt = collision_time(mat) / steps_per_collision;
    Engine e(pair_scene(mat, d + 2.0 * v0 * dt * phase, v0), settings(dt, 0.2 * d));
    e.run(static_cast<std::int64_t>(3.0 * steps_per_collision) + 4);  // the collision takes about n + 1 steps
    const Eigen::Matrix3Xd& v = e.grains().v;
    REQUIRE(v(0, 0) * v0 < 0.0);  // rebounded, and apart: no force left
    REQUIRE(e.grains().a.norm() == 0.0);
    return (v.col(0).squaredNorm() + v.col(1).squaredNorm()) / (2.0 * v0 * v0) - 1.0;
}

}  // namespace

// The scheme maps the normal coordinate exactly as the one-dimensional model
// does (drift, force, trapezoidal kick), so the engine's energy change of each
// collision equals the model's for the same contact phase, to rounding (the
// energies are O(1e-2) relative; rounding over ~30 steps is ~1e-14). Then the
// properties the energy study relies on: over the phases the error averages to
// a small positive mean, falling as dt^4, while its spread (rms) goes as dt^2.
TEST_CASE("a binary collision under velocity-Verlet gains or loses the energy the scheme predicts for its phase",
          "[engine][energy]") {
    const int phases = 64;
    for (const double n : {8.857, 17.71}) {  // steps per collision: the paper's dt and half of it
        double mean = 0.0, worst = 0.0;
        for (int i = 0; i < phases; ++i) {
            const double phase = (i + 0.5) / phases;
            const double engine = engine_collision(n, phase);
            const double model = validation::vv_collision_energy_change(n, phase);
            worst = std::max(worst, std::abs(engine - model));
            mean += engine / phases;
        }
        INFO("n = " << n << ": largest |engine - model| " << worst << ", engine's mean over phases " << mean);
        CHECK(worst < 1e-10);
        CHECK(mean > 0.0);
    }
    // For one exact n the mean and the rms oscillate with the fraction of a step
    // the collision lasts; spread over contact times (+-25 %, as the grain's
    // other contacts do in a packing) they fall as dt^4 and dt^2.
    const validation::CollisionError coarse = validation::vv_collision_error_band(8.857, 0.25);
    const validation::CollisionError fine = validation::vv_collision_error_band(2.0 * 8.857, 0.25);
    INFO("rms " << coarse.rms << " -> " << fine.rms << ", mean " << coarse.mean << " -> " << fine.mean);
    CHECK(coarse.rms / fine.rms == Approx(4.0).epsilon(0.2));     // dt^2
    CHECK(coarse.mean / fine.mean == Approx(16.0).epsilon(0.25));  // dt^4
    CHECK(coarse.mean > 0.0);
    CHECK(coarse.mean < 0.05 * coarse.rms);  // a small bias on a large scatter
}
