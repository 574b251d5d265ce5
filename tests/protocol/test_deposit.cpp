// Gravitational deposition: grains poured into a container with flat walls
// settle under gravity and drag. At rest, the floor carries the whole weight
// (force balance: the container's side walls are vertical and frictionless, so
// they take no vertical load), nothing leaves the container, and a seed fixes
// the packing.
#include "shearcell/core/planes.hpp"
#include "shearcell/protocol/deposit.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

using namespace shearcell;

namespace {

// n grains into a container `side` grain diameters wide and deep.
DepositResult pour(std::uint64_t seed, std::size_t n, double side) {
    const Material mat;  // the paper's Table I
    DepositSettings s;
    s.grains = n;
    s.width = side * mat.diameter;
    s.depth = side * mat.diameter;
    s.seed = seed;
    return deposit(mat, 9.81, EngineSettings{2.0 / 45600.0, 0.1 * mat.diameter, 0.2, 0.5}, s);
}

}  // namespace

TEST_CASE("deposition settles a packing whose floor carries its weight", "[protocol][deposit]") {
    const Material mat;
    const double d = mat.diameter;
    // 600 grains, 6 d x 6 d: a column ~14 d high.
    const DepositResult r = pour(1, 600, 6.0);
    const Grains& g = r.grains;
    REQUIRE(g.size() == 600);
    CHECK(r.kinetic_per_grain < 1e-6 * mat.mass * 9.81 * d);

    // Inside the container: the walls hold every centre within half a grain plus
    // the overlap the walls allow (well below the 0.2 d guard).
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        CHECK(g.x(0, i) > 0.3 * d);
        CHECK(g.x(0, i) < 6.0 * d - 0.3 * d);
        CHECK(g.x(1, i) > 0.3 * d);
    }

    // The floor's push on the grains balances their weight N m g. Residual
    // accelerations at rest are below sqrt(2 KE/m)/t_drag per grain, ~1e-3 g.
    const LinearSpring law{mat.stiffness, d};
    const Plane floor{{0.0, 1.0, 0.0}, 0.0};
    Eigen::Matrix3Xd f = Eigen::Matrix3Xd::Zero(3, g.cols());
    const PlaneStats ps = add_plane_forces(std::span<const Plane>(&floor, 1), law, g, f);
    const double weight = 600.0 * mat.mass * 9.81;
    INFO("floor force " << f.row(1).sum() << " N against weight " << weight << " N; " << ps.touching
                        << " grains on the floor; " << r.steps << " steps to settle; top at " << r.top / d << " d");
    CHECK(f.row(1).sum() == Approx(weight).epsilon(1e-2));
    CHECK(ps.touching > 20);

    // A poured frictionless packing: the bulk volume fraction, counted in a slab
    // away from the floor and the free surface, lies between random loose and
    // random close packing (~0.55-0.64; walls 6 d apart lower it a little).
    const double y0 = 2.0 * d, y1 = r.top - 2.0 * d;
    REQUIRE(y1 > y0 + 2.0 * d);
    std::size_t inside = 0;
    for (Eigen::Index i = 0; i < g.cols(); ++i) inside += (g.x(1, i) >= y0 && g.x(1, i) < y1) ? 1 : 0;
    const double phi = static_cast<double>(inside) * std::numbers::pi * d * d * d / 6.0 / (6.0 * d * 6.0 * d * (y1 - y0));
    INFO("bulk volume fraction " << phi);
    CHECK(phi > 0.50);
    CHECK(phi < 0.68);
}

TEST_CASE("deposition is reproducible per seed and differs between seeds", "[protocol][deposit]") {
    const DepositResult a = pour(7, 150, 6.0), b = pour(7, 150, 6.0), c = pour(8, 150, 6.0);
    CHECK(a.steps == b.steps);
    CHECK((a.grains.x - b.grains.x).cwiseAbs().maxCoeff() == 0.0);
    CHECK((a.grains.x - c.grains.x).cwiseAbs().maxCoeff() > 0.1 * Material{}.diameter);
}
