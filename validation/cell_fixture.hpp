#pragma once
// Shear-cell scenes for the studies. `compressed_cell` runs the protocol
// (deposit, cut, compress) once and keeps its checkpoint; `CellSim` starts an
// engine from that state at t = 0 with any time step, stiffness or wall
// method, the load held at P L^2 and theta = A sin(omega t) from t = 0, so runs
// that differ only in dt start from the same grains.
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/config.hpp"

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace shearcell::validation {

// A cell config for the studies: L = `edge` d, the paper's material, P, g and
// dt (45600 steps per cycle of omega = pi: at omega = 10 pi, 4560 steps), seed.
[[nodiscard]] Config cell_config(double edge, double amplitude, double omega, std::int64_t steps_per_cycle,
                                 std::uint64_t seed);

struct CompressedCell {
    Config cfg;
    CellCheckpoint state;  // at the end of compress
};
// Runs deposit, cut, compress of `cfg` in `work` (its output is kept there).
[[nodiscard]] CompressedCell compressed_cell(Config cfg, const std::filesystem::path& work);

struct CellSimOptions {
    double dt = 0.0;                     // s (0: the config's cell dt)
    double stiffness_factor = 1.0;       // k = factor x the config's
    WallMethod wall_method = WallMethod::cvode_bdf;
    double wall_rtol = 0.0;              // 0: the config's
    bool drag = true;                    // false: b = 0 for the grains (the wall keeps N_b b)
    DragScheme drag_scheme = DragScheme::trapezoidal;
};

struct CellSim {
    std::shared_ptr<CellDrive> drive;
    std::unique_ptr<Engine> engine;
    // Free grains' positions by id, m (3 x N; wall columns hold the walls').
    [[nodiscard]] Eigen::Matrix3Xd positions_by_id() const;
};
[[nodiscard]] CellSim shear_from(const CompressedCell& c, const CellSimOptions& opt);

// Ids of the free grains of a sim, ascending (columns of positions_by_id()).
[[nodiscard]] std::vector<std::int64_t> free_ids(const CellSim& sim);
// Steps the engine `steps` times and returns the wall-clock time spent, s
// (std::chrono::steady_clock around the stepping only).
double run_timed(CellSim& sim, std::int64_t steps);

}  // namespace shearcell::validation
