#include "shearcell/wall/euler_wall.hpp"

#include "shearcell/core/error.hpp"

#include <cmath>
#include <fmt/format.h>

namespace shearcell {

namespace {

class EulerWall final : public WallIntegrator {
public:
    EulerWall(const WallSettings& settings, double t0, WallState initial)
        : WallIntegrator(settings, t0, initial) {}

    void advance(double t0, double t1, const LoadModel& load) override {
        check_interval(t0, t1);
        if (t1 == t0) return;
        const double h = t1 - t0;  // s
        const LoadSample sample = load.evaluate(state_.s, t0);
        // Overdamped: s_{n+1} - s* = (1 + h dQ/ds / b_w)(s_n - s*), so explicit Euler
        // diverges once h |dQ/ds| / b_w > 2. Say so now, rather than let the error
        // grow until some later guard stops the run without naming the wall.
        const double amplification = std::abs(1.0 + h * sample.dq_ds / settings_.b_w);
        if (settings_.stability_check && settings_.law == WallLaw::overdamped && amplification > 1.0)
            throw BlowUpError(fmt::format(
                "bottom wall (overdamped law, explicit-euler) is unstable at t = {:.9g} s: dt |dQ/ds| / b_w = {:.4g} "
                "> 2 (dQ/ds = {:.4g} N/m, b_w = {:.4g} kg/s, dt = {:.4g} s), so any error grows by {:.4g} per step; "
                "use scene.cell.wall_method = \"cvode-bdf\" (implicit, stable at any dt)",
                t0, h * std::abs(sample.dq_ds) / settings_.b_w, sample.dq_ds, settings_.b_w, h, amplification));
        const WallRate r = wall_rate(settings_, sample, state_.v);
        ++stats_.advances;
        ++stats_.steps;
        ++stats_.rhs_evals;
        const double s = state_.s + h * r.ds;
        // Overdamped: the velocity is the rate the step used (Q/b_w + u_n at t0).
        const double v = settings_.law == WallLaw::inertial ? state_.v + h * r.dv : r.ds;
        check_admissible(s, t1, stats_.advances);
        state_ = {s, v};
        t_ = t1;
    }

    void reinit(double t, WallState state) override {
        ++stats_.reinits;
        state_ = state;
        t_ = t;
    }

    [[nodiscard]] WallStats stats() const override { return stats_; }
    void restore_stats(const WallStats& saved) override { stats_ = saved; }
    [[nodiscard]] WallMethod method() const override { return WallMethod::explicit_euler; }

private:
    WallStats stats_;
};

}  // namespace

std::unique_ptr<WallIntegrator> make_explicit_euler_wall(const WallSettings& settings, double t0,
                                                         WallState initial) {
    return std::make_unique<EulerWall>(settings, t0, initial);
}

}  // namespace shearcell
