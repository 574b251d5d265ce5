// The implicit whole-system integrator (CVODE BDF + KLU): its Jacobian against
// finite differences, agreement with modified velocity-Verlet, overdamped
// relaxation against the analytic exponential, a stiff case, the ledger, errors.
#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/integrate/grain_system.hpp"
#include "shearcell/integrate/overdamped.hpp"
#include "support/jacobian.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace shearcell;
using namespace shearcell::test;
using Catch::Matchers::Contains;

namespace {

EngineSettings implicit_settings(double dt, double skin, double rtol, double atol_d,
                                 Dynamics dyn = Dynamics::inertial) {
    EngineSettings s = settings(dt, skin);
    s.method = IntegratorMethod::cvode_bdf;
    s.dynamics = dyn;
    s.tolerances.rtol = rtol;
    s.tolerances.atol = atol_d;
    return s;
}

// Separation x_1 - x_0 of the two grains (unwrapped), m.
double separation(const Engine& e) {
    const Eigen::Matrix3Xd u = unwrapped_by_id(e.grains(), e.box());
    return (u.col(1) - u.col(0)).norm();
}

}  // namespace

TEST_CASE("implicit: the sparse Jacobian equals a finite-difference Jacobian of the right-hand side",
          "[integrate][implicit]") {
    const Dynamics dyn = GENERATE(Dynamics::inertial, Dynamics::overdamped);
    CHECK(check_jacobian_against_fd(paper_material(), dyn) > 20);
}

TEST_CASE("implicit: two grains collide as with velocity-Verlet at small dt", "[integrate][implicit]") {
    // Head-on collision with drag: overlap peaks near v / omega0 ~ 2e-2 d.
    const Material mat = paper_material();
    const double d = mat.diameter, tc = collision_time(mat);
    const double horizon = 3.0 * tc;
    auto verlet = [&](double dt) {
        Engine e(pair_scene(mat, 1.02 * d, 0.3), settings(dt, 0.2 * d));
        e.run(static_cast<std::int64_t>(std::llround(horizon / dt)));
        return separation(e);
    };
    const double dt = tc / 200.0;
    const double r1 = verlet(dt), r2 = verlet(0.5 * dt);
    // Verlet is O(dt^2): r(dt) - r(dt/2) = (3/4) C dt^2, so the error of r(dt/2) is about |r1 - r2| / 3.
    const double verlet_err = std::abs(r1 - r2) / 3.0;
    const double rtol = 1e-9, atol = 1e-11;
    Engine e(pair_scene(mat, 1.02 * d, 0.3), implicit_settings(horizon / 30.0, 0.2 * d, rtol, atol));
    e.run(30);
    const double rc = separation(e);
    // CVODE controls the local error to rtol |y| + atol; the global error over a
    // few hundred steps is allowed 10 times that (on each grain's position, |y| ~ 5 d).
    const double cvode_err = 10.0 * 2.0 * (rtol * 5.0 * d + atol * d);
    INFO("r verlet " << r2 << " cvode " << rc << " verlet err " << verlet_err << " cvode err " << cvode_err);
    CHECK(verlet_err < 1e-5 * d);   // the reference is converged
    CHECK(std::abs(rc - r2) <= 2.0 * (verlet_err + cvode_err));
    CHECK(r2 > 1.02 * d);           // they did collide and bounce apart... (drag took some energy)
    CHECK(e.ledger().drag_dissipated > 0.0);
}

TEST_CASE("implicit: a 100-grain packing follows velocity-Verlet over a short horizon", "[integrate][implicit]") {
    const Material mat = paper_material();
    const double d = mat.diameter, tc = collision_time(mat);
    Scene s = dense_packing(100, 0.60, 2e-2, 11, mat);
    s.material.drag = mat.drag;
    random_velocities(s.grains, 5e-2, 5);
    const double horizon = 4.0 * tc;
    // Skin 0.04 d: the fastest grains (~0.15 m/s) move 0.08 d over the horizon,
    // so CVODE rebuilds the list (at skin/4) inside its integration, and the
    // Jacobian gets new patterns, which the agreement must survive.
    const double skin = 0.04 * d;
    auto verlet = [&](double dt) {
        Engine e(s, settings(dt, skin));
        e.run(static_cast<std::int64_t>(std::llround(horizon / dt)));
        return flat(unwrapped_by_id(e.grains(), e.box()));
    };
    const double dt = tc / 100.0;
    const std::vector<double> x1 = verlet(dt), x2 = verlet(0.5 * dt);
    double verlet_err = 0.0;
    for (std::size_t i = 0; i < x1.size(); ++i) verlet_err = std::max(verlet_err, std::abs(x1[i] - x2[i]) / 3.0);
    const double rtol = 1e-8, atol = 1e-10;
    Engine e(s, implicit_settings(horizon / 8.0, skin, rtol, atol));
    e.run(8);
    const std::vector<double> xc = flat(unwrapped_by_id(e.grains(), e.box()));
    const double box = s.box.length().x();
    const double cvode_err = 10.0 * (rtol * box + atol * d);
    INFO("verlet err " << verlet_err / d << " d, cvode err " << cvode_err / d << " d");
    CHECK(verlet_err < 1e-4 * d);
    // Absolute comparison: floor = the box size turns compare()'s relative tolerance into an absolute one.
    SHEARCELL_CHECK_CLOSE(xc, x2, 2.0 * (verlet_err + cvode_err) / box, box);
    const ImplicitStats st = e.implicit()->stats();
    CHECK(st.steps > 0);
    CHECK(st.list_rebuilds >= 1);
    // The first pattern, then at most one per build (a pattern is made at the
    // first Jacobian evaluation after a build).
    CHECK(st.pattern_rebuilds >= 2);
    CHECK(st.pattern_rebuilds <= st.list_rebuilds + 1);
    CHECK(st.factorizations >= st.pattern_rebuilds);
    CHECK(st.nnz > 0);
    // The ledger closes to the integration tolerance (path integrals are states).
    CHECK(std::abs(e.ledger().residual()) < 1e-6 * e.energy_scale());
}

TEST_CASE("implicit: overdamped relaxation of a compressed pair is exp(-2 k t / b)", "[integrate][implicit][overdamped]") {
    // b dx_0/dt = -k d delta x̂, b dx_1/dt = +k d delta x̂ with r = d (1 - delta):
    // dr/dt = 2 k d delta / b, so d delta / dt = -(2k/b) delta: delta(t) = delta_0 exp(-2 k t / b).
    const Material mat = paper_material();
    const double d = mat.diameter, k = mat.stiffness, b = mat.drag;
    const double delta0 = 0.05, rate = 2.0 * k / b;
    const double t_end = 5.0 / rate, rtol = 1e-8, atol = 1e-12;
    Engine e(pair_scene(mat, (1.0 - delta0) * d, 0.0),
             implicit_settings(t_end / 10.0, 0.2 * d, rtol, atol, Dynamics::overdamped));
    for (int n = 1; n <= 10; ++n) {
        e.step();
        const double t = e.time();
        const double delta = 1.0 - separation(e) / d;
        const double exact = delta0 * std::exp(-rate * t);
        // The separation is a difference of positions ~5 d, each within about
        // 10 (rtol 5 d + atol d) of its exact value.
        SHEARCELL_CHECK_CLOSE(delta, exact, 2.0 * 10.0 * (rtol * 5.0 + atol) / delta0, delta0);
    }
    // The drag dissipated the whole spring energy (1/2) k d^2 delta^2.
    const double e0 = 0.5 * k * d * d * delta0 * delta0;
    SHEARCELL_CHECK_CLOSE(e.ledger().drag_dissipated + e.ledger().spring, e0, 1e-6);
    CHECK(e.ledger().kinetic == 0.0);

}

TEST_CASE("implicit: forward Euler for overdamped grains is stable exactly below dt = b / k", "[integrate][overdamped]") {
    // A free grain between two fixed grains 1.9 d apart (both overlapping it by
    // 5e-2 d), displaced by eps along the axis. Along the axis the force is exactly
    // linear, F = -2 k eps, so Euler gives eps_n = eps_0 (1 - 2 k dt / b)^n:
    // stable iff dt < b / k (euler_stable_dt with z = 1: each contact's k, both
    // acting on one coordinate, is the pair bound).
    const Material mat = paper_material();
    const double d = mat.diameter, k = mat.stiffness, b = mat.drag, eps = 1e-4 * d;
    auto displacement = [&](double dt, int steps) {
        Scene s = empty_scene(3, cube(10 * d, {true, true, true}), mat);
        s.grains.role[0] = s.grains.role[1] = Role::fixed;
        s.grains.x.col(0) = Eigen::Vector3d(4.05 * d, 5 * d, 5 * d);
        s.grains.x.col(1) = Eigen::Vector3d(5.95 * d, 5 * d, 5 * d);
        s.grains.x.col(2) = Eigen::Vector3d(5 * d + eps, 5 * d, 5 * d);
        EngineSettings st = settings(dt, 0.2 * d);
        st.dynamics = Dynamics::overdamped;
        Engine e(s, st);
        e.run(steps);
        return e.grains().x(0, index_of(e.grains(), 2)) - 5 * d;
    };
    const double limit = euler_stable_dt(b, k, 1.0);
    for (const double f : {0.9, 1.1}) {
        const double factor = 1.0 - 2.0 * f;  // 1 - 2 k dt / b at dt = f b / k
        SHEARCELL_CHECK_CLOSE(displacement(f * limit, 10), eps * std::pow(factor, 10), 1e-6, eps);
    }
}

TEST_CASE("implicit: a stiff overdamped grain settles on a fixed grain in far fewer steps than Euler needs",
          "[integrate][implicit][stiff]") {
    // k x 1e4. One free grain 0.2 d above a fixed grain falls at m g / b and
    // comes to rest on it at delta = m g / (k d): gravity against one spring.
    Material mat = paper_material();
    mat.stiffness *= 1e4;
    const double d = mat.diameter, g = 9.81;
    Box box = cube(6 * d, {true, false, true});
    Scene s = empty_scene(2, box, mat, g);
    s.grains.role[0] = Role::fixed;
    s.grains.x.col(0) = Eigen::Vector3d(3 * d, 2 * d, 3 * d);
    s.grains.x.col(1) = Eigen::Vector3d(3 * d, 3.2 * d, 3 * d);
    const double fall = 0.2 * d / (mat.mass * g / mat.drag);  // s, time to reach contact
    const double t_end = 3.0 * fall;
    const int samples = 30;
    Engine e(s, implicit_settings(t_end / samples, 0.3 * d, 1e-6, 1e-10, Dynamics::overdamped));
    e.run(samples);
    const Eigen::Matrix3Xd u = unwrapped_by_id(e.grains(), e.box());
    const double delta = 1.0 - (u.col(1) - u.col(0)).norm() / d;
    SHEARCELL_CHECK_CLOSE(delta, mat.mass * g / (mat.stiffness * d), 1e-4);
    const long cvode_steps = e.implicit()->stats().steps;
    // Forward Euler needs dt < b / k (a pair, z = 1) over the whole run.
    const double euler_steps = t_end / euler_stable_dt(mat.drag, mat.stiffness, 1.0);
    WARN("stiff overdamped settle, k = " << mat.stiffness << " N/m: CVODE " << cvode_steps
                                         << " steps, forward Euler needs " << euler_steps);
    CHECK(static_cast<double>(cvode_steps) * 1e4 < euler_steps);
}

TEST_CASE("implicit: a grain lands on a flat floor and rests where the wall carries its weight, as with Verlet",
          "[integrate][implicit][planes]") {
    // A flat wall pushes as the grain's mirror image, k (d - 2h) along its
    // normal for the linear law: at rest on a floor, h = (d - m g / k) / 2.
    const Material mat = paper_material();
    const double d = mat.diameter, g = 9.81;
    for (const Dynamics dyn : {Dynamics::inertial, Dynamics::overdamped}) {
        Scene s = empty_scene(1, cube(6 * d, {true, false, true}), mat, g);
        s.planes = {{Eigen::Vector3d(0.0, 1.0, 0.0), d}};
        s.grains.x.col(0) = Eigen::Vector3d(3 * d, 1.7 * d, 3 * d);
        // s: inertial, 32 decay times 2m/b of the bounce; overdamped, 12 times the fall
        const double t_end = dyn == Dynamics::inertial ? 1.0 : 0.05;
        const double dt_verlet = dyn == Dynamics::inertial ? 2e-5 : 0.2 * mat.drag / mat.stiffness;
        EngineSettings verlet = settings(dt_verlet, 0.3 * d);
        verlet.dynamics = dyn;
        Engine ev(s, verlet);
        ev.run(static_cast<std::int64_t>(std::round(t_end / dt_verlet)));
        Engine ei(s, implicit_settings(t_end / 50, 0.3 * d, 1e-8, 1e-10, dyn));
        ei.run(50);
        const double rest = d + 0.5 * (d - mat.mass * g / mat.stiffness);
        INFO(to_string(dyn));
        SHEARCELL_CHECK_CLOSE(ei.grains().x(1, 0), rest, 1e-7);  // 1e-7 of 1.5 d: 1e-3 of m g / k
        SHEARCELL_CHECK_CLOSE(ev.grains().x(1, 0), rest, 1e-7);
    }
}

TEST_CASE("implicit: a stiff overdamped column lands grain by grain and rests under its weight",
          "[integrate][implicit][stiff]") {
    // k x 1e4. Four free grains above a fixed grain, 0.1 d apart, fall at
    // m g / b (overdamped) and land one on another: contacts form inside CVODE
    // steps, where the chord iteration's Jacobian (at the prediction) lacks the
    // new contact, and the Newton solver falls back to full Newton
    // (integrate/contact_newton.hpp; measured: 79 steps, 4 fallbacks, all
    // converged; with the chord retry of SUNDIALS' own Newton instead, 86
    // steps). At rest the contact under grain j carries the weight of the
    // grains from j up: delta_j = (5 - j) m g / (k d).
    Material mat = paper_material();
    mat.stiffness *= 1e4;
    const double d = mat.diameter, g = 9.81;
    Scene s = empty_scene(5, cube(10 * d, {true, false, true}), mat, g);
    s.grains.role[0] = Role::fixed;
    for (Eigen::Index i = 0; i < 5; ++i) s.grains.x.col(i) = Eigen::Vector3d(5 * d, (2.0 + 1.1 * i) * d, 5 * d);
    const double fall = 0.4 * d / (mat.mass * g / mat.drag);  // s: the top grain's fall
    const int samples = 40;
    Engine e(s, implicit_settings(3.0 * fall / samples, 0.3 * d, 1e-6, 1e-10, Dynamics::overdamped));
    e.run(samples);
    const Eigen::Matrix3Xd u = unwrapped_by_id(e.grains(), e.box());
    for (Eigen::Index j = 1; j < 5; ++j) {
        const double delta = 1.0 - (u.col(j) - u.col(j - 1)).norm() / d;
        INFO("contact under grain " << j);
        SHEARCELL_CHECK_CLOSE(delta, static_cast<double>(5 - j) * mat.mass * g / (mat.stiffness * d), 1e-4);
    }
    const ImplicitStats st = e.implicit_stats();
    WARN("stiff overdamped column: " << st.steps << " CVODE steps, " << st.full_newton_solves
                                     << " full-Newton fallbacks (" << st.full_newton_successes << " converged)");
}

TEST_CASE("implicit: a stiff, strongly damped inertial grain settles in far fewer CVODE steps than Verlet needs",
          "[integrate][implicit][stiff]") {
    // k x 1e4 and a drag five times critical for one contact, b = 10 sqrt(k m):
    // the time scales are m/b, b/k (fast) and the fall at m g / b (slow). The
    // grain settles on a fixed grain at delta = m g / (k d). Verlet (with its
    // implicit drag) is stable only for dt < 2 / sqrt(k/m), the contact's
    // frequency against a fixed grain. With the paper's drag the contact rings
    // (underdamped) and BDF must resolve the ringing: no gain there, see
    // notes/performance.md.
    Material mat = paper_material();
    mat.stiffness *= 1e4;
    mat.drag = 10.0 * std::sqrt(mat.stiffness * mat.mass);
    const double d = mat.diameter, g = 9.81;
    Scene s = empty_scene(2, cube(6 * d, {true, false, true}), mat, g);
    s.grains.role[0] = Role::fixed;
    s.grains.x.col(0) = Eigen::Vector3d(3 * d, 2 * d, 3 * d);
    s.grains.x.col(1) = Eigen::Vector3d(3 * d, 3.01 * d, 3 * d);
    const double t_end = 3.0 * 0.01 * d / (mat.mass * g / mat.drag);
    Engine e(s, implicit_settings(t_end / 30.0, 0.3 * d, 1e-6, 1e-10));
    e.run(30);
    const Eigen::Matrix3Xd u = unwrapped_by_id(e.grains(), e.box());
    SHEARCELL_CHECK_CLOSE(1.0 - (u.col(1) - u.col(0)).norm() / d, mat.mass * g / (mat.stiffness * d), 1e-4);
    const double verlet_steps = t_end / (2.0 / std::sqrt(mat.stiffness / mat.mass));
    const long cvode_steps = e.implicit()->stats().steps;
    WARN("stiff damped inertial settle, k = " << mat.stiffness << " N/m, b = " << mat.drag << " kg/s: CVODE "
                                               << cvode_steps << " steps, Verlet needs more than " << verlet_steps);
    CHECK(static_cast<double>(cvode_steps) * 100.0 < verlet_steps);
}

TEST_CASE("implicit: a CVODE failure names the flag and the time", "[integrate][implicit]") {
    const Material mat = paper_material();
    EngineSettings st = implicit_settings(1e-3, 0.2 * mat.diameter, 1e-10, 1e-14);
    st.tolerances.max_steps = 5;  // far too few for a collision at this accuracy
    Engine e(pair_scene(mat, 1.01 * mat.diameter, 0.3), st);
    try {
        e.step();
        FAIL("no error");
    } catch (const BlowUpError& err) {
        const std::string what = err.what();
        CHECK(what.find("CV_TOO_MUCH_WORK") != std::string::npos);
        CHECK(what.find("t = ") != std::string::npos);
    }
}

