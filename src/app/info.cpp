// `shearcell info CONFIG`: the derived numbers of spec section 1, which tell a
// user at once whether a scene is hard-sphere, quasistatic and overdamped, and
// a warning when dt is too large a fraction of the collision time.
#include "shearcell/app/commands.hpp"

#include "shearcell/core/derived.hpp"
#include "shearcell/io/config.hpp"

#include <cmath>
#include <numbers>
#include <fmt/format.h>

namespace shearcell {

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
    if (cfg.time.dt > cfg.guard.safe_dt_fraction * dn.collision_time)
        fmt::print("warning: dt = {:.4g} s is {:.3g} t_c, above the safe fraction {:.3g} t_c "
                   "(guard.safe_dt_fraction): collisions are poorly resolved ({:.3g} steps each)\n",
                   cfg.time.dt, cfg.time.dt / dn.collision_time, cfg.guard.safe_dt_fraction,
                   dn.steps_per_collision);
    return 0;
}

}  // namespace shearcell
