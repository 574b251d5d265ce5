// A cell run's per-row energy balance (issue 21, "a live error estimate"):
// `residual_per_drag` is the ledger residual's change since the previous row
// over the drag dissipated in that interval. The residual is the scheme's
// discretization error of the energy balance, O(dt^2) (notes/validation:
// the energy study's order 2.01 with the paper's drag), so the column is a
// relative error that a production run carries in every row.
#include "shearcell/app/commands.hpp"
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
