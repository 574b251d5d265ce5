#include "shearcell/io/scene_setup.hpp"

#include "shearcell/core/contact_model.hpp"
#include "shearcell/core/packing.hpp"
#include "shearcell/io/import.hpp"

#include "shearcell/core/error.hpp"

#include <cmath>
#include <numbers>
#include <fmt/format.h>

namespace shearcell {

Scene build_scene(const Config& cfg) {
    Scene scene;
    scene.material = cfg.material;
    scene.gravity = cfg.forces.gravity;
    scene.fluid = cfg.forces.fluid;
    switch (cfg.scene.kind) {
        case SceneKind::box: {
            const BoxSceneConfig& b = cfg.scene.box;
            scene.grains.resize(static_cast<std::size_t>(b.grains));
            scene.box = cubic_box(scene.grains.size(), cfg.material.diameter, b.volume_fraction);
            const PackingResult packed = random_packing(scene.grains, scene.box, cfg.material, b.max_overlap, b.seed);
            if (packed.max_overlap > b.max_overlap)
                throw InputError(fmt::format(
                    "{}: scene.box.volume_fraction = {}: the random packing jammed with overlaps up to {:.3g} d, past "
                    "scene.box.max_overlap = {} d (frictionless spheres cannot be placed much above random close "
                    "packing, phi ~ 0.64, without overlap); lower the volume fraction or raise max_overlap",
                    cfg.source.string(), b.volume_fraction, packed.max_overlap, b.max_overlap));
            random_velocities(scene.grains, b.initial_speed, b.seed);
            scene.description = fmt::format("periodic box, {} free grains, phi = {:.4g}", b.grains, b.volume_fraction);
            break;
        }
        case SceneKind::import: {
            Snapshot snap = import_configuration(cfg.scene.import, cfg.source.parent_path());
            if (snap.diameter > 0.0 && std::abs(snap.diameter - cfg.material.diameter) > 1e-6 * cfg.material.diameter)
                throw InputError(fmt::format("{}: the grains of {} have diameter {:.6g} m, material.diameter is {:.6g} m; "
                                             "set material.diameter to the file's", cfg.source.string(),
                                             cfg.scene.import.file.string(), snap.diameter, cfg.material.diameter));
            scene.grains = std::move(snap.grains);
            scene.box = snap.box;
            scene.description = fmt::format("imported from {}: {} free, {} fixed, {} driven grains",
                                            cfg.scene.import.file.string(), scene.grains.count(Role::free),
                                            scene.grains.count(Role::fixed), scene.grains.count(Role::driven));
            break;
        }
        case SceneKind::cell:
            // The cell is built by its protocol (deposit, then cut): protocol/cell_run.
            throw InputError(fmt::format("{}: scene.kind = \"cell\" is run by the shear-cell protocol, not built "
                                         "as a static scene", cfg.source.string()));
    }
    return scene;
}

EngineSettings engine_settings(const Config& cfg) {
    const std::string file = cfg.source.string();
    const bool overdamped = cfg.scene.dynamics == Dynamics::overdamped;
    if (cfg.time.dt.automatic) {
        if (overdamped || cfg.integrator.method != IntegratorMethod::verlet)
            throw InputError(fmt::format("{}: time.dt = \"auto\" chooses a velocity-Verlet step for inertial "
                                         "grains (integrator.method = \"verlet\", scene.dynamics = \"inertial\"); "
                                         "cvode-bdf chooses its own steps",
                                         file));
        EngineSettings s{0.0, cfg.neighbor.skin * cfg.material.diameter, cfg.guard.hard_overlap,
                         cfg.guard.energy_growth};
        // Until resolve_auto_dt: a tenth of a binary collision, stable for any packing.
        s.dt = 0.1 * std::numbers::pi / std::sqrt(2.0 * scale_stiffness(cfg.material) / cfg.material.mass);
        return s;
    }
    if (overdamped && !(cfg.material.drag > 0.0))
        throw InputError(fmt::format("{}: scene.dynamics = \"overdamped\" needs material.drag > 0 (b dx/dt = F)", file));
    EngineSettings s{cfg.time.dt, cfg.neighbor.skin * cfg.material.diameter, cfg.guard.hard_overlap,
                     cfg.guard.energy_growth};
    s.method = cfg.integrator.method;
    s.dynamics = cfg.scene.dynamics;
    s.tolerances = {cfg.integrator.rtol, cfg.integrator.atol, static_cast<long>(cfg.integrator.max_steps)};
    // cvode-bdf chooses its own steps; time.dt is only the sampling interval.
    if (s.method == IntegratorMethod::cvode_bdf) return s;
    // The law's stiffness scale: k for eq. 1, the tangent stiffness at
    // material.hertz_overlap for Hertz (whose limit is then that overlap's).
    const double k = scale_stiffness(cfg.material);
    if (overdamped) {
        // Forward Euler on a binary contact: delta_{n+1} = (1 - 2 k dt / b) delta_n.
        const double limit = cfg.material.drag / k;
        if (cfg.time.dt >= limit)
            throw InputError(fmt::format(
                "{}: time.dt = {:.4g} s is above forward Euler's stability limit for overdamped grains, b/k = {:.4g} s "
                "(a packing needs below b/(k z)); use integrator.method = \"cvode-bdf\"",
                file, cfg.time.dt, limit));
        return s;
    }
    // Velocity-Verlet on a binary contact is unstable above 2/omega0,
    // omega0 = sqrt(2k/m); a packing's limit is lower still (2/omega_max of the
    // contact network), which the run-time energy guard catches. A dt above the
    // pair limit cannot work at all, so it is refused before anything runs.
    const double limit = 2.0 / std::sqrt(2.0 * k / cfg.material.mass);
    if (cfg.time.dt >= limit)
        throw InputError(fmt::format(
            "{}: time.dt = {:.4g} s is above the stability limit of a binary contact, 2/sqrt(2k/m) = {:.4g} s "
            "(k = {:.4g} N/m, m = {:.4g} kg); a dense packing needs dt well below it (the paper: {:.4g} s)",
            cfg.source.string(), cfg.time.dt, limit, k, cfg.material.mass, 2.0 / 45600.0));
    return s;
}

AutoDtChoice auto_dt_now(const Config& cfg, const Engine& engine) {
    AutoDtChoice out;
    out.network = network_frequency(engine);
    const double t_c = std::numbers::pi / out.network.omega_0;
    out.horizon = cfg.time.error_horizon * t_c;
    out.choice = choose_dt(out.network, cfg.time.error_target, out.horizon);
    return out;
}

AutoDtChoice resolve_auto_dt(const Config& cfg, const Scene& scene, EngineSettings& s) {
    const AutoDtChoice out = auto_dt_now(cfg, Engine(scene, s));  // the scene's list and contacts at t = 0
    s.dt = out.choice.dt;
    return out;
}

std::string auto_dt_text(const Config& cfg, const AutoDtChoice& a) {
    const double t_c = std::numbers::pi / a.network.omega_0;
    return fmt::format(
        "time.dt = \"auto\": dt = {:.4g} s ({:.3g} steps per t_c): predicted rms position error {:.3g} d at {:.3g} t_c "
        "(target {:.3g} d{}); the network's omega_max {:.4g} 1/s ({} contacts, mean overlap {:.3g} d), "
        "omega dt = {:.3f}, {:.2f} of the stability limit 2",
        a.choice.dt, t_c / a.choice.dt, a.choice.predicted_error, cfg.time.error_horizon, cfg.time.error_target,
        a.choice.stability_limited ? ", met with room: dt is held at the stability margin" : "",
        a.network.omega_max, a.network.contacts, a.network.mean_overlap, a.choice.omega_dt, a.choice.omega_dt / 2.0);
}

}  // namespace shearcell
