#pragma once
// The commands behind the CLI. Each returns the process exit code; errors are
// reported by exception (InputError, BlowUpError) and printed by main.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace shearcell {

struct Material;
struct Config;

struct RunOptions {
    std::filesystem::path config;
    std::filesystem::path out;          // default: out/<config stem>
    std::vector<std::string> overrides; // --set key=value
    bool force = false;
    std::filesystem::path resume;       // --resume DIR: continue from DIR's last checkpoint (cell runs)
    std::int64_t halt_after_cycle = -1; // --halt-after-cycle N: stop at the first checkpoint at or after cycle N
    bool phases = false;                // --phases: where each shear cycle's time went (cell runs)
    bool log = true;                    // copy stdout and stderr into DIR/run.log (io/console.hpp) once DIR is open
};
int run_command(const RunOptions& opt);

int info_command(const std::filesystem::path& config, const std::vector<std::string>& overrides);

// Bytes a run of `cfg` needs, roughly (info prints it), and this machine's
// memory; a run that would need more is refused before it allocates.
[[nodiscard]] double estimated_memory(const Config& cfg);
[[nodiscard]] double physical_memory();
void refuse_if_too_large(const Config& cfg);

struct BenchOptions {
    std::int64_t grains = 5000;
    std::int64_t steps = 2000;
    int repeat = 5;
    int threads = 0;  // 0: default_threads() (core/threads.hpp)
    double volume_fraction = 0.645;  // jammed: see notes/performance.md
    std::uint64_t seed = 1;
};
int bench_command(const BenchOptions& opt);

// Grain-steps per second of this machine and build on one thread, the median
// of three short runs of 1000 grains at phi = 0.62 (about a second): what
// `info` scales its run-time estimate by.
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

namespace shearcell {

// `shearcell analyze FILE`: Voronoi phi, Steinhardt order and crystallinity of
// one frame (a run file's frame, or an extended XYZ / LAMMPS data file).
struct AnalyzeOptions {
    std::filesystem::path in;
    std::string frame;                 // run files: a frame name, or N for cycle_N; empty: "final"
    double diameter = 0.0;             // m; 0: the run file's material (required for other files)
    std::string neighbors = "voronoi-weighted";  // voronoi | voronoi-weighted | cutoff:R (R in d) | nearest:K
    double bond_threshold = 0.7;
    std::int64_t min_bonds = 7;
    std::int64_t min_neighbors = 4;
    std::string phi_bins = "0.4:1:120";  // LO:HI:N
    std::string q6_bins = "0:1:100";
    std::vector<std::string> walls;    // type labels of imported files that are wall (fixed) grains
    std::string periodic;              // LAMMPS data files: the periodic axes ("xyz", "z", "none"); empty: xyz
    bool json = false;
    std::filesystem::path out;         // HDF5 with the per-grain arrays and PDFs
    bool force = false;
    int bench = 0;                     // > 0: time the analysis this many times, print the median
};
int analyze_command(const AnalyzeOptions& opt);

}  // namespace shearcell
