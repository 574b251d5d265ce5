#pragma once
// The bottom wall's one degree of freedom s (m) under its load law (spec.md §1):
//   overdamped:  b_w ds/dt      = Q(s, t) + b_w u_n(t)
//   inertial:    m_b d²s/dt²    = Q(s, t) − b_w (ds/dt − u_n(t))
// with Q the generalized force (load_model.hpp), u_n the fluid velocity along n̂,
// b_w the wall's drag constant (kg/s, N_b b by default) and m_b its mass (kg).
// The overdamped law is stiff: its rate K/b_w ≈ k N_contacts / (N_b b) ~ 3e5 1/s
// makes dt·rate ≈ 10–20 at the paper's grain step, where explicit Euler diverges.
//
// One grain step is one advance(t0, t1) (operator splitting): the wall integrator
// carries its state from t0 to t1 exactly (CVODE's stop time is t1), and the grain
// engine reads state() at the step end. reinit() starts a fresh integration at
// cycle boundaries and after any discontinuity of the load, so a checkpoint
// written there restarts bit-for-bit.
#include "shearcell/wall/load_model.hpp"

#include <limits>
#include <memory>
#include <string_view>

namespace shearcell {

enum class WallLaw { overdamped, inertial };
enum class WallMethod { cvode_bdf, explicit_euler };

[[nodiscard]] std::string_view to_string(WallLaw law);        // "overdamped", "inertial"
[[nodiscard]] std::string_view to_string(WallMethod method);  // "cvode-bdf", "explicit-euler"

struct WallSettings {
    WallLaw law = WallLaw::overdamped;
    double b_w = 0.0;  // kg/s: wall drag constant (> 0)
    double m_b = 0.0;  // kg: wall mass (> 0 for the inertial law; unused otherwise)
    // CVODE's local error control: weighted RMS of the local error estimate <= 1 with
    // weight 1/(rtol |y_i| + atol_i). atol_s is far below an overlap (k d δ ~ P d²
    // gives d δ ~ 1e-5 m), atol_v below any wall speed of interest.
    double rtol = 1e-7;     // 1
    double atol_s = 1e-12;  // m
    double atol_v = 1e-9;   // m/s (inertial law only)
    long max_steps = 5000;  // CVODE internal steps allowed per advance
    // Explicit Euler, overdamped law: stop with an error naming the method as
    // soon as dt |dQ/ds| / b_w > 2 (where it diverges). The tests that show the
    // divergence itself turn it off.
    bool stability_check = true;
    // The admissible range of s (m): leaving it is a blow-up (the wall fell through
    // the bed or left the cell), checked at every advance by both methods.
    // The default is no range: only a non-finite s stops the run.
    double s_min = -std::numeric_limits<double>::infinity();
    double s_max = std::numeric_limits<double>::infinity();
};

// Wall state: s (m) and ds/dt (m/s). For the overdamped law v is the rate
// (Q/b_w + u_n) at the state's time, reported for output and settling tests.
struct WallState {
    double s = 0.0;  // m
    double v = 0.0;  // m/s
};

// Integrator work, accumulated over every advance and across reinit() (CVODE
// resets its own counters at a re-initialization; these do not).
struct WallStats {
    long advances = 0;                 // advance() calls that moved time (a failed one included)
    long reinits = 0;
    long steps = 0;                    // internal steps
    long rhs_evals = 0;                // right-hand-side (load model) evaluations
    long jac_evals = 0;                // analytic Jacobian evaluations
    long error_test_failures = 0;      // steps rejected by the local error test
    long nonlinear_conv_failures = 0;  // Newton failures to converge
};

// ds/dt and dv/dt of the law at one load sample (for the overdamped law dv = 0
// and ds = Q/b_w + u_n). Shared by both methods so they integrate the same ODE.
struct WallRate {
    double ds;  // m/s
    double dv;  // m/s^2
};
[[nodiscard]] inline WallRate wall_rate(const WallSettings& w, const LoadSample& l, double v) {
    if (w.law == WallLaw::overdamped) return {l.q / w.b_w + l.u_n, 0.0};
    return {v, (l.q - w.b_w * (v - l.u_n)) / w.m_b};
}

// The law's derivatives, for the Newton iterations of both implicit paths (the
// wall's own CVODE and the whole-system integrator): d_state[r][c] =
// ∂(ds/dt, dv/dt)_r / ∂(s, v)_c and d_force = ∂(ds/dt, dv/dt) / ∂Q, given
// dq_ds = ∂Q/∂s (N/m) and du_ds = ∂u_n/∂s (1/s; the fluid along n̂ at the wall,
// nonzero when it moves with the wall in an affine fluid). Overdamped: one
// state (the v row and column are zero).
struct WallJacobian {
    double d_state[2][2];
    double d_force[2];
};
[[nodiscard]] inline WallJacobian wall_jacobian(const WallSettings& w, double dq_ds, double du_ds) {
    if (w.law == WallLaw::overdamped) return {{{dq_ds / w.b_w + du_ds, 0.0}, {0.0, 0.0}}, {1.0 / w.b_w, 0.0}};
    return {{{0.0, 1.0}, {(dq_ds + w.b_w * du_ds) / w.m_b, -w.b_w / w.m_b}}, {0.0, 1.0 / w.m_b}};
}

// What every bottom wall has: its settings, its state at time(), its work
// counters, and a restart. Two kinds: a WallIntegrator advances itself over
// each grain step (CVODE or explicit Euler, operator splitting); a CoupledWall
// is a state of the grains' whole-system implicit integrator, which hands it
// each step end (adopt).
class BottomWall {
public:
    virtual ~BottomWall() = default;
    BottomWall(const BottomWall&) = delete;
    BottomWall& operator=(const BottomWall&) = delete;

    // Restarts the integration at time t (s) from `state` (cycle boundaries,
    // discontinuities of the load). For the overdamped law state.v is ignored
    // and recomputed at the next advance.
    virtual void reinit(double t, WallState state) = 0;

    [[nodiscard]] virtual WallStats stats() const = 0;
    // Continues the counters of a checkpointed run: stats() from now on adds
    // to `saved` (call right after construction or reinit()).
    virtual void restore_stats(const WallStats& saved) = 0;
    [[nodiscard]] const WallState& state() const { return state_; }
    [[nodiscard]] double time() const { return t_; }  // s
    [[nodiscard]] const WallSettings& settings() const { return settings_; }
    [[nodiscard]] virtual WallMethod method() const = 0;

protected:
    // Validates the settings (InputError naming the bad value) and the initial state.
    BottomWall(const WallSettings& settings, double t0, WallState initial);
    // BlowUpError when s is non-finite or outside [s_min, s_max].
    void check_admissible(double s, double t, long step) const;

    WallSettings settings_;
    WallState state_;
    double t_;  // s
};

// A wall that advances itself over each grain step.
class WallIntegrator : public BottomWall {
public:
    // Advances the state from t0 (s, must equal time()) to t1 >= t0 under `load`,
    // which must be valid on [t0, t1]. Throws BlowUpError (naming the cause, the
    // method and the time) when the integration fails or s leaves
    // [s_min, s_max] or becomes non-finite; the state and time() are then left at
    // t0, the last good step end, and the integrator can continue from there (CVODE
    // is restarted there). An exception thrown by `load` propagates unchanged.
    // Throws std::logic_error when t0 != time() or t1 < t0.
    virtual void advance(double t0, double t1, const LoadModel& load) = 0;

protected:
    using BottomWall::BottomWall;
    // std::logic_error unless t0 == time() and t1 >= t0.
    void check_interval(double t0, double t1) const;
};

// A wall whose s (and ds/dt) are states of the whole grain system integrated by
// CVODE (integrator.method = "cvode-bdf", integrate/grain_system.hpp): it holds
// the settings, the state and the counters; the grain system evaluates the same
// law (wall_rate) inside its right-hand side. method() is cvode_bdf; stats()
// counts advances (adopted step ends) and reinits, its steps stay 0 (the
// whole-system integrator's steps are in its own statistics).
class CoupledWall final : public BottomWall {
public:
    CoupledWall(const WallSettings& settings, double t0, WallState initial) : BottomWall(settings, t0, initial) {}

    // The state the whole system reached at the step end t. Throws BlowUpError,
    // like WallIntegrator::advance(), when s is non-finite or outside [s_min, s_max].
    void adopt(double t, WallState state);

    void reinit(double t, WallState state) override;
    [[nodiscard]] WallStats stats() const override { return stats_; }
    void restore_stats(const WallStats& saved) override { stats_ = saved; }
    [[nodiscard]] WallMethod method() const override { return WallMethod::cvode_bdf; }

private:
    WallStats stats_;
};

[[nodiscard]] std::unique_ptr<CoupledWall> make_coupled_wall(const WallSettings& settings, double t0,
                                                             WallState initial);

// The integrator for `method`, starting at time t0 (s) from `initial`.
[[nodiscard]] std::unique_ptr<WallIntegrator> make_wall_integrator(WallMethod method,
                                                                   const WallSettings& settings,
                                                                   double t0, WallState initial);

}  // namespace shearcell
