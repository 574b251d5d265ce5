// Checkpoint and restart of cell runs (io/checkpoint.hpp, protocol/cell_run.hpp):
// a run halted at a checkpoint and resumed repeats the uninterrupted run bit for
// bit (every time-series column but the wall-clock throughput, and every frame);
// a damaged newest checkpoint falls back to the previous one; a resume with
// another config, of a completed run, or without checkpoints is refused before
// anything is touched. The timeline's phases (shear:N, relax) give the rows
// they promise. tests/cli/kill_resume.sh does the same with a real kill -9.
#include "shearcell/app/commands.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "support/messages.hpp"
#include "support/run_files.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace shearcell;
using Catch::Matchers::Contains;

namespace {

// Four cycles at A = 0.1 with a checkpoint after each, frames every 2.
// Error checks every second cycle: the rows after a resume carry the last
// check's figures from before it (the columns compared below).
const std::string four_cycles =
    test::small_cell + "amplitude = 0.1\ncycles = 4\ncheckpoint_every = 1\nframe_every = 2\nerror_check_every = 2\n";

RunOptions options(const fs::path& config, const fs::path& out) {
    RunOptions o;
    o.config = config;
    o.out = out;
    return o;
}

RunOptions resume(const fs::path& config, const fs::path& dir) {
    RunOptions o;
    o.config = config;
    o.resume = dir;
    return o;
}

// The uninterrupted run of `four_cycles`, in a directory of the test's own
// (ctest runs test cases in parallel processes).
fs::path reference_run(const std::string& test_name) {
    const fs::path dir = test::scratch_dir(test_name + "_reference");
    const fs::path cfg = test::write_file(dir / "cell.toml", four_cycles);
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    return dir / "out" / "run.h5";
}

}  // namespace

TEST_CASE("a cell run halted at a checkpoint and resumed repeats the uninterrupted run bit for bit",
          "[protocol][checkpoint]") {
    const fs::path dir = test::scratch_dir("checkpoint_halt_resume");
    const fs::path cfg = test::write_file(dir / "cell.toml", four_cycles);
    RunOptions halt = options(cfg, dir / "out");
    halt.halt_after_cycle = 2;
    REQUIRE(run_command(halt) == 0);
    CHECK_FALSE(fs::exists(dir / "out" / "run.h5"));
    REQUIRE(fs::exists(checkpoint_path(dir / "out")));
    {
        const h5::File ck(checkpoint_path(dir / "out"), h5::File::Mode::read_only);
        const CellCheckpoint c = read_checkpoint(ck.root());
        CHECK(c.cycle == 2);
        CHECK(c.rows == 3);  // after compress, cycles 1 and 2
        CHECK(test::read_series(checkpoint_path(dir / "out")).rows() == 3);
    }
    REQUIRE(run_command(resume(cfg, dir / "out")) == 0);
    const fs::path file = dir / "out" / "run.h5";
    CHECK(test::first_difference(reference_run("checkpoint_halt_resume"), file) == "");
    const h5::File f(file, h5::File::Mode::read_only);
    CHECK(f.root().attr_string("status") == "completed");
    CHECK_FALSE(f.root().exists("checkpoint"));
    CHECK(test::read_series(file)["cycle"] == std::vector<double>{0, 1, 2, 3, 4});
}

TEST_CASE("a cvode-bdf cell run closes its ledger and repeats bit for bit when halted and resumed",
          "[protocol][checkpoint][implicit]") {
    // The grains and the bottom wall as one implicit system (integrator.method
    // = "cvode-bdf"): two cycles of a small cell, halted after the first.
    const std::string text = "[scene]\nkind = \"cell\"\n[scene.cell]\nedge = 4.0\nseed = 1\namplitude = 0.1\n"
                             "omega = 31.41592653589793\nsteps_per_cycle = 4560\ncycles = 2\ncheckpoint_every = 1\n"
                             "[integrator]\nmethod = \"cvode-bdf\"\n";
    const fs::path dir = test::scratch_dir("checkpoint_implicit");
    const fs::path cfg = test::write_file(dir / "cell.toml", text);
    REQUIRE(run_command(options(cfg, dir / "ref")) == 0);
    const test::Series ref = test::read_series(dir / "ref" / "run.h5");
    CHECK(ref["cycle"] == std::vector<double>{0, 1, 2});
    // The wall is a state of the implicit system: it takes no steps of its own.
    CHECK(ref["wall_steps"] == std::vector<double>{0, 0, 0});
    // The ledger closes to CVODE's tolerance. At the default rtol 1e-6 (atol
    // 1e-8 d) the residual is set by the positions' tolerance rtol |x|, |x| ~ L
    // (an energy error of about F rtol L per contact): measured 1.1e-3 of the
    // work after compress, 3.3e-4 and 1.7e-4 with atol 1e-9 and 1e-10 d. A
    // wrong sign or a missing term in the wall's work would leave a residual of
    // the order of the work itself.
    for (std::size_t i = 0; i < ref.rows(); ++i) {
        INFO("row " << i << ": residual " << ref["ledger_residual"][i] << " J, work " << ref["work_driven"][i] << " J");
        CHECK(std::abs(ref["ledger_residual"][i]) < 1e-2 * std::abs(ref["work_driven"][i]));
    }
    {
        const h5::File f(dir / "ref" / "run.h5", h5::File::Mode::read_only);
        const h5::Group g = f.root().open_group("integrator");
        CHECK(g.attr_string("method") == "cvode-bdf");
        CHECK(g.attr_int("steps") > 0);
    }
    RunOptions halt = options(cfg, dir / "out");
    halt.halt_after_cycle = 1;
    REQUIRE(run_command(halt) == 0);
    REQUIRE(run_command(resume(cfg, dir / "out")) == 0);
    CHECK(test::first_difference(dir / "ref" / "run.h5", dir / "out" / "run.h5") == "");
}

TEST_CASE("a damaged newest checkpoint is passed over for the previous one, and the run still repeats exactly",
          "[protocol][checkpoint]") {
    const fs::path dir = test::scratch_dir("checkpoint_damaged");
    const fs::path cfg = test::write_file(dir / "cell.toml", four_cycles);
    RunOptions halt = options(cfg, dir / "out");
    halt.halt_after_cycle = 3;
    REQUIRE(run_command(halt) == 0);
    const fs::path newest = checkpoint_path(dir / "out");
    REQUIRE(fs::exists(checkpoint_prev_path(dir / "out")));
    // A write cut short: the file's second half is gone.
    fs::resize_file(newest, fs::file_size(newest) / 2);
    const FoundCheckpoint found = find_checkpoint(dir / "out");
    CHECK(found.path == checkpoint_prev_path(dir / "out"));
    REQUIRE(found.rejected.size() == 1);
    CHECK_THAT(found.rejected[0], Contains("checkpoint.h5"));
    {
        const h5::File ck(found.path, h5::File::Mode::read_only);
        CHECK(read_checkpoint(ck.root()).cycle == 2);
    }
    REQUIRE(run_command(resume(cfg, dir / "out")) == 0);
    CHECK(test::first_difference(reference_run("checkpoint_damaged"), dir / "out" / "run.h5") == "");

    // With both damaged there is nothing to resume from, and the message says why.
    const fs::path dir2 = test::scratch_dir("checkpoint_both_damaged");
    fs::create_directories(dir2);
    test::write_file(checkpoint_path(dir2), "not HDF5");
    CHECK_THAT(test::input_error([&] { (void)find_checkpoint(dir2); }),
               Contains("no complete checkpoint") && Contains("checkpoint.prev.h5: not there"));
}

TEST_CASE("resume is refused, touching nothing, with another config, after completion, or without checkpoints",
          "[protocol][checkpoint]") {
    const fs::path dir = test::scratch_dir("checkpoint_refusals");
    const fs::path cfg = test::write_file(dir / "cell.toml", four_cycles);
    RunOptions halt = options(cfg, dir / "out");
    halt.halt_after_cycle = 1;
    REQUIRE(run_command(halt) == 0);
    const auto before = fs::last_write_time(dir / "out" / "run.h5.tmp");

    const fs::path other = test::write_file(dir / "other.toml", four_cycles + "pressure = 900.0\n");
    CHECK_THAT(test::input_error([&] { (void)run_command(resume(other, dir / "out")); }),
               Contains("another config") && Contains("pressure = 954.0") && Contains("pressure = 900.0"));
    CHECK(fs::last_write_time(dir / "out" / "run.h5.tmp") == before);

    REQUIRE(run_command(resume(cfg, dir / "out")) == 0);
    CHECK_THAT(test::input_error([&] { (void)run_command(resume(cfg, dir / "out")); }),
               Contains("run.h5 exists") && Contains("nothing to resume"));

    const fs::path none = test::write_file(dir / "none.toml", test::small_cell + "checkpoint_every = 0\n");
    RunOptions no_ckpt = options(none, dir / "none");
    no_ckpt.halt_after_cycle = 1;
    CHECK_THAT(test::input_error([&] { (void)run_command(no_ckpt); }), Contains("checkpoint_every = 0"));
}

TEST_CASE("the timeline runs shear:N and relax phases in order, one row per cycle and per phase end",
          "[protocol][timeline]") {
    const fs::path dir = test::scratch_dir("timeline_phases");
    const fs::path cfg = test::write_file(
        dir / "cell.toml",
        test::small_cell + "amplitude = 0.1\nphases = [\"deposit\", \"cut\", \"compress\", \"shear:2\", \"relax\", "
                           "\"shear:1\"]\ncheckpoint_every = 0\n");
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    const test::Series s = test::read_series(dir / "out" / "run.h5");
    // compress, cycles 1 and 2, the relax (still cycle 2), cycle 3
    CHECK(s["cycle"] == std::vector<double>{0, 1, 2, 2, 3});
    const std::vector<double>& t = s["time"];
    const double period = 2.0 / 10.0;  // omega = 10 pi
    CHECK(t[2] - t[1] == Approx(period).epsilon(1e-12));
    CHECK(t[3] > t[2]);                                       // the relax took time
    CHECK(t[4] - t[3] == Approx(period).epsilon(1e-12));      // and the next cycle is whole
    CHECK(s["kinetic"][3] < s["kinetic"][2]);                 // at rest after relax
    CHECK(test::first_non_finite(s).empty());
    CHECK(!fs::exists(checkpoint_path(dir / "out")));         // checkpoint_every = 0 writes none
}

TEST_CASE("a cell run repeats to the bit with 1, 2 and 3 threads, and resumes exactly on another count",
          "[protocol][checkpoint][threads]") {
    const fs::path dir = test::scratch_dir("checkpoint_threads");
    const fs::path cfg = test::write_file(
        dir / "cell.toml", test::small_cell + "amplitude = 0.1\ncycles = 2\ncheckpoint_every = 1\nframe_every = 1\n");
    struct Restore {
        ~Restore() { set_default_threads(1); }
    } restore;
    for (const int threads : {1, 2, 3}) {
        set_default_threads(threads);
        REQUIRE(run_command(options(cfg, dir / fmt::format("t{}", threads))) == 0);
    }
    CHECK(test::first_difference(dir / "t1" / "run.h5", dir / "t2" / "run.h5") == "");
    CHECK(test::first_difference(dir / "t1" / "run.h5", dir / "t3" / "run.h5") == "");
    {
        const h5::File f(dir / "t3" / "run.h5", h5::File::Mode::read_only);
        CHECK(f.root().attr_int("threads") == 3);
    }
    // Halted on two threads, resumed on three: the same run.
    set_default_threads(2);
    RunOptions halt = options(cfg, dir / "mixed");
    halt.halt_after_cycle = 1;
    REQUIRE(run_command(halt) == 0);
    set_default_threads(3);
    REQUIRE(run_command(resume(cfg, dir / "mixed")) == 0);
    CHECK(test::first_difference(dir / "t1" / "run.h5", dir / "mixed" / "run.h5") == "");
}
