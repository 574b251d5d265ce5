#pragma once
// The commands behind the CLI. Each returns the process exit code; errors are
// reported by exception (InputError, BlowUpError) and printed by main.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace shearcell {

struct Material;

struct RunOptions {
    std::filesystem::path config;
    std::filesystem::path out;          // default: out/<config stem>
    std::vector<std::string> overrides; // --set key=value
    bool force = false;
    std::filesystem::path resume;       // --resume DIR: continue from DIR's last checkpoint (cell runs)
    std::int64_t halt_after_cycle = -1; // --halt-after-cycle N: stop at the first checkpoint at or after cycle N
};
int run_command(const RunOptions& opt);

int info_command(const std::filesystem::path& config, const std::vector<std::string>& overrides);

struct BenchOptions {
    std::int64_t grains = 5000;
    std::int64_t steps = 2000;
    int repeat = 5;
    int threads = 1;
    double volume_fraction = 0.645;  // jammed: see notes/performance.md
    std::uint64_t seed = 1;
};
int bench_command(const BenchOptions& opt);

// Grain-steps per second of this machine and build, the median of three short
// runs of 1000 grains at phi = 0.62 (about a second): what `info` scales its
// run-time estimate by.
[[nodiscard]] double quick_throughput(const Material& material, double dt);

}  // namespace shearcell

namespace shearcell {

// `shearcell convert IN OUT`: IN is a run file (.h5, frame `frame`), an extended
// XYZ or a LAMMPS data file; OUT's extension picks the format.
struct ConvertOptions {
    std::filesystem::path in, out;
    std::string frame = "final";
    bool force = false;
};
int convert_command(const ConvertOptions& opt);

}  // namespace shearcell
