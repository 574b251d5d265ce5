// The commands behind the CLI, end to end on tiny scenes: `run` writes a
// complete run file whose config reads back, refuses to overwrite without
// force, names the key and file of a bad config, keeps a failed run's file
// (finite, with the reason); `convert` exports the final frame losslessly.
#include "shearcell/app/commands.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/io/frame_io.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/scene_setup.hpp"
#include "shearcell/io/lammps_data.hpp"
#include "shearcell/io/xyz.hpp"
#include "support/messages.hpp"
#include "support/run_files.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace shearcell;
using test::first_non_finite;
using test::read_series;
using test::Series;
using test::write_file;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

// 100 free grains in a periodic box, no gravity, 200 steps of the paper's dt:
// about 20 collision times, a few milliseconds of work.
const char* const tiny_box = R"(# tiny box for tests/io/test_run_command.cpp
[scene.box]
grains = 100
volume_fraction = 0.5
seed = 3
initial_speed = 0.05   # m/s
[forces]
gravity = 0.0
[time]
steps = 200
[output]
sample_every = 20
)";

bool same_bits(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
    return a.cols() == b.cols() &&
           std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(double)) == 0;
}

// A small shear cell (L = 5 d) with a fast cycle (omega = 10 pi over 4560 steps:
// the paper's dt), plus the given scene.cell lines.
const std::string& small_cell = test::small_cell;

RunOptions options(const fs::path& config, const fs::path& out, std::vector<std::string> overrides = {},
                   bool force = false) {
    RunOptions o;
    o.config = config;
    o.out = out;
    o.overrides = std::move(overrides);
    o.force = force;
    return o;
}

}  // namespace

TEST_CASE("run writes a complete run file: finite time series, config that parses back", "[app][run]") {
    const fs::path dir = test::scratch_dir("run_command_basic");
    const fs::path cfg = write_file(dir / "tiny.toml", tiny_box);
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);

    const fs::path file = dir / "out" / "run.h5";
    REQUIRE(fs::exists(file));
    CHECK_FALSE(fs::exists(dir / "out" / "run.h5.tmp"));
    {
        const h5::File f(file, h5::File::Mode::read_only);
        CHECK(f.root().attr_string("format") == "shearcell-run");
        CHECK(f.root().attr_string("status") == "completed");
        CHECK(f.root().exists("frames/final/position"));

        // The stored config is the fully resolved one: it parses back to the
        // same text, and holds what the file and the defaults said.
        const std::string stored = f.root().read_string("config");
        const Config back = parse_config(stored, "run.h5:/config");
        CHECK(to_toml(back) == stored);
        CHECK(back.scene.box.grains == 100);
        CHECK(back.time.steps == 200);
        CHECK(back.forces.gravity == 0.0);
        CHECK(back.material.stiffness == 654.0);  // a default, written out
    }

    const Series s = read_series(file);
    CHECK(first_non_finite(s).empty());
    // One row at step 0, then one every sample_every = 20 steps.
    REQUIRE(s.rows() == 11);
    CHECK(s["step"].front() == 0.0);
    CHECK(s["step"].back() == 200.0);
    SHEARCELL_CHECK_CLOSE(s["time"].back(), 200 * (2.0 / 45600.0), 1e-12);
    // Drag only removes energy, and the ledger closes to a small fraction of it.
    CHECK(s["kinetic"].back() < s["kinetic"].front());
    CHECK(s["drag_dissipated"].back() > 0.0);
    CHECK(std::abs(s["ledger_residual"].back()) < 0.05 * s["kinetic"].front());
}

TEST_CASE("run refuses to overwrite without --force and leaves the old file as it was", "[app][run]") {
    const fs::path dir = test::scratch_dir("run_command_overwrite");
    const fs::path cfg = write_file(dir / "tiny.toml", tiny_box);
    const fs::path file = dir / "out" / "run.h5";
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    const std::string before = shearcell::test::file_bytes(file);
    REQUIRE_FALSE(before.empty());

    const std::string msg =
        shearcell::test::message_of<InputError>([&] { (void)run_command(options(cfg, dir / "out", {"time.steps=100"})); });
    CHECK_THAT(msg, Contains("--force"));
    CHECK_THAT(msg, Contains("run.h5"));
    CHECK(shearcell::test::file_bytes(file) == before);
    CHECK_FALSE(fs::exists(dir / "out" / "run.h5.tmp"));

    // With force the new run replaces it.
    REQUIRE(run_command(options(cfg, dir / "out", {"time.steps=100"}, true)) == 0);
    CHECK(shearcell::test::file_bytes(file) != before);
    const Series s = read_series(file);
    CHECK(s.rows() == 6);
    CHECK(s["step"].back() == 100.0);
    const h5::File f(file, h5::File::Mode::read_only);
    CHECK(parse_config(f.root().read_string("config"), "run.h5:/config").time.steps == 100);
}

TEST_CASE("run names the key and the file of a bad config, and writes nothing", "[app][run]") {
    const fs::path dir = test::scratch_dir("run_command_bad_config");
    const fs::path out = dir / "out";

    SECTION("an unknown key") {
        const fs::path cfg = write_file(dir / "typo.toml", std::string(tiny_box) + "[neighbor]\nskim = 0.1\n");
        const std::string msg = shearcell::test::message_of<InputError>([&] { (void)run_command(options(cfg, out)); });
        CHECK_THAT(msg, Contains("neighbor.skim"));
        CHECK_THAT(msg, Contains("typo.toml"));
    }
    SECTION("k <= 0 in the file") {
        const fs::path cfg = write_file(dir / "soft.toml", std::string(tiny_box) + "[material]\nstiffness = 0.0\n");
        const std::string msg = shearcell::test::message_of<InputError>([&] { (void)run_command(options(cfg, out)); });
        CHECK_THAT(msg, Contains("material.stiffness"));
        CHECK_THAT(msg, Contains("soft.toml"));
    }
    SECTION("k <= 0 from --set") {
        const fs::path cfg = write_file(dir / "tiny.toml", tiny_box);
        const std::string msg =
            shearcell::test::message_of<InputError>([&] { (void)run_command(options(cfg, out, {"material.stiffness=-654"})); });
        CHECK_THAT(msg, Contains("material.stiffness"));
        CHECK_THAT(msg, Contains("-654"));
        CHECK_THAT(msg, Contains("tiny.toml"));
    }
    SECTION("info checks the same way") {
        const fs::path cfg = write_file(dir / "tiny.toml", tiny_box);
        const std::string msg =
            shearcell::test::message_of<InputError>([&] { (void)info_command(cfg, {"time.dt=0"}); });
        CHECK_THAT(msg, Contains("time.dt"));
        CHECK_THAT(msg, Contains("tiny.toml"));
    }
    CHECK_FALSE(fs::exists(out));
}

TEST_CASE("a run stopped by a guard keeps a finite file whose status says why", "[app][run][guard]") {
    // dt = 0.2 ms is below the pair stability limit 2/sqrt(2k/m) = 0.247 ms (so
    // the run starts) but far above the contact network's, 2/omega_max with
    // omega_max ~ sqrt(z) omega0: contact oscillations grow every step.
    const fs::path dir = test::scratch_dir("run_command_blow_up");
    const fs::path cfg = write_file(dir / "tiny.toml", tiny_box);
    std::vector<std::string> overrides{"time.dt=2e-4", "guard.hard_overlap=0.05", "output.sample_every=1"};
    std::string guard_key;
    SECTION("the energy guard") { guard_key = "guard.energy_growth"; }
    SECTION("the overlap guard, with the energy guard out of the way") {
        // Grains at 3 m/s: a binary contact reaches v / (omega0 d) ~ 0.17 d.
        overrides.emplace_back("guard.energy_growth=1e300");
        overrides.emplace_back("scene.box.initial_speed=3");
        guard_key = "guard.hard_overlap";
    }
    const std::string msg = shearcell::test::message_of<BlowUpError>([&] { (void)run_command(options(cfg, dir / "out", overrides)); });
    CHECK_THAT(msg, Contains(guard_key));
    CHECK_THAT(msg, Contains("step "));

    const fs::path file = dir / "out" / "run.h5";
    REQUIRE(fs::exists(file));
    CHECK_FALSE(fs::exists(dir / "out" / "run.h5.tmp"));
    const Series s = read_series(file);
    CHECK(s.rows() >= 1);
    CHECK(first_non_finite(s).empty());
    const h5::File f(file, h5::File::Mode::read_only);
    const std::string status = f.root().attr_string("status");
    CHECK_THAT(status, StartsWith("failed"));
    CHECK_THAT(status, Contains(guard_key));
    CHECK_FALSE(f.root().exists("frames/final"));  // the bad state is not written
}

TEST_CASE("a time step above the binary-contact stability limit is refused before anything is written", "[app][run]") {
    const fs::path dir = test::scratch_dir("run_command_dt_limit");
    const fs::path cfg = write_file(dir / "tiny.toml", tiny_box);
    const std::string msg = shearcell::test::message_of<InputError>(
        [&] { (void)run_command(options(cfg, dir / "out", {"time.dt=1e-3"})); });
    CHECK_THAT(msg, Contains("time.dt = 0.001 s"));
    CHECK_THAT(msg, Contains("stability limit"));
    CHECK_THAT(msg, Contains("tiny.toml"));
    CHECK_FALSE(fs::exists(dir / "out"));
}

TEST_CASE("a shear cell without gravity or without drag is refused before anything is written", "[app][run][cell]") {
    // Nothing pours without gravity, and nothing comes to rest without drag
    // (frictionless, undamped contacts): both are refused by name at once,
    // not after a pour that never settles.
    const fs::path dir = test::scratch_dir("run_command_cell_refused");
    const fs::path cfg = write_file(dir / "cell.toml", "[scene]\nkind = \"cell\"\n");
    const std::string no_drag = shearcell::test::message_of<InputError>(
        [&] { (void)run_command(options(cfg, dir / "out", {"material.drag=0"})); });
    CHECK_THAT(no_drag, Contains("material.drag > 0"));
    CHECK_THAT(no_drag, Contains("cell.toml"));
    const std::string no_gravity = shearcell::test::message_of<InputError>(
        [&] { (void)run_command(options(cfg, dir / "out", {"forces.gravity=0"})); });
    CHECK_THAT(no_gravity, Contains("forces.gravity > 0"));
    CHECK_FALSE(fs::exists(dir / "out"));
}

TEST_CASE("convert exports the final frame to extended XYZ and LAMMPS data losslessly", "[app][convert]") {
    const fs::path dir = test::scratch_dir("run_command_convert");
    const fs::path cfg = write_file(dir / "tiny.toml", tiny_box);
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    const fs::path run = dir / "out" / "run.h5";
    const Snapshot frame = read_run_frame(run, "final");
    REQUIRE(frame.grains.size() == 100);
    // Positions in files are wrapped into the box on periodic axes (the engine
    // itself wraps only at neighbour rebuilds).
    for (Eigen::Index i = 0; i < frame.grains.cols(); ++i)
        for (int a = 0; a < 3; ++a) {
            CHECK(frame.grains.x(a, i) >= frame.box.lo[a]);
            CHECK(frame.grains.x(a, i) < frame.box.hi[a]);
        }

    ConvertOptions conv;
    conv.in = run;

    conv.out = dir / "final.xyz";
    REQUIRE(convert_command(conv) == 0);
    const Snapshot xyz = read_xyz(conv.out);
    REQUIRE(xyz.grains.size() == frame.grains.size());
    CHECK(same_bits(xyz.grains.x, frame.grains.x));
    CHECK(same_bits(xyz.grains.v, frame.grains.v));
    CHECK(xyz.grains.id == frame.grains.id);
    CHECK(xyz.box.periodic == frame.box.periodic);
    CHECK(xyz.box.lo == frame.box.lo);

    conv.out = dir / "final.data";
    REQUIRE(convert_command(conv) == 0);
    const Snapshot lmp = read_lammps_data(conv.out, frame.box.periodic);
    REQUIRE(lmp.grains.size() == frame.grains.size());
    CHECK(same_bits(lmp.grains.x, frame.grains.x));
    CHECK(same_bits(lmp.grains.v, frame.grains.v));
    CHECK(lmp.grains.image == frame.grains.image);
    CHECK(lmp.grains.type == frame.grains.type);
    CHECK(lmp.box.lo == frame.box.lo);
    CHECK(lmp.box.hi == frame.box.hi);

    // An existing output is not overwritten without force.
    const std::string before = shearcell::test::file_bytes(conv.out);
    CHECK_THAT(shearcell::test::message_of<InputError>([&] { (void)convert_command(conv); }), Contains("--force"));
    CHECK(shearcell::test::file_bytes(conv.out) == before);
    conv.force = true;
    CHECK(convert_command(conv) == 0);
}

TEST_CASE("the example configs load, and the imported bed runs a few steps", "[app][run][examples]") {
    // The source tree, found from this file (tests/io/ -> the repository root).
    const fs::path root = fs::path(__FILE__).parent_path().parent_path().parent_path();
    const fs::path dir = test::scratch_dir("run_command_examples");
    for (const char* name : {"configs/examples/box.toml", "configs/examples/bed.toml"}) {
        INFO(name);
        CHECK_NOTHROW((void)load_config(root / name));
    }
    REQUIRE(run_command(options(root / "configs/examples/bed.toml", dir / "bed", {"time.steps=50"})) == 0);
    const Snapshot s = read_run_frame(dir / "bed" / "run.h5", "final");
    CHECK(s.grains.count(Role::fixed) == 64);
    CHECK(s.grains.count(Role::free) == 200);
    CHECK(s.box.periodic == std::array<bool, 3>{true, false, true});
}

// The shear-cell protocol end to end: pour, cut, compress, one cycle. A small
// cell (L = 5 d) and a fast cycle (omega = 10 pi, 4560 steps: the paper's dt).
TEST_CASE("a shear-cell run pours, compresses and shears, one row per cycle", "[app][run][cell]") {
    const fs::path dir = test::scratch_dir("run_command_cell");
    const fs::path cfg = write_file(dir / "cell.toml", small_cell + R"(cycles = 1
frame_every = 1
)");
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    const fs::path file = dir / "out" / "run.h5";
    const Series s = read_series(file);
    REQUIRE(s.rows() == 2);  // after compress, and after the cycle
    CHECK(first_non_finite(s).empty());
    CHECK(s["cycle"][1] == 1.0);
    // After compress the bottom carries P L^2 - m_b g (Q = 0 at rest, to 1e-3).
    const double load = 954.0 * (5.0 * 3e-3) * (5.0 * 3e-3);
    CHECK(-s["bottom_force"][0] == Approx(load).epsilon(0.05));  // minus the wall's weight, a few %
    for (std::size_t r = 0; r < 2; ++r) {
        CHECK(s["phi"][r] > 0.55);
        CHECK(s["phi"][r] < 0.70);
        CHECK(s["max_overlap"][r] < 0.05);
    }
    CHECK(s["wall_steps"][1] > s["wall_steps"][0]);  // CVODE advanced the wall through the cycle
    const h5::File f(file, h5::File::Mode::read_only);
    CHECK(f.root().attr_string("status") == "completed");
    CHECK(f.root().exists("frames/final"));
    CHECK(f.root().exists("frames/cycle_0"));
    CHECK(f.root().exists("frames/cycle_1"));
    // Every free grain of the cut is still inside the cell at every row.
    const std::vector<std::int64_t> roles = f.root().read_ints("frames/final/role");
    const auto n_free = static_cast<double>(std::count(roles.begin(), roles.end(), 0));
    CHECK(n_free > 100);
    for (const double n : s["free_inside"]) CHECK(n == n_free);
}

TEST_CASE("a shear-cell run with the affine fluid: the fluid follows the walls and the ledger books its work",
          "[app][run][cell]") {
    const fs::path dir = test::scratch_dir("run_command_cell_affine");
    // The cell sets the fluid's rate and reference height; a user's values are refused.
    const fs::path bad = write_file(dir / "bad.toml", small_cell + "[forces.fluid]\nmodel = \"affine\"\nshear_rate = 2.0\n");
    const std::string msg = shearcell::test::message_of<InputError>([&] { (void)run_command(options(bad, dir / "bad")); });
    CHECK_THAT(msg, Contains("forces.fluid.shear_rate") && Contains("bad.toml"));
    CHECK_FALSE(fs::exists(dir / "bad"));

    const fs::path cfg = write_file(dir / "cell.toml", small_cell + "amplitude = 0.1\ncycles = 2\n[forces.fluid]\nmodel = \"affine\"\n");
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    const Series s = read_series(dir / "out" / "run.h5");
    CHECK(first_non_finite(s).empty());
    // Still before the shear starts, then working on the grains; the ledger
    // closes with it to the same O(dt^2) fraction as without (< 2 % here).
    CHECK(s["fluid_work"][0] == 0.0);
    CHECK(s["fluid_work"][2] != 0.0);
    const double scale = std::abs(s["work_driven"][2]) + std::abs(s["fluid_work"][2]) + s["drag_dissipated"][2];
    CHECK(std::abs(s["ledger_residual"][2] - s["ledger_residual"][0]) < 0.02 * scale);
}

// The paper's second protocol (SM Fig. S4): after each cycle the walls are held
// at theta = 0 and the grains brought to rest before the next cycle.
TEST_CASE("relax after each cycle leaves the grains at rest at every cycle end", "[app][run][cell]") {
    const fs::path dir = test::scratch_dir("run_command_cell_relax");
    const fs::path cfg = write_file(dir / "cell.toml", small_cell + R"(amplitude = 0.1
cycles = 2
relax_each_cycle = true
)");
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    const Series s = read_series(dir / "out" / "run.h5");
    REQUIRE(s.rows() == 3);
    // At rest: kinetic energy per grain below settle m g d = 1e-6 * 5.9e-7 J.
    // The cell of L = 5 d holds ~230 free grains; 1e-9 J in all is far above
    // that bound and far below a sheared packing's.
    for (std::size_t r = 1; r < 3; ++r) CHECK(s["kinetic"][r] < 1e-9);
    CHECK(s["time"][2] - s["time"][1] > 4560 * 2.0 / 45600.0);  // the relax took time beyond the cycle
}

// The paper's claim that gravity is not essential: pour with gravity, then
// compress and shear at g = 0. At rest the bottom then carries exactly P L^2
// (no wall weight), and the gravitational energy is zero from the cut on.
TEST_CASE("a shear cell with gravity off after the deposit carries P L^2 on the bottom", "[app][run][cell]") {
    const fs::path dir = test::scratch_dir("run_command_cell_g0");
    const fs::path cfg = write_file(dir / "cell.toml", small_cell + R"(cycles = 1
gravity_after_deposit = false
)");
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    const Series s = read_series(dir / "out" / "run.h5");
    REQUIRE(s.rows() == 2);
    const double load = 954.0 * (5.0 * 3e-3) * (5.0 * 3e-3);
    CHECK(-s["bottom_force"][0] == Approx(load).epsilon(1e-3));  // |Q| < 1e-3 P L^2 at rest
    CHECK(s["gravity"][0] == 0.0);
    CHECK(s["gravity"][1] == 0.0);
    CHECK(first_non_finite(s).empty());
}

// The analysis (issue 4) in cell runs: the time series' phi is the Voronoi
// phi (the mean of phi_local over free grains, the paper's) at every row, next
// to phi_occupied; the frames carry per-grain arrays; analysis.enabled = false
// removes both. A poured, compressed random packing sits near random close
// packing (0.60 to 0.66) and is hardly crystalline (under 10 %), with <q6>
// about 0.41 for area-weighted Voronoi neighbours (spec section 2).
TEST_CASE("a cell run samples the Voronoi phi and the order parameters into its rows and frames", "[app][run][cell][analysis]") {
    const fs::path dir = test::scratch_dir("run_command_cell_analysis");
    const fs::path cfg = write_file(dir / "cell.toml", small_cell + "cycles = 1\nframe_every = 1\n");
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    const Series s = read_series(dir / "out" / "run.h5");
    REQUIRE(s.rows() == 2);
    for (std::size_t r = 0; r < s.rows(); ++r) {
        CHECK(s["phi"][r] > 0.60);
        CHECK(s["phi"][r] < 0.66);
        CHECK(s["phi_weighted"][r] > 0.60);
        CHECK(s["phi"][r] < s["phi_occupied"][r]);  // the walls' rough surface is in the occupied region, not in the cells
        CHECK(s["q6_mean"][r] > 0.38);
        CHECK(s["q6_mean"][r] < 0.45);
        CHECK(s["crystalline_fraction"][r] < 0.1);
        CHECK(s["n_q_undefined"][r] == 0.0);
    }
    const h5::File f(dir / "out" / "run.h5", h5::File::Mode::read_only);
    for (const char* frame : {"frames/cycle_0", "frames/cycle_1", "frames/final"}) {
        INFO(frame);
        const h5::Group a = f.root().open_group(std::string(frame) + "/analysis");
        const std::vector<double> phi_local = a.read_doubles("phi_local");
        CHECK(phi_local.size() == static_cast<std::size_t>(a.attr_double("n_free")));
    }
    // The frame's mean is the row's phi (the same state: the last row and "final").
    CHECK(f.root().open_group("frames/final/analysis").attr_double("phi_mean") == s["phi"][1]);

    const fs::path off = write_file(dir / "off.toml", small_cell + "cycles = 1\n[analysis]\nenabled = false\n");
    REQUIRE(run_command(options(off, dir / "off")) == 0);
    const Series so = read_series(dir / "off" / "run.h5");
    CHECK(std::find(so.names.begin(), so.names.end(), "phi") == so.names.end());
    CHECK(std::find(so.names.begin(), so.names.end(), "phi_occupied") != so.names.end());
    const h5::File fo(dir / "off" / "run.h5", h5::File::Mode::read_only);
    CHECK_FALSE(fo.root().exists("frames/final/analysis"));
}

// relax_method = "fire": FIRE velocity mixing on the run's own steps brings the
// sheared packing to the same kind of rest (the settle criteria) in fewer steps
// than the drag alone, and the kinetic energy it removes is booked (quenched),
// so the ledger still closes.
TEST_CASE("a relax phase with FIRE reaches rest sooner than damped dynamics, with the ledger closed", "[app][run][cell]") {
    const fs::path dir = test::scratch_dir("run_command_relax_fire");
    std::vector<double> relax_time;
    for (const char* method : {"damped", "fire"}) {
        const fs::path cfg = write_file(dir / (std::string(method) + ".toml"),
                                        small_cell + "amplitude = 0.1\nphases = [\"deposit\", \"cut\", \"compress\", "
                                                     "\"shear:1\", \"relax\"]\ncheckpoint_every = 0\nrelax_method = \"" +
                                            method + "\"\n[analysis]\nenabled = false\n");
        REQUIRE(run_command(options(cfg, dir / method)) == 0);
        const Series s = read_series(dir / method / "run.h5");
        REQUIRE(s.rows() == 3);  // compress, cycle 1, relax
        relax_time.push_back(s["time"][2] - s["time"][1]);
        INFO(method << ": relax " << relax_time.back() << " s, quenched " << s["quenched"][2] << " J");
        // At rest: kinetic energy per free grain below settle m g d = 5.9e-10 J.
        CHECK(s["kinetic"][2] / s["free_inside"][2] < 1e-6 * 2e-5 * 9.81 * 3e-3);
        CHECK(std::abs(s["ledger_residual"][2]) < 0.02 * std::abs(s["work_driven"][2]));
        if (std::string(method) == "damped") CHECK(s["quenched"][2] == 0.0);
        else CHECK(s["quenched"][2] > 0.0);
    }
    INFO("relax took " << relax_time[0] << " s damped, " << relax_time[1] << " s with FIRE");
    CHECK(relax_time[1] < 0.5 * relax_time[0]);
}

// time.dt = "auto": the run takes the step the chooser gives for the scene's
// network at t = 0 (core/auto_dt.hpp), records it, and runs at it.
TEST_CASE("a box run with time.dt = \"auto\" runs at the chosen step and records it", "[app][run][auto_dt]") {
    const fs::path dir = test::scratch_dir("run_command_auto_dt");
    const fs::path cfg = write_file(dir / "tiny.toml", tiny_box);
    const std::vector<std::string> set{"time.dt=\"auto\"", "time.error_target=1e-6"};
    REQUIRE(run_command(options(cfg, dir / "out", set)) == 0);
    const Config c = load_config(cfg, set);
    EngineSettings s = engine_settings(c);
    const AutoDtChoice expected = resolve_auto_dt(c, build_scene(c), s);
    REQUIRE(expected.network.contacts > 0);
    const h5::File f(dir / "out" / "run.h5", h5::File::Mode::read_only);
    CHECK(f.root().attr_double("dt_auto") == expected.choice.dt);
    CHECK(f.root().attr_double("dt_auto_predicted_error") == Approx(1e-6).epsilon(1e-12));
    CHECK(parse_config(f.root().read_string("config"), "run.h5:/config").time.dt.automatic);
    const Series series = read_series(dir / "out" / "run.h5");
    CHECK(series["time"].back() == 200.0 * expected.choice.dt);
    // A target this fine asks for a step below the paper's.
    CHECK(expected.choice.dt < 2.0 / 45600.0);
}
