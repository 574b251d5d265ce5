#pragma once
// Checkpoints of a shear-cell run (notes/output-format.md, "Checkpoints").
//
// A checkpoint is DIR/checkpoint.h5: a copy of the run file as it stands (the
// time series and frames so far) plus a /checkpoint group with everything the
// next step depends on. It is written only at a cycle or phase boundary, right
// after Engine::rebuild_now() and with the wall's CVODE just re-initialized, so
// the state is the grains (in list order), the engine's counters and ledger,
// the cut (wall grains' reference positions), the drive (shear, wall s, load
// ramp) and where the timeline stands. A run resumed from it repeats the
// uninterrupted run bit for bit.
//
// Writing goes through checkpoint.h5.tmp (fsync'ed) and renames: the previous
// checkpoint.h5 becomes checkpoint.prev.h5 first, so a kill at any moment
// leaves at least one complete checkpoint, and a damaged newest one falls back
// to the previous.
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/overlap_monitor.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/wall/wall_integrator.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace shearcell {

struct CellCheckpoint {
    // The timeline: continue phase `phase` (an index into scene.cell.phases)
    // with `phase_cycles` of its cycles done; `cycle` counts the run's cycles.
    std::int64_t phase = 0;
    std::int64_t phase_cycles = 0;
    std::int64_t cycle = 0;
    std::int64_t rows = 0;   // time-series rows written before it (a consistency check)
    // Grain steps per shear cycle at the checkpoint: scene.cell.steps_per_cycle,
    // or with time.dt = "auto" the phase's choice (0 in a checkpoint of format 2 or 3).
    std::int64_t steps_per_cycle = 0;

    Grains grains;           // the engine's grains, in list order
    EngineState engine;
    CutCell cut;             // the cell as cut (reference positions, wall ids)

    ShearDrive shear;
    double shear_start = 0.0;  // s
    WallState wall;            // bottom wall s (m), ds/dt (m/s)
    double wall_time = 0.0;    // s
    WallStats wall_stats;
    LoadRamp load;
    double wall_weight = 0.0;  // N, m_b g
    std::vector<std::int64_t> backstop_touched;  // ids of grains that touched a backstop so far
    OverlapMonitor::Window overlaps;             // the overlap monitor's window since the last row
};

// Writes `c` as the group /checkpoint of `root` (which must not have one).
// The attribute `complete` = 1 is written last.
void write_checkpoint(const h5::Group& root, const CellCheckpoint& c);

// Reads /checkpoint of `root`. Throws InputError naming the file when it is
// missing, incomplete or inconsistent (array sizes, ids).
[[nodiscard]] CellCheckpoint read_checkpoint(const h5::Group& root);

// DIR/checkpoint.h5, or DIR/checkpoint.prev.h5 when the newest is missing or
// unreadable; `rejected` lists why a newer file was passed over. Throws
// InputError when neither holds a complete checkpoint.
struct FoundCheckpoint {
    std::filesystem::path path;
    std::vector<std::string> rejected;
};
[[nodiscard]] FoundCheckpoint find_checkpoint(const std::filesystem::path& dir);

[[nodiscard]] std::filesystem::path checkpoint_path(const std::filesystem::path& dir);       // DIR/checkpoint.h5
[[nodiscard]] std::filesystem::path checkpoint_prev_path(const std::filesystem::path& dir);  // DIR/checkpoint.prev.h5
// Whether DIR has a checkpoint file at all (complete or not: find_checkpoint says).
[[nodiscard]] bool has_checkpoint(const std::filesystem::path& dir);

}  // namespace shearcell
