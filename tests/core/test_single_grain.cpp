// One free grain without contacts: gravity, Stokes drag and the affine fluid,
// against the closed-form solution and against the scheme's own recurrence.
#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

using namespace shearcell;
using namespace shearcell::test;

namespace {

// Paper's m, b, g: drag time tau = m/b = 15.6 ms, terminal speed m g / b = 0.153 m/s.
struct Falling {
    Material mat = paper_material();
    double g = 9.81;
    [[nodiscard]] double tau() const { return mat.mass / mat.drag; }
    [[nodiscard]] double v_terminal() const { return mat.mass * g / mat.drag; }
};

// One grain in a fully periodic cube of 10 d, starting at rest: it falls through
// the y faces several times, which the ledger's unwrapped heights must survive.
Engine falling_engine(const Falling& f, double dt) {
    const double d = f.mat.diameter;
    Scene s = empty_scene(1, cube(10 * d, {true, true, true}), f.mat, f.g);
    s.grains.x.col(0) = Eigen::Vector3d(5 * d, 5 * d, 5 * d);
    return Engine(s, settings(dt, 0.2 * d));
}

}  // namespace

// m v' = -m g - b v, v(0) = 0:  v_y(t) = -(m g / b) (1 - exp(-t / tau)), tau = m / b.
// Without contact forces the modified Verlet's velocity update is the trapezoidal
// rule for this linear ODE:
//   v_{n+1} = R v_n - g dt / (1 + h/2),  R = (1 - h/2) / (1 + h/2),  h = dt / tau,
// whose fixed point is exactly -m g / b and whose solution is v_n = -v_T (1 - R^n).
// ln R = -h - h^3/12 - ..., so R^n = exp(-t/tau) exp(-(t/tau) h^2 / 12): the error
// against the exact solution is v_T exp(-t/tau) (t/tau) h^2 / 12 to leading order.
TEST_CASE("single grain under gravity and drag: velocity and terminal velocity", "[engine]") {
    const Falling f;
    const double tau = f.tau(), vt = f.v_terminal();
    const int per_tau = 100;  // h = 0.01
    const double h = 1.0 / per_tau;
    Engine e = falling_engine(f, tau / per_tau);
    std::int64_t done = 0;
    for (const double t_over_tau : {0.5, 1.0, 2.0, 5.0}) {
        const auto n = static_cast<std::int64_t>(std::lround(t_over_tau * per_tau));
        e.run(n - done);
        done = n;
        const double vy = e.grains().v(1, 0);
        const double exact = -vt * (1.0 - std::exp(-t_over_tau));
        const double R = (1.0 - h / 2) / (1.0 + h / 2);
        const double recurrence = -vt * (1.0 - std::pow(R, static_cast<double>(n)));
        INFO("t = " << t_over_tau << " tau: v_y = " << vy << " m/s, exact " << exact << ", recurrence "
                    << recurrence);
        // The leading O(dt^2) term above, plus 20% for the next order (h^4) and rounding.
        const double predicted = std::exp(-t_over_tau) * t_over_tau * h * h / 12.0;
        SHEARCELL_CHECK_CLOSE(vy, exact, 1.2 * predicted + 1e-13, vt);
        // ... and the error really is that term: it is 8e-7 v_T at t = tau, well
        // above rounding, so the scheme is the trapezoidal drag and not some
        // other second-order variant. 10% covers the h^4 term.
        // (The scheme decays faster: v_n - v(t) = -v_T exp(-t/tau) (t/tau) h^2/12.)
        CHECK(std::abs((vy - exact) + predicted * vt) < 0.1 * predicted * vt);
        // Against the recurrence only rounding remains: each step contracts the
        // accumulated rounding by R, so it saturates at ~ eps / h = 2e-14 of v_T.
        SHEARCELL_CHECK_CLOSE(vy, recurrence, 1e-12, vt);
        CHECK(e.grains().v(0, 0) == 0.0);
        CHECK(e.grains().v(2, 0) == 0.0);
    }
    // Terminal velocity: after 40 tau, exp(-40) = 4e-18, below rounding.
    e.run(40 * per_tau - done);
    SHEARCELL_CHECK_CLOSE(e.grains().v(1, 0), -vt, 1e-12);
    // It fell through the periodic y faces several times; the images count it.
    CHECK(e.grains().image(1, 0) < -2);
}

// Energy ledger with gravity and drag and no contacts:
//   -dE_grav = dE_kin + D_drag,  D_drag = integral of b v^2 dt.
// The ledger evaluates the state energies exactly and integrates the drag power
// with the trapezoidal rule; the trajectory itself is O(dt^2), so the residual
// at a fixed time is O(dt^2): halving dt must divide it by ~4.
TEST_CASE("single grain: energy ledger closes to O(dt^2) under gravity and drag", "[engine]") {
    const Falling f;
    const double tau = f.tau();
    std::vector<double> residual;
    double lost = 0.0;
    for (const int per_tau : {25, 50, 100}) {
        Engine e = falling_engine(f, tau / per_tau);
        e.run(3 * per_tau);  // t = 3 tau
        const EnergyLedger& l = e.ledger();
        lost = l.initial_mechanical - l.gravity;
        // Every term is there: the grain fell, gained speed and dissipated.
        CHECK(lost > 0.0);
        CHECK(l.kinetic > 0.0);
        CHECK(l.drag_dissipated > 0.0);
        CHECK(l.work_driven == 0.0);
        CHECK(l.fluid_work == 0.0);
        residual.push_back(l.residual());
        INFO("dt = tau/" << per_tau << ": residual " << l.residual() << " J of " << lost << " J lost");
        // An O(h^2) relative error with a coefficient below 1 (it is ~ 1/18).
        const double h = 1.0 / per_tau;
        CHECK(std::abs(l.residual()) < h * h * lost);
    }
    const double r1 = residual[0] / residual[1], r2 = residual[1] / residual[2];
    INFO("residual ratios on halving dt: " << r1 << ", " << r2);
    // Second order: 4, up to the h^4 term (h <= 0.04: a few per cent).
    CHECK(r1 > 3.6);
    CHECK(r1 < 4.4);
    CHECK(r2 > 3.6);
    CHECK(r2 < 4.4);
}

// Affine fluid u = gamma (y - y_ref) x̂, g = 0: at fixed height the grain obeys
// m v_x' = -b (v_x - u), so v_x(t) = u (1 - exp(-t / tau)) with the same drag
// time, and v_x -> u. The scheme is the same trapezoidal recurrence as above
// (with g dt replaced by -h u), so the same O(h^2) budget applies.
TEST_CASE("affine fluid: a free grain relaxes to the local fluid velocity", "[engine]") {
    Material mat = paper_material();
    const double d = mat.diameter, tau = mat.mass / mat.drag;
    const int per_tau = 100;
    const double h = 1.0 / per_tau;
    Box box = cube(20 * d, {true, false, true});
    Scene s = empty_scene(2, box, mat, 0.0);
    s.fluid.model = FluidModel::affine;
    s.fluid.shear_rate = 2.0;  // 1/s
    s.fluid.y_ref = 10 * d;
    // Two grains 6 d apart in height: they move in opposite directions and never meet.
    const double heights[2] = {13 * d, 7 * d};
    for (Eigen::Index i = 0; i < 2; ++i) s.grains.x.col(i) = Eigen::Vector3d(10 * d, heights[i], 10 * d);
    Engine e(s, settings(tau / per_tau, 0.2 * d));
    std::int64_t done = 0;
    for (const double t_over_tau : {1.0, 2.0, 40.0}) {
        const auto n = static_cast<std::int64_t>(std::lround(t_over_tau * per_tau));
        e.run(n - done);
        done = n;
        for (std::int64_t id = 0; id < 2; ++id) {
            const Eigen::Index i = index_of(e.grains(), id);
            const double u = s.fluid.shear_rate * (heights[id] - s.fluid.y_ref);
            const double exact = u * (1.0 - std::exp(-t_over_tau));
            INFO("grain " << id << " at t = " << t_over_tau << " tau: v_x = " << e.grains().v(0, i)
                          << " m/s, exact " << exact);
            // O(h^2) term as in the falling case, plus rounding.
            const double predicted = std::exp(-t_over_tau) * t_over_tau * h * h / 12.0;
            SHEARCELL_CHECK_CLOSE(e.grains().v(0, i), exact, 1.2 * predicted + 1e-12, std::abs(u));
            CHECK(e.grains().v(1, i) == 0.0);
            CHECK(e.grains().v(2, i) == 0.0);
            CHECK(e.grains().x(1, i) == heights[id]);  // no force moves it in y
        }
    }
    // The moving fluid did work on the grains; drag dissipated part of it and the
    // rest is kinetic energy: the ledger closes to O(h^2), coefficient below 1.
    const EnergyLedger& l = e.ledger();
    INFO("fluid work " << l.fluid_work << " J, dissipated " << l.drag_dissipated << " J, kinetic " << l.kinetic
                       << " J, residual " << l.residual() << " J");
    CHECK(l.fluid_work > 0.0);
    CHECK(l.drag_dissipated > 0.0);
    CHECK(std::abs(l.residual()) < h * h * l.fluid_work);
}

// Switching gravity off mid-run moves the ledger's reference with the
// gravitational energy: the residual does not jump, and afterwards the grain
// only slows by drag (v(t) = v0 exp(-b t / m)).
TEST_CASE("switching gravity off keeps the ledger closed and leaves drag alone", "[engine]") {
    using namespace shearcell;
    const Material mat;
    Scene s;
    s.material = mat;
    s.gravity = 9.81;
    s.grains.resize(1);
    const double d = mat.diameter;
    s.box.lo.setZero();
    s.box.hi = Eigen::Vector3d(10 * d, 10 * d, 10 * d);
    s.box.periodic = {true, true, true};
    s.grains.x.col(0) = Eigen::Vector3d(5 * d, 5 * d, 5 * d);
    const double dt = 1e-5;  // s, 1/1562 of the drag time
    Engine e(s, EngineSettings{dt, 0.1 * d, 0.2, 0.5});
    e.run(1000);
    const double residual_before = e.ledger().residual();
    const double v0 = e.grains().v(1, 0);
    e.set_gravity(0.0);
    CHECK(e.ledger().gravity == 0.0);
    CHECK(e.ledger().residual() == Approx(residual_before).margin(1e-18));
    e.run(1000);
    // Implicit trapezoidal drag: v_{n+1} = v_n (1 - b dt/2m)/(1 + b dt/2m), exact to O((b dt/m)^3) per step.
    const double r = (1.0 - mat.drag * dt / (2 * mat.mass)) / (1.0 + mat.drag * dt / (2 * mat.mass));
    CHECK(e.grains().v(1, 0) == Approx(v0 * std::pow(r, 1000)).epsilon(1e-12));
    CHECK(std::abs(e.ledger().residual()) < 1e-6 * e.ledger().drag_dissipated);
}

// Engine::set_dt (time.dt = "auto" in a cell changes the step at a phase
// start): the recurrence above holds per step with each step's own R, and its
// fixed point -v_T does not depend on h, so n1 steps at h1 and then n2 at h2
// give v = -v_T + (v_1 + v_T) R2^n2 with v_1 = -v_T (1 - R1^n1); the clock goes
// on as n1 dt1 + n2 dt2. A state saved after the change restarts the engine
// bit for bit with the new dt, and is refused with another one.
TEST_CASE("single grain: a change of dt between steps keeps the clock and the scheme, and restarts exactly",
          "[engine]") {
    const Falling f;
    const double tau = f.tau(), vt = f.v_terminal();
    const double h1 = 0.01, h2 = 0.004;
    const std::int64_t n1 = 70, n2 = 130;
    Engine e = falling_engine(f, h1 * tau);
    e.run(n1);
    const double v1 = e.grains().v(1, 0);
    e.set_dt(h2 * tau);
    CHECK(e.dt() == h2 * tau);
    CHECK(e.time() == static_cast<double>(n1) * (h1 * tau));  // the origin moved to the change
    e.run(n2);
    const auto R = [](double h) { return (1.0 - h / 2) / (1.0 + h / 2); };
    SHEARCELL_CHECK_CLOSE(v1, -vt * (1.0 - std::pow(R(h1), static_cast<double>(n1))), 1e-12, vt);
    SHEARCELL_CHECK_CLOSE(e.grains().v(1, 0), -vt + (v1 + vt) * std::pow(R(h2), static_cast<double>(n2)), 1e-12, vt);
    SHEARCELL_CHECK_CLOSE(e.time(), static_cast<double>(n1) * h1 * tau + static_cast<double>(n2) * h2 * tau, 1e-14,
                          tau);
    CHECK(e.step_index() == n1 + n2);

    const EngineState saved = e.state();
    CHECK(saved.dt == h2 * tau);
    CHECK(saved.step_origin == n1);
    Scene s = e.scene();
    s.grains = e.grains();
    Engine restarted(s, settings(h2 * tau, 0.2 * f.mat.diameter), nullptr, saved);
    CHECK(restarted.time() == e.time());
    e.run(50);
    restarted.run(50);
    CHECK(restarted.time() == e.time());
    CHECK(restarted.grains().x == e.grains().x);
    CHECK(restarted.grains().v == e.grains().v);
    CHECK_THROWS_AS(Engine(s, settings(h1 * tau, 0.2 * f.mat.diameter), nullptr, saved), InputError);
}
