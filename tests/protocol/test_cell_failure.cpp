// A cell run stopped by a guard keeps what a user needs to look at the failure
// (protocol/cell_run.hpp): the run file is marked failed, its last row is the
// state at the failure, and the frame "failed" holds that state with its
// analysis; the guard's message names both grains, what they are and where.
// And the overlap monitor (core/overlap_monitor.hpp) warns before the guard.
#include "shearcell/app/commands.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "support/run_files.hpp"
#include "support/tolerance.hpp"

#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>
#include <string>

namespace fs = std::filesystem;
using namespace shearcell;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

TEST_CASE("a guard stop writes the failed frame, a last row, and names both grains", "[protocol][cell][guards]") {
    const fs::path dir = test::scratch_dir("cell_failure");
    // A hard bound the sheared packing passes in its first cycle at this fast
    // rate, above the pour's overlaps (0.016 d at the container's walls) and
    // the compressed packing's (0.009 d): the cell of before issue 15 (sliding
    // corners, no corner blocks), whose bottom corners squeeze a grain by
    // 0.035-0.039 d every cycle at omega = 10 pi.
    const std::string text = test::small_cell +
                             "amplitude = 0.1\ncycles = 6\ncorners = \"sliding\"\ncorner_height = 0.0\n"
                             "[guard]\nhard_overlap = 0.03\nwarn_fraction = 0.5\n";
    RunOptions o;
    o.config = test::write_file(dir / "cell.toml", text);
    o.out = dir / "out";
    std::string message;
    try {
        (void)run_command(o);
        FAIL("the run was expected to stop at the hard bound");
    } catch (const BlowUpError& e) {
        message = e.what();
    }
    INFO(message);
    // "overlap 0.03 d between grains I and J exceeds ...: grain I is a free grain at (x, y, z) d, grain J is a
    // <wall> grain at (...) d"
    const std::regex who(R"(between grains (\d+) and (\d+) exceeds the hard bound 0\.03 d \(guard\.hard_overlap\): )"
                         R"(grain \d+ is an? (free|left sidewall|right sidewall|bottom wall|top wall) grain at )"
                         R"(\([-0-9.]+, [-0-9.]+, [-0-9.]+\) d, grain \d+ is an? (free|left sidewall|right sidewall|)"
                         R"(bottom wall|top wall) grain at \(([-0-9.]+), ([-0-9.]+), ([-0-9.]+)\) d)");
    std::smatch m;
    REQUIRE(std::regex_search(message, m, who));
    const long id_i = std::stol(m[1]), id_j = std::stol(m[2]);

    const h5::File f(dir / "out" / "run.h5", h5::File::Mode::read_only);
    CHECK_THAT(f.root().attr_string("status"), StartsWith("failed: ") && Contains("hard bound"));
    const h5::Group frame = f.root().open_group("frames").open_group("failed");
    CHECK(frame.attr_string("stopped_by") == message);
    CHECK(frame.exists("analysis"));
    // The frame is the state the guard saw: the two grains overlap past the bound.
    const std::vector<std::int64_t> ids = frame.read_ints("id");
    const std::vector<double> x = frame.read_doubles("position");
    const std::vector<double> box = f.root().open_group("frames").open_group("failed").attr_doubles("box_hi");
    auto at = [&](long id) {
        const auto k = static_cast<std::size_t>(std::find(ids.begin(), ids.end(), id) - ids.begin());
        REQUIRE(k < ids.size());
        return Eigen::Vector3d(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
    };
    Eigen::Vector3d sep = at(id_i) - at(id_j);
    sep.z() -= box[2] * std::round(sep.z() / box[2]);  // periodic in z
    const double overlap = 1.0 - sep.norm() / 3e-3;
    CHECK(overlap > 0.03);
    CHECK(overlap < 0.032);
    // The message's position of grain J is the frame's, in d.
    SHEARCELL_CHECK_CLOSE(std::stod(m[5]), at(id_j).x() / 3e-3, 1e-3, 1.0);
    SHEARCELL_CHECK_CLOSE(std::stod(m[6]), at(id_j).y() / 3e-3, 1e-3, 1.0);

    // The last row is at the failure: within a cycle, its peak past the bound,
    // every value finite; the monitor warned in the shear before the guard
    // (at 0.5 of the bound, 0.015 d: none after compress, whose largest overlap
    // is 0.009 d; the failed state itself is the guard's to report), and its
    // largest sampled contact is the guard's pair.
    const test::Series s = test::read_series(dir / "out" / "run.h5");
    CHECK(test::first_non_finite(s).empty());
    const std::size_t last = s.rows() - 1;
    CHECK(s["peak_overlap"][last] > 0.03);
    CHECK(s["cycle"][last] != std::floor(s["cycle"][last]));
    CHECK(s["overlap_warnings"][0] == 0.0);
    CHECK(s["overlap_warnings"][last] >= 1.0);
    const double mid_y = 0.5 * (at(id_i).y() + at(id_j).y()) / 3e-3;  // the shear's undoing keeps y
    CHECK(std::abs(s["peak_y"][last] - mid_y) < 1e-6);
}
