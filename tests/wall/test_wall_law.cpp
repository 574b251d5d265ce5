// The bottom-wall ODE alone, against a bed of linear springs Q = −K (s − s_eq),
// with the paper's numbers (Table I): K = k N_contacts, k = 654 N/m, 100 contacts;
// b_w = N_b b, b = 1.28e-3 kg/s, N_b = 170; m_b = N_b m, m = 2e-5 kg; the grain step
// dt = 2/45600 s. Then K/b_w = 3.0e5 1/s and dt K/b_w = 13.2: stiff.
#include "shearcell/core/error.hpp"
#include "shearcell/wall/load_model.hpp"
#include "shearcell/wall/wall_integrator.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

using namespace shearcell;
using namespace shearcell::test;
using Catch::Matchers::Contains;

namespace {

constexpr double k_spring = 654.0;           // N/m
constexpr double contacts = 100.0;           // bed contacts under the wall
constexpr double bed_k = k_spring * contacts;  // K, N/m
constexpr double b_grain = 1.28e-3;          // kg/s
constexpr double n_b = 170.0;                // bottom-wall grains
constexpr double b_w = n_b * b_grain;        // kg/s
constexpr double m_b = n_b * 2e-5;           // kg
constexpr double dt_paper = 2.0 / 45600.0;   // s
constexpr double rate = bed_k / b_w;         // 1/s, the overdamped relaxation rate
constexpr double tau = 1.0 / rate;           // s
constexpr double s_eq = 0.04;                // m, a wall ~13 d from the hinge
constexpr double ds0 = 1e-4;                 // m, initial offset (a few overlaps)

WallSettings overdamped(double rtol = 1e-7, double atol = 1e-12) {
    WallSettings w;
    w.law = WallLaw::overdamped;
    w.b_w = b_w;
    w.rtol = rtol;
    w.atol_s = atol;
    w.s_min = 0.0;  // m: the hinge
    w.s_max = 0.1;  // m: well below the cell
    return w;
}

WallSettings inertial(double rtol, double atol_s, double atol_v) {
    WallSettings w = overdamped(rtol, atol_s);
    w.law = WallLaw::inertial;
    w.m_b = m_b;
    w.atol_v = atol_v;
    return w;
}

double exponential(double t, double s0, double s_inf) { return s_inf + (s0 - s_inf) * std::exp(-rate * t); }

// Underdamped oscillator m x'' = −K x − b_w x', x(0) = x0, x'(0) = v0:
// x = e^{−γt} (x0 cos ω_d t + (v0 + γ x0)/ω_d sin ω_d t), γ = b_w/(2 m), ω_d² = K/m − γ².
struct Oscillator {
    double gamma = b_w / (2.0 * m_b);                                // 1/s
    double omega_d = std::sqrt(bed_k / m_b - gamma * gamma);         // rad/s
    double x0, v0;                                                   // m, m/s
    [[nodiscard]] double x(double t) const {
        return std::exp(-gamma * t) *
               (x0 * std::cos(omega_d * t) + (v0 + gamma * x0) / omega_d * std::sin(omega_d * t));
    }
    [[nodiscard]] double v(double t) const {
        const double c = std::cos(omega_d * t), s = std::sin(omega_d * t);
        const double b = (v0 + gamma * x0) / omega_d;
        return std::exp(-gamma * t) * (-gamma * (x0 * c + b * s) + omega_d * (-x0 * s + b * c));
    }
};

// A bed that turns non-finite after t_bad (a contact force gone NaN upstream).
class PoisonedBed final : public LoadModel {
public:
    explicit PoisonedBed(double t_bad) : bed_(bed_k, s_eq), t_bad_(t_bad) {}
    [[nodiscard]] LoadSample evaluate(double s, double t) const override {
        LoadSample l = bed_.evaluate(s, t);
        if (t > t_bad_) l.q = std::numeric_limits<double>::quiet_NaN();
        return l;
    }

private:
    LinearBed bed_;
    double t_bad_;
};

class ThrowingBed final : public LoadModel {
public:
    [[nodiscard]] LoadSample evaluate(double, double) const override {
        throw std::runtime_error("bed: grain 42 vanished");
    }
};

std::string blow_up_message(WallIntegrator& w, double t0, double t1, const LoadModel& load) {
    try {
        w.advance(t0, t1, load);
    } catch (const BlowUpError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

// Tolerance reasoning. CVODE keeps each step's local error estimate below
// rtol |s| + atol (one component, so the weighted RMS norm is that ratio). For
// this contractive ODE every local error is damped afterwards by exp(−rate Δt) <= 1,
// so the global error is a sum of local errors of which only the last few
// e-foldings' worth survive: a small multiple of one step's tolerance. We allow
// 10 (rtol |s| + atol): with rtol = 1e-7 and s = 0.04 m that is 4e-8 m, 4e-4 of
// the initial offset; the measured error is printed and is well inside it.
TEST_CASE("wall: overdamped CVODE matches the analytic exponential", "[wall]") {
    const WallSettings set = overdamped(1e-7, 1e-12);
    const LinearBed bed(bed_k, s_eq);
    auto w = make_wall_integrator(WallMethod::cvode_bdf, set, 0.0, {s_eq + ds0, 0.0});
    double t = 0.0, worst = 0.0, worst_ratio = 0.0;
    for (const double f : {0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 64.0}) {
        w->advance(t, f * tau, bed);
        t = f * tau;
        REQUIRE(w->time() == t);  // the stop time is hit exactly
        const double exact = exponential(t, s_eq + ds0, s_eq);
        const double bound = 10.0 * (set.rtol * std::abs(exact) + set.atol_s);
        const double err = std::abs(w->state().s - exact);
        worst = std::max(worst, err);
        worst_ratio = std::max(worst_ratio, err / bound);
        INFO("t = " << f << " tau: s = " << w->state().s << " exact " << exact << " error " << err
                    << " m, bound " << bound << " m");
        CHECK(err <= bound);
        // ds/dt of the overdamped law is the rate at the step end: −rate (s − s_eq).
        SHEARCELL_CHECK_CLOSE(w->state().v, -rate * (w->state().s - s_eq), 1e-12, 1e-300);
    }
    INFO("overdamped CVODE rtol 1e-7: worst |s - exact| = " << worst << " m = " << worst_ratio
                                                          << " x 10(rtol|s|+atol)");
}

TEST_CASE("wall: the measured decay rate is K/b_w", "[wall]") {
    // Tight tolerances so that rtol |s| (4e-12 m) is far below the offsets sampled.
    const LinearBed bed(bed_k, s_eq);
    auto w = make_wall_integrator(WallMethod::cvode_bdf, overdamped(1e-10, 1e-16), 0.0,
                                  {s_eq + ds0, 0.0});
    const double t1 = 0.5 * tau, t2 = 4.0 * tau;  // offsets 6e-5 m and 1.8e-6 m
    w->advance(0.0, t1, bed);
    const double d1 = w->state().s - s_eq;
    w->advance(t1, t2, bed);
    const double d2 = w->state().s - s_eq;
    const double measured = std::log(d1 / d2) / (t2 - t1);
    INFO("decay rate: measured " << measured << " 1/s, K/b_w = " << rate << " 1/s");
    SHEARCELL_CHECK_CLOSE(measured, rate, 1e-5);
}

TEST_CASE("wall: the overdamped wall drifts with the fluid to s_eq + b_w u_n / K", "[wall]") {
    const double u_n = 0.01;  // m/s, ~ the affine fluid speed at the bottom of a sheared cell
    const LinearBed bed(bed_k, s_eq, u_n);
    auto w = make_wall_integrator(WallMethod::cvode_bdf, overdamped(1e-10, 1e-16), 0.0,
                                  {s_eq + ds0, 0.0});
    w->advance(0.0, 3.0 * tau, bed);
    const double s_inf = s_eq + b_w * u_n / bed_k;
    // Absolute: |s| < 1 m, so the floor 1 makes tol a bound in metres.
    SHEARCELL_CHECK_CLOSE(w->state().s, exponential(3.0 * tau, s_eq + ds0, s_inf), 1e-10, 1.0);
    w->advance(3.0 * tau, 40.0 * tau, bed);
    SHEARCELL_CHECK_CLOSE(w->state().s, s_inf, 1e-10, 1.0);
}

// The oscillator is not contractive (γ/ω_d = 7e-3), so local errors are not
// damped: the global error can grow with the number of steps, bounded by
// N_steps (rtol |y| + atol) if every local error adds up. That worst case is the
// bound checked, with N_steps CVODE's count: rtol = 1e-10 on s = 0.04 m is 4e-12 m
// a step, and on ds/dt (<= x0 ω_d = 0.044 m/s) 4.4e-12 m/s plus atol_v = 1e-12 m/s.
TEST_CASE("wall: inertial CVODE matches the damped oscillator", "[wall]") {
    const double x0 = 1e-5, v0 = 0.0;
    const Oscillator osc{.x0 = x0, .v0 = v0};
    const double period = 2.0 * std::numbers::pi / osc.omega_d;  // s, ~1.4e-3 s: 33 grain steps
    const LinearBed bed(bed_k, s_eq);
    auto w = make_wall_integrator(WallMethod::cvode_bdf, inertial(1e-10, 1e-16, 1e-12), 0.0,
                                  {s_eq + x0, v0});
    std::vector<double> s_num, s_exact, v_num, v_exact;
    const int steps = static_cast<int>(std::ceil(3.0 * period / dt_paper));
    for (int n = 1; n <= steps; ++n) {
        w->advance((n - 1) * dt_paper, n * dt_paper, bed);
        s_num.push_back(w->state().s - s_eq);
        s_exact.push_back(osc.x(n * dt_paper));
        v_num.push_back(w->state().v);
        v_exact.push_back(osc.v(n * dt_paper));
    }
    const WallSettings& set = w->settings();
    const auto n_steps = static_cast<double>(w->stats().steps);
    const double bound_s = n_steps * (set.rtol * (s_eq + x0) + set.atol_s);           // m
    const double bound_v = n_steps * (set.rtol * x0 * osc.omega_d + set.atol_v);      // m/s
    // Absolute bounds through the floor (values stay below it): x0 for offsets,
    // x0 ω_d for velocities, so the tolerances are bound / floor.
    const Comparison cs = compare(s_num, s_exact, bound_s / x0, x0);
    const Comparison cv = compare(v_num, v_exact, bound_v / (x0 * osc.omega_d), x0 * osc.omega_d);
    INFO("inertial CVODE rtol 1e-10: " << steps << " grain steps, worst offset error "
                                       << cs.worst_error << " x0, velocity " << cv.worst_error
                                       << " x0 w_d; " << w->stats().steps << " CVODE steps; bounds "
                                       << bound_s << " m, " << bound_v << " m/s");
    INFO(cs.describe());
    CHECK(cs.ok);
    INFO(cv.describe());
    CHECK(cv.ok);
}

// With a fluid velocity u_n the oscillator's centre moves to s_eq + b_w u_n / K
// (the drag −b_w (v − u_n) pushes the wall along the flow). u_n = 1 m/s is far above
// the cell's (~1e-2 m/s) so the shift, 3.3e-6 m, stands well above the tolerances.
TEST_CASE("wall: the inertial wall oscillates about s_eq + b_w u_n / K", "[wall]") {
    const double u_n = 1.0;                          // m/s
    const double s_inf = s_eq + b_w * u_n / bed_k;   // m
    const double x0 = 1e-5;                          // m, from s_eq
    const Oscillator osc{.x0 = s_eq + x0 - s_inf, .v0 = 0.0};
    const LinearBed bed(bed_k, s_eq, u_n);
    auto w = make_wall_integrator(WallMethod::cvode_bdf, inertial(1e-10, 1e-16, 1e-12), 0.0,
                                  {s_eq + x0, 0.0});
    std::vector<double> s_num, s_exact;
    for (int n = 1; n <= 40; ++n) {
        w->advance((n - 1) * dt_paper, n * dt_paper, bed);
        s_num.push_back(w->state().s - s_inf);
        s_exact.push_back(osc.x(n * dt_paper));
    }
    // 1e-4 x0 = 1e-9 m: above the n_steps (rtol |s| + atol) bound (~400 steps, 1.6e-9 m
    // would be the worst case), far below the shift 3.3e-6 m being tested.
    SHEARCELL_CHECK_CLOSE(s_num, s_exact, 1e-4, x0);
}

// Forward Euler multiplies the offset by g = 1 − dt K/b_w per step (= −12.2 at the
// paper's dt), so the test predicts the advance at which s leaves [0, 0.1] m.
TEST_CASE("wall: explicit Euler diverges at the paper's dt while CVODE does not", "[wall]") {
    WallSettings set = overdamped();
    set.stability_check = false;  // let it diverge, to show it does
    const LinearBed bed(bed_k, s_eq);
    const double g = 1.0 - dt_paper * rate;
    REQUIRE(g < -10.0);
    int predicted = 0;
    for (double dev = ds0; s_eq + dev >= set.s_min && s_eq + dev <= set.s_max; dev *= g) ++predicted;

    auto euler = make_wall_integrator(WallMethod::explicit_euler, set, 0.0, {s_eq + ds0, 0.0});
    auto cvode = make_wall_integrator(WallMethod::cvode_bdf, set, 0.0, {s_eq + ds0, 0.0});
    std::string message;
    int blew_up_at = 0;
    for (int n = 1; n <= 100 && message.empty(); ++n) {
        message = blow_up_message(*euler, (n - 1) * dt_paper, n * dt_paper, bed);
        if (!message.empty()) blew_up_at = n;
    }
    INFO("dt K/b_w = " << dt_paper * rate << "; explicit Euler: " << message);
    CHECK(blew_up_at == predicted);
    CHECK_THAT(message, Contains("explicit-euler") && Contains("left the admissible range") &&
                            Contains("advance " + std::to_string(predicted)));
    // The state stays at the last good step end (predicted - 1 steps).
    CHECK(euler->time() == (predicted - 1) * dt_paper);

    // CVODE at the same dt, for two thousand grain steps: at rest on the bed.
    double worst = 0.0;
    for (int n = 1; n <= 2000; ++n) {
        cvode->advance((n - 1) * dt_paper, n * dt_paper, bed);
        worst = std::max(worst, std::abs(cvode->state().s - exponential(n * dt_paper, s_eq + ds0, s_eq)));
    }
    CHECK(worst <= 10.0 * (set.rtol * s_eq + set.atol_s));
    const WallStats st = cvode->stats();
    INFO("CVODE at the paper's dt, 2000 advances: worst |s - exact| = "
         << worst << " m; steps " << st.steps << ", rhs " << st.rhs_evals << ", jac " << st.jac_evals
         << ", error-test fails " << st.error_test_failures << ", Newton fails "
         << st.nonlinear_conv_failures);
}

// Above its limit the explicit wall stops at once, naming the method and the
// stability number dt K / b_w (= 13.2 here), unless told to let it diverge.
TEST_CASE("wall: explicit Euler above its stability limit stops at the first step, naming the cause", "[wall]") {
    const LinearBed bed(bed_k, s_eq);
    auto w = make_wall_integrator(WallMethod::explicit_euler, overdamped(), 0.0, {s_eq + ds0, 0.0});
    const std::string message = blow_up_message(*w, 0.0, dt_paper, bed);
    CHECK_THAT(message, Contains("explicit-euler") && Contains("unstable") &&
                            Contains(fmt::format("{:.4g}", dt_paper * rate)) && Contains("cvode-bdf"));
    CHECK(w->time() == 0.0);  // nothing advanced
    // Below the limit (dt K/b_w = 1.9) it runs.
    auto ok = make_wall_integrator(WallMethod::explicit_euler, overdamped(), 0.0, {s_eq + ds0, 0.0});
    CHECK(blow_up_message(*ok, 0.0, 1.9 * tau, bed).empty());
}

TEST_CASE("wall: explicit Euler is the exact recurrence below its stability limit", "[wall]") {
    // dt K/b_w = 0.5: the offset halves each step, exactly (to rounding).
    const LinearBed bed(bed_k, s_eq);
    auto w = make_wall_integrator(WallMethod::explicit_euler, overdamped(), 0.0, {s_eq + ds0, 0.0});
    const double h = 0.5 * tau;
    for (int n = 1; n <= 20; ++n) w->advance((n - 1) * h, n * h, bed);
    SHEARCELL_CHECK_CLOSE(w->state().s - s_eq, ds0 * std::pow(0.5, 20), 1e-6, 1e-300);
    CHECK(w->stats().steps == 20);
    CHECK(w->stats().rhs_evals == 20);
}

TEST_CASE("wall: a non-finite wall position is caught by explicit Euler", "[wall]") {
    WallSettings set = overdamped();
    set.s_min = -std::numeric_limits<double>::infinity();  // no range: only non-finiteness
    set.s_max = std::numeric_limits<double>::infinity();
    set.stability_check = false;
    const LinearBed bed(bed_k, s_eq);
    auto w = make_wall_integrator(WallMethod::explicit_euler, set, 0.0, {s_eq + ds0, 0.0});
    std::string message;
    for (int n = 1; n <= 1000 && message.empty(); ++n)
        message = blow_up_message(*w, (n - 1) * dt_paper, n * dt_paper, bed);
    CHECK_THAT(message, Contains("explicit-euler") && Contains("non-finite"));
}

TEST_CASE("wall: reinit restarts the integration and keeps the statistics", "[wall]") {
    const WallSettings set = overdamped();
    const LinearBed bed(bed_k, s_eq);
    auto w = make_wall_integrator(WallMethod::cvode_bdf, set, 0.0, {s_eq + ds0, 0.0});
    w->advance(0.0, 5.0 * tau, bed);
    const WallStats before = w->stats();
    // A cycle boundary at T with a kicked wall (a discontinuity): fresh start.
    const double big_t = 5.0 * tau;
    w->reinit(big_t, {s_eq - 2.0 * ds0, 0.0});
    CHECK(w->time() == big_t);
    CHECK(w->state().s == s_eq - 2.0 * ds0);
    w->advance(big_t, big_t + tau, bed);
    const double exact = exponential(tau, s_eq - 2.0 * ds0, s_eq);
    CHECK(std::abs(w->state().s - exact) <= 10.0 * (set.rtol * s_eq + set.atol_s));
    const WallStats after = w->stats();
    CHECK(after.reinits == 1);
    CHECK(after.advances == 2);
    CHECK(after.steps > before.steps);  // accumulated, although CVodeReInit zeroes CVODE's
    CHECK(after.rhs_evals > before.rhs_evals);
    CHECK(after.jac_evals > before.jac_evals);
    // Continuing from any other time than the current one is a programming error.
    CHECK_THROWS_AS(w->advance(0.0, tau, bed), std::logic_error);
    CHECK_THROWS_AS(w->advance(w->time(), w->time() - tau, bed), std::logic_error);
}

TEST_CASE("wall: CVODE statistics are positive and sensible", "[wall]") {
    const LinearBed bed(bed_k, s_eq);
    auto w = make_wall_integrator(WallMethod::cvode_bdf, overdamped(), 0.0, {s_eq + ds0, 0.0});
    for (int n = 1; n <= 100; ++n) w->advance((n - 1) * dt_paper, n * dt_paper, bed);
    const WallStats st = w->stats();
    INFO("100 paper steps: CVODE steps " << st.steps << ", rhs " << st.rhs_evals << ", jac "
                                         << st.jac_evals << ", error-test fails "
                                         << st.error_test_failures << ", Newton fails "
                                         << st.nonlinear_conv_failures);
    CHECK(st.advances == 100);
    CHECK(st.steps >= 100);              // at least one step per stop time
    CHECK(st.rhs_evals >= st.steps);     // at least one Newton iteration per step
    CHECK(st.jac_evals >= 1);
    CHECK(st.jac_evals <= st.steps);     // the Jacobian is reused across steps
    CHECK(st.error_test_failures >= 0);
    CHECK(st.error_test_failures < st.steps);
    CHECK(st.nonlinear_conv_failures == 0);  // the problem is linear, J exact
}

TEST_CASE("wall: a CVODE failure is a BlowUpError naming the flag and the time", "[wall]") {
    const double t_bad = 10.5 * dt_paper;
    const PoisonedBed bed(t_bad);
    auto w = make_wall_integrator(WallMethod::cvode_bdf, overdamped(), 0.0, {s_eq + ds0, 0.0});
    std::string message;
    int failed_at = 0;
    for (int n = 1; n <= 20 && message.empty(); ++n) {
        message = blow_up_message(*w, (n - 1) * dt_paper, n * dt_paper, bed);
        if (!message.empty()) failed_at = n;
    }
    INFO("poisoned bed: " << message);
    CHECK(failed_at == 11);
    CHECK_THAT(message, Contains("cvode-bdf") && Contains("CV_REPTD_RHSFUNC_ERR") &&
                            Contains("at t = 0.000460526"));
    CHECK(w->time() == 10 * dt_paper);  // the state stays at the last good step end
    CHECK(w->stats().steps > 0);        // still readable after the failure
    // The wall can go on from the last good state once the load is sound again.
    const LinearBed sound(bed_k, s_eq);
    w->advance(w->time(), w->time() + dt_paper, sound);
    CHECK(std::abs(w->state().s - s_eq) < 1e-9);

    // Too little work allowed: CV_TOO_MUCH_WORK.
    WallSettings tight = overdamped();
    tight.max_steps = 3;
    auto w2 = make_wall_integrator(WallMethod::cvode_bdf, tight, 0.0, {s_eq + ds0, 0.0});
    CHECK_THAT(blow_up_message(*w2, 0.0, 100.0 * dt_paper, LinearBed(bed_k, s_eq)),
               Contains("CV_TOO_MUCH_WORK"));
}

TEST_CASE("wall: an exception from the load model passes through CVODE unchanged", "[wall]") {
    auto w = make_wall_integrator(WallMethod::cvode_bdf, overdamped(), 0.0, {s_eq + ds0, 0.0});
    CHECK_THROWS_WITH(w->advance(0.0, dt_paper, ThrowingBed()), "bed: grain 42 vanished");
}

TEST_CASE("wall: bad settings are refused with the value named", "[wall]") {
    WallSettings set = overdamped();
    set.b_w = 0.0;
    CHECK_THROWS_WITH(make_wall_integrator(WallMethod::cvode_bdf, set, 0.0, {s_eq, 0.0}),
                      Contains("b_w"));
    set = inertial(1e-7, 1e-12, 1e-9);
    set.m_b = -1.0;
    CHECK_THROWS_AS(make_wall_integrator(WallMethod::explicit_euler, set, 0.0, {s_eq, 0.0}),
                    InputError);
    CHECK_THROWS_WITH(make_wall_integrator(WallMethod::cvode_bdf, overdamped(), 0.0, {0.2, 0.0}),
                      Contains("admissible range"));
}

// The law's Jacobian (both implicit paths use wall_jacobian) against central
// differences of wall_rate, with a load Q = -K (s - s_eq) and a fluid along n
// that moves with the wall, u_n = c s.
TEST_CASE("wall: the law's Jacobian matches finite differences of its rates", "[wall]") {
    const double c = 37.0;  // 1/s
    for (const WallSettings& w : {overdamped(), inertial(1e-7, 1e-12, 1e-9)}) {
        auto rate = [&](double s, double v, double q_extra) {
            return wall_rate(w, LoadSample{-bed_k * (s - s_eq) + q_extra, -bed_k, c * s}, v);
        };
        const double s = s_eq + ds0, v = 3e-3, hs = 1e-9, hv = 1e-6, hq = 1e-3;
        const WallJacobian j = wall_jacobian(w, -bed_k, c);
        const WallRate ps = rate(s + hs, v, 0.0), ms = rate(s - hs, v, 0.0);
        const WallRate pv = rate(s, v + hv, 0.0), mv = rate(s, v - hv, 0.0);
        const WallRate pq = rate(s, v, hq), mq = rate(s, v, -hq);
        const double fd[2][2] = {{(ps.ds - ms.ds) / (2 * hs), (pv.ds - mv.ds) / (2 * hv)},
                                 {(ps.dv - ms.dv) / (2 * hs), (pv.dv - mv.dv) / (2 * hv)}};
        const double fq[2] = {(pq.ds - mq.ds) / (2 * hq), (pq.dv - mq.dv) / (2 * hq)};
        for (int r = 0; r < 2; ++r) {
            for (int col = 0; col < 2; ++col) {
                INFO(fmt::format("{} law, d rate {} / d state {}", to_string(w.law), r, col));
                CHECK(j.d_state[r][col] == Approx(fd[r][col]).epsilon(1e-6).margin(1e-9));
            }
            CHECK(j.d_force[r] == Approx(fq[r]).epsilon(1e-6).margin(1e-12));
        }
    }
}
