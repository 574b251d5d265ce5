// With b = g = 0 the modified Verlet is plain velocity-Verlet: time-reversible and
// symplectic (after CabanaMD's tstIntegrator.hpp).
#include "shearcell/core/engine.hpp"
#include "shearcell/core/packing.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

using namespace shearcell;
using namespace shearcell::test;

namespace {

// 256 grains relaxed to overlaps < 1e-3 d at phi = 0.6, random velocities of rms
// 0.05 m/s: collisions reach overlaps ~ v / (omega0 d) = 2e-3, every grain has
// contacts all the time.
Scene gas(std::uint64_t seed) {
    Scene s = dense_packing(256, 0.6, 1e-3, seed);
    random_velocities(s.grains, 0.05, seed);
    return s;
}

}  // namespace

// Velocity-Verlet maps (x_n, v_n) to (x_{n+1}, v_{n+1}); with the velocities
// negated the same map retraces the path: x_{n+1} - v_n' dt + (1/2) a dt^2 with
// v' = -v gives back x_n exactly in exact arithmetic. So n steps forward, a
// velocity flip and n steps more return every grain to its start. In floating
// point each step adds rounding ~ eps L = 1.3e-15 d (L = 6 d), which the contact
// dynamics amplify as exp(lambda t); measured lambda ~ 0.33 / t_c (the return
// error is 1e-8 d after 50 t_c, 0.2 d after 150 t_c). Over 10 t_c the bound
// n eps L exp(lambda t) = 200 * 1.3e-15 d * 27 = 7e-12 d; tolerance 1e-10 d.
TEST_CASE("velocity-Verlet with b = g = 0 is time-reversible", "[engine]") {
    const Scene s = gas(11);
    const double d = s.material.diameter;
    const double dt = collision_time(s.material) / 20.0;
    const EngineSettings set = settings(dt, 0.1 * d, 0.5, 0.5);
    const std::int64_t n = 200;  // 10 collision times

    Engine forward(s, set);
    forward.run(n);
    Scene back = forward.scene();
    back.grains.v = -back.grains.v;
    Engine backward(back, set);
    backward.run(n);

    // The list rebuilt and reordered along the way: compare by id, unwrapped.
    REQUIRE(forward.neighbors().builds() + backward.neighbors().builds() > 2);
    const Eigen::Matrix3Xd start = unwrapped_by_id(s.grains, s.box);
    const Eigen::Matrix3Xd mid = unwrapped_by_id(forward.grains(), s.box);
    const Eigen::Matrix3Xd end = unwrapped_by_id(backward.grains(), s.box);
    const double moved = (mid - start).colwise().norm().maxCoeff();
    const double error = (end - start).colwise().norm().maxCoeff();
    INFO("largest move " << moved / d << " d, largest return error " << error / d << " d");
    CHECK(moved > 0.05 * d);  // the test would pass trivially if nothing moved
    CHECK(error < 1e-10 * d);
    // The velocities come back negated too.
    Eigen::Matrix3Xd v0(3, s.grains.cols()), v_end(3, s.grains.cols());
    for (Eigen::Index i = 0; i < s.grains.cols(); ++i) {
        v0.col(s.grains.id[static_cast<std::size_t>(i)]) = s.grains.v.col(i);
        v_end.col(backward.grains().id[static_cast<std::size_t>(i)]) = -backward.grains().v.col(i);
    }
    // A position error dx in contact gives a velocity error ~ omega0 dx: with
    // dx = 1e-10 d that is 2.4e-9 m/s, 5e-8 of the rms speed 0.05 m/s.
    const double v_tol = pair_omega(s.material) * 1e-10 * d / 0.05;
    SHEARCELL_CHECK_CLOSE(flat(v_end), flat(v0), v_tol, 0.05);
}

// Velocity-Verlet conserves a shadow energy H~ = H + O(dt^2), so the energy error
// max_t |E(t) - E(0)| over a fixed physical time is bounded and O(dt^2): halving dt
// divides it by 4. The contact force has a kink at r = d (its derivative jumps),
// which the shadow-energy expansion does not see, but the kink's contribution per
// contact event is also O(dt^2) for a force continuous at r = d. The max over
// time is a statistic of a chaotic trajectory that differs between the two runs:
// over seeds 1..10 the ratio was 3.87..4.37, so 3.2..4.8 is 4 +- 20%.
TEST_CASE("velocity-Verlet energy error is O(dt^2) on a dense random packing", "[engine]") {
    const Scene s = gas(5);
    const double d = s.material.diameter, tc = collision_time(s.material);
    double worst[2] = {0.0, 0.0};
    double e0 = 0.0;
    for (int k = 0; k < 2; ++k) {
        const int per_tc = 20 << k;
        Engine e(s, settings(tc / per_tc, 0.1 * d, 0.5, 0.5));
        e0 = e.ledger().mechanical();
        for (int step = 0; step < 20 * per_tc; ++step) {  // 20 collision times
            e.step();
            worst[k] = std::max(worst[k], std::abs(e.ledger().mechanical() - e0));
        }
    }
    const double ratio = worst[0] / worst[1];
    INFO("max |E - E0| / E0: dt = t_c/20: " << worst[0] / e0 << ", t_c/40: " << worst[1] / e0 << "; ratio "
                                           << ratio);
    CHECK(ratio > 3.2);
    CHECK(ratio < 4.8);
}
