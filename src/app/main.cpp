// The command line, kept thin: parse arguments, call one command, print errors.
#include "shearcell/app/commands.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/config.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fmt/format.h>

int main(int argc, char** argv) {
    using namespace shearcell;
    CLI::App app{"shearcell: discrete-element simulation of cyclically sheared frictionless grains"};
    app.set_version_flag("--version", std::string("shearcell ") + SHEARCELL_VERSION);
    app.require_subcommand(1);

    RunOptions run;
    auto* run_cmd = app.add_subcommand("run", "Run the scene a config describes; writes DIR/run.h5");
    run_cmd->add_option("config", run.config, "TOML config file")->required()->check(CLI::ExistingFile);
    run_cmd->add_option("--out", run.out, "Output directory (default out/<config name>)");
    run_cmd->add_option("--set", run.overrides, "Override a config key: --set time.dt=1e-5 (repeatable)");
    run_cmd->add_flag("--force", run.force, "Overwrite an existing DIR/run.h5");
    run_cmd->add_option("--resume", run.resume,
                        "Continue the cell run in DIR from its last checkpoint (same config); bit-for-bit the "
                        "uninterrupted run")
        ->check(CLI::ExistingDirectory)
        ->excludes("--force");
    run_cmd->add_option("--halt-after-cycle", run.halt_after_cycle,
                        "Cell runs: stop at the first checkpoint at or after cycle N, leaving DIR ready for --resume")
        ->check(CLI::NonNegativeNumber);

    std::filesystem::path info_config;
    std::vector<std::string> info_overrides;
    auto* info_cmd = app.add_subcommand("info", "Print the derived numbers of a config (t_c, steps per collision, ...)");
    info_cmd->add_option("config", info_config, "TOML config file")->required()->check(CLI::ExistingFile);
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

    CLI11_PARSE(app, argc, argv);
    try {
        if (*run_cmd) return run_command(run);
        if (*info_cmd) return info_command(info_config, info_overrides);
        if (*bench_cmd) return bench_command(bench);
        if (*conv_cmd) return convert_command(conv);
        if (*keys_cmd) {
            fmt::print("{}", describe_keys_markdown());
            return 0;
        }
    } catch (const InputError& e) {
        fmt::print(stderr, "shearcell: error: {}\n", e.what());
        return 2;
    } catch (const BlowUpError& e) {
        fmt::print(stderr, "shearcell: run stopped: {}\n", e.what());
        return 3;
    } catch (const std::exception& e) {
        fmt::print(stderr, "shearcell: error: {}\n", e.what());
        return 1;
    }
    return 0;
}
