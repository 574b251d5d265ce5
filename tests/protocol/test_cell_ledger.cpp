// A cell run's per-row energy balance (issue 21, "a live error estimate"):
// `residual_per_drag` is the ledger residual's change since the previous row
// over the drag dissipated in that interval. The residual is the scheme's
// discretization error of the energy balance, O(dt^2) (notes/validation:
// the energy study's order 2.01 with the paper's drag), so the column is a
// relative error that a production run carries in every row.
#include "shearcell/app/commands.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "support/run_files.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace shearcell;

namespace {

test::Series one_cycle(const std::string& name, int steps_per_cycle) {
    const fs::path dir = test::scratch_dir(name);
    const std::string text = "[scene]\nkind = \"cell\"\n[scene.cell]\nedge = 4.0\nseed = 1\namplitude = 0.1\n"
                             "omega = 31.41592653589793\nsteps_per_cycle = " +
                             std::to_string(steps_per_cycle) + "\ncycles = 1\ncheckpoint_every = 0\n"
                             "[analysis]\nenabled = false\n";
    RunOptions o;
    o.config = test::write_file(dir / "cell.toml", text);
    o.out = dir / "out";
    REQUIRE(run_command(o) == 0);
    return test::read_series(dir / "out" / "run.h5");
}

}  // namespace

TEST_CASE("a cell run's residual_per_drag is each interval's residual over its drag and falls with dt",
          "[protocol][cell][ledger]") {
    const test::Series a = one_cycle("cell_ledger_dt", 9120), b = one_cycle("cell_ledger_dt2", 18240);
    for (const test::Series* s : {&a, &b}) {
        REQUIRE(s->rows() == 2);  // after compress, after the cycle
        const auto& res = (*s)["ledger_residual"];
        const auto& drag = (*s)["drag_dissipated"];
        const auto& rel = (*s)["residual_per_drag"];
        // The first row's interval starts at the cut cell, where the ledger is zero.
        CHECK(rel[0] == res[0] / drag[0]);
        CHECK(rel[1] == (res[1] - res[0]) / (drag[1] - drag[0]));
        // The interval's error is a small part of what drag dissipated in it.
        CHECK(std::abs(rel[1]) < 2e-3);
    }
    // Halving dt shrinks it by about 4 (order 2). The two runs pour their own
    // packings (the pour's dt follows the cell's), so this is one draw of a
    // scattered ratio: 3.9, 5.3 and 6.5 for seeds 1, 2 and 3; a column that
    // did not measure the discretization error would not fall with dt.
    const double ratio = a["residual_per_drag"][1] / b["residual_per_drag"][1];
    INFO("residual_per_drag " << a["residual_per_drag"][1] << " at dt, " << b["residual_per_drag"][1] << " at dt/2");
    CHECK(ratio > 2.5);
    CHECK(ratio < 10.0);
}

// scene.cell.error_check_every: copies of a cycle's start stepped over 10
// binary collision times at dt, dt/2 and dt/4. The run itself must not change (every column
// and frame the same to the bit), and the copies must show the scheme's
// order 2 (the timestep study's 2.02 at this horizon), or the Richardson
// estimate error_dx = (4/3) |x(dt) - x(dt/2)| is not the error of x(dt).
TEST_CASE("a cell run's error checks leave the run unchanged and see order 2", "[protocol][cell][ledger]") {
    const fs::path dir = test::scratch_dir("cell_error_check");
    const std::string base = "[scene]\nkind = \"cell\"\n[scene.cell]\nedge = 4.0\nseed = 1\namplitude = 0.1\n"
                             "omega = 31.41592653589793\nsteps_per_cycle = 4560\ncycles = 3\ncheckpoint_every = 0\n"
                             "frame_every = 3\n";
    RunOptions plain, checked;
    plain.config = test::write_file(dir / "plain.toml", base + "[analysis]\nenabled = false\n");
    plain.out = dir / "plain";
    checked.config = test::write_file(dir / "checked.toml", base + "error_check_every = 1\n[analysis]\nenabled = false\n");
    checked.out = dir / "checked";
    REQUIRE(run_command(plain) == 0);
    REQUIRE(run_command(checked) == 0);
    const test::Series a = test::read_series(plain.out / "run.h5"), b = test::read_series(checked.out / "run.h5");
    REQUIRE(a.rows() == 4);
    REQUIRE(b.rows() == 4);
    for (const std::string& n : a.names) {
        if (n == "grain_steps_per_s") continue;
        INFO(n);
        CHECK(a[n] == b[n]);
    }
    {
        const h5::File fa(plain.out / "run.h5", h5::File::Mode::read_only);
        const h5::File fb(checked.out / "run.h5", h5::File::Mode::read_only);
        for (const char* d : {"frames/cycle_3/position", "frames/cycle_3/velocity", "frames/final/position"}) {
            INFO(d);
            CHECK(fa.root().read_doubles(d) == fb.root().read_doubles(d));
        }
    }
    CHECK(b["error_cycle"] == std::vector<double>{0, 1, 2, 3});
    for (std::size_t r = 1; r < b.rows(); ++r) {
        INFO("row " << r << ": error_dx " << b["error_dx"][r] << " d, order " << b["error_order"][r]);
        // 2 +- 0.3, the timestep study's bound for its fitted orders.
        CHECK(b["error_order"][r] > 1.7);
        CHECK(b["error_order"][r] < 2.3);
        // At the paper's dt the position error at this horizon is far below the
        // overlap scale P d / k = 4.4e-3 d (the timestep study: 6.2e-4 d, L = 8 d).
        CHECK(b["error_dx"][r] > 0.0);
        CHECK(b["error_dx"][r] < 1e-3);
        CHECK(b["error_dx_rms"][r] > 0.0);
        CHECK(b["error_dx_rms"][r] <= b["error_dx"][r]);
        CHECK(b["error_dphi"][r] < 1e-5);
    }
}
