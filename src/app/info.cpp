// `shearcell info CONFIG`: the derived numbers of spec section 1, which tell a
// user at once whether a scene is hard-sphere, quasistatic and overdamped, and
// a warning when dt is too large a fraction of the collision time.
#include "shearcell/app/commands.hpp"

#include "shearcell/core/threads.hpp"
#include "shearcell/core/contact_model.hpp"
#include "shearcell/core/derived.hpp"
#include "shearcell/core/material.hpp"
#include "shearcell/cell/geometry.hpp"
#include "shearcell/cell/roughness.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/scene_setup.hpp"
#include "shearcell/io/wall_roughness_io.hpp"
#include "shearcell/protocol/cell_run.hpp"

#include <cmath>
#include <numbers>
#include <fmt/format.h>
#include <unistd.h>
#include <fmt/ranges.h>
#include <optional>

namespace shearcell {

namespace {

// What a cell run will cost: grains, steps, memory, file sizes and run time.
// Grain counts follow the deposit's sizing (protocol/cell_run.hpp:
// deposit_grains); the cut keeps the grains of the cell's box at phi = 0.64
// (measured: 5207 grains at L = 13 d, phi 0.642, with the default margin; 5123
// without). The run time scales this machine's measured one-thread engine
// throughput by the measured ratio of a paper L = 13 cycle (5207 grains x 45600
// steps, walls and CVODE included) to one-thread `bench` on the same machine
// (notes/performance.md, 2026-12-17): 0.85 on one thread (11.1 s per cycle
// against 2.52e7 grain-steps/s), 0.96 on two (9.8 s). More threads were not
// measured; the estimate assumes they gain nothing beyond two.
void print_cell_estimate(const Config& cfg) {
    const CellSceneConfig& c = cfg.scene.cell;
    const double d = cfg.material.diameter;
    const CellGeometry geo = cell_geometry(cfg);
    const double box = geo.lx() * geo.ly() * geo.lz(), grain = std::numbers::pi * d * d * d / 6.0;
    const double poured = static_cast<double>(deposit_grains(geo, c.deposit_margin * d));
    const double cell_grains = std::round(0.64 * box / grain);
    std::int64_t cycles = 0, relaxes = 0;
    for (std::size_t p = 0; p < c.phases.size(); ++p) {
        cycles += shear_cycles(c, p);
        if (c.phases[p].kind == PhaseKind::relax) ++relaxes;
    }
    if (c.relax_each_cycle) relaxes += cycles;
    const double dt = 2.0 * std::numbers::pi / c.omega / static_cast<double>(c.steps_per_cycle);
    const double shear_steps = static_cast<double>(cycles) * static_cast<double>(c.steps_per_cycle);
    const double ramp_steps = c.ramp * cfg.material.mass / cfg.material.drag / dt;
    const double memory = estimated_memory(cfg);
    const double rows = 1.0 + static_cast<double>(cycles / c.sample_every) + static_cast<double>(c.phases.size());
    const double frames = 2.0 + (c.frame_every > 0 ? static_cast<double>(cycles / c.frame_every) : 0.0);
    const double frame_bytes = cell_grains * (3 * 8 + 3 * 8 + 3 * 8 + 8 + 8 + 1);
    const double file = rows * 20.0 * 8.0 + frames * frame_bytes;
    const int threads = default_threads();
    double rate = 0.0;
    try {
        rate = (threads > 1 ? 0.96 : 0.85) * quick_throughput(cfg.material, dt);
    } catch (const BlowUpError& e) {  // info describes a config; a run would refuse it, info says why
        fmt::print("  warning: the throughput benchmark at this dt ({:.4g} s) stopped: {}\n", dt, e.what());
    }
    fmt::print("walls (scene.cell.deposit_margin = {} d):\n", c.deposit_margin);
    if (c.deposit_margin > 0.0)
        fmt::print("  poured into a container {:.4g} d wide, the cell cut {} d above its floor and inside its sides, "
                   "so no wall grain touched the container: random walls (the run file's /cell/walls and "
                   "`shearcell info RUN.h5` give the measured roughness)\n",
                   geo.lx() / d + 2.0 * c.deposit_margin, c.deposit_margin);
    else
        fmt::print("  warning: the container is the cell: the sidewalls and the bottom are the monolayers that "
                   "settled flat against it, which nucleate crystals; the run {} them (scene.cell.wall_check)\n",
                   c.wall_check == WallCheck::refuse ? "refuses" : "warns about");
    fmt::print("estimate (cell run):\n");
    fmt::print("  grains                                 ~{:.0f} poured, ~{:.0f} in the cell\n", poured, cell_grains);
    fmt::print("  steps                                  {:.4g} of shear ({} cycles), >= {:.3g} of compress; "
               "deposit and {} relax(es) until at rest\n",
               shear_steps, cycles, ramp_steps, relaxes);
    fmt::print("  memory                                 ~{:.3g} MB\n", memory / 1e6);
    fmt::print("  run file                               ~{:.3g} MB ({:.0f} rows, {:.0f} frames); "
               "checkpoint.h5 and .prev.h5 about as much again each\n",
               file / 1e6, rows, frames);
    if (memory > physical_memory())
        fmt::print("  warning: that is more than this machine's {:.3g} MB: `shearcell run` refuses it\n",
                   physical_memory() / 1e6);
    if (rate > 0.0)
        fmt::print("  shear time at {:.3g} grain-steps/s     ~{:.3g} h ({:.3g} s per cycle on {} thread{})\n", rate,
                   cell_grains * shear_steps / rate / 3600.0,
                   cell_grains * static_cast<double>(c.steps_per_cycle) / rate, threads, threads > 1 ? "s" : "");
}

}  // namespace

double physical_memory() {
    return static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGE_SIZE));
}

double estimated_memory(const Config& cfg) {
    // Bytes per grain: x, v, a, f, the list's reference and displacement (6 x
    // 24), image 12, role, id, type 13, about 8 list pairs (4 + 1) and
    // offsets, the per-pair force buffer (8 x 32): some 500 with slack.
    constexpr double per_grain = 500.0;
    switch (cfg.scene.kind) {
        case SceneKind::box: return per_grain * static_cast<double>(cfg.scene.box.grains);
        case SceneKind::cell: {
            const double d = cfg.material.diameter;
            const CellGeometry geo = cell_geometry(cfg);
            const double cell_grains = 0.64 * geo.lx() * geo.ly() * geo.lz() / (std::numbers::pi * d * d * d / 6.0);
            // deposit_grains' count, in floating point (a huge edge would overflow its size_t).
            const double margin = cfg.scene.cell.deposit_margin * d;
            const double poured = 1.15 * 0.62 * (geo.lx() + 2.0 * margin) * (geo.ly() + 2.0 * margin) * geo.lz() /
                                  (std::numbers::pi * d * d * d / 6.0);
            return per_grain * (cell_grains + poured);
        }
        case SceneKind::import: return 0.0;  // the file's size is bounded by its reader
    }
    return 0.0;
}

void refuse_if_too_large(const Config& cfg) {
    const double need = estimated_memory(cfg), have = physical_memory();
    if (need > have)
        throw InputError(fmt::format("{}: this scene needs about {:.3g} MB of memory, more than this machine's {:.3g} "
                                     "MB (`shearcell info` gives the estimate)",
                                     cfg.source.string(), need / 1e6, have / 1e6));
}

// `shearcell info RUN.h5`: what a run file says about its cell's walls.
int info_run_file(const std::filesystem::path& file) {
    const h5::File f(file, h5::File::Mode::read_only);
    fmt::print("run file: {} ({})\n", file.string(), f.root().attr_string("status"));
    const StoredRoughness s = read_wall_roughness(f.root());
    const WallRoughness& r = s.roughness;
    fmt::print("walls (scene.cell.deposit_margin = {} d, thickness {} d): distances of the wall grains from their "
               "faces, in d\n",
               s.deposit_margin, r.thickness);
    fmt::print("  {:<12} {:>6} {:>7} {:>7} {:>7} {:>12} {:>10}  {}\n", "", "grains", "mean", "sd", "median",
               "near median", "roughness", "histogram (10 bins over [0, t))");
    auto line = [&](const char* name, const DistanceSpread& d, double rough, const char* verdict) {
        fmt::print("  {:<12} {:>6} {:>7.3f} {:>7.3f} {:>7.3f} {:>11.0f}% {:>10}  {} {}\n", name, d.count, d.mean, d.sd,
                   d.median, 100.0 * d.near_median, rough > 0.0 ? fmt::format("{:.2f}", rough) : std::string("-"),
                   fmt::join(d.histogram, " "), verdict);
    };
    for (const WallId w : cell_walls) line(wall_name(w), r.wall(w), r.roughness(w), r.flat(w) ? "FLAT" : "random");
    line("interior x", r.interior_x, 0.0, "");
    line("interior y", r.interior_y, 0.0, "");
    fmt::print("  (random: sd t/sqrt(12) = {:.3f} d, 4 % within 0.02 d of the median; flat: {:.0f} % or more)\n",
               r.thickness / std::sqrt(12.0), 100.0 * WallRoughness::flat_share);
    return 0;
}

int info_command(const std::filesystem::path& config, const std::vector<std::string>& overrides) {
    if (config.extension() == ".h5") {
        if (!overrides.empty()) throw InputError("info: --set is for a config file, not a run file");
        return info_run_file(config);
    }
    Config cfg = load_config(config, overrides);
    const Material& m = cfg.material;
    const bool cell = cfg.scene.kind == SceneKind::cell;
    ShearParameters shear{};
    bool cell_auto = false;  // time.dt = "auto" in a cell: chosen during the run
    if (cell) {
        // A cell's step is its cycle over steps_per_cycle (exact cycle ends).
        const CellSceneConfig& c = cfg.scene.cell;
        cell_auto = cfg.time.dt.automatic;
        if (cell_auto) (void)engine_settings(cfg);  // refuses "auto" where it has no meaning
        cfg.time.dt = 2.0 * std::numbers::pi / c.omega / static_cast<double>(c.steps_per_cycle);
        cfg.time.steps = c.steps_per_cycle * c.cycles;
        shear = {c.pressure, c.amplitude, c.omega};
    }
    std::optional<AutoDtChoice> auto_dt;
    if (cfg.time.dt.automatic) {
        // The step a run would take: from the scene's contact network at its start.
        EngineSettings s = engine_settings(cfg);  // refuses "auto" where it has no meaning
        auto_dt = resolve_auto_dt(cfg, build_scene(cfg), s);
        cfg.time.dt.value = s.dt;
    }
    const DerivedNumbers dn = derive(m, cfg.forces.gravity, cfg.time.dt, shear);
    fmt::print("config: {}\n", config.string());
    if (m.contact == HertzContact::name)
        fmt::print("  grains: m = {:.4g} kg, d = {:.4g} m, Hertz contact k_h = {:.4g} N/m^1.5 (as k = {:.4g} N/m at "
                   "{:.3g} d, which the derived numbers use), b = {:.4g} kg/s; g = {:.4g} m/s^2\n",
                   m.mass, m.diameter, m.hertz_stiffness, scale_stiffness(m), m.hertz_overlap, m.drag,
                   cfg.forces.gravity);
    else
        fmt::print("  grains: m = {:.4g} kg, d = {:.4g} m, k = {:.4g} N/m, b = {:.4g} kg/s; g = {:.4g} m/s^2\n",
                   m.mass, m.diameter, m.stiffness, m.drag, cfg.forces.gravity);
    fmt::print("  time step dt = {:.4g} s, {} steps ({:.4g} s simulated)\n", cfg.time.dt.value, cfg.time.steps,
               cfg.time.dt * static_cast<double>(cfg.time.steps));
    if (auto_dt) fmt::print("  {}\n", auto_dt_text(cfg, *auto_dt));
    if (cell_auto)
        fmt::print("  time.dt = \"auto\": the run chooses the step at the compress and at each shear phase's start, "
                   "from the contact network then, for an rms position error of {:.3g} d at {:.3g} t_c (a whole "
                   "number of steps per cycle; the rows' dt column); the packing does not exist yet, so the figures "
                   "here are at scene.cell.steps_per_cycle's step (the pour's)\n",
                   cfg.time.error_target, cfg.time.error_horizon);
    fmt::print("  threads {} (the engine's passes; OMP_NUM_THREADS or run --threads; each pass on all of them or on "
               "one, as its timings choose, unless --fixed-threads; the results do not depend on it)\n",
               default_threads());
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
