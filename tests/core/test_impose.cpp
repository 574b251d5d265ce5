// An imposed deformation between steps (Engine::impose, the affine step of
// athermal quasistatic shear): the forces and energies afterwards are those of
// the new positions, computed here independently by a direct pair sum, and the
// ledger books the change as work, so the balance closes and then stays
// closed under energy-conserving dynamics (b = g = 0).
#include "shearcell/core/engine.hpp"
#include "support/scenes.hpp"

#include <catch2/catch.hpp>
#include <cmath>

using namespace shearcell;
using namespace shearcell::test;

namespace {

// Spring energy (J) of every pair and the force (N) on each grain, by id.
struct Direct {
    double energy = 0.0;
    Eigen::Matrix3Xd force;
};
Direct direct_sum(const Grains& g, const Box& box, const Material& mat) {
    Direct out;
    out.force.setZero(3, g.cols());
    const double d = mat.diameter, k = mat.stiffness;
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        for (Eigen::Index j = i + 1; j < g.cols(); ++j) {
            const Eigen::Vector3d r = box.min_image(Eigen::Vector3d(g.x.col(i) - g.x.col(j)));
            const double dist = r.norm(), delta = 1.0 - dist / d;
            if (delta <= 0.0) continue;
            out.energy += 0.5 * k * d * d * delta * delta;
            const Eigen::Vector3d f = k * d * delta * r / dist;  // on i, away from j
            out.force.col(g.id[static_cast<std::size_t>(i)]) += f;
            out.force.col(g.id[static_cast<std::size_t>(j)]) -= f;
        }
    return out;
}

// The residual the dynamics add over `time` (s) after an imposed push of grain
// 0 by 0.05 d towards its nearest neighbour, at time step dt; the checks of the
// state right after the push.
double residual_after_push(double dt, double time) {
    const Material mat = paper_material();
    const double d = mat.diameter;
    Scene s = dense_packing(64, 0.62, 1e-3, 7);
    s.material.drag = 0.0;
    Engine e(s, settings(dt, 0.3 * d));
    e.run(static_cast<std::int64_t>(std::lround(1e-4 / dt)));
    const EnergyLedger before = e.ledger();

    Eigen::Vector3d push = Eigen::Vector3d::Zero();
    {
        const Grains& g = e.grains();
        const Eigen::Index i0 = index_of(g, 0);
        double best = 1e300;
        for (Eigen::Index j = 0; j < g.cols(); ++j) {
            if (j == i0) continue;
            const Eigen::Vector3d r = e.box().min_image(Eigen::Vector3d(g.x.col(j) - g.x.col(i0)));
            if (r.norm() < best) {
                best = r.norm();
                push = 0.05 * d * r / r.norm();
            }
        }
    }
    e.impose([&](Grains& g) { g.x.col(index_of(g, 0)) += push; });

    const Direct ref = direct_sum(e.grains(), e.box(), mat);
    REQUIRE(ref.energy > before.spring);
    CHECK(e.ledger().spring == Approx(ref.energy).epsilon(1e-12));
    const Grains& g = e.grains();
    double worst = 0.0, scale = 0.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        const Eigen::Vector3d want = ref.force.col(g.id[static_cast<std::size_t>(i)]) / mat.mass;
        worst = std::max(worst, (g.a.col(i) - want).norm());
        scale = std::max(scale, want.norm());
    }
    CHECK(worst <= 1e-10 * scale);  // the accelerations of the new positions, not the old
    // The energy change is the imposed work: the balance closes to rounding.
    CHECK(e.ledger().work_driven - before.work_driven == Approx(ref.energy - before.spring).epsilon(1e-12));
    CHECK(std::abs(e.ledger().residual() - before.residual()) <= 1e-12 * e.energy_scale());

    const double after_impose = e.ledger().residual();
    double most = 0.0;  // the largest over the window: the residual oscillates as contacts open and close
    for (std::int64_t n = std::lround(time / dt); n > 0; --n) {
        e.step();
        most = std::max(most, std::abs(e.ledger().residual() - after_impose));
    }
    return most / e.energy_scale();
}

}  // namespace

TEST_CASE("impose books an imposed move as work, recomputes the forces, and the ledger stays closed after it") {
    // After the push, with b = g = 0, the residual is the integrator's own: its
    // largest value over 20 collision times falls as dt^2 (energy that impose
    // failed to book would not depend on dt, so the order would be near 0).
    // Measured: order 2.00 from 50 to 100 steps per collision (and 2.00 from
    // 100 to 200); the bound 2 +- 0.3 is the validation harness's on the order.
    const double tc = collision_time(paper_material());
    const double coarse = residual_after_push(tc / 50.0, 20.0 * tc);
    const double fine = residual_after_push(tc / 100.0, 20.0 * tc);
    INFO("residual over the energy scale: " << coarse << " at tc/50, " << fine << " at tc/100");
    REQUIRE(fine > 0.0);
    const double order = std::log2(coarse / fine);
    CHECK(order > 1.7);
    CHECK(order < 2.3);
}
