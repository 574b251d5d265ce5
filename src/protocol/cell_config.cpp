// The cell's config-level derived numbers and checks (cell_run.hpp): its
// geometry, how many grains the pour needs, and what a cell run refuses
// before it starts.
#include "shearcell/protocol/cell_run.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/scene_setup.hpp"

#include <cmath>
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
    Config with_dt = cfg;
    with_dt.time.dt = cell_dt(cfg.scene.cell);
    (void)cell_geometry(cfg);
    return engine_settings(with_dt);  // refuses an impossible dt
}

}  // namespace shearcell
