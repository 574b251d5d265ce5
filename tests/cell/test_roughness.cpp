// Wall roughness (cell/roughness.hpp): the spread of wall grains' distances from
// their faces against an interior slice. Hand-made cases give the analytic
// spreads (uniform over [0, t): sd t/sqrt(12); a monolayer at d/2: sd 0); a
// poured and cut cell (protocol/cell_run.hpp) has random walls with the
// default deposit margin and flat ones, refused by name, without it.
#include "shearcell/app/commands.hpp"
#include "shearcell/cell/roughness.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/wall_roughness_io.hpp"
#include "support/run_files.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <random>

namespace fs = std::filesystem;
using namespace shearcell;
using Catch::Matchers::Contains;

namespace {

// n grains with centres spread evenly (a regular grid of distances, not random)
// through the wall layer of each wall, and as many in each interior slice.
struct Synthetic {
    CellGeometry geo;
    std::vector<WallId> wall;
    Eigen::Matrix3Xd x;
};

Synthetic synthetic(std::size_t n, bool monolayer) {
    const double d = 1.0;
    Synthetic s{CellGeometry::make(10.0, d), {}, Eigen::Matrix3Xd(3, static_cast<Eigen::Index>(6 * n))};
    const double t = s.geo.t, lx = s.geo.lx(), ly = s.geo.ly();
    Eigen::Index c = 0;
    for (std::size_t k = 0; k < n; ++k) {
        const double u = (static_cast<double>(k) + 0.5) / static_cast<double>(n) * t;  // evenly over [0, t)
        const double h = monolayer ? 0.5 * d : u;
        const double along = 2.0 + 5.0 * static_cast<double>(k) / static_cast<double>(n);
        auto put = [&](WallId w, double px, double py) {
            s.wall.push_back(w);
            s.x.col(c++) = Eigen::Vector3d(px, py, 1.0);
        };
        put(WallId::left, h, along);
        put(WallId::right, lx - h, along);
        put(WallId::bottom, along, h);
        put(WallId::top, along, ly - h);
        put(WallId::none, 0.5 * lx + u, along);        // the vertical interior slice (y < Ly/2)
        put(WallId::none, 0.5 * along, 0.5 * ly + u);  // the horizontal one (x < Lx/2)
    }
    return s;
}

}  // namespace

TEST_CASE("wall roughness: evenly spread wall grains match the interior, a monolayer is flat", "[cell][roughness]") {
    const Synthetic even = synthetic(200, false);
    const WallRoughness r = wall_roughness(even.geo, even.wall, even.x);
    const double uniform_sd = even.geo.t / std::sqrt(12.0);  // sd of U[0, t)
    for (const WallId w : cell_walls) {
        INFO(wall_name(w));
        CHECK(r.wall(w).count == 200);
        CHECK(r.wall(w).mean == Approx(0.5).epsilon(1e-12));
        CHECK(r.wall(w).sd == Approx(uniform_sd).epsilon(0.01));  // the n/(n-1) of the sample sd
        CHECK(r.roughness(w) == Approx(1.0).epsilon(1e-9));  // the slices hold the same distances
        CHECK(r.wall(w).near_median == Approx(0.04).margin(0.006));  // 8 or 9 of 200 within 0.02 d of 0.5 d
        CHECK_FALSE(r.flat(w));
        CHECK(r.wall(w).histogram == std::vector<std::size_t>(WallRoughness::bins, 20));
    }
    CHECK(r.interior_x.count == 200);
    CHECK(r.interior_y.count == 200);

    const Synthetic mono = synthetic(200, true);
    const WallRoughness f = wall_roughness(mono.geo, mono.wall, mono.x);
    for (const WallId w : cell_walls) {
        INFO(wall_name(w));
        CHECK(f.wall(w).sd == Approx(0.0).margin(1e-12));
        CHECK(f.wall(w).near_median == 1.0);
        CHECK(f.roughness(w) < 1e-9);
        CHECK(f.flat(w));
    }
}

TEST_CASE("a poured cell's walls are random with the deposit margin and refused as flat without it",
          "[cell][roughness][protocol]") {
    const fs::path dir = test::scratch_dir("roughness_cut");
    // Pour and cut only (no shear): L = 5 d.
    const std::string cut_only = test::small_cell + "phases = [\"deposit\", \"cut\", \"compress\"]\n";
    RunOptions o;
    o.config = test::write_file(dir / "cut.toml", cut_only);
    o.out = dir / "random";
    REQUIRE(run_command(o) == 0);
    {
        const h5::File f(dir / "random" / "run.h5", h5::File::Mode::read_only);
        const StoredRoughness s = read_wall_roughness(f.root());
        CHECK(s.deposit_margin == 4.0);
        for (const WallId w : cell_walls) {
            INFO(wall_name(w) << ": sd " << s.roughness.wall(w).sd << " d against "
                              << s.roughness.interior(w).sd << " d, " << s.roughness.wall(w).count << " grains");
            // Cut from the interior of the packing: no plane (a random wall
            // has about 4 % of its grains within 0.02 d of the median), and
            // spread like the interior within the sampling error of 25-45
            // grains (the bottom's sd is 0.65 of the interior's for this seed;
            // 0.94-0.97 at L = 13 d, notes/cell-geometry.md).
            CHECK_FALSE(s.roughness.flat(w));
            CHECK(s.roughness.wall(w).near_median < 0.25);  // 4 of the 24 bottom grains for this seed
            CHECK(s.roughness.roughness(w) > 0.55);
            CHECK(s.roughness.roughness(w) < 1.45);
        }
    }
    // The container as wide as the cell: the sidewalls and the bottom are the
    // monolayers that settled against its planes.
    o.out = dir / "flat";
    o.overrides = {"scene.cell.deposit_margin=0"};
    CHECK_THROWS_AS(run_command(o), InputError);
    CHECK_THROWS_WITH(run_command(o), Contains("wall's grains lie in a plane") &&
                                          Contains("scene.cell.deposit_margin") && Contains("wall_check"));
    o.overrides = {"scene.cell.deposit_margin=0", "scene.cell.wall_check=\"warn\""};
    o.force = true;
    REQUIRE(run_command(o) == 0);
    const h5::File f(dir / "flat" / "run.h5", h5::File::Mode::read_only);
    const StoredRoughness s = read_wall_roughness(f.root());
    for (const WallId w : {WallId::left, WallId::right, WallId::bottom}) {
        INFO(wall_name(w) << ": sd " << s.roughness.wall(w).sd << " d");
        CHECK(s.roughness.flat(w));
        CHECK(s.roughness.wall(w).near_median > 0.6);
        CHECK(s.roughness.wall(w).median == Approx(0.5).margin(0.01));  // centres d/2 from the container's plane
    }
}
