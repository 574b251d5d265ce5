// The overlaps of a sheared cell stay at the pressure scale (issue 15): a small
// cell with the defaults (random walls, fixed corners with corner blocks of
// 1 d) sheared at A = 0.1 keeps its largest overlap, at every step of every
// cycle (the exact peak of the overlap monitor), below 8 P d / k.
//
// Why 8 P d / k (0.035 d at the paper's P and k): a loaded packing's contacts
// hold P d / k on average and its strongest force chains a few times that, and
// the shear at this rate adds collisions at the walls' speed. The bound lies
// below the squeeze of a grain wedged in an open bottom corner, whose angle
// closes from 90 degrees to 90 - A: (d/2)(1/sin(pi/4 - A/2) - sqrt 2) = 0.039 d
// at A = 0.1 (cell/geometry.hpp). Measured in this cell: 0.028 d with the
// defaults; 0.038-0.040 d with fixed corners but no corner blocks, and 0.031-
// 0.039 d with the sliding corners of before issue 15 (both fail this test).
//
// The cell is L = 8 d at omega = 10 pi (a cycle of 4560 steps, some 0.4 s of
// one core); it does not compact in a test's time (phi_occupied 0.634-0.635
// over 80 cycles, after the shear's first dilation), so the growth of a corner
// pinch with compaction is covered by the corners' kinematics test
// (tests/core/test_cell_drive.cpp) and the paper's runs (notes/cell-geometry.md).
#include "shearcell/app/commands.hpp"
#include "support/run_files.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace shearcell;

TEST_CASE("a sheared cell's largest overlap stays below 8 P d / k at every step of 80 cycles",
          "[protocol][cell][overlap]") {
    const fs::path dir = test::scratch_dir("cell_overlaps");
    const std::string text = "[scene]\nkind = \"cell\"\n[scene.cell]\nedge = 8.0\nseed = 1\n"
                             "omega = 31.41592653589793\nsteps_per_cycle = 4560\namplitude = 0.1\ncycles = 80\n"
                             "[analysis]\nenabled = false\n";
    RunOptions o;
    o.config = test::write_file(dir / "cell.toml", text);
    o.out = dir / "out";
    REQUIRE(run_command(o) == 0);
    const test::Series s = test::read_series(dir / "out" / "run.h5");
    const double pressure_scale = 954.0 * 3e-3 / 654.0;  // P d / k, in d: 4.38e-3
    const double bound = 8.0 * pressure_scale;
    REQUIRE(s.rows() == 81);
    double worst = 0.0;
    std::size_t at = 0;
    for (std::size_t r = 0; r < s.rows(); ++r)
        if (s["peak_overlap"][r] > worst) {
            worst = s["peak_overlap"][r];
            at = r;
        }
    INFO("largest overlap " << worst << " d at row " << at << " (" << worst / pressure_scale
                            << " P d / k), at (" << s["peak_x"][at] << ", " << s["peak_y"][at] << ") d");
    CHECK(worst < bound);
    CHECK(s["overlap_warnings"][s.rows() - 1] == 0.0);  // never past 0.25 of the hard bound (0.05 d)
    CHECK(s["free_inside"][s.rows() - 1] == s["free_inside"][0]);
    // The bound is not idle: the shear raises the peaks well above the compressed packing's.
    CHECK(s["peak_overlap"][0] < 0.5 * worst);
}
