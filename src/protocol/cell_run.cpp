#include "shearcell/protocol/cell_run.hpp"

#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/geometry.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/scene_setup.hpp"
#include "shearcell/protocol/deposit.hpp"

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

namespace shearcell {

const std::vector<std::pair<std::string, std::string>>& cell_columns() {
    static const std::vector<std::pair<std::string, std::string>> c{
        {"cycle", "1"},          {"time", "s"},           {"phi", "1"},
        {"s", "m"},              {"s_dot", "m/s"},        {"bottom_force", "N"},
        {"kinetic", "J"},        {"spring", "J"},         {"gravity", "J"},
        {"work_driven", "J"},    {"drag_dissipated", "J"}, {"ledger_residual", "J"},
        {"max_overlap", "d"},    {"mean_overlap", "d"},   {"rebuilds", "1"},
        {"wall_steps", "1"},     {"wall_rhs_evals", "1"}, {"grain_steps_per_s", "1/s"},
    };
    return c;
}

namespace {

// The cell's own time step: one cycle over steps_per_cycle, so cycle ends are
// exact step indices.
double cell_dt(const CellSceneConfig& c) { return 2.0 * std::numbers::pi / c.omega / static_cast<double>(c.steps_per_cycle); }

// phi of the occupied region: the free grains' volume over the interior between
// the bottom's and the top's inner faces (a parallelogram of width L, depth L).
double occupied_fraction(const Engine& e, const CellGeometry& geo, const CellKinematics& kin, const CellState& q) {
    const double d = e.scene().material.diameter;
    const double bottom_inner = geo.t + q.s * std::cos(q.theta) - kin.s0();
    const double height = geo.hinge_height() - bottom_inner;
    const double grains = static_cast<double>(e.grains().count(Role::free)) * std::numbers::pi * d * d * d / 6.0;
    return grains / (geo.L * geo.L * height);
}

}  // namespace

EngineSettings check_cell_config(const Config& cfg) {
    if (!(cfg.forces.gravity > 0.0))
        throw InputError(fmt::format("{}: scene.kind = \"cell\" needs forces.gravity > 0 to pour the packing",
                                     cfg.source.string()));
    if (cfg.forces.fluid.model == FluidModel::affine)
        throw InputError(fmt::format("{}: forces.fluid.model = \"affine\" is not yet coupled to the shear cell's "
                                     "kinematics; use \"still\"", cfg.source.string()));
    Config with_dt = cfg;
    with_dt.time.dt = cell_dt(cfg.scene.cell);
    (void)CellGeometry::make(cfg.scene.cell.edge * cfg.material.diameter, cfg.material.diameter,
                             cfg.scene.cell.wall_thickness * cfg.material.diameter);
    return engine_settings(with_dt);  // refuses an impossible dt
}

void run_cell(const Config& cfg, RunOutput& out) {
    const CellSceneConfig& cc = cfg.scene.cell;
    const Material& mat = cfg.material;
    const double d = mat.diameter, g = cfg.forces.gravity;
    const EngineSettings es = check_cell_config(cfg);
    const CellGeometry geo = CellGeometry::make(cc.edge * d, d, cc.wall_thickness * d);

    // 1. deposit: enough grains that the settled packing (phi ~ 0.6) overfills the cell.
    DepositSettings ds;
    ds.width = geo.lx();
    ds.depth = geo.lz();
    ds.seed = cc.seed;
    ds.settle_fraction = cc.settle;
    ds.grains = static_cast<std::size_t>(
        std::ceil(1.15 * 0.62 * geo.lx() * geo.ly() * geo.lz() / (std::numbers::pi * d * d * d / 6.0)));
    const auto t0 = std::chrono::steady_clock::now();
    const DepositResult dep = deposit(mat, g, es, ds);
    fmt::print("deposit: {} grains settled in {} steps, top at {:.3f} d\n", ds.grains, dep.steps, dep.top / d);
    if (dep.top < geo.ly())
        throw BlowUpError(fmt::format("deposit: the packing's top ({:.3f} d) is below the cell's height ({:.3f} d)",
                                      dep.top / d, geo.ly() / d));

    // 2. cut
    const CutCell cut = cut_cell(dep.grains, geo, Eigen::Vector3d::Zero());
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    const auto counts = count_walls(cut.wall);
    const double n_bottom = static_cast<double>(counts[static_cast<std::size_t>(WallId::bottom)]);
    fmt::print("cut: L = {} d, {} grains: {} free, walls left {} right {} bottom {} top {}\n", cc.edge,
               cut.grains.size(), counts[0], counts[1], counts[2], counts[3], counts[4]);

    auto drive = std::make_shared<CellDrive>(cut, kin, ShearDrive{}, LinearSpring{mat.stiffness, d});
    Scene scene;
    scene.grains = cut.grains;
    scene.box = geo.box();
    scene.material = mat;
    scene.gravity = g;
    scene.fluid = cfg.forces.fluid;
    scene.description = fmt::format("shear cell L = {} d", cc.edge);
    Engine engine(std::move(scene), es, drive);

    // 3. compress: what the bottom carries with the wall held, then the ramp.
    const double g_cell = cc.gravity_after_deposit ? g : 0.0;
    if (!cc.gravity_after_deposit) engine.set_gravity(0.0);
    engine.step();
    const double weight_b = n_bottom * mat.mass * g_cell, load = cc.pressure * geo.loaded_area();
    const double carried = -drive->bottom_contact_force() + weight_b;
    WallSettings ws;
    ws.law = cc.wall_law;
    ws.b_w = n_bottom * mat.drag;
    ws.m_b = n_bottom * mat.mass;
    ws.rtol = cc.wall_rtol;
    ws.s_min = kin.s0() - 0.5 * geo.ly();  // the wall may not leave the cell
    ws.s_max = kin.s0() + 0.5 * geo.ly();
    const double t_ramp0 = engine.time(), ramp = cc.ramp * mat.mass / mat.drag;
    drive->set_load(make_wall_integrator(cc.wall_method, ws, engine.time(), {kin.s0(), 0.0}),
                    BottomLoad{[=](double t) { return carried + (load - carried) * std::min((t - t_ramp0) / ramp, 1.0); },
                               weight_b});
    const double n_free = static_cast<double>(engine.grains().count(Role::free));
    const double ke_tol = cc.settle * mat.mass * g * d;  // the deposit's g sets the scale even at g = 0
    // Step until at rest: kinetic energy per grain below the tolerance and the
    // bottom wall in force balance (|Q| < 1e-3 P L^2), after `not_before` (s).
    auto settle = [&](const char* phase, double not_before) {
        const std::int64_t limit = engine.step_index() + 200 * cc.steps_per_cycle;
        while (true) {
            engine.run(std::max<std::int64_t>(cc.steps_per_cycle / 100, 10));
            const double residual = std::abs(drive->bottom_contact_force() + load - weight_b) / load;
            if (engine.time() > not_before && engine.ledger().kinetic / n_free < ke_tol && residual < 1e-3) return;
            if (engine.step_index() > limit)
                throw BlowUpError(fmt::format("{}: not at rest after {} steps: kinetic energy per grain {:.3g} J, "
                                              "|Q|/(P L^2) = {:.3g}", phase, engine.step_index(),
                                              engine.ledger().kinetic / n_free, residual));
        }
    };
    settle("compress", t_ramp0 + ramp);
    fmt::print("compress: at rest at step {}: wall carries {:.6g} N of P L^2 - m_b g = {:.6g} N\n",
               engine.step_index(), -drive->bottom_contact_force(), load - weight_b);

    // 4. shear: one row per cycle, CVODE re-initialized at each cycle boundary.
    drive->set_shear(ShearDrive{cc.amplitude, cc.omega}, engine.time());
    drive->reinit_wall(engine.time());
    auto row = [&](double cycle, double rate) {
        const CellState q = drive->state(engine.time());
        const EnergyLedger& L = engine.ledger();
        const WallStats ws_now = drive->wall()->stats();
        out.append_row({cycle, engine.time(), occupied_fraction(engine, geo, kin, q), q.s, q.s_dot,
                        drive->bottom_contact_force(), L.kinetic, L.spring, L.gravity, L.work_driven,
                        L.drag_dissipated, L.residual(), engine.contacts().max_overlap,
                        engine.contacts().mean_overlap(), static_cast<double>(engine.neighbors().builds()),
                        static_cast<double>(ws_now.steps), static_cast<double>(ws_now.rhs_evals), rate});
    };
    auto frame = [&](const std::string& name) {
        Grains copy = engine.grains();
        wrap_positions(copy, engine.box());
        out.write_frame(name, copy, engine.box(), engine.step_index(), engine.time());
    };
    row(0.0, 0.0);
    if (cc.frame_every > 0) frame("cycle_0");
    for (std::int64_t c = 1; c <= cc.cycles; ++c) {
        const auto tc = std::chrono::steady_clock::now();
        engine.run(cc.steps_per_cycle);
        drive->reinit_wall(engine.time());
        if (cc.relax_each_cycle) {
            // theta(T) = 0: hold the walls there (shear paused, load on) until at
            // rest, then start the next cycle's theta(t) afresh.
            drive->set_shear(ShearDrive{0.0, cc.omega}, engine.time());
            settle("relax", engine.time());
            drive->set_shear(ShearDrive{cc.amplitude, cc.omega}, engine.time());
            drive->reinit_wall(engine.time());
        }
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - tc).count();
        const double rate = static_cast<double>(engine.grains().size() * static_cast<std::size_t>(cc.steps_per_cycle)) / secs;
        row(static_cast<double>(c), rate);
        if (cc.frame_every > 0 && c % cc.frame_every == 0) frame(fmt::format("cycle_{}", c));
        fmt::print("cycle {}: {:.2f} s, phi = {:.4f}, s = {:.6g} m\n", c, secs,
                   occupied_fraction(engine, geo, kin, drive->state(engine.time())), drive->state(engine.time()).s);
    }
    frame("final");
    fmt::print("cell run: {:.1f} s in all\n",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

}  // namespace shearcell
