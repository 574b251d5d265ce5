// time.dt = "auto" in a cell run (protocol/cell_run.cpp; cell_parts.hpp
// cell_auto_dt): the compress and each shear phase choose their step from the
// contact network at their start, a whole number of steps per cycle, for
// time.error_target (the rms position error of the free grains at
// time.error_horizon = 10 t_c). The run's own error check
// (scene.cell.error_check_every: the cycle's start rerun at dt/2 and dt/4,
// Richardson) measures that very error, so the chosen step is judged by an
// independent measurement, not by the model that chose it. A finer target
// gives a smaller step, and a run halted and resumed repeats the
// uninterrupted one bit for bit.
#include "support/run_files.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <string>

namespace fs = std::filesystem;
using namespace shearcell;

namespace {

std::string auto_cell(double target) {
    return test::small_cell + fmt::format("amplitude = 0.1\ncycles = 2\ncheckpoint_every = 1\nerror_check_every = 1\n"
                                          "[time]\ndt = \"auto\"\nerror_target = {}\n",
                                          target);
}

}  // namespace

TEST_CASE("time.dt = auto in a cell: the shear phase's step meets the target, measured by the run's error check",
          "[protocol][auto_dt]") {
    const fs::path dir = test::scratch_dir("cell_auto_dt");
    const double period = 2.0 / 10.0;  // omega = 10 pi
    std::vector<double> shear_dt;
    for (const double target : {1e-5, 1e-6}) {
        const fs::path out = dir / fmt::format("t{:g}", target);
        REQUIRE(run_command(test::run_options(test::write_file(dir / "cell.toml", auto_cell(target)), out)) == 0);
        const test::Series s = test::read_series(out / "run.h5");
        REQUIRE(s.rows() == 3);  // after compress, cycles 1 and 2
        const std::vector<double>& dt = s["dt"];
        INFO("target " << target << " d: compress dt " << dt[0] << " s, shear dt " << dt[1] << " s");
        // One shear phase: one step, a whole number of them per cycle, and the cycle whole.
        CHECK(dt[2] == dt[1]);
        const double steps = period / dt[1];
        CHECK(std::abs(steps - std::round(steps)) < 1e-6 * steps);
        CHECK(s["time"][2] - s["time"][1] == Approx(period).epsilon(1e-12));
        CHECK(s["cycle"] == std::vector<double>{0, 1, 2});
        // The error check at each cycle's start, at the run's dt: the target met within a factor of two.
        for (const std::size_t r : {std::size_t{1}, std::size_t{2}}) {
            const double e = s["error_dx_rms"][r];
            INFO("row " << r << ": measured rms error " << e << " d (order " << s["error_order"][r] << ")");
            CHECK(e < 2.0 * target);
            CHECK(e > 0.5 * target);
            CHECK(std::abs(s["error_order"][r] - 2.0) < 0.3);  // in the asymptotic range, so e can be trusted
        }
        shear_dt.push_back(dt[1]);
        CHECK(test::first_non_finite(s).empty());
    }
    // e ~ dt^2: ten times finer is sqrt(10) = 3.16 times smaller (up to the rounding to whole steps).
    INFO("shear dt " << shear_dt[0] << " s at 1e-5 d, " << shear_dt[1] << " s at 1e-6 d");
    CHECK(shear_dt[0] / shear_dt[1] == Approx(std::sqrt(10.0)).epsilon(0.05));
}

TEST_CASE("time.dt = auto in a cell: a run halted and resumed repeats the uninterrupted run bit for bit",
          "[protocol][auto_dt][checkpoint]") {
    const fs::path dir = test::scratch_dir("cell_auto_dt_resume");
    const fs::path cfg = test::write_file(dir / "cell.toml", auto_cell(1e-5));
    REQUIRE(run_command(test::run_options(cfg, dir / "ref")) == 0);
    // Halted after compress (the resumed run chooses the shear phase's step) and
    // within the shear phase (it goes on with the step the checkpoint holds).
    for (const int cycle : {0, 1}) {
        const fs::path out = dir / fmt::format("halt{}", cycle);
        REQUIRE(run_command(test::run_options(cfg, out, cycle)) == 0);
        REQUIRE(run_command(test::run_options(cfg, {}, -1, out)) == 0);
        INFO("halted after cycle " << cycle);
        CHECK(test::first_difference(dir / "ref" / "run.h5", out / "run.h5") == "");
    }
}
