// The shear cell's building blocks (cell_parts.hpp): its geometry, how many
// grains the pour needs, what a cell run refuses before it starts, and the
// drive, scene, wall and rest criterion a run and the harness are built from.
#include "shearcell/protocol/cell_parts.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/scene_setup.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <numeric>
#include <utility>
#include <vector>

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
    // time.dt = "auto": velocity-Verlet only (engine_settings refuses the rest);
    // the pour runs at steps_per_cycle's dt, and CellRun chooses the step of
    // the compress and of each shear phase from the contact network at its start.
    if (cfg.time.dt.automatic) (void)engine_settings(cfg);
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

ErrorCheck check_discretization(const CellCopySource& src, double cycle) {
    const Config& cfg = src.cfg;
    const double t_c = std::numbers::pi / std::sqrt(2.0 * scale_stiffness(cfg.material) / cfg.material.mass);
    const double dt = src.engine.dt();  // the run's step now (time.dt = "auto": the phase's)
    const auto horizon = std::max<std::int64_t>(1, std::llround(error_check_horizon * t_c / dt));
    struct End {
        Eigen::Matrix3Xd x;  // m, in the copy's grain order
        std::vector<std::int64_t> id;
        double phi = 0.0;
    };
    const auto copy_run = [&](int halvings) {
        const std::shared_ptr<CellDrive> drive = make_cell_drive(cfg, src.cut, src.kin, cfg.material);
        drive->set_shear(src.drive.shear(), src.drive.shear_start());
        drive->set_load(make_cell_wall(src.es.method, cfg.scene.cell.wall_method,
                                       cell_wall_settings(cfg, src.cut, src.kin), src.drive.wall()->time(),
                                       src.drive.wall()->state()),
                        BottomLoad{src.ramp, src.weight});
        EngineSettings es = src.es;
        es.dt = std::ldexp(dt, -halvings);  // exact: the copy's clock reads the run's time at its start
        EngineState state = src.engine.state();
        state.step <<= halvings;
        state.step_origin <<= halvings;
        state.dt = es.dt;
        Engine e(cell_scene(cfg, src.geo, src.kin, src.engine.grains()), es, drive, state);
        e.run(horizon << halvings);
        return End{e.grains().x, e.grains().id, occupied_fraction(e, src.geo, src.kin, drive->state(e.time()))};
    };
    const End a = copy_run(0), b = copy_run(1), c = copy_run(2);
    const Grains& g = src.engine.grains();
    const double d = cfg.material.diameter;
    // The copies' grains in one order: by id (a list build may reorder them).
    const auto by_id = [&](const End& e) {
        std::vector<Eigen::Index> at(e.id.size());
        std::iota(at.begin(), at.end(), Eigen::Index{0});
        std::sort(at.begin(), at.end(), [&](Eigen::Index i, Eigen::Index j) { return e.id[i] < e.id[j]; });
        Eigen::Matrix3Xd x(3, static_cast<Eigen::Index>(at.size()));
        for (std::size_t k = 0; k < at.size(); ++k) x.col(static_cast<Eigen::Index>(k)) = e.x.col(at[k]);
        return x;
    };
    const Eigen::Matrix3Xd xa = by_id(a), xb = by_id(b), xc = by_id(c);
    std::vector<std::int64_t> ids = a.id;
    std::sort(ids.begin(), ids.end());
    std::vector<bool> free_by_rank(ids.size(), false);
    for (std::size_t i = 0; i < g.id.size(); ++i)
        if (g.role[i] == Role::free)
            free_by_rank[static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), g.id[i]) - ids.begin())] =
                true;
    // Differences across the periodic axis by the nearest image: a grain
    // near that face may have wrapped in one copy and not in another.
    const Box& box = src.engine.box();
    double ab = 0.0, ab2 = 0.0, bc2 = 0.0;
    for (Eigen::Index k = 0; k < xa.cols(); ++k) {
        if (!free_by_rank[static_cast<std::size_t>(k)]) continue;
        const double e_ab = box.min_image(Eigen::Vector3d(xa.col(k) - xb.col(k))).norm();
        ab = std::max(ab, e_ab);
        ab2 += e_ab * e_ab;
        bc2 += box.min_image(Eigen::Vector3d(xb.col(k) - xc.col(k))).squaredNorm();
    }
    const double n_free = static_cast<double>(std::count(free_by_rank.begin(), free_by_rank.end(), true));
    const double rms_ab = n_free > 0 ? std::sqrt(ab2 / n_free) : 0.0, rms_bc = n_free > 0 ? std::sqrt(bc2 / n_free) : 0.0;
    return {cycle, 4.0 / 3.0 * ab / d, 4.0 / 3.0 * rms_ab / d, 4.0 / 3.0 * std::abs(a.phi - b.phi),
            rms_ab > 0.0 && rms_bc > 0.0 ? std::log2(rms_ab / rms_bc) : 0.0};
}

CellAutoDt cell_auto_dt(const Config& cfg, const Engine& engine) {
    CellAutoDt out{auto_dt_now(cfg, engine), 0};
    const double period = 2.0 * std::numbers::pi / cfg.scene.cell.omega;
    out.steps_per_cycle = std::max<std::int64_t>(10, static_cast<std::int64_t>(std::ceil(period / out.auto_dt.choice.dt)));
    AutoDt& c = out.auto_dt.choice;
    c.dt = period / static_cast<double>(out.steps_per_cycle);  // at most the choice: the error at most the target
    c.predicted_error = predicted_error(out.auto_dt.network, c.dt, out.auto_dt.horizon);
    c.omega_dt = std::max(out.auto_dt.network.omega_max, out.auto_dt.network.omega_0) * c.dt;
    return out;
}

void write_escapes(const h5::Group& root, const ContainmentError& e, double cycle, std::int64_t step) {
    const h5::Group g = (root.exists("cell") ? root.open_group("cell") : root.create_group("cell")).create_group("escaped");
    std::vector<std::int64_t> ids;
    std::vector<double> x;
    for (const ContainmentError::Escape& s : e.escaped()) {
        ids.push_back(s.id);
        x.insert(x.end(), s.x.begin(), s.x.end());
    }
    g.write("id", ids, ids.size(), 1);
    g.write("position", x, ids.size(), 3);
    g.set_attr_of("position", "unit", "m");
    g.set_attr("time", e.time());
    g.set_attr("cycle", cycle);
    g.set_attr("step", step);
}

}  // namespace shearcell
