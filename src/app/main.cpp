// The command line, kept thin: parse arguments, call one command, print errors.
#include "shearcell/app/commands.hpp"
#include "shearcell/app/ensemble.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/core/interrupt.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/core/observables.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/protocol/cell_columns.hpp"
#include "validation/study.hpp"

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <new>
#include <fmt/format.h>

int main(int argc, char** argv) {
    using namespace shearcell;
    // A batch log (stdout redirected to a file) gets each line as it is
    // printed, not a block minutes later.
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    // A file-size limit (ulimit -f, a batch system's) makes a write fail with
    // EFBIG, reported with the file's name like a full disk, instead of
    // killing the process with SIGXFSZ.
    std::signal(SIGXFSZ, SIG_IGN);
    CLI::App app{"shearcell: discrete-element simulation of cyclically sheared frictionless grains"};
    app.set_version_flag("--version", std::string("shearcell ") + SHEARCELL_VERSION);
    app.require_subcommand(1);

    RunOptions run;
    auto* run_cmd = app.add_subcommand("run", "Run the scene a config describes; writes DIR/run.h5");
    run_cmd->add_option("config", run.config, "TOML config file (not needed with --resume: the checkpoint has it)")
        ->check(CLI::ExistingFile);
    run_cmd->add_option("--out", run.out, "Output directory (default out/<config name>)");
    run_cmd->add_option("--set", run.overrides, "Override a config key: --set time.dt=1e-5 (repeatable)");
    run_cmd->add_flag("--force", run.force, "Overwrite an existing DIR/run.h5");
    run_cmd->add_option("--resume", run.resume,
                        "Continue the cell run in DIR from its last checkpoint, with the config it holds (a config "
                        "given too must resolve to the same); bit-for-bit the uninterrupted run")
        ->check(CLI::ExistingDirectory)
        ->excludes("--force");
    run_cmd->add_option("--halt-after-cycle", run.halt_after_cycle,
                        "Cell runs: stop at the first checkpoint at or after cycle N, leaving DIR ready for --resume")
        ->check(CLI::NonNegativeNumber);
    run_cmd->add_flag("--phases", run.phases,
                      "Cell runs: after each shear cycle, print where its time went per grain step (drift, wall "
                      "drive, list builds, contacts, kick, the rest)");

    std::filesystem::path info_config;
    std::vector<std::string> info_overrides;
    auto* info_cmd = app.add_subcommand(
        "info", "Print the derived numbers of a config (t_c, steps per collision, ...), or a cell run file's walls");
    info_cmd->add_option("config", info_config, "TOML config file, or a cell run's run.h5 (its walls' roughness)")
        ->required()
        ->check(CLI::ExistingFile);
    info_cmd->add_option("--set", info_overrides, "Override a config key (repeatable)");

    BenchOptions bench;
    auto* bench_cmd = app.add_subcommand("bench", "Grain-steps per second on a dense random packing");
    bench_cmd->add_option("--grains", bench.grains, "Number of grains")->capture_default_str();
    bench_cmd->add_option("--steps", bench.steps, "Timed steps per repeat")->capture_default_str();
    bench_cmd->add_option("--repeat", bench.repeat, "Repeats (the median is reported)")->capture_default_str();
    bench_cmd->add_option("--threads", bench.threads, "OpenMP threads")->capture_default_str();
    bench_cmd->add_option("--phi", bench.volume_fraction, "Volume fraction")->capture_default_str();
    bench_cmd->add_option("--seed", bench.seed, "Seed of the packing")->capture_default_str();

    ConvertOptions conv;
    auto* conv_cmd = app.add_subcommand("convert", "Export a run frame (or a file) to extended XYZ or LAMMPS data");
    conv_cmd->add_option("in", conv.in, "run.h5, .xyz or LAMMPS data file")->required()->check(CLI::ExistingFile);
    conv_cmd->add_option("out", conv.out, "Output: .xyz/.extxyz or .data/.lmp")->required();
    conv_cmd->add_option("--frame", conv.frame, "Frame of a run file")->capture_default_str();
    conv_cmd->add_flag("--force", conv.force, "Overwrite the output");

    auto* keys_cmd = app.add_subcommand("keys", "Print every config key with its unit, default and range (markdown)");
    auto* columns_cmd = app.add_subcommand(
        "columns", "Print the time-series columns of box and import runs and of cell runs, in row order (markdown)");

    AnalyzeOptions ana;
    auto* ana_cmd = app.add_subcommand("analyze", "Voronoi phi, Steinhardt q4/q6/w6 and crystallites of one frame");
    ana_cmd->add_option("file", ana.in, "run.h5, .xyz/.extxyz or LAMMPS data file")->required()->check(CLI::ExistingFile);
    ana_cmd->add_option("--frame", ana.frame, "Frame of a run file: a name (final, cycle_10) or N for cycle_N (default final)");
    ana_cmd->add_option("--diameter", ana.diameter, "Grain diameter d in m (default: the run file's material)");
    ana_cmd->add_option("--neighbors", ana.neighbors, "voronoi-weighted | voronoi | cutoff:R (R in d) | nearest:K")
        ->capture_default_str();
    ana_cmd->add_option("--bond-threshold", ana.bond_threshold, "ten Wolde solid-bond threshold on d6")->capture_default_str();
    ana_cmd->add_option("--min-bonds", ana.min_bonds, "Solid bonds of a crystalline grain")->capture_default_str();
    ana_cmd->add_option("--min-neighbors", ana.min_neighbors, "Fewer neighbours: q_l undefined (NaN)")->capture_default_str();
    ana_cmd->add_option("--phi-bins", ana.phi_bins, "PDF of phi_local: LO:HI:N")->capture_default_str();
    ana_cmd->add_option("--q6-bins", ana.q6_bins, "PDF of q6: LO:HI:N")->capture_default_str();
    ana_cmd->add_option("--wall", ana.walls, "Imported files: grains of this type label are walls (repeatable)");
    ana_cmd->add_option("--periodic", ana.periodic, "LAMMPS data files: periodic axes, e.g. xyz, z, none (default xyz)");
    ana_cmd->add_flag("--json", ana.json, "Print one JSON object (the last line) instead of the text summary");
    ana_cmd->add_option("--out", ana.out, "Write per-grain arrays and PDFs to this HDF5 file");
    ana_cmd->add_flag("--force", ana.force, "Overwrite --out");
    ana_cmd->add_option("--bench", ana.bench, "Time the analysis R times (on --threads threads); print the median");

    EnsembleOptions ens;
    auto* ens_cmd = app.add_subcommand(
        "ensemble", "Run a base config over a grid of config values (notes/ensembles.md): serially, with --jobs N, "
                    "or under mpirun/srun; DIR/NAME per member, DIR/manifest.toml");
    ens_cmd->add_option("file", ens.file, "Ensemble file (TOML: [ensemble] base, [set], [grid])")
        ->required()
        ->check(CLI::ExistingFile);
    ens_cmd->add_option("--out", ens.out, "Output directory (default out/<ensemble file name>)");
    ens_cmd->add_flag("--resume", ens.resume,
                      "Continue the ensemble in DIR: ended members are skipped, started ones resume from their "
                      "checkpoints");
    ens_cmd->add_option("--jobs", ens.jobs, "Local worker processes (without mpirun)")->check(CLI::Range(1, 1024));
    ens_cmd->add_flag("--list", ens.list, "Print the members and their values; run nothing");
    ens_cmd->add_option("--member", ens.member, "Run one member (what --jobs workers are started with)")->group("");

    validation::HarnessOptions val;
    bool val_full = false;
    auto* val_cmd = app.add_subcommand("validate", "Run the validation studies; writes DIR/report.md and NAME.json "
                                                   "(figures: validation/plot.py DIR, or validation/run)");
    val_cmd->add_option("study", val.names, "Studies to run (default: all)");
    bool val_quick = false;
    val_cmd->add_flag("--quick", val_quick, "Small sizes, for CI (the default)");
    val_cmd->add_flag("--full", val_full, "The sizes a paper needs")->excludes("--quick");
    val_cmd->add_option("--out", val.out, "Output directory")->capture_default_str();
    val_cmd->add_option("--known-failures", val.known_failures,
                        "File of criteria known to fail (study.id | reason): reported, not counted")
        ->check(CLI::ExistingFile);
    val_cmd->add_option("--jobs", val.jobs,
                        "Processes for the seeds of a study that runs independent seeds (quasistatic); "
                        "the results do not depend on it")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    val_cmd->add_flag("--reanalyze", val.reanalyze,
                      "Rebuild the studies' sections from DIR/NAME.runs.json of an earlier run, in its mode, "
                      "without running again");
    val_cmd->add_flag("--resume", val.resume,
                      "Go on with an interrupted run into DIR: the quasistatic study reuses the seeds it finished "
                      "(DIR/work/quasistatic/seedN/runs.json, refused if of other sizes); the other studies run again")
        ->excludes("--reanalyze");

    int threads = 0;
    for (CLI::App* c : {run_cmd, val_cmd, ana_cmd, info_cmd, ens_cmd})
        c->add_option("--threads", threads,
                      "Threads of the engine's passes and the per-grain analysis (default: OMP_NUM_THREADS, "
                      "else 1); the results do not depend on it")
            ->check(CLI::Range(1, 1024));
    bool fixed_threads = false;
    for (CLI::App* c : {run_cmd, val_cmd, ens_cmd})
        c->add_flag("--fixed-threads", fixed_threads,
                    "Run every pass of a step on all --threads threads; by default each pass runs on all of them "
                    "or on one, whichever its timings show faster (a busy machine); the results do not depend on it");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help and --version exit 0; every usage error exits 2, as bad input does.
        const int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    try {
        if (threads > 0) set_default_threads(threads);
        if (fixed_threads) set_adaptive_threads(false);
        // Ctrl-C or a batch system's SIGTERM ends a run at a step boundary,
        // its files marked "interrupted" (core/interrupt.hpp); exit 130 or 143.
        if (*run_cmd || *ens_cmd) install_interrupt_handlers();
        if (*run_cmd) return run_command(run);
        if (*info_cmd) return info_command(info_config, info_overrides);
        if (*bench_cmd) return bench_command(bench);
        if (*conv_cmd) return convert_command(conv);
        if (*keys_cmd) {
            fmt::print("{}", describe_keys_markdown());
            return 0;
        }
        if (*columns_cmd) {
            fmt::print("Box and import runs:\n\n{}\nCell runs (analysis.enabled):\n\n{}", columns_markdown(engine_columns()),
                       columns_markdown(cell_columns(Config{})));
            return 0;
        }
        if (*ana_cmd) return analyze_command(ana);
        if (*ens_cmd) return ensemble_command(ens);
        if (*val_cmd) {
            val.mode = val_full ? validation::Mode::full : validation::Mode::quick;
            return validation::run_harness(val) == 0 ? 0 : 1;
        }
    } catch (const InputError& e) {
        fmt::print(stderr, "shearcell: error: {}\n", e.what());
        return 2;
    } catch (const BlowUpError& e) {
        fmt::print(stderr, "shearcell: run stopped: {}\n", e.what());
        return 3;
    } catch (const std::bad_alloc&) {
        fmt::print(stderr, "shearcell: error: out of memory: the scene or the file is too large for this machine "
                           "(`shearcell info CONFIG` estimates a run's memory)\n");
        return 2;
    } catch (const std::exception& e) {
        fmt::print(stderr, "shearcell: error: {}\n", e.what());
        return 1;
    }
    return 0;
}
