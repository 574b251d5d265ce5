#pragma once
// The shear-cell protocol of the paper on one clock: deposit (pour and settle),
// cut (the cell and its random walls), compress (ramp the load on the bottom
// wall from what it carries up to P L^2, then wait until at rest), shear (cycles of
// theta = A sin(omega t), one time-series row per cycle; the wall's CVODE is
// re-initialized at every cycle boundary). `run_command` calls it for
// scene.kind = "cell".
#include "shearcell/core/engine.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/io/run_output.hpp"

#include <string>
#include <vector>

namespace shearcell {

// Time-series columns of a cell run, and their units.
[[nodiscard]] const std::vector<std::pair<std::string, std::string>>& cell_columns();

// Checks what a cell run needs beyond the key ranges (InputError naming the
// key); returns the engine settings with the cell's dt.
[[nodiscard]] EngineSettings check_cell_config(const Config& cfg);

// Runs the protocol, writing rows and the final frame to `out` (not finished).
// Prints one line per phase on stdout.
void run_cell(const Config& cfg, RunOutput& out);

}  // namespace shearcell
