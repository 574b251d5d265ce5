// The engine driving the shear cell's walls through a Drive (core/cell_drive.hpp):
// the sidewalls tilt with theta = A sin(omega t) about their top edges, the
// bottom is held at its cut position s0 (the CVODE load law comes with issue 3),
// the top is fixed. A lattice of free grains fills the cell.
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/geometry.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"

#include <catch2/catch.hpp>

#include <cstring>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <memory>
#include <numbers>

namespace {

using namespace shearcell;

struct CellScene {
    CellGeometry geo;
    CutCell cut;
};

// A rectangular lattice that tiles the cell box exactly (8 x 10 x 6 sites,
// spacings d, 1.005 d and d), so every wall has a full layer of grains: the
// first and last columns and rows are within d of the faces.
CellScene lattice_cell(const Material& mat) {
    const double d = mat.diameter;
    CellScene c{CellGeometry::make(6.0 * d, d), {}};
    const int nx = 8, ny = 10, nz = 6;
    const double ax = c.geo.lx() / nx, ay = c.geo.ly() / ny, az = c.geo.lz() / nz;
    Grains packing;
    packing.resize(static_cast<std::size_t>(nx * ny * nz));
    Eigen::Index k = 0;
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j)
            for (int l = 0; l < nz; ++l)
                packing.x.col(k++) = Eigen::Vector3d((i + 0.5) * ax, (j + 0.5) * ay, (l + 0.5) * az);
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

TEST_CASE("free grains thrown at each wall are repelled and stay in the cell", "[engine][cell]") {
    Material mat;
    mat.drag = 0.0;  // without drag only the walls can take momentum away
    const CellScene c = lattice_cell(mat);
    const CellKinematics kin = CellKinematics::from_cut(c.geo, c.cut.wall, c.cut.grains.x);
    const double dt = 2.0 / 45600.0;
    const LinearSpring law{mat.stiffness, mat.diameter};
    // A slow tilt, so the sidewalls move while the grains hit them.
    const ShearDrive shear{0.05, 2.0 * std::numbers::pi / (4000 * dt)};
    const EngineSettings es{dt, 0.1 * mat.diameter, 0.2, 0.5};

    // Towards -x, +x, -y (bottom), +y (top) and +z (across the periodic seam).
    // At 0.5 m/s a head-on contact reaches v / (omega0 d) ~ 0.02 d; in 600 steps a
    // grain travels 4.4 d, so every grain meets the wall it is thrown at.
    const Eigen::Vector3d directions[] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, 1}};
    for (const Eigen::Vector3d& dir : directions) {
        Scene scene;
        scene.grains = c.cut.grains;
        scene.box = c.geo.box();
        scene.material = mat;
        scene.gravity = 0.0;
        for (Eigen::Index i = 0; i < scene.grains.cols(); ++i)
            if (scene.grains.role[static_cast<std::size_t>(i)] == Role::free) scene.grains.v.col(i) = 0.5 * dir;
        auto drive = std::make_shared<CellDrive>(c.cut, kin, shear, law);
        Engine engine(scene, es, drive);
        const auto momentum = [&engine, &dir] {  // sum of v . dir over free grains (equal masses), m/s
            double p = 0.0;
            for (Eigen::Index i = 0; i < engine.grains().cols(); ++i)
                if (engine.grains().role[static_cast<std::size_t>(i)] == Role::free) p += engine.grains().v.col(i).dot(dir);
            return p;
        };
        const double p0 = momentum();
        REQUIRE_NOTHROW(engine.run(600));  // the drive checks containment at every list build
        const CellState q = drive->state(engine.time());
        std::size_t outside = 0;
        for (Eigen::Index i = 0; i < engine.grains().cols(); ++i)
            if (engine.grains().role[static_cast<std::size_t>(i)] == Role::free)
                outside += kin.contains(engine.grains().x.col(i), q) ? 0 : 1;
        INFO("direction " << dir.transpose() << ": sum of free-grain velocities along it " << p0 << " -> " << momentum()
                          << " m/s");
        CHECK(outside == 0);
        if (dir.z() == 0.0)
            CHECK(momentum() < 0.5 * p0);  // the wall pushed the crowd back
        else
            CHECK(momentum() > 0.25 * p0);  // no wall in z: the tilting sidewalls scatter some of it, none reverses it
    }
}

TEST_CASE("a free grain outside the walls' outer faces stops the run naming it", "[engine][cell]") {
    const Material mat;
    const CellScene c = lattice_cell(mat);
    const CellKinematics kin = CellKinematics::from_cut(c.geo, c.cut.wall, c.cut.grains.x);
    auto drive = std::make_shared<CellDrive>(c.cut, kin, ShearDrive{}, LinearSpring{mat.stiffness, mat.diameter});
    // Hold the bottom two grains higher than cut: its outer face rises above the
    // lowest free grains, which are then outside the cell.
    const double s_up = kin.s0() + 2.0 * mat.diameter;
    drive->set_bottom([s_up](double) { return std::pair<double, double>{s_up, 0.0}; });
    Scene scene;
    scene.grains = c.cut.grains;
    scene.box = c.geo.box();
    scene.material = mat;
    CHECK_THROWS_WITH(Engine(scene, EngineSettings{2.0 / 45600.0, 0.1 * mat.diameter, 0.2, 0.5}, drive),
                      Catch::Matchers::Contains("left the shear cell") && Catch::Matchers::Contains("free grains"));
    // Every free grain below the raised face is listed, each once, with its
    // position, and no other grain is.
    const Grains& g = c.cut.grains;
    const CellState q = drive->state(0.0);
    std::vector<std::int64_t> outside;
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        if (g.role[static_cast<std::size_t>(i)] == Role::free && !kin.contains(g.x.col(i), q))
            outside.push_back(g.id[static_cast<std::size_t>(i)]);
    REQUIRE(outside.size() > 1);
    try {
        Engine(scene, EngineSettings{2.0 / 45600.0, 0.1 * mat.diameter, 0.2, 0.5}, drive);
        FAIL("no containment error");
    } catch (const ContainmentError& e) {
        std::vector<std::int64_t> listed;
        for (const ContainmentError::Escape& s : e.escaped()) {
            listed.push_back(s.id);
            const auto i = static_cast<Eigen::Index>(std::find(g.id.begin(), g.id.end(), s.id) - g.id.begin());
            REQUIRE(i < g.cols());
            CHECK(Eigen::Vector3d(s.x[0], s.x[1], s.x[2]) == Eigen::Vector3d(g.x.col(i)));
        }
        std::sort(listed.begin(), listed.end());
        std::sort(outside.begin(), outside.end());
        CHECK(listed == outside);
        CHECK_THAT(e.what(), Catch::Matchers::Contains(fmt::format("{} free grains have left", outside.size())));
    }
}

// With b = 0 (and g = 0) the modified scheme is velocity-Verlet, and the driven
// walls' work is a trapezoid in space: both are second order, so the ledger's
// residual over the same stretch of shear shrinks as dt^2 (ratio 4 per halving).
// The walls push the lattice hard enough at A = 0.1 and a fast cycle that the
// residual is far above rounding. Asserted: the observed order is 2 +- 0.3, a
// ratio in [2^1.7, 2^2.3] per halving (measured: 4.24 and 4.27).
TEST_CASE("a shear run with b = 0 closes the energy ledger better as dt shrinks, as dt^2", "[engine][cell][ledger]") {
    Material mat;
    mat.drag = 0.0;
    const CellScene c = lattice_cell(mat);
    const CellKinematics kin = CellKinematics::from_cut(c.geo, c.cut.wall, c.cut.grains.x);
    const double dt0 = 2.0 / 45600.0, period = 2000 * dt0;
    const ShearDrive shear{0.1, 2.0 * std::numbers::pi / period};
    std::vector<double> worst;  // max |residual| over the stretch, J
    double work = 0.0;
    for (const int refine : {1, 2, 4}) {
        auto drive = std::make_shared<CellDrive>(c.cut, kin, shear, LinearSpring{mat.stiffness, mat.diameter});
        Scene scene;
        scene.grains = c.cut.grains;
        scene.box = c.geo.box();
        scene.material = mat;
        scene.gravity = 0.0;
        const double dt = dt0 / refine;
        Engine engine(scene, EngineSettings{dt, 0.1 * mat.diameter, 0.2, 0.5}, drive);
        double w = 0.0;
        for (int s = 0; s < 500 * refine; ++s) {  // a quarter cycle
            engine.step();
            w = std::max(w, std::abs(engine.ledger().residual()));
        }
        worst.push_back(w);
        work = std::abs(engine.ledger().work_driven);
    }
    INFO("max |residual| at dt, dt/2, dt/4: " << worst[0] << ", " << worst[1] << ", " << worst[2]
                                              << " J; wall work " << work << " J");
    CHECK(work > 0.0);
    CHECK(worst[0] < 0.05 * work);
    for (int k = 0; k < 2; ++k) {
        const double order = std::log2(worst[k] / worst[k + 1]);
        CHECK(order > 1.7);
        CHECK(order < 2.3);
    }
}

namespace {

// The lattice cell without the grains of one wall: a hole as large as the wall.
CutCell without_wall(const CutCell& cut, WallId gone) {
    std::vector<std::size_t> keep;
    for (std::size_t i = 0; i < cut.grains.size(); ++i)
        if (cut.wall[i] != gone) keep.push_back(i);
    CutCell out;
    out.grains.resize(keep.size());
    for (std::size_t k = 0; k < keep.size(); ++k) {
        const auto from = static_cast<Eigen::Index>(keep[k]), to = static_cast<Eigen::Index>(k);
        out.grains.x.col(to) = cut.grains.x.col(from);
        out.grains.role[k] = cut.grains.role[keep[k]];
        out.grains.id[k] = static_cast<std::int64_t>(k);
        out.wall.push_back(cut.wall[keep[k]]);
        out.source_id.push_back(cut.source_id[keep[k]]);
    }
    return out;
}

}  // namespace

// The backstops (CellDrive::set_backstops) stand in for a wall whose grains are
// missing: free grains thrown at the gap are stopped by the plane at the outer
// face, moving with the tilting sidewall, and pushed back; without backstops
// they run out and the containment guard stops the run. The drive counts the
// grains that touched a plane (only free ones). The energy ledger books the
// planes' spring energy and power: with b = 0 its largest residual over the run
// shrinks as dt^2 (order 2 +- 0.3, measured at dt0/4 and dt0/8: 2.04), so it is
// the integration error of the collisions, not a missing term. (At dt0 the
// grains' collisions with the fixed planes of the top wall's sides, cross-faded
// with the sidewalls' below the hinge, are not yet in the asymptotic range:
// 2.64 from dt0 to dt0/2, 2.26 from dt0/2 to dt0/4.)
TEST_CASE("backstop planes move with their walls, stop grains that pass a hole, and keep the ledger closed",
          "[engine][cell][backstop]") {
    Material mat;
    mat.drag = 0.0;
    const CellScene c = lattice_cell(mat);
    const CutCell holed = without_wall(c.cut, WallId::left);
    const CellKinematics kin = CellKinematics::from_cut(c.geo, holed.wall, holed.grains.x);
    const double dt0 = 2.0 / 45600.0;
    const ShearDrive shear{0.05, 2.0 * std::numbers::pi / (4000 * dt0)};

    // The sidewall planes' velocity is the derivative of the wall's motion.
    const CellState q{0.03, 0.7, kin.s0(), 0.0};
    const Eigen::Vector3d r0(0.4 * mat.diameter, 5.0 * mat.diameter, 1e-3);
    const Eigen::Vector3d x = kin.position(WallId::left, r0, q), h = kin.hinge(WallId::left);
    const Eigen::Vector3d u(q.theta_dot * (x.y() - h.y()), -q.theta_dot * (x.x() - h.x()), 0.0);
    CHECK((u - kin.velocity(WallId::left, r0, q)).norm() < 1e-12 * u.norm());

    auto engine_for = [&](bool backstops, int refine, std::shared_ptr<CellDrive>& drive) {
        Scene scene;
        scene.grains = holed.grains;
        scene.box = c.geo.box();
        scene.material = mat;
        scene.gravity = 0.0;
        for (Eigen::Index i = 0; i < scene.grains.cols(); ++i)
            if (scene.grains.role[static_cast<std::size_t>(i)] == Role::free) scene.grains.v(0, i) = -0.5;
        drive = std::make_shared<CellDrive>(holed, kin, shear, LinearSpring{mat.stiffness, mat.diameter});
        drive->set_backstops(backstops);
        return Engine(scene, EngineSettings{dt0 / refine, 0.1 * mat.diameter, 0.2, 0.5}, drive);
    };
    std::shared_ptr<CellDrive> drive;
    {
        Engine open = engine_for(false, 1, drive);
        CHECK_THROWS_AS(open.run(600), BlowUpError);
    }
    std::vector<double> worst;
    for (const int refine : {4, 8}) {
        Engine engine = engine_for(true, refine, drive);
        double w = 0.0;
        int pushed = 0, differ = 0;
        for (int s = 0; s < 600 * refine; ++s) {
            REQUIRE_NOTHROW(engine.step());
            w = std::max(w, std::abs(engine.ledger().residual()));
            // The step tries only the grains the drive keeps near its planes
            // (given the list); every grain gives the same bits.
            const Grains& g = engine.grains();
            Eigen::Matrix3Xd all = Eigen::Matrix3Xd::Zero(3, g.cols()), near = all;
            const DriveForces a = drive->add_forces(engine.time(), g, all, nullptr);
            const DriveForces b = drive->add_forces(engine.time(), g, near, &engine.neighbors());
            pushed += a.energy > 0.0;
            differ += std::memcmp(all.data(), near.data(), sizeof(double) * static_cast<std::size_t>(all.size())) != 0 ||
                      std::memcmp(&a.energy, &b.energy, sizeof a.energy) != 0 ||
                      std::memcmp(&a.power, &b.power, sizeof a.power) != 0 || a.grain != b.grain;
        }
        CHECK(pushed > 50 * refine);
        CHECK(differ == 0);
        worst.push_back(w);
        const CellState qe = drive->state(engine.time());
        std::size_t outside = 0;
        double px = 0.0;
        for (Eigen::Index i = 0; i < engine.grains().cols(); ++i)
            if (engine.grains().role[static_cast<std::size_t>(i)] == Role::free) {
                outside += kin.contains(engine.grains().x.col(i), qe) ? 0 : 1;
                px += engine.grains().v(0, i);
            }
        CHECK(outside == 0);
        CHECK(px > 0.0);  // pushed back
        const std::vector<std::int64_t> touched = drive->backstop_touched();
        CHECK(touched.size() >= 8);  // the column next to the gap, at least
        for (const std::int64_t id : touched) CHECK(holed.wall[static_cast<std::size_t>(id)] == WallId::none);
    }
    INFO("max |residual| at dt0/4 and dt0/8: " << worst[0] << ", " << worst[1] << " J");
    const double order = std::log2(worst[0] / worst[1]);
    CHECK(order > 1.7);
    CHECK(order < 2.3);
}

// Given the list, the backstops try only the free grains the drive keeps near
// them (CellDrive::NearBackstops): within reach + skin + 0.1 d of a face when
// collected, collected again at each list build and once a face has moved
// 0.1 d. A grain at rest 0.25 d beyond that, in the hole of a missing
// sidewall, is reached by the plane as the sidewall tilts towards it: it is
// pushed, and at every angle the forces are those of trying every grain, to the bit.
TEST_CASE("the backstops keep the grains near them, and a tilting sidewall reaches one it was far from",
          "[engine][cell][backstop]") {
    Material mat;
    const double d = mat.diameter;
    const CellScene c = lattice_cell(mat);
    const CutCell holed = without_wall(c.cut, WallId::left);
    const CellKinematics kin = CellKinematics::from_cut(c.geo, holed.wall, holed.grains.x);
    const Eigen::Vector3d h = kin.hinge(WallId::left);
    const double lever = 0.6 * h.y(), skin = 0.1 * d;  // the grain's depth below the hinge
    REQUIRE(h.y() - lever > 1.5 * d);                 // clear of the bottom plane at y = 0
    Grains g = holed.grains;
    std::size_t k = 0;
    while (g.role[k] != Role::free) ++k;
    const std::int64_t probe = g.id[k];
    g.x.col(static_cast<Eigen::Index>(k)) =
        Eigen::Vector3d(h.x() - c.geo.t + 0.5 * d + skin + 0.1 * d + 0.25 * d, h.y() - lever, 0.5 * c.geo.lz());
    const double amplitude = std::asin(0.7 * d / lever), period = 1.0;
    CellDrive drive(holed, kin, ShearDrive{amplitude, 2.0 * std::numbers::pi / period},
                    LinearSpring{mat.stiffness, d});
    drive.set_backstops(true);
    VerletList nl(d, skin);
    nl.build(g, c.geo.box());
    int pushed = 0, differ = 0;
    for (int s = 0; s <= 400; ++s) {
        const double t = period * s / 400.0;
        Eigen::Matrix3Xd all = Eigen::Matrix3Xd::Zero(3, g.cols()), near = all;
        const DriveForces a = drive.add_forces(t, g, all, nullptr);
        const DriveForces b = drive.add_forces(t, g, near, &nl);
        pushed += a.grain == probe;
        differ += std::memcmp(all.data(), near.data(), sizeof(double) * static_cast<std::size_t>(all.size())) != 0 ||
                  std::memcmp(&a.energy, &b.energy, sizeof a.energy) != 0 || a.grain != b.grain;
    }
    CHECK(pushed > 20);  // 111 of the 401 angles, those around theta = -A
    CHECK(differ == 0);
}

// The affine fluid of a cell follows its walls (CellDrive::fluid_shear_rate):
// v_fluid = (gamma_dot (y - y_h), 0, 0) with gamma_dot = theta_dot / cos^2 theta.
// A lone free grain in strong drag (m/b = 0.16 ms, 1/570 of the cycle) moves with
// it: its x velocity is the fluid's at its height, lagging by m/b (omega m/b =
// 1.1 %), so within 2 % of the fluid's amplitude. The ledger books the fluid's
// work; its residual is the trapezoid's O(dt^2) error (b dt/m = 0.28 here), so
// it shrinks by 4 when dt halves (order 2 +- 0.3).
TEST_CASE("with an affine fluid a lone grain in strong drag moves with the cell's shear flow", "[engine][cell][fluid]") {
    Material mat;
    mat.drag *= 100.0;
    const CellScene c = lattice_cell(mat);
    // The walls and one free grain near the middle.
    CutCell lone = c.cut;
    {
        std::vector<std::size_t> keep;
        std::size_t middle = 0;
        double best = 1e9;
        const Eigen::Vector3d centre(0.5 * c.geo.lx(), 0.6 * c.geo.ly(), 0.5 * c.geo.lz());
        for (std::size_t i = 0; i < c.cut.grains.size(); ++i) {
            if (c.cut.wall[i] != WallId::none) {
                keep.push_back(i);
            } else if (const double r = (c.cut.grains.x.col(static_cast<Eigen::Index>(i)) - centre).norm(); r < best) {
                best = r;
                middle = i;
            }
        }
        keep.push_back(middle);
        lone.grains.resize(keep.size());
        lone.wall.clear();
        lone.source_id.clear();
        for (std::size_t k = 0; k < keep.size(); ++k) {
            lone.grains.x.col(static_cast<Eigen::Index>(k)) = c.cut.grains.x.col(static_cast<Eigen::Index>(keep[k]));
            lone.grains.role[k] = c.cut.grains.role[keep[k]];
            lone.wall.push_back(c.cut.wall[keep[k]]);
            lone.source_id.push_back(static_cast<std::int64_t>(keep[k]));
        }
    }
    const CellKinematics kin = CellKinematics::from_cut(c.geo, lone.wall, lone.grains.x);
    const double dt0 = 2.0 / 45600.0, period = 2000 * dt0;
    const ShearDrive shear{0.1, 2.0 * std::numbers::pi / period};
    const Eigen::Index free = static_cast<Eigen::Index>(lone.grains.size() - 1);
    const double amplitude = shear.amplitude * shear.omega * std::abs(lone.grains.x(1, free) - kin.affine_reference_height());
    std::vector<double> residual;
    for (const int refine : {1, 2}) {
        auto drive = std::make_shared<CellDrive>(lone, kin, shear, LinearSpring{mat.stiffness, mat.diameter});
        drive->set_affine_fluid(true);
        Scene scene;
        scene.grains = lone.grains;
        scene.box = c.geo.box();
        scene.material = mat;
        scene.gravity = 0.0;
        scene.fluid = {FluidModel::affine, 0.0, kin.affine_reference_height()};
        Engine engine(scene, EngineSettings{dt0 / refine, 0.1 * mat.diameter, 0.2, 0.5}, drive);
        double worst = 0.0;
        for (int s = 1; s <= 2000 * refine; ++s) {
            engine.step();
            if (s < 200 * refine) continue;  // the start-up transient (the grain starts at rest) dies out in ~ 10 m/b
            const Grains& g = engine.grains();
            Eigen::Index i = 0;
            while (g.role[static_cast<std::size_t>(i)] != Role::free) ++i;
            const CellState q = drive->state(engine.time());
            worst = std::max(worst, std::abs(g.v(0, i) - kin.affine_velocity(g.x.col(i), q).x()));
        }
        INFO("largest |v_x - u_x| " << worst << " m/s against the fluid's amplitude " << amplitude << " m/s");
        CHECK(worst < 0.02 * amplitude);
        const EnergyLedger& L = engine.ledger();
        CHECK(L.fluid_work > 0.0);
        CHECK(L.drag_dissipated > 0.0);
        residual.push_back(std::abs(L.residual()));
    }
    INFO("ledger residual at dt and dt/2: " << residual[0] << ", " << residual[1] << " J");
    const double order = std::log2(residual[0] / residual[1]);
    CHECK(order > 1.7);
    CHECK(order < 2.3);
}

// Fixed corners (CellDrive::set_fixed_corners): as the bottom travels along n,
// every sidewall grain follows it by the share xi = (y0 - y_h)/s0 of its depth
// below the hinge, at every step: a sidewall grain at the bottom's reference
// height keeps its place next to the bottom's grains, one at the hinge stays.
// With sliding corners (off) the bottom slides past the sidewall grains by the
// whole travel. The travel is prescribed (s(t) a ramp of 0.5 d over 0.1 s, then
// held), the tilt held at 0, so the stretch is along y; the sidewall grains'
// velocities are the derivative of their positions.
TEST_CASE("fixed corners: the sidewalls' lowest grains follow the bottom's travel, the top ones stay",
          "[engine][cell][corners]") {
    const Material mat;
    const CellScene c = lattice_cell(mat);
    const CellKinematics kin = CellKinematics::from_cut(c.geo, c.cut.wall, c.cut.grains.x);
    const double d = mat.diameter, dt = 2.0 / 45600.0;
    const double travel = 0.5 * d, ramp = 0.1;  // m, s
    const double s0 = kin.s0();
    auto s_of_t = [=](double t) {
        return t < ramp ? std::pair<double, double>{s0 + travel * t / ramp, travel / ramp}
                        : std::pair<double, double>{s0 + travel, 0.0};
    };
    Scene scene;
    scene.grains = c.cut.grains;
    scene.box = c.geo.box();
    scene.material = mat;
    scene.gravity = 0.0;
    for (const bool fixed : {true, false}) {
        INFO((fixed ? "fixed" : "sliding") << " corners");
        auto drive = std::make_shared<CellDrive>(c.cut, kin, ShearDrive{}, LinearSpring{mat.stiffness, d});
        drive->set_bottom(s_of_t);
        drive->set_fixed_corners(fixed);
        Engine engine(scene, EngineSettings{dt, 0.1 * d, 0.5, 0.5}, drive);
        for (const double until : {0.5 * ramp, 1.5 * ramp}) {
            engine.run(static_cast<std::int64_t>(std::llround(until / dt)) - engine.step_index());
            const double t = engine.time();
            const auto [s, s_dot] = s_of_t(t);
            const CellState q = drive->state(t);
            CHECK(q.stretch == (fixed ? s - s0 : 0.0));
            CHECK(q.stretch_dot == (fixed ? s_dot : 0.0));
            double worst_low = 0.0, worst_top = 0.0;
            const Grains& g = engine.grains();
            for (Eigen::Index i = 0; i < g.cols(); ++i) {
                const auto id = g.id[static_cast<std::size_t>(i)];
                const WallId w = drive->wall_of(id);
                if (w != WallId::left && w != WallId::right) continue;
                const Eigen::Vector3d r0 = c.cut.grains.x.col(id);
                const double xi = kin.depth_share(r0), moved = g.x(1, i) - r0.y();
                CHECK(std::abs(moved - xi * q.stretch) < 1e-12 * d);
                CHECK(std::abs(g.v(1, i) - xi * q.stretch_dot) < 1e-12);
                if (xi > 0.9) worst_low = std::max(worst_low, std::abs(moved - (s - s0)));
                if (xi < 0.1) worst_top = std::max(worst_top, std::abs(moved));
            }
            // The lowest rows move with the bottom (to within their xi's spread), the top ones hardly.
            CHECK(worst_low < (fixed ? 0.1 * travel : 1.0));
            if (!fixed) CHECK(worst_low == Approx(s - s0).epsilon(1e-12));  // the bottom slides past them by its whole travel
            CHECK(worst_top < 0.1 * travel + 1e-15);
        }
    }
}
