#pragma once
// `shearcell ensemble FILE`: one base config run over a grid of config values
// (the paper's L x A x seeds), each member an ordinary run directory
// DIR/NAME with its resolved config.toml, checkpoints, run.h5 and run.log.
// notes/ensembles.md has the file format, the manifest and the three ways to
// run one (serially, --jobs N local processes, under mpirun or srun); a
// member's files are the same whichever way it ran, because every way runs
// the same `run_command` on the same config.toml.
//
// The ensemble file (TOML):
//   [ensemble]
//   base = "L13_A0p05.toml"            # relative to this file
//   [set]                              # the same for every member (optional)
//   scene.cell.cycles = 20
//   [grid]                             # one array per key; the product is run
//   scene.cell.amplitude = [0.05, 0.10]
//   scene.cell.seed = [1, 2]
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace shearcell {

struct EnsembleMember {
    std::string name;                                         // "L13_A0.05_s2": the grid values, in grid order
    std::vector<std::pair<std::string, std::string>> values;  // grid key, TOML value text
    std::vector<std::string> overrides;                       // --set strings: [set], then the grid values
    std::string resolved_config;                              // to_toml of the member's config
};

struct Ensemble {
    std::filesystem::path file, base;
    std::vector<std::string> grid_keys;   // in file order
    std::vector<EnsembleMember> members;  // the grid's product, the first key outermost
};

// Reads FILE and expands its grid. Every member's config is loaded and
// checked here, so a key that is not a config key, or a value out of its
// range, is an InputError naming the key (and the member) before anything runs.
[[nodiscard]] Ensemble load_ensemble(const std::filesystem::path& file);

enum class MemberStatus { pending, running, done, failed };
[[nodiscard]] const char* to_string(MemberStatus s);

// What a member's directory says of it: run.h5 exists once the run ended
// (its `status` attribute: "completed", or "failed: <guard message>"; a box
// run's "interrupted by SIG..." counts as not run); a checkpoint without
// run.h5 is a started run that resumes from it.
struct MemberState {
    MemberStatus status = MemberStatus::pending;
    bool started = false;     // a checkpoint exists (pending runs resume from it)
    std::string message;      // failed: why
    std::int64_t cycles = 0;  // cycles done (the time series' last `cycle`; 0 for box runs)
};
[[nodiscard]] MemberState read_member_state(const std::filesystem::path& member_dir);

// Runs one member in this process, its stdout and stderr appended to
// DIR/NAME/run.log: fresh, or resumed from its checkpoint. Returns the
// member's state after the run (failed with the message on a guard stop or
// any error; never throws for a member's failure).
MemberState run_member(const std::filesystem::path& member_dir);

// The bookkeeping every way of running shares: the queue of members still to
// run, their states, the manifest DIR/manifest.toml (rewritten atomically at
// each change) and the summary.
class EnsembleRun {
public:
    // Creates DIR and each member's DIR/NAME/config.toml. A DIR that already
    // holds an ensemble needs `resume` (and then every member's config.toml
    // must equal the file's expansion); a member that ended (done or failed)
    // is not run again. InputError, writing nothing, otherwise.
    EnsembleRun(Ensemble ensemble, std::filesystem::path dir, bool resume);
    [[nodiscard]] const Ensemble& ensemble() const { return ens_; }
    [[nodiscard]] std::filesystem::path member_dir(std::size_t i) const;
    // The next member to run (marked running), or -1 when none is left.
    [[nodiscard]] long next();
    // Records member i's end (read from its directory) and its wall seconds.
    void finished(std::size_t i, double seconds, const std::string& fallback_message = {});
    // Prints the summary; returns 0, or 3 if any member failed.
    [[nodiscard]] int summary() const;

private:
    void write_manifest() const;
    Ensemble ens_;
    std::filesystem::path dir_;
    std::vector<MemberState> state_;
    std::vector<double> seconds_;
    std::vector<std::size_t> queue_;
    std::size_t queued_at_ = 0;
};

struct EnsembleOptions {
    std::filesystem::path file;
    std::filesystem::path out;  // default: out/<file stem>
    bool resume = false;
    int jobs = 0;               // > 0: that many local worker processes
    bool list = false;          // print the members and their --set values; run nothing
    std::string member;         // internal (a --jobs worker): run this one member
};
// Serially, with --jobs, or under MPI (when launched by mpirun or srun).
int ensemble_command(const EnsembleOptions& opt);

// Under MPI: rank 0 sets up the EnsembleRun and hands out the members one at
// a time; the other ranks run them (src/app/ensemble_mpi.cpp; with one rank,
// serially). Only in builds with MPI (SHEARCELL_MPI).
int run_ensemble_mpi(const Ensemble& ensemble, const std::filesystem::path& dir, bool resume);

}  // namespace shearcell
