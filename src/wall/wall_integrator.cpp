#include "shearcell/wall/wall_integrator.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/wall/cvode_wall.hpp"
#include "shearcell/wall/euler_wall.hpp"

#include <cmath>
#include <fmt/format.h>
#include <memory>
#include <stdexcept>

namespace shearcell {

std::string_view to_string(WallLaw law) {
    return law == WallLaw::overdamped ? "overdamped" : "inertial";
}

std::string_view to_string(WallMethod method) {
    return method == WallMethod::cvode_bdf ? "cvode-bdf" : "explicit-euler";
}

namespace {

// Positive and finite; the name is the config key's meaning, for the message.
void require_positive(double value, const char* what) {
    if (!(std::isfinite(value) && value > 0.0))
        throw InputError(fmt::format("wall: {} must be positive and finite, got {}", what, value));
}

}  // namespace

BottomWall::BottomWall(const WallSettings& settings, double t0, WallState initial)
    : settings_(settings), state_(initial), t_(t0) {
    require_positive(settings.b_w, "the drag constant b_w (kg/s)");
    if (settings.law == WallLaw::inertial) require_positive(settings.m_b, "the mass m_b (kg)");
    require_positive(settings.rtol, "the relative tolerance rtol");
    require_positive(settings.atol_s, "the absolute tolerance atol_s (m)");
    if (settings.law == WallLaw::inertial)
        require_positive(settings.atol_v, "the absolute tolerance atol_v (m/s)");
    if (settings.max_steps <= 0)
        throw InputError(fmt::format("wall: max_steps must be positive, got {}", settings.max_steps));
    if (!(settings.s_min < settings.s_max))
        throw InputError(fmt::format("wall: the admissible range [{}, {}] m is empty", settings.s_min,
                                     settings.s_max));
    if (!std::isfinite(t0)) throw InputError(fmt::format("wall: start time {} s is not finite", t0));
    if (!(std::isfinite(initial.s) && std::isfinite(initial.v)) || initial.s < settings.s_min ||
        initial.s > settings.s_max)
        throw InputError(fmt::format("wall: initial state s = {} m, ds/dt = {} m/s is outside the "
                                     "admissible range [{}, {}] m",
                                     initial.s, initial.v, settings.s_min, settings.s_max));
}

void BottomWall::check_admissible(double s, double t, long step) const {
    const char* cause = nullptr;
    if (!std::isfinite(s))
        cause = "became non-finite";
    else if (s < settings_.s_min || s > settings_.s_max)
        cause = "left the admissible range";
    if (cause == nullptr) return;
    throw BlowUpError(fmt::format("bottom wall ({} law, {}): s = {:.9g} m {} [{:.9g}, {:.9g}] m at "
                                  "t = {:.9g} s (advance {})",
                                  to_string(settings_.law), to_string(method()), s, cause,
                                  settings_.s_min, settings_.s_max, t, step));
}

void WallIntegrator::check_interval(double t0, double t1) const {
    if (t0 != t_ || !(t1 >= t0))
        throw std::logic_error(fmt::format("wall: advance({:.17g}, {:.17g}) s does not continue from "
                                           "t = {:.17g} s; call reinit() after a jump in time",
                                           t0, t1, t_));
}

void CoupledWall::adopt(double t, WallState state) {
    ++stats_.advances;
    check_admissible(state.s, t, stats_.advances);
    state_ = state;
    t_ = t;
}

void CoupledWall::reinit(double t, WallState state) {
    ++stats_.reinits;
    state_ = state;
    t_ = t;
}

std::unique_ptr<CoupledWall> make_coupled_wall(const WallSettings& settings, double t0, WallState initial) {
    return std::make_unique<CoupledWall>(settings, t0, initial);
}

std::unique_ptr<WallIntegrator> make_wall_integrator(WallMethod method, const WallSettings& settings,
                                                     double t0, WallState initial) {
    if (method == WallMethod::cvode_bdf) return make_cvode_wall(settings, t0, initial);
    return make_explicit_euler_wall(settings, t0, initial);
}

}  // namespace shearcell
