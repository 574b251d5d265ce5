#pragma once
// From a validated Config to the objects a run needs: the scene (only the terms
// it needs) and the engine settings.
#include "shearcell/core/engine.hpp"
#include "shearcell/core/scene.hpp"
#include "shearcell/io/config.hpp"

namespace shearcell {

[[nodiscard]] Scene build_scene(const Config& cfg);
[[nodiscard]] EngineSettings engine_settings(const Config& cfg);

}  // namespace shearcell
