#pragma once
// The time-series columns of a cell run (notes/output-format.md, "The time
// series of a shear-cell run"): one named table (core/observables.hpp) of what
// a row reads from a CellRowSample, the analysis columns only with
// analysis.enabled.
#include "shearcell/analysis/frame_analysis.hpp"
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/observables.hpp"
#include "shearcell/core/overlap_monitor.hpp"
#include "shearcell/io/config.hpp"

#include <cstddef>
#include <vector>

namespace shearcell {

// The last error check of a cell run (scene.cell.error_check_every): the
// state at a cycle's start stepped over 10 binary collision times at dt, dt/2
// and dt/4.
struct ErrorCheck {
    double cycle = 0.0;   // the cycle whose start was checked (0: none yet)
    double dx = 0.0;      // d: max over free grains of |x(dt) - x(dt/2)| x 4/3, the error of x(dt) (Richardson)
    double dx_rms = 0.0;  // d: the rms over free grains of the same
    double dphi = 0.0;    // the same for phi_occupied
    double order = 0.0;   // log2 of rms|x(dt) - x(dt/2)| / rms|x(dt/2) - x(dt/4)|: 2 in the asymptotic range
};

// What one cell-run row is read from, at a cycle or phase end (or a failure).
struct CellRowSample {
    const Engine& engine;
    const CellDrive& drive;
    CellState q;                                      // the walls at the row's time
    double cycle;                                     // cycles completed (fractional in a failed run's last row)
    double phi_occupied;                              // protocol/cell_parts.hpp occupied_fraction
    const OverlapMonitor::Window& overlaps;           // since the previous row
    WallStats wall;                                   // zero before compress's load
    std::size_t free_inside;                          // free grains within the walls' outer faces
    const std::vector<analysis::SummaryValue>* analysis;  // analysis::summary of the row's state; null without analysis
    double grain_steps_per_s;                         // 1/s, throughput of the last cycle
    // The ledger's residual and drag dissipation at the previous row (0 for the
    // first: the ledger starts at the cut cell), J.
    double residual_before = 0.0, drag_before = 0.0;
    ErrorCheck error_check{};                         // the last one (columns only with scene.cell.error_check_every)
};

using CellColumn = Observable<CellRowSample>;

[[nodiscard]] std::vector<CellColumn> cell_columns(const Config& cfg);

}  // namespace shearcell
