// The engine driving the shear cell's walls through a Drive (core/cell_drive.hpp):
// the sidewalls tilt with theta = A sin(omega t) about their top edges, the
// bottom is held at its cut position s0 (the CVODE load law comes with issue 3),
// the top is fixed. A lattice of free grains fills the cell.
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/geometry.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <numbers>

namespace {

using namespace shearcell;

struct CellScene {
    CellGeometry geo;
    CutCell cut;
};

// A cubic lattice (spacing 1.05 d in x and y, d in z so it tiles the periodic z
// period L = 6 d) covering the cell box, cut into the cell.
CellScene lattice_cell(const Material& mat) {
    const double d = mat.diameter;
    CellScene c{CellGeometry::make(6.0 * d, d), {}};
    const double ax = 1.05 * d, az = d;
    const int nx = static_cast<int>(std::floor(c.geo.lx() / ax)), ny = static_cast<int>(std::floor(c.geo.ly() / ax));
    const int nz = static_cast<int>(std::lround(c.geo.lz() / az));
    Grains packing;
    packing.resize(static_cast<std::size_t>(nx * ny * nz));
    Eigen::Index k = 0;
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j)
            for (int l = 0; l < nz; ++l)
                packing.x.col(k++) = Eigen::Vector3d((i + 0.5) * ax, (j + 0.5) * ax, (l + 0.5) * az);
    c.cut = cut_cell(packing, c.geo, Eigen::Vector3d::Zero());
    return c;
}

}  // namespace

TEST_CASE("a CellDrive moves the wall grains exactly along the cell kinematics, and back after a cycle", "[engine][cell]") {
    const Material mat;  // the paper's Table I
    const CellScene c = lattice_cell(mat);
    const CellKinematics kin = CellKinematics::from_cut(c.geo, c.cut.wall, c.cut.grains.x);
    const double dt = 2.0 / 45600.0;
    const int steps_per_cycle = 2000;  // a fast cycle, so the test is short
    const ShearDrive shear{0.05, 2.0 * std::numbers::pi / (steps_per_cycle * dt)};
    auto drive = std::make_shared<CellDrive>(c.cut, kin, shear, LinearSpring{mat.stiffness, mat.diameter});

    Scene scene;
    scene.grains = c.cut.grains;
    scene.box = c.geo.box();
    scene.material = mat;
    scene.gravity = 0.0;
    Engine engine(scene, EngineSettings{dt, 0.1 * mat.diameter, 0.2, 0.5}, drive);

    const Grains start = engine.grains();
    REQUIRE(start.count(Role::driven) > 0);
    REQUIRE(start.count(Role::free) > 0);
    std::size_t outside = 0;
    for (int s = 1; s <= steps_per_cycle; ++s) {
        engine.step();
        const Grains& g = engine.grains();
        const CellState q = drive->state(engine.time());
        for (Eigen::Index i = 0; i < g.cols(); ++i) {
            const auto id = g.id[static_cast<std::size_t>(i)];
            if (g.role[static_cast<std::size_t>(i)] == Role::free) {
                outside += kin.contains(g.x.col(i), q) ? 0 : 1;
                continue;
            }
            if (s % 250 != 0 || g.role[static_cast<std::size_t>(i)] != Role::driven) continue;
            // Exactly where the kinematics put a grain with this reference position.
            const Eigen::Vector3d r0 = c.cut.grains.x.col(id);
            CHECK((g.x.col(i) - kin.position(drive->wall_of(id), r0, q)).norm() == 0.0);
            CHECK((g.v.col(i) - kin.velocity(drive->wall_of(id), r0, q)).norm() == 0.0);
        }
    }
    CHECK(outside == 0);  // no free grain left the cell
    // theta(T) = A sin(2 pi) ~ 1e-17: the walls are back where they started, to
    // that angle times the wall height (~1e-18 m).
    const Grains& g = engine.grains();
    double worst = 0.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::driven) continue;
        worst = std::max(worst, (g.x.col(i) - c.cut.grains.x.col(g.id[static_cast<std::size_t>(i)])).norm());
    }
    CHECK(worst < 1e-12 * mat.diameter);
    // The walls did work on the grains, and the ledger books it: the residual is
    // the O(dt^2) integration error, a small fraction of that work.
    const EnergyLedger& L = engine.ledger();
    INFO("work by the driven walls " << L.work_driven << " J, drag dissipated " << L.drag_dissipated
                                     << " J, residual " << L.residual() << " J");
    CHECK(std::abs(L.work_driven) > 0.0);
    CHECK(std::abs(L.residual()) < 0.05 * (std::abs(L.work_driven) + L.drag_dissipated));
}
