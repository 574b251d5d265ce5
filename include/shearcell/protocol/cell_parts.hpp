#pragma once
// The shear cell's building blocks: what CellRun (cell_run.cpp) builds a run
// from, public so that the validation harness (validation/cell_fixture.cpp)
// builds its cells from the same parts and cannot drift from the protocol.
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/geometry.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/io/scene_setup.hpp"
#include "shearcell/protocol/cell_columns.hpp"
#include "shearcell/wall/wall_integrator.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace shearcell {

// Grains poured for a cell: 1.15 x 0.62 of the container's volume up to the
// cell's top plus `margin` (m) above, with the container `margin` wider on
// each side and the cell `margin` above its floor, so the settled packing
// (phi ~ 0.6) overfills the cell and the margin above it.
[[nodiscard]] std::size_t deposit_grains(const CellGeometry& geo, double margin);

// The cell's geometry from the config (edge, wall thickness, corner blocks).
[[nodiscard]] CellGeometry cell_geometry(const Config& cfg);

// Checks what a cell run needs beyond the key ranges (InputError naming the
// key); returns the engine settings with the cell's dt.
[[nodiscard]] EngineSettings check_cell_config(const Config& cfg);

// The shear cycles of scene.cell.phases[phase] (scene.cell.cycles for a bare
// "shear"; 0 for a phase that is not shear).
[[nodiscard]] std::int64_t shear_cycles(const CellSceneConfig& c, std::size_t phase);

// Refuses (InputError, naming the field) a checkpoint that does not fit the
// run's timeline: its phase, the cycles done in it, and its cycle count.
struct CellCheckpoint;
void check_checkpoint_timeline(const CellSceneConfig& c, const CellCheckpoint& ck);

// The cut cell's drive with scene.cell's backstops and corners and the fluid
// model, for grains of `mat` (its contact law); no shear and no load yet.
[[nodiscard]] std::shared_ptr<CellDrive> make_cell_drive(const Config& cfg, const CutCell& cut,
                                                         const CellKinematics& kin, const Material& mat);

// The scene of a cell run: `grains` in the cell's box, the config's material,
// gravity and fluid, the affine fluid at rest at the walls' reference height
// (its rate follows the walls, CellDrive).
[[nodiscard]] Scene cell_scene(const Config& cfg, const CellGeometry& geo, const CellKinematics& kin, Grains grains);

// The bottom wall's load law (scene.cell.wall_*): the friction N_b b and mass
// N_b m of its N_b grains, the tolerances, and s within half the box height of
// s0 (the wall may not leave the cell).
[[nodiscard]] WallSettings cell_wall_settings(const Config& cfg, const CutCell& cut, const CellKinematics& kin);

// The bottom wall's integrator: its own (`wall`, scene.cell.wall_method), or,
// when the grains run on cvode-bdf, a wall whose s is a state of the grains'
// implicit system (GrainSystem), integrated with them.
[[nodiscard]] std::unique_ptr<BottomWall> make_cell_wall(IntegratorMethod grains, WallMethod wall,
                                                             const WallSettings& ws, double t, WallState state);

// The height between the bottom's and the top's inner faces (m), and phi of the
// free grains in that region (a parallelogram of width L, depth L): the
// time series' phi_occupied.
[[nodiscard]] double occupied_height(const CellGeometry& geo, const CellKinematics& kin, const CellState& q);
[[nodiscard]] double occupied_fraction(const Engine& e, const CellGeometry& geo, const CellKinematics& kin,
                                       const CellState& q);

// At rest, the end of compress and relax (and of the harness's quasistatic
// steps): kinetic energy per free grain below scene.cell.settle x m g d (the
// deposit's g sets the scale even at g = 0), the bottom wall no faster than a
// grain with that energy, and the wall in force balance along n,
// |Q_c + (P L^2 - m_b g) cos theta| < 1e-3 P L^2.
struct RestCriterion {
    double ke_tol;                // J per free grain
    double v_tol;                 // m/s
    double residual_tol = 1e-3;   // of P L^2

    [[nodiscard]] static RestCriterion of(const Config& cfg);
    [[nodiscard]] bool holds(double kinetic_per_grain, double s_dot, double residual) const {
        return kinetic_per_grain < ke_tol && std::abs(s_dot) < v_tol && residual < residual_tol;
    }
};

// The wall's force residual |Q_c + (load - weight) cos theta| / load at t.
[[nodiscard]] double load_residual(const CellDrive& drive, double load, double weight, double t);

// The discretization error at a cycle's start (scene.cell.error_check_every):
// copies of the state, each with its own drive and a fresh wall as at every
// cycle's start (so the copy at dt repeats the run's own steps), stepped over
// error_check_horizon binary collision times t_c (the timestep study's horizon
// is 8.6 t_c, short of the chaotic divergence: an e-folding time of about 7
// t_c) at dt, dt/2 and dt/4. The run itself is not touched.
inline constexpr double error_check_horizon = 10.0;  // t_c
struct CellCopySource {
    const Config& cfg;
    const CutCell& cut;
    const CellKinematics& kin;
    const CellGeometry& geo;
    const CellDrive& drive;
    const Engine& engine;
    const EngineSettings& es;
    LoadRamp ramp;
    double weight;  // N, m_b g
};
[[nodiscard]] ErrorCheck check_discretization(const CellCopySource& src, double cycle);

// time.dt = "auto" in a cell: the step for time.error_target from `engine`'s
// contact network now (io/scene_setup.hpp auto_dt_now), rounded down to a
// whole number of steps per cycle (cycle ends stay exact step indices), with
// the predicted error and omega dt at that step.
struct CellAutoDt {
    AutoDtChoice auto_dt;
    std::int64_t steps_per_cycle = 0;
};
[[nodiscard]] CellAutoDt cell_auto_dt(const Config& cfg, const Engine& engine);

// The containment guard's list of escaped grains into root's /cell/escaped
// (notes/output-format.md), at `cycle` (fractional) and `step`.
void write_escapes(const h5::Group& root, const ContainmentError& e, double cycle, std::int64_t step);

}  // namespace shearcell
