// `shearcell run CONFIG`: build the scene the config asks for, step it, and
// write DIR/run.h5 (resolved config, time series, final frame).
#include "shearcell/app/commands.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/core/interrupt.hpp"
#include "shearcell/core/observables.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/console.hpp"
#include "shearcell/io/contacts_io.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/implicit_stats_io.hpp"
#include "shearcell/io/progress.hpp"
#include "shearcell/io/run_output.hpp"
#include "shearcell/io/scene_setup.hpp"
#include "shearcell/protocol/cell_run.hpp"

#include <chrono>
#include <ctime>
#include <memory>
#include <optional>
#include <fmt/format.h>

namespace shearcell {

namespace {

// From here on every line printed also goes to DIR/run.log (appended: a
// resumed run continues the log), under a line saying what started.
void start_log(const RunOptions& opt, const std::filesystem::path& dir) {
    if (!opt.log) return;
    copy_output_to(dir / "run.log");
    const std::time_t now = std::time(nullptr);
    char when[32];
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S %Z", std::localtime(&now));
    fmt::print("==== shearcell {} {}: {}\n", SHEARCELL_VERSION,
               opt.resume.empty() ? "run " + opt.config.string() : "run --resume " + opt.resume.string(), when);
}

// The resolved config a checkpoint of DIR was written with.
Config checkpoint_config(const std::filesystem::path& dir) {
    const FoundCheckpoint found = find_checkpoint(dir);
    const h5::File f(found.path, h5::File::Mode::read_only);
    return parse_config(f.root().read_string("config"), found.path);
}

// scene.kind = "cell": the shear-cell protocol (protocol/cell_run.hpp), fresh
// or resumed from DIR's last checkpoint.
int run_cell_command(const Config& cfg, const RunOptions& opt, const std::filesystem::path& dir) {
    (void)check_cell_config(cfg);  // bad input costs nothing: no output is created
    // The protocol's settling tests and FIRE are written for grains with inertia.
    if (cfg.scene.dynamics != Dynamics::inertial)
        throw InputError(fmt::format("{}: scene.kind = \"cell\" runs with scene.dynamics = \"inertial\" only "
                                     "(overdamped dynamics are for box and import scenes so far)",
                                     cfg.source.string()));
    RunOutputInfo info;
    info.resolved_config = to_toml(cfg);
    info.diameter = cfg.material.diameter;
    info.set_columns(cell_columns(cfg));
    std::optional<CellCheckpoint> checkpoint;
    std::unique_ptr<RunOutput> out;
    if (!opt.resume.empty()) {
        const FoundCheckpoint found = find_checkpoint(dir);
        for (const std::string& why : found.rejected)
            if (found.path != checkpoint_path(dir)) fmt::print(stderr, "shearcell run: passed over {}\n", why);
        {
            const h5::File f(found.path, h5::File::Mode::read_only);
            checkpoint = read_checkpoint(f.root());
        }
        out = std::make_unique<RunOutput>(dir, info, ResumeFrom{found.path});
        start_log(opt, dir);
        fmt::print("resume: from {}\n", found.path.string());
    } else {
        out = std::make_unique<RunOutput>(dir, info, opt.force);
        start_log(opt, dir);
    }
    CellRunControl control;
    control.resume = checkpoint ? &*checkpoint : nullptr;
    control.halt_after_cycle = opt.halt_after_cycle;
    control.phases = opt.phases;
    CellRunEnd end{};
    // The checkpoint holds the resolved config: no config file or --set is needed to continue.
    const std::string resume_with = fmt::format("shearcell run --resume {}", dir.string());
    try {
        end = run_cell(cfg, *out, control);
    } catch (const BlowUpError& e) {
        const auto path = out->finish(std::string("failed: ") + e.what());
        fmt::print(stderr, "shearcell run: output with the time series up to the failure: {}\n", path.string());
        throw;
    } catch (const Interrupted& e) {
        // Rows so far kept in run.h5.tmp; the resume starts from the last
        // checkpoint (a checkpoint now, off its schedule, would change the
        // trajectory: it rebuilds the neighbour list).
        const bool resumable = has_checkpoint(dir);
        out->suspend(fmt::format("{}{}", e.what(),
                                 resumable ? "; resume with: " + resume_with : "; no checkpoint yet: run it again"));
        fmt::print(stderr, "shearcell run: {}; {}\n", e.what(),
                   resumable ? "continue from the last checkpoint with: " + resume_with
                             : "it stopped before its first checkpoint: run it again");
        return e.exit_code();
    }
    if (end == CellRunEnd::halted) {
        out->suspend("halted; continue with: " + resume_with);
        fmt::print("halted: continue with: {}\n", resume_with);
        return 0;
    }
    fmt::print("output: {}\n", out->finish("completed").string());
    return 0;
}

}  // namespace

int run_command(const RunOptions& opt) {
    if (opt.config.empty() && opt.resume.empty())
        throw InputError("run: a config file is needed (or --resume DIR, which takes the config from DIR's checkpoint)");
    if (opt.config.empty() && !opt.overrides.empty())
        throw InputError("run --resume DIR without a config: the checkpoint's config is used as it is, so --set "
                         "cannot change it");
    const Config cfg = opt.config.empty() ? checkpoint_config(opt.resume) : load_config(opt.config, opt.overrides);
    refuse_if_too_large(cfg);
    const std::filesystem::path dir = !opt.resume.empty() ? opt.resume
                                      : opt.out.empty()   ? std::filesystem::path("out") / opt.config.stem()
                                                          : opt.out;
    if (cfg.scene.kind == SceneKind::cell) return run_cell_command(cfg, opt, dir);
    if (!opt.resume.empty() || opt.halt_after_cycle >= 0)
        throw InputError(fmt::format("{}: --resume and --halt-after-cycle are for cell runs (scene.kind = \"cell\"); "
                                     "box and import runs are short and write no checkpoints",
                                     opt.config.string()));
    if (opt.phases)
        throw InputError(fmt::format("{}: --phases times a cell run's shear cycles (scene.kind = \"cell\"); for a "
                                     "box, `shearcell bench` prints the same breakdown",
                                     opt.config.string()));
    EngineSettings settings = engine_settings(cfg);  // refuses an impossible dt before any output

    RunOutputInfo info;
    info.resolved_config = to_toml(cfg);
    info.diameter = cfg.material.diameter;
    info.set_columns(engine_columns());
    // The refusal to overwrite first (it costs nothing), then the scene (bad
    // input writes nothing), then the output.
    if (!opt.force && std::filesystem::exists(dir / "run.h5"))
        throw InputError(fmt::format("{} exists; use --force to overwrite", (dir / "run.h5").string()));
    Scene scene = build_scene(cfg);
    std::optional<AutoDtChoice> auto_dt;
    if (cfg.time.dt.automatic) auto_dt = resolve_auto_dt(cfg, scene, settings);
    RunOutput out(dir, info, opt.force);
    start_log(opt, dir);
    if (auto_dt) {
        fmt::print("{}\n", auto_dt_text(cfg, *auto_dt));
        out.root().set_attr("dt_auto", auto_dt->choice.dt);
        out.root().set_attr("dt_auto_predicted_error", auto_dt->choice.predicted_error);
    }

    // A guard stop at step 0 (grains that start overlapping past the hard
    // bound) is a failed run like any other: run.h5 marked "failed".
    std::optional<Engine> built;
    try {
        built.emplace(std::move(scene), settings);
    } catch (const BlowUpError& e) {
        const auto path = out.finish(std::string("failed: ") + e.what());
        fmt::print(stderr, "shearcell run: stopped before its first step; output: {}\n", path.string());
        throw;
    }
    Engine& engine = *built;
    const std::size_t n = engine.grains().size();
    fmt::print("shearcell run: {}; {} steps of {:.4g} s; {} dynamics, {} integrator\n", engine.scene().description,
               cfg.time.steps, engine.dt(), to_string(cfg.scene.dynamics), to_string(cfg.integrator.method));

    auto sample = [&](double rate) {
        out.append_row(sample_row(engine_columns(), EngineSample{engine, rate}));
    };
    using clock = std::chrono::steady_clock;
    auto t_last = clock::now();
    std::int64_t step_last = 0;
    Progress progress(cfg.time.steps, n);
    try {
        sample(0.0);
        for (std::int64_t s = 0; s < cfg.time.steps; ++s) {
            check_interrupt();
            engine.step();
            if (engine.step_index() % cfg.output.sample_every == 0 || s + 1 == cfg.time.steps) {
                const auto now = clock::now();
                const double secs = std::chrono::duration<double>(now - t_last).count();
                const double rate = secs > 0.0 ? static_cast<double>(n) *
                                                     static_cast<double>(engine.step_index() - step_last) / secs
                                               : 0.0;
                sample(rate);
                t_last = now;
                step_last = engine.step_index();
            }
            progress.update(s + 1);
        }
        progress.done();
    } catch (const BlowUpError& e) {
        progress.done();
        // The time series up to the last good sample is kept; the state with the
        // bad values is not written.
        write_integrator_stats(out, engine);
        const auto path = out.finish(std::string("failed: ") + e.what());
        fmt::print(stderr, "shearcell run: output with the time series up to the failure: {}\n", path.string());
        throw;
    } catch (const Interrupted& e) {
        progress.done();
        // Box and import runs write no checkpoints: the rows so far, marked.
        write_integrator_stats(out, engine);
        const auto path = out.finish(fmt::format("interrupted: {} at step {}", e.what(), engine.step_index()));
        fmt::print(stderr, "shearcell run: {} at step {}; the time series so far: {}\n", e.what(), engine.step_index(),
                   path.string());
        return e.exit_code();
    }
    write_integrator_stats(out, engine);
    if (engine.implicit() != nullptr) {
        const ImplicitStats st = engine.implicit_stats();
        fmt::print("shearcell run: cvode-bdf: {} steps, {} Newton iterations, {} Jacobians, {} factorizations, "
                   "{} pattern rebuilds, {} error-test failures\n",
                   st.steps, st.nonlinear_iters, st.jac_evals, st.factorizations, st.pattern_rebuilds,
                   st.error_test_failures);
    }
    if (cfg.output.final_frame) {
        // The engine wraps positions only at neighbour rebuilds; files hold them wrapped.
        Grains frame = engine.grains();
        wrap_positions(frame, engine.box());
        out.write_frame("final", frame, engine.box(), engine.step_index(), engine.time(), [&](const h5::Group& g) {
            if (cfg.output.contacts) write_contacts(g, engine);
        });
    }
    const auto path = out.finish("completed");
    const EnergyLedger& L = engine.ledger();
    fmt::print("shearcell run: done; kinetic {:.4g} J, spring {:.4g} J, drag dissipated {:.4g} J, ledger residual {:.3g} J\n",
               L.kinetic, L.spring, L.drag_dissipated, L.residual());
    fmt::print("output: {}\n", path.string());
    return 0;
}

}  // namespace shearcell
