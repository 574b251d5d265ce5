#pragma once
// The shear-cell protocol of the paper as a timeline on one clock
// (scene.cell.phases): deposit (pour and settle), cut (the cell and its random
// walls), compress (ramp the load on the bottom wall from what it carries up to
// P L^2, then wait until at rest), then any sequence of shear (n cycles of
// theta = A sin(omega t)) and relax (walls held at theta = 0, load on, until at
// rest). Phases advance the engine by whole steps, so every cycle ends on an
// exact step index.
//
// Events fire at those step indices, in this order at the end of each cycle:
// re-initialize the wall's CVODE; relax (scene.cell.relax_each_cycle); a
// time-series row (every sample_every cycles); a frame (every frame_every); a
// checkpoint (every checkpoint_every); halt (RunControl::halt_after_cycle, at
// a checkpoint). At the end of every phase after the cut: a row and a
// checkpoint. Condition events end compress and relax (at rest: kinetic energy
// per grain and the wall's force residual below tolerance) and stop the run
// (blow-up, containment: BlowUpError).
#include "shearcell/core/engine.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/io/run_output.hpp"
#include "shearcell/protocol/cell_columns.hpp"
#include "shearcell/protocol/cell_parts.hpp"

#include <string>
#include <vector>

namespace shearcell {

struct CellRunControl {
    const CellCheckpoint* resume = nullptr;  // continue from this checkpoint (its rows are in `out`)
    std::int64_t halt_after_cycle = -1;      // stop at the first checkpoint at or after this cycle; -1: never
    bool phases = false;                     // print where each shear cycle's time went (Engine::phase_times)
};

enum class CellRunEnd { completed, halted };

// Runs the timeline, writing rows, frames and checkpoints to `out` (not
// finished). Prints one line per phase and per cycle on stdout.
CellRunEnd run_cell(const Config& cfg, RunOutput& out, const CellRunControl& control = {});

}  // namespace shearcell
