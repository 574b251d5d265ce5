// The Verlet list against brute force N^2 (after CabanaMD's tstNeighbor.hpp), its
// rebuild criterion, and the spatial reordering it does at each build.
#include "shearcell/contact/linear_spring.hpp"
#include "shearcell/contact/pair_loop.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/packing.hpp"
#include "shearcell/neighbor/cell_list.hpp"
#include "shearcell/neighbor/verlet_list.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <unordered_set>
#include <vector>

using namespace shearcell;
using namespace shearcell::test;

namespace {

constexpr double d = 3e-3;      // m
constexpr double skin = 0.3 * d;  // m
constexpr double radius = d + skin;

struct BoxCase {
    std::string name;
    Eigen::Vector3d cells;  // box length in list radii along x, y, z
    std::array<bool, 3> periodic;
    bool reflect = true;    // false: grains may leave through the open faces
};

// Grains at uniform random positions (overlaps allowed: this is geometry only)
// at volume fraction ~0.3, roles 70% free, 15% fixed, 15% driven.
Grains random_grains(const Box& box, std::uint64_t seed) {
    const double grain_volume = std::numbers::pi * d * d * d / 6.0;
    const auto n = static_cast<std::size_t>(std::max(8.0, 0.3 * box.volume() / grain_volume));
    Grains g;
    g.resize(n);
    Random rng(seed);
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        for (int a = 0; a < 3; ++a) g.x(a, i) = box.lo[a] + rng.uniform() * box.length()[a];
        const double u = rng.uniform();
        g.role[static_cast<std::size_t>(i)] = u < 0.7 ? Role::free : u < 0.85 ? Role::fixed : Role::driven;
    }
    return g;
}

// Contact forces by brute force over all pairs with at least one free grain,
// minimum image on the periodic axes.
Eigen::Matrix3Xd brute_forces(const LinearSpring& law, const Grains& g, const Box& box) {
    Eigen::Matrix3Xd f = Eigen::Matrix3Xd::Zero(3, g.cols());
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        for (Eigen::Index j = i + 1; j < g.cols(); ++j) {
            if (g.role[static_cast<std::size_t>(i)] != Role::free && g.role[static_cast<std::size_t>(j)] != Role::free)
                continue;
            const Eigen::Vector3d dr = box.min_image(Eigen::Vector3d(g.x.col(i) - g.x.col(j)));
            const Eigen::Vector3d fij = law(dr.squaredNorm()).f_over_r * dr;
            f.col(i) += fij;
            f.col(j) -= fij;
        }
    return f;
}

}  // namespace

// Invariant of a Verlet list with skin s rebuilt when some grain has moved more
// than s/2 since the last build: any pair closer than d now was closer than
// d + s at the build (each grain moved at most s/2), so it is listed. Checked at
// every step of a random walk (free and driven grains move, driven ones also
// drift steadily across the periodic faces), in several box shapes down to two
// cells per axis. At every step the pair loop's forces (which use the image
// shifts stored at the build, positions not re-wrapped in between) must equal a
// brute-force minimum-image sum.
TEST_CASE("Verlet list holds every pair closer than d after random moves (brute force N^2)", "[neighbor]") {
    const std::vector<BoxCase> cases = {
        {"fully periodic", {6.5, 5.5, 6.2}, {true, true, true}},
        {"z-only periodic", {6.5, 5.5, 6.2}, {false, false, true}},
        {"x and z periodic", {6.5, 5.5, 6.2}, {true, false, true}},
        {"fully periodic, 3 cells per axis", {3.5, 3.2, 3.9}, {true, true, true}},
        {"x and z periodic, 3-4 cells per axis", {4.3, 3.1, 3.6}, {true, false, true}},
        {"z-only periodic, 3 cells per axis", {3.3, 3.6, 3.4}, {false, false, true}},
        {"fully periodic, 2 cells per axis", {2.4, 2.7, 2.2}, {true, true, true}},
        // Nothing stops a grain leaving a box scene through an open face; the
        // cell list clamps it into the end cell, which must still find its pairs.
        {"z-only periodic, grains leaving the open faces", {4.5, 3.5, 4.2}, {false, false, true}, false},
    };
    const LinearSpring law(654.0, d);
    const double sigma = 0.005 * d;                     // m, random step per component
    const Eigen::Vector3d drift(0.011 * d, 0.004 * d, -0.007 * d);  // m per step, driven grains
    for (const BoxCase& bc : cases) {
        Box box;
        box.lo = Eigen::Vector3d(-1.0 * d, 0.5 * d, 2.0 * d);  // not at the origin
        box.hi = box.lo + radius * bc.cells;
        box.periodic = bc.periodic;
        Grains g = random_grains(box, 42);
        const auto n = g.size();
        VerletList nl(d, skin);
        nl.build(g, box);
        std::unordered_set<std::size_t> listed;
        auto collect = [&]() {
            listed.clear();
            for (std::size_t i = 0; i < n; ++i)
                for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) listed.insert(i * n + nl.neighbors()[k]);
        };
        collect();
        Random rng(7);
        std::size_t missing = 0, close_pairs = 0, crossed = 0, outside = 0;
        double worst_force = 0.0;
        const std::int64_t builds0 = nl.builds();
        for (int step = 0; step < 300; ++step) {
            double max2 = 0.0;
            for (Eigen::Index i = 0; i < g.cols(); ++i) {
                const Role r = g.role[static_cast<std::size_t>(i)];
                if (r == Role::fixed) continue;
                Eigen::Vector3d dx(sigma * rng.normal(), sigma * rng.normal(), sigma * rng.normal());
                if (r == Role::driven) dx += drift;
                for (int a = 0; a < 3; ++a) {
                    const double xa = g.x(a, i) + dx[a];
                    if (bc.reflect && !box.periodic[static_cast<std::size_t>(a)] && (xa < box.lo[a] || xa >= box.hi[a]))
                        dx[a] = -dx[a];  // reflect at a closed face
                    if (box.periodic[static_cast<std::size_t>(a)] && (xa < box.lo[a] || xa >= box.hi[a])) ++crossed;
                }
                g.x.col(i) += dx;
                nl.displacement().col(i) += dx;
                max2 = std::max(max2, nl.displacement().col(i).squaredNorm());
            }
            for (Eigen::Index i = 0; i < g.cols(); ++i)
                for (int a = 0; a < 3; ++a)
                    if (!box.periodic[static_cast<std::size_t>(a)] && (g.x(a, i) < box.lo[a] || g.x(a, i) >= box.hi[a]))
                        ++outside;
            if (nl.needs_rebuild(max2)) {
                nl.build(g, box);
                collect();
            }
            for (std::size_t i = 0; i < n; ++i)
                for (std::size_t j = i + 1; j < n; ++j) {
                    if (g.role[i] != Role::free && g.role[j] != Role::free) continue;
                    const auto ci = static_cast<Eigen::Index>(i), cj = static_cast<Eigen::Index>(j);
                    if (box.min_image(Eigen::Vector3d(g.x.col(ci) - g.x.col(cj))).squaredNorm() >= d * d) continue;
                    ++close_pairs;
                    if (!listed.count(i * n + j) && !listed.count(j * n + i)) ++missing;
                }
            Eigen::Matrix3Xd f;
            (void)compute_contacts(law, nl, g.x, f);
            const auto cmp = compare(flat(f), flat(brute_forces(law, g, box)), 0.0, law.k * d);
            worst_force = std::max(worst_force, cmp.worst_error);
        }
        INFO(bc.name << ": " << n << " grains, " << nl.builds() - builds0 << " rebuilds, " << close_pairs
                     << " close pair-steps, " << missing << " missing; periodic crossings " << crossed
                     << "; grain-steps outside an open face " << outside << "; worst force error " << worst_force
                     << " k d");
        CHECK(nl.builds() - builds0 >= 3);  // the walk did cross the rebuild threshold
        CHECK(close_pairs > 1000);
        CHECK((bc.reflect ? outside == 0 : outside > 100));
        CHECK(missing == 0);
        // Same pair terms in a different summation order: ~ (pairs per grain) eps
        // of the largest force k d; 1e-12 leaves a factor 100.
        CHECK(worst_force < 1e-12);
    }
}

// needs_rebuild compares the largest squared displacement with (skin / 2)^2.
// Through the engine: a grain moving at constant velocity u (a driven wall grain,
// or a free grain with b = g = 0 and no contacts) has moved k u dt after k steps,
// so with skin / 2 = 10.5 u dt the list is rebuilt exactly every 11 steps.
TEST_CASE("the list is rebuilt exactly when the largest displacement exceeds skin/2", "[neighbor]") {
    const double s_skin = 0.2 * d;
    VerletList probe(d, s_skin);
    const double half2 = 0.25 * s_skin * s_skin;
    CHECK_FALSE(probe.needs_rebuild(half2 * (1 - 1e-12)));
    CHECK(probe.needs_rebuild(half2 * (1 + 1e-12)));

    Material mat = paper_material();
    mat.drag = 0.0;
    const double dt = 1e-5;                                     // s
    const double speed = 0.5 * s_skin / (10.5 * dt);            // m/s
    const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -2.0, 2.0) / 3.0;  // unit, oblique
    for (const Role mover : {Role::driven, Role::free}) {
        INFO("moving grain is " << role_name(mover));
        // A free grain at rest (a scene needs one) far from the mover's line,
        // and the mover crossing the periodic faces.
        Scene s = empty_scene(2, cube(12 * d, {true, true, true}), mat, 0.0);
        s.grains.x.col(0) = Eigen::Vector3d(1 * d, 1 * d, 1 * d);
        s.grains.x.col(1) = Eigen::Vector3d(7 * d, 7 * d, 11.5 * d);
        s.grains.role[1] = mover;
        s.grains.v.col(1) = speed * dir;
        Engine e(s, settings(dt, s_skin));
        REQUIRE(e.neighbors().builds() == 1);
        for (int step = 1; step <= 200; ++step) {
            e.step();
            INFO("step " << step);
            REQUIRE(e.neighbors().builds() == 1 + step / 11);
        }
        const Eigen::Index i = index_of(e.grains(), 1);
        CHECK(e.grains().image.col(i).cwiseAbs().sum() > 0);  // it did cross faces
        // The mover kept its velocity (no contacts, no drag, no gravity).
        CHECK(e.grains().v.col(i) == s.grains.v.col(1));
    }
}

// The build wraps positions into the box and sorts grains by cell. That must be
// a permutation that carries every per-grain array along: ids, roles, types,
// velocities unchanged by id, unwrapped positions unchanged to rounding.
TEST_CASE("reordering at a rebuild is a consistent permutation", "[neighbor]") {
    Box box = cube(7 * radius, {true, false, true});
    Grains g = random_grains(box, 5);
    Random rng(9);
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        // Some grains outside the box on the periodic axes, as after many drifts.
        g.x(0, i) += box.length().x() * std::floor(3.0 * rng.uniform() - 1.0);
        g.x(2, i) += box.length().z() * std::floor(3.0 * rng.uniform() - 1.0);
        g.v.col(i) = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
        g.type[static_cast<std::size_t>(i)] = 1 + static_cast<int>(i % 5);
    }
    const Grains before = g;
    VerletList nl(d, skin);
    nl.build(g, box);

    std::vector<std::int64_t> ids = g.id;
    std::sort(ids.begin(), ids.end());
    std::vector<std::int64_t> iota(g.size());
    std::iota(iota.begin(), iota.end(), std::int64_t{0});
    REQUIRE(ids == iota);
    bool moved = false;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        const std::size_t ui = static_cast<std::size_t>(i);
        const std::int64_t id = g.id[ui];
        moved = moved || id != static_cast<std::int64_t>(i);
        CHECK(g.role[ui] == before.role[static_cast<std::size_t>(id)]);
        CHECK(g.type[ui] == before.type[static_cast<std::size_t>(id)]);
        CHECK(g.v.col(i) == before.v.col(id));
        for (int a = 0; a < 3; ++a)
            if (box.periodic[static_cast<std::size_t>(a)]) {
                CHECK(g.x(a, i) >= box.lo[a]);
                CHECK(g.x(a, i) < box.hi[a]);
            }
        // Wrapping subtracts a whole number of box lengths: exact up to one
        // rounding of x - n L, |error| <= eps (|x| + 2 L).
        const double tol = 4 * std::numeric_limits<double>::epsilon() * box.length().maxCoeff();
        CHECK((unwrapped(g, box, i) - unwrapped(before, box, id)).cwiseAbs().maxCoeff() <= tol);
    }
    CHECK(moved);  // it did reorder
    // Sorted by cell: the cell index never decreases along the new order.
    const CellList cells(g.x, box, nl.radius());
    for (std::size_t i = 1; i < g.size(); ++i) CHECK(cells.cell_of(i - 1) <= cells.cell_of(i));
    CHECK(nl.displacement().cols() == g.cols());
    CHECK(nl.displacement().isZero(0.0));
}

// Regressions found by fuzzing the wrap: a grain a hair outside a periodic face
// used to land on hi (then lo with the wrong image), or just below lo.
TEST_CASE("wrapping keeps x inside the box and the unwrapped position unchanged at the rounding edge", "[neighbor]") {
    using shearcell::test::cube;
    shearcell::Grains g;
    g.resize(1);
    g.x.col(0) = Eigen::Vector3d(-1e-17, 0.5, 0.5);
    shearcell::wrap_positions(g, cube(1.0, {true, true, true}));
    CHECK(g.x(0, 0) >= 0.0);
    CHECK(g.x(0, 0) < 1.0);
    CHECK(g.x(0, 0) + g.image(0, 0) * 1.0 == Approx(-1e-17).margin(1e-15));

    shearcell::Box b;
    b.lo = Eigen::Vector3d::Constant(0.3);
    b.hi = Eigen::Vector3d::Constant(1.0);
    g.resize(1);
    g.x.col(0) = Eigen::Vector3d(std::nextafter(1.0, 0.0), 0.5, 0.5);
    shearcell::wrap_positions(g, b);
    CHECK(g.x(0, 0) >= 0.3);
    CHECK(g.x(0, 0) < 1.0);
    CHECK(g.x(0, 0) + g.image(0, 0) * 0.7 == Approx(std::nextafter(1.0, 0.0)).margin(1e-15));
}

// A frame's box: open axes widen to hold every grain centre with the margin,
// periodic axes and a box that already holds them are left as they are.
TEST_CASE("enclosing_box widens open axes to hold every grain and leaves periodic axes alone", "[neighbor]") {
    shearcell::Grains g;
    g.resize(3);
    g.x.col(0) = Eigen::Vector3d(0.5, -0.2, 0.5);  // below y = 0 (open)
    g.x.col(1) = Eigen::Vector3d(1.4, 0.5, 1.7);   // beyond x = 1 (open), z = 1.7 (periodic)
    g.x.col(2) = Eigen::Vector3d(0.5, 0.5, 0.5);
    const shearcell::Box box = cube(1.0, {false, false, true});
    const shearcell::Box out = shearcell::enclosing_box(g, box, 0.1);
    CHECK(out.lo.x() == 0.0);
    CHECK(out.hi.x() == Approx(1.5));
    CHECK(out.lo.y() == Approx(-0.3));
    CHECK(out.hi.y() == 1.0);
    CHECK(out.lo.z() == 0.0);
    CHECK(out.hi.z() == 1.0);
    CHECK(out.periodic == box.periodic);
    g.resize(1);
    g.x.col(0) = Eigen::Vector3d(0.5, 0.5, 0.5);
    const shearcell::Box same = shearcell::enclosing_box(g, box, 0.1);
    CHECK(same.lo == box.lo);
    CHECK(same.hi == box.hi);
}

// A periodic axis shorter than two list radii has more than one image of a
// partner within reach; the list refuses it instead of silently missing pairs.
TEST_CASE("a periodic box shorter than two list radii is refused, and small packings see every image", "[neighbor]") {
    const shearcell::Material mat;
    const double d = mat.diameter;
    shearcell::Grains g;
    g.resize(4);
    for (Eigen::Index i = 0; i < 4; ++i) g.x.col(i) = Eigen::Vector3d::Constant(0.4 * d * static_cast<double>(i));
    shearcell::VerletList nl(d, 0.1 * d);
    CHECK_THROWS_WITH(nl.build(g, shearcell::test::cube(2.1 * d, {true, true, true})),
                      Catch::Matchers::Contains("shorter than two list radii"));

    // 14 grains at phi = 0.6: a box of 2.3 d, two list radii of the default
    // 0.1 d skin but not of a 0.2 d one. The relaxed packing must have no
    // hidden overlaps across the periodic faces.
    g.resize(14);
    const shearcell::Box box = shearcell::cubic_box(14, d, 0.6);
    const auto res = shearcell::random_packing(g, box, mat, 1e-3, 3);
    double worst = 0.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        for (Eigen::Index j = i + 1; j < g.cols(); ++j)
            worst = std::max(worst, 1.0 - box.min_image(Eigen::Vector3d(g.x.col(i) - g.x.col(j))).norm() / d);
    CHECK(worst <= res.max_overlap + 1e-12);
}
