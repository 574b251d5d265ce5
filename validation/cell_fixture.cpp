#include "cell_fixture.hpp"

#include "shearcell/cell/geometry.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/run_output.hpp"
#include "shearcell/protocol/cell_run.hpp"

#include <algorithm>
#include <chrono>
#include <fmt/format.h>
#include <numbers>

namespace shearcell::validation {

Config cell_config(double edge, double amplitude, double omega, std::int64_t steps_per_cycle, std::uint64_t seed) {
    Config cfg;
    cfg.scene.kind = SceneKind::cell;
    CellSceneConfig& c = cfg.scene.cell;
    c.edge = edge;
    c.amplitude = amplitude;
    c.omega = omega;
    c.steps_per_cycle = steps_per_cycle;
    c.seed = seed;
    c.cycles = 0;
    c.frame_every = 0;
    c.checkpoint_every = 1;
    cfg.analysis.enabled = false;
    cfg.source = "validation";
    return cfg;
}

CompressedCell compressed_cell(Config cfg, const std::filesystem::path& work) {
    cfg.scene.cell.phases = {{PhaseKind::deposit, -1}, {PhaseKind::cut, -1}, {PhaseKind::compress, -1}};
    cfg.scene.cell.checkpoint_every = 1;
    std::filesystem::remove_all(work);
    RunOutputInfo info;
    info.resolved_config = to_toml(cfg);
    for (const auto& [name, unit] : cell_columns(cfg)) {
        info.columns.push_back(name);
        info.units.push_back(unit);
    }
    {
        RunOutput out(work, info, true);
        (void)run_cell(cfg, out);
        (void)out.finish("completed");
    }
    const h5::File f(checkpoint_path(work), h5::File::Mode::read_only);
    return {cfg, read_checkpoint(f.root())};
}

Eigen::Matrix3Xd CellSim::positions_by_id() const {
    const Grains& g = engine->grains();
    Eigen::Matrix3Xd x(3, g.cols());
    for (Eigen::Index i = 0; i < g.cols(); ++i) x.col(g.id[static_cast<std::size_t>(i)]) = g.x.col(i) + g.image.col(i).cast<double>().cwiseProduct(engine->box().length());
    return x;
}

CellSim shear_from(const CompressedCell& c, const CellSimOptions& opt) {
    const Config& cfg = c.cfg;
    const CellSceneConfig& cc = cfg.scene.cell;
    Material mat = cfg.material;
    mat.stiffness *= opt.stiffness_factor;
    const double d = mat.diameter;
    const CellGeometry geo = CellGeometry::make(cc.edge * d, d, cc.wall_thickness * d);
    const CellKinematics kin = CellKinematics::from_cut(geo, c.state.cut.wall, c.state.cut.grains.x);
    CellSim sim;
    sim.drive = std::make_shared<CellDrive>(c.state.cut, kin, ShearDrive{}, LinearSpring{mat.stiffness, d});
    sim.drive->set_backstops(cc.backstops);
    sim.drive->set_shear(ShearDrive{cc.amplitude, cc.omega}, 0.0);
    // The load held at P L^2 from t = 0 (compress is over).
    const LoadRamp load{c.state.load.to, c.state.load.to, 0.0, 1.0};
    WallSettings ws;
    const double n_bottom = static_cast<double>(count_walls(c.state.cut.wall)[static_cast<std::size_t>(WallId::bottom)]);
    ws.law = cc.wall_law;
    ws.b_w = n_bottom * cfg.material.drag;
    ws.m_b = n_bottom * mat.mass;
    ws.rtol = opt.wall_rtol > 0.0 ? opt.wall_rtol : cc.wall_rtol;
    ws.atol_s = cc.wall_atol_s;
    ws.atol_v = cc.wall_atol_v;
    ws.s_min = kin.s0() - 0.5 * geo.ly();
    ws.s_max = kin.s0() + 0.5 * geo.ly();
    sim.drive->set_load(make_wall_integrator(opt.wall_method, ws, 0.0, c.state.wall), BottomLoad{load, c.state.wall_weight});

    Scene scene;
    scene.grains = c.state.grains;
    scene.box = geo.box();
    scene.material = mat;
    if (!opt.drag) scene.material.drag = 0.0;
    scene.gravity = c.state.engine.gravity;
    scene.fluid = cfg.forces.fluid;
    scene.fluid.y_ref = kin.affine_reference_height();
    const double dt = opt.dt > 0.0 ? opt.dt : 2.0 * std::numbers::pi / cc.omega / static_cast<double>(cc.steps_per_cycle);
    EngineSettings es{dt, cfg.neighbor.skin * d, cfg.guard.hard_overlap, cfg.guard.energy_growth, opt.drag_scheme};
    sim.engine = std::make_unique<Engine>(std::move(scene), es, sim.drive);
    return sim;
}

std::vector<std::int64_t> free_ids(const CellSim& sim) {
    const Grains& g = sim.engine->grains();
    std::vector<std::int64_t> ids;
    for (std::size_t i = 0; i < g.id.size(); ++i)
        if (g.role[i] == Role::free) ids.push_back(g.id[i]);
    std::sort(ids.begin(), ids.end());
    return ids;
}

double run_timed(CellSim& sim, std::int64_t steps) {
    const auto t0 = std::chrono::steady_clock::now();
    sim.engine->run(steps);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace shearcell::validation
