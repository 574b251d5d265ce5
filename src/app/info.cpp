// `shearcell info CONFIG`: the derived numbers of spec section 1, which tell a
// user at once whether a scene is hard-sphere, quasistatic and overdamped, and
// a warning when dt is too large a fraction of the collision time.
#include "shearcell/app/commands.hpp"

#include "shearcell/core/derived.hpp"
#include "shearcell/core/material.hpp"
#include "shearcell/io/config.hpp"

#include <cmath>
#include <numbers>
#include <fmt/format.h>

namespace shearcell {

namespace {

// What a cell run will cost: grains, steps, memory, file sizes and run time.
// Grain counts follow the deposit's sizing (protocol/cell_run.cpp: 1.15 x 0.62
// of the box's volume in grains); the cut keeps about 0.88 of them (measured:
// 342 of 400 at L = 5 d, 5123 of 5783 at L = 13 d; more at larger L). The run time scales this machine's
// measured engine throughput by 0.75, the ratio of a paper L = 13 cycle (5123
// grains x 45600 steps in 13.1 s, walls and CVODE included) to `bench` on the
// same machine (notes/performance.md).
void print_cell_estimate(const Config& cfg) {
    const CellSceneConfig& c = cfg.scene.cell;
    const double d = cfg.material.diameter, L = c.edge * d;
    const double box = (L + 2.0 * d) * 1.675 * L * L, grain = std::numbers::pi * d * d * d / 6.0;
    const double poured = std::ceil(1.15 * 0.62 * box / grain), cell_grains = 0.88 * poured;
    std::int64_t cycles = 0, relaxes = 0;
    for (const CellPhase& p : c.phases) {
        if (p.kind == PhaseKind::shear) cycles += p.cycles < 0 ? c.cycles : p.cycles;
        if (p.kind == PhaseKind::relax) ++relaxes;
    }
    if (c.relax_each_cycle) relaxes += cycles;
    const double dt = 2.0 * std::numbers::pi / c.omega / static_cast<double>(c.steps_per_cycle);
    const double shear_steps = static_cast<double>(cycles) * static_cast<double>(c.steps_per_cycle);
    const double ramp_steps = c.ramp * cfg.material.mass / cfg.material.drag / dt;
    // Bytes: x, v, a, f, list displacement (5 x 24), image 12, role, id, type 13,
    // about 8 list pairs (4 + 1) and offsets: some 200 per grain with slack.
    const double memory = cell_grains * 200.0 + poured * 200.0;
    const double rows = 1.0 + static_cast<double>(cycles / c.sample_every) + static_cast<double>(c.phases.size());
    const double frames = 2.0 + (c.frame_every > 0 ? static_cast<double>(cycles / c.frame_every) : 0.0);
    const double frame_bytes = cell_grains * (3 * 8 + 3 * 8 + 3 * 8 + 8 + 8 + 1);
    const double file = rows * 20.0 * 8.0 + frames * frame_bytes;
    const double rate = 0.75 * quick_throughput(cfg.material, dt);
    fmt::print("estimate (cell run):\n");
    fmt::print("  grains                                 ~{:.0f} poured, ~{:.0f} in the cell\n", poured, cell_grains);
    fmt::print("  steps                                  {:.4g} of shear ({} cycles), >= {:.3g} of compress; "
               "deposit and {} relax(es) until at rest\n",
               shear_steps, cycles, ramp_steps, relaxes);
    fmt::print("  memory                                 ~{:.3g} MB\n", memory / 1e6);
    fmt::print("  run file                               ~{:.3g} MB ({:.0f} rows, {:.0f} frames); "
               "checkpoint.h5 and .prev.h5 about as much again each\n",
               file / 1e6, rows, frames);
    fmt::print("  shear time at {:.3g} grain-steps/s     ~{:.3g} h ({:.3g} s per cycle)\n", rate,
               cell_grains * shear_steps / rate / 3600.0,
               cell_grains * static_cast<double>(c.steps_per_cycle) / rate);
}

}  // namespace

int info_command(const std::filesystem::path& config, const std::vector<std::string>& overrides) {
    Config cfg = load_config(config, overrides);
    const Material& m = cfg.material;
    const bool cell = cfg.scene.kind == SceneKind::cell;
    ShearParameters shear{};
    if (cell) {
        // A cell's step is its cycle over steps_per_cycle (exact cycle ends).
        const CellSceneConfig& c = cfg.scene.cell;
        cfg.time.dt = 2.0 * std::numbers::pi / c.omega / static_cast<double>(c.steps_per_cycle);
        cfg.time.steps = c.steps_per_cycle * c.cycles;
        shear = {c.pressure, c.amplitude, c.omega};
    }
    const DerivedNumbers dn = derive(m, cfg.forces.gravity, cfg.time.dt, shear);
    fmt::print("config: {}\n", config.string());
    fmt::print("  grains: m = {:.4g} kg, d = {:.4g} m, k = {:.4g} N/m, b = {:.4g} kg/s; g = {:.4g} m/s^2\n", m.mass,
               m.diameter, m.stiffness, m.drag, cfg.forces.gravity);
    fmt::print("  time step dt = {:.4g} s, {} steps ({:.4g} s simulated)\n", cfg.time.dt, cfg.time.steps,
               cfg.time.dt * static_cast<double>(cfg.time.steps));
    fmt::print("derived numbers:\n");
    fmt::print("  collision time t_c = pi/sqrt(2k/m)     {:.4g} s\n", dn.collision_time);
    fmt::print("  steps per collision t_c/dt             {:.3g}\n", dn.steps_per_collision);
    fmt::print("  contact duration with drag             {:.4g} s (restitution e = {:.4f})\n",
               dn.collision_time_damped, dn.restitution);
    fmt::print("  pair stability limit 2/sqrt(2k/m)      {:.4g} s (a dense packing's limit is lower)\n",
               dn.stability_limit_dt);
    if (std::isfinite(dn.drag_time))
        fmt::print("  drag time m/b                          {:.4g} s ({:.3g} steps)\n", dn.drag_time,
                   dn.drag_time / cfg.time.dt);
    else
        fmt::print("  drag time m/b                          infinite (b = 0: no drag)\n");
    fmt::print("  gravity overlap scale m g/(k d)        {:.3g}\n", dn.gravity_overlap);
    if (cell) {
        fmt::print("  pressure overlap scale P d/k           {:.3g}\n", dn.pressure_overlap);
        fmt::print("  inertial number A w d sqrt(rho/P)      {:.3g}\n", dn.inertial_number);
    } else {
        fmt::print("  pressure overlap scale P d/k           n/a (no load in this scene)\n");
        fmt::print("  inertial number A w d sqrt(rho/P)      n/a (no shear in this scene)\n");
    }
    if (cell) print_cell_estimate(cfg);
    if (cfg.time.dt > cfg.guard.safe_dt_fraction * dn.collision_time)
        fmt::print("warning: dt = {:.4g} s is {:.3g} t_c, above the safe fraction {:.3g} t_c "
                   "(guard.safe_dt_fraction): collisions are poorly resolved ({:.3g} steps each)\n",
                   cfg.time.dt, cfg.time.dt / dn.collision_time, cfg.guard.safe_dt_fraction,
                   dn.steps_per_collision);
    return 0;
}

}  // namespace shearcell
