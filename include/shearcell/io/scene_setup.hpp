#pragma once
// From a validated Config to the objects a run needs: the scene (only the terms
// it needs) and the engine settings.
#include "shearcell/core/auto_dt.hpp"
#include <string>
#include "shearcell/core/engine.hpp"
#include "shearcell/core/scene.hpp"
#include "shearcell/io/config.hpp"

namespace shearcell {

[[nodiscard]] Scene build_scene(const Config& cfg);
[[nodiscard]] EngineSettings engine_settings(const Config& cfg);

// time.dt = "auto" (core/auto_dt.hpp): the step for time.error_target over
// time.error_horizon, from `scene`'s contact network at its start; `s.dt` is
// set to it. Only for velocity-Verlet, inertial (engine_settings refuses the rest).
struct AutoDtChoice {
    NetworkFrequency network;
    AutoDt choice;
    double horizon = 0.0;  // s
};
[[nodiscard]] AutoDtChoice resolve_auto_dt(const Config& cfg, const Scene& scene, EngineSettings& s);
// The same for `engine`'s current contact network (a cell's phase start).
[[nodiscard]] AutoDtChoice auto_dt_now(const Config& cfg, const Engine& engine);
// One line for the terminal and info: the step, its predicted error and the margin.
[[nodiscard]] std::string auto_dt_text(const Config& cfg, const AutoDtChoice& a);

}  // namespace shearcell
