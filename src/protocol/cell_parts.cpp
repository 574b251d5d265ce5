// The shear cell's building blocks (cell_parts.hpp): its geometry, how many
// grains the pour needs, what a cell run refuses before it starts, and the
// drive, scene, wall and rest criterion a run and the harness are built from.
#include "shearcell/protocol/cell_parts.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/scene_setup.hpp"

#include <cmath>
#include <utility>
#include <fmt/format.h>
#include <numbers>

namespace shearcell {

namespace {

// The cell's own time step: one cycle over steps_per_cycle, so cycle ends are
// exact step indices.
double cell_dt(const CellSceneConfig& c) { return 2.0 * std::numbers::pi / c.omega / static_cast<double>(c.steps_per_cycle); }

}  // namespace

CellGeometry cell_geometry(const Config& cfg) {
    const CellSceneConfig& c = cfg.scene.cell;
    const double d = cfg.material.diameter;
    return CellGeometry::make(c.edge * d, d, c.wall_thickness * d, c.corner_height * d);
}

std::size_t deposit_grains(const CellGeometry& geo, double margin) {
    const double d = geo.d;
    return static_cast<std::size_t>(std::ceil(1.15 * 0.62 * (geo.lx() + 2.0 * margin) * (geo.ly() + 2.0 * margin) *
                                              geo.lz() / (std::numbers::pi * d * d * d / 6.0)));
}

std::int64_t shear_cycles(const CellSceneConfig& c, std::size_t phase) {
    const CellPhase& p = c.phases[phase];
    if (p.kind != PhaseKind::shear) return 0;
    return p.cycles < 0 ? c.cycles : p.cycles;
}

void check_checkpoint_timeline(const CellSceneConfig& c, const CellCheckpoint& ck) {
    const auto phases = static_cast<std::int64_t>(c.phases.size());
    if (ck.phase < 3 || ck.phase > phases)
        throw InputError(fmt::format("checkpoint: phase {} is outside this run's phases 3 .. {}", ck.phase, phases));
    std::int64_t cycles_before = 0;
    for (std::int64_t p = 3; p < ck.phase; ++p) cycles_before += shear_cycles(c, static_cast<std::size_t>(p));
    const std::int64_t in_phase = ck.phase < phases ? shear_cycles(c, static_cast<std::size_t>(ck.phase)) : 0;
    if (ck.phase_cycles < 0 || ck.phase_cycles > in_phase)
        throw InputError(fmt::format("checkpoint: {} cycles done in phase {}, which has {}", ck.phase_cycles,
                                     ck.phase, in_phase));
    if (ck.cycle != cycles_before + ck.phase_cycles)
        throw InputError(fmt::format("checkpoint: cycle {} does not match phase {} after {} of its cycles (cycle "
                                     "{} expected)",
                                     ck.cycle, ck.phase, ck.phase_cycles, cycles_before + ck.phase_cycles));
}

EngineSettings check_cell_config(const Config& cfg) {
    if (!(cfg.forces.gravity > 0.0))
        throw InputError(fmt::format("{}: scene.kind = \"cell\" needs forces.gravity > 0 to pour the packing",
                                     cfg.source.string()));
    if (!(cfg.material.drag > 0.0))
        throw InputError(fmt::format(
            "{}: scene.kind = \"cell\" needs material.drag > 0 (it is {:g} kg/s): contacts have no damping, so drag "
            "alone brings the pour and the compress to rest, the load ramps over drag times m/b, and the "
            "overdamped bottom wall's friction is N_b b; b = 0 runs in a periodic box (scene.kind = \"box\")",
            cfg.source.string(), cfg.material.drag));
    if (cfg.forces.fluid.model == FluidModel::affine && (cfg.forces.fluid.shear_rate != 0.0 || cfg.forces.fluid.y_ref != 0.0))
        throw InputError(fmt::format("{}: forces.fluid.shear_rate and forces.fluid.y_ref are set by the shear cell "
                                     "(theta_dot / cos^2 theta, at rest at the hinge height); leave them at 0",
                                     cfg.source.string()));
    if (cfg.integrator.method == IntegratorMethod::cvode_bdf && cfg.scene.cell.wall_method != WallMethod::cvode_bdf)
        throw InputError(fmt::format("{}: scene.cell.wall_method = \"{}\" has no meaning with integrator.method = "
                                     "\"cvode-bdf\": the bottom wall is then a state of the whole implicit system; "
                                     "leave it at \"cvode-bdf\"",
                                     cfg.source.string(), to_string(cfg.scene.cell.wall_method)));
    if (cfg.integrator.method == IntegratorMethod::cvode_bdf && cfg.scene.cell.error_check_every > 0)
        throw InputError(fmt::format("{}: scene.cell.error_check_every needs integrator.method = \"verlet\": "
                                     "cvode-bdf chooses its own steps within time.dt, to its tolerances",
                                     cfg.source.string()));
    if (cfg.time.dt.automatic) (void)engine_settings(cfg);  // refuses it for a cell, saying why
    Config with_dt = cfg;
    with_dt.time.dt = cell_dt(cfg.scene.cell);
    (void)cell_geometry(cfg);
    return engine_settings(with_dt);  // refuses an impossible dt
}

std::shared_ptr<CellDrive> make_cell_drive(const Config& cfg, const CutCell& cut, const CellKinematics& kin,
                                           const Material& mat) {
    auto drive = std::make_shared<CellDrive>(cut, kin, ShearDrive{}, make_contact_model(mat));
    drive->set_backstops(cfg.scene.cell.backstops);
    drive->set_fixed_corners(cfg.scene.cell.corners == CornerMode::fixed);
    drive->set_affine_fluid(cfg.forces.fluid.model == FluidModel::affine);
    return drive;
}

Scene cell_scene(const Config& cfg, const CellGeometry& geo, const CellKinematics& kin, Grains grains) {
    Scene scene;
    scene.grains = std::move(grains);
    scene.box = geo.box();
    scene.material = cfg.material;
    scene.gravity = cfg.forces.gravity;
    scene.fluid = cfg.forces.fluid;
    scene.fluid.y_ref = kin.affine_reference_height();
    scene.description = fmt::format("shear cell L = {} d", cfg.scene.cell.edge);
    return scene;
}

WallSettings cell_wall_settings(const Config& cfg, const CutCell& cut, const CellKinematics& kin) {
    const CellSceneConfig& cc = cfg.scene.cell;
    const double n_bottom = static_cast<double>(count_walls(cut.wall)[static_cast<std::size_t>(WallId::bottom)]);
    WallSettings ws;
    ws.law = cc.wall_law;
    ws.b_w = n_bottom * cfg.material.drag;
    ws.m_b = n_bottom * cfg.material.mass;
    ws.rtol = cc.wall_rtol;
    ws.atol_s = cc.wall_atol_s;
    ws.atol_v = cc.wall_atol_v;
    ws.s_min = kin.s0() - 0.5 * kin.geometry().ly();
    ws.s_max = kin.s0() + 0.5 * kin.geometry().ly();
    return ws;
}

std::unique_ptr<BottomWall> make_cell_wall(IntegratorMethod grains, WallMethod wall, const WallSettings& ws,
                                               double t, WallState state) {
    if (grains == IntegratorMethod::cvode_bdf) return make_coupled_wall(ws, t, state);
    return make_wall_integrator(wall, ws, t, state);
}

double occupied_height(const CellGeometry& geo, const CellKinematics& kin, const CellState& q) {
    const double bottom_inner = geo.t + q.s * std::cos(q.theta) - kin.s0();
    return geo.top_inner() - bottom_inner;
}

double occupied_fraction(const Engine& e, const CellGeometry& geo, const CellKinematics& kin, const CellState& q) {
    const double d = e.scene().material.diameter;
    const double grains = static_cast<double>(e.grains().count(Role::free)) * std::numbers::pi * d * d * d / 6.0;
    return grains / (geo.L * geo.L * occupied_height(geo, kin, q));
}

RestCriterion RestCriterion::of(const Config& cfg) {
    const Material& mat = cfg.material;
    const double ke_tol = cfg.scene.cell.settle * mat.mass * cfg.forces.gravity * mat.diameter;
    return {ke_tol, std::sqrt(2.0 * ke_tol / mat.mass)};
}

double load_residual(const CellDrive& drive, double load, double weight, double t) {
    return std::abs(drive.bottom_contact_force() + (load - weight) * std::cos(drive.state(t).theta)) / load;
}

}  // namespace shearcell
