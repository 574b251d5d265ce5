// Fixed (wall) grains: they never move, they carry load by the same contact law,
// and wall-wall pairs are never listed.
#include "shearcell/core/engine.hpp"
#include "shearcell/neighbor/verlet_list.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <utility>

using namespace shearcell;
using namespace shearcell::test;

namespace {

// A floor of 6 x 6 fixed grains (spacing 1.02 d, so they do not touch each other)
// at y = d in a box periodic in x and z, with `n_free` free grains dropped on it
// at 0.5 m/s from a few diameters above. Free-fixed impacts reach overlaps of
// v / (sqrt(k/m) d) = 3e-2.
Scene floor_scene(std::size_t n_free, std::uint64_t seed) {
    const Material mat = paper_material();
    const double d = mat.diameter, a = 1.02 * d;
    const std::size_t n_fixed = 36;
    Box box = cube(6 * a, {true, false, true});
    box.hi.y() = 12 * d;
    Scene s = empty_scene(n_fixed + n_free, box, mat, 9.81);
    for (std::size_t k = 0; k < n_fixed; ++k) {
        const auto i = static_cast<Eigen::Index>(k);
        s.grains.role[k] = Role::fixed;
        s.grains.x.col(i) = Eigen::Vector3d((static_cast<double>(k % 6) + 0.5) * a, d,
                                            (static_cast<double>(k / 6) + 0.5) * a);
    }
    Random rng(seed);
    // Free grains on a loose lattice above the floor (no initial overlaps), jittered.
    for (std::size_t k = 0; k < n_free; ++k) {
        const auto i = static_cast<Eigen::Index>(n_fixed + k);
        const double x = (static_cast<double>(k % 4) + 0.5) * 1.5 * a + 0.1 * d * rng.uniform();
        const double z = (static_cast<double>((k / 4) % 4) + 0.5) * 1.5 * a + 0.1 * d * rng.uniform();
        const double y = 2.5 * d + 1.2 * d * static_cast<double>(k / 16);
        s.grains.x.col(i) = Eigen::Vector3d(x, y, z);
        s.grains.v.col(i) = Eigen::Vector3d(0.05 * rng.normal(), -0.5, 0.05 * rng.normal());
    }
    return s;
}

// All listed pairs as (id, id) with the smaller id first, and a count of entries
// (to catch duplicates).
std::pair<std::set<std::pair<std::int64_t, std::int64_t>>, std::size_t> listed_pairs(const VerletList& nl,
                                                                                    const Grains& g) {
    std::set<std::pair<std::int64_t, std::int64_t>> out;
    std::size_t entries = 0;
    for (std::size_t i = 0; i < g.size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::size_t j = nl.neighbors()[k];
            out.emplace(std::min(g.id[i], g.id[j]), std::max(g.id[i], g.id[j]));
            ++entries;
        }
    return {out, entries};
}

}  // namespace

// Fixed grains are skipped by drift and kick, and wrapping leaves a grain already
// inside the box untouched, so their coordinates must stay bitwise equal while
// free grains hit them for many steps.
TEST_CASE("fixed grains never move while free grains hit them", "[engine]") {
    const Scene s = floor_scene(48, 3);
    const double d = s.material.diameter;
    Engine e(s, settings(4.386e-5, 0.2 * d, 0.2));  // the paper's dt
    std::set<std::int64_t> hit;  // fixed grains that some free grain touched
    for (int step = 0; step < 3000; ++step) {
        e.step();
        const Grains& g = e.grains();
        for (Eigen::Index i = 0; i < g.cols(); ++i) {
            if (g.role[static_cast<std::size_t>(i)] != Role::fixed) continue;
            for (Eigen::Index j = 0; j < g.cols(); ++j)
                if (g.role[static_cast<std::size_t>(j)] == Role::free &&
                    e.box().min_image(Eigen::Vector3d(g.x.col(i) - g.x.col(j))).norm() < d)
                    hit.insert(g.id[static_cast<std::size_t>(i)]);
        }
    }
    INFO("fixed grains hit: " << hit.size() << " of 36");
    CHECK(hit.size() > 18);  // the floor was hit, by many grains
    CHECK(e.neighbors().builds() > 1);  // and the grains were reordered on the way
    const Grains& g = e.grains();
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        const std::int64_t id = g.id[static_cast<std::size_t>(i)];
        if (g.role[static_cast<std::size_t>(i)] != Role::fixed) continue;
        INFO("fixed grain " << id);
        CHECK(g.x(0, i) == s.grains.x(0, id));
        CHECK(g.x(1, i) == s.grains.x(1, id));
        CHECK(g.x(2, i) == s.grains.x(2, id));
        CHECK(g.v.col(i).isZero(0.0));
        CHECK(g.image.col(i).isZero());
    }
}

// A free grain resting on three fixed grains whose centres form an equilateral
// triangle of side s = d in a horizontal plane (circumradius rho = s / sqrt(3)).
// At rest the centre distance to each is r = d (1 - delta), the contact normal
// makes an angle alpha with the vertical, cos(alpha) = sqrt(r^2 - rho^2) / r, and
// by symmetry the three forces are equal:
//   3 F cos(alpha) = m g,  F = k d delta   =>   F = m g / (3 cos alpha),  delta = F / (k d),
// solved self-consistently (alpha depends on delta; the fixed point iteration
// contracts by ~ delta per pass). The discrete equilibrium of the modified
// Verlet (v = 0, a = 0) is exactly F_c = m g, independent of dt.
TEST_CASE("a free grain resting on three fixed grains carries m g by the contact law", "[engine]") {
    const Material mat = paper_material();
    const double m = mat.mass, d = mat.diameter, k = mat.stiffness, g = 9.81;
    const double rho = d / std::sqrt(3.0);
    double delta = 0.0, cos_a = 0.0;
    for (int it = 0; it < 50; ++it) {
        const double r = d * (1.0 - delta);
        cos_a = std::sqrt(r * r - rho * rho) / r;
        delta = m * g / (3.0 * cos_a * k * d);
    }
    const double force = m * g / (3.0 * cos_a);

    Scene s = empty_scene(4, open_box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(4 * d)), mat, g);
    const Eigen::Vector3d c(2 * d, d, 2 * d);
    for (Eigen::Index j = 0; j < 3; ++j) {
        const double th = std::numbers::pi / 2 + 2.0 * std::numbers::pi * static_cast<double>(j) / 3.0;
        s.grains.x.col(j) = c + rho * Eigen::Vector3d(std::cos(th), 0.0, std::sin(th));
        s.grains.role[static_cast<std::size_t>(j)] = Role::fixed;
    }
    // Free grain (id 3) starts just touching, at rest: it sinks by ~ delta d and
    // rings down with the drag rate b / (2m) = 32 1/s.
    s.grains.x.col(3) = c + std::sqrt(d * d - rho * rho) * Eigen::Vector3d::UnitY();
    Engine e(s, settings(4.386e-5, 0.2 * d, 0.2, 0.5));
    e.run(22800);  // 1 s: the oscillation decays by exp(-32) = 1e-14

    const Grains& gr = e.grains();
    const Eigen::Index i = index_of(gr, 3);
    CHECK(e.contacts().contacts == 3);
    // Rounding of the positions (eps * 4 d) against the overlap length delta d
    // (delta = 4.1e-5): ~ 7e-11 relative; the residual ringing is 1e-14 of delta.
    const double tol = 1e-9;
    INFO("analytic delta " << delta << ", F " << force << " N, cos(alpha) " << cos_a);
    SHEARCELL_CHECK_CLOSE(e.contacts().max_overlap, delta, tol, 0.0);
    const LinearSpring law(k, d);
    double sum_y = 0.0;
    for (std::int64_t id = 0; id < 3; ++id) {
        const Eigen::Index j = index_of(gr, id);
        const Eigen::Vector3d dr = gr.x.col(i) - gr.x.col(j);
        const PairForce pf = law(dr.squaredNorm());
        const Eigen::Vector3d f = pf.f_over_r * dr;  // force of fixed grain j on the free grain
        SHEARCELL_CHECK_CLOSE(f.norm(), force, tol, 0.0);
        SHEARCELL_CHECK_CLOSE(pf.overlap, force / (k * d), tol, 0.0);
        sum_y += f.y();
    }
    SHEARCELL_CHECK_CLOSE(sum_y, m * g, tol, 0.0);
    // The engine's contact force on the free grain is that sum: (0, m g, 0).
    SHEARCELL_CHECK_CLOSE(gr.f(1, i), m * g, tol, 0.0);
    CHECK(std::abs(gr.f(0, i)) < tol * m * g);
    CHECK(std::abs(gr.f(2, i)) < tol * m * g);
    CHECK(gr.v.col(i).norm() < 1e-12);  // m/s: at rest (ringing ~ 1e-14 omega delta d)
}

// The Verlet list holds exactly the pairs closer than d + skin with at least one
// free grain: wall-wall pairs (fixed-fixed, fixed-driven, driven-driven) never,
// every free-wall and free-free pair within the radius always.
TEST_CASE("wall-wall pairs are never listed, every free-wall pair within the radius is", "[neighbor]") {
    const Material mat = paper_material();
    const double d = mat.diameter, skin = 0.3 * d;
    for (const auto periodic : {std::array{true, true, true}, std::array{false, false, true}}) {
        Box box = cube(7 * d, periodic);
        Grains g;
        g.resize(300);
        Random rng(17);
        for (Eigen::Index i = 0; i < g.cols(); ++i) {
            for (int a = 0; a < 3; ++a) g.x(a, i) = box.lo[a] + rng.uniform() * box.length()[a];
            const double u = rng.uniform();
            g.role[static_cast<std::size_t>(i)] = u < 0.4 ? Role::free : u < 0.8 ? Role::fixed : Role::driven;
        }
        VerletList nl(d, skin);
        nl.build(g, box);
        const auto [listed, entries] = listed_pairs(nl, g);
        CHECK(entries == listed.size());  // no pair twice

        std::set<std::pair<std::int64_t, std::int64_t>> expected;
        std::size_t wall_wall_near = 0;
        for (Eigen::Index i = 0; i < g.cols(); ++i)
            for (Eigen::Index j = i + 1; j < g.cols(); ++j) {
                const double r = box.min_image(Eigen::Vector3d(g.x.col(i) - g.x.col(j))).norm();
                if (r >= d + skin) continue;
                const auto ui = static_cast<std::size_t>(i), uj = static_cast<std::size_t>(j);
                if (g.role[ui] != Role::free && g.role[uj] != Role::free) {
                    ++wall_wall_near;
                    continue;
                }
                expected.emplace(std::min(g.id[ui], g.id[uj]), std::max(g.id[ui], g.id[uj]));
            }
        REQUIRE(wall_wall_near > 100);  // there were wall-wall pairs to leave out
        CHECK(listed == expected);
        for (const auto& [a, b] : listed) {
            const bool a_free = g.role[static_cast<std::size_t>(index_of(g, a))] == Role::free;
            const bool b_free = g.role[static_cast<std::size_t>(index_of(g, b))] == Role::free;
            CHECK((a_free || b_free));
        }
    }
}

// A driven wall grain moving at constant velocity u through free grains does work
// on them: the ledger's trapezoidal integral of its power -F_j . u must balance
//   dE_kin + dE_spring = W_driven - D_drag
// to O(dt^2), like every other path integral. Three free grains in a row ahead of
// it in a periodic box, paper's b, no gravity: the driven grain knocks them on,
// drag slows them, it catches up again, for 20 ms. The residual at one instant
// depends on where that instant falls in a collision (it changes sign between
// runs), so the measure is its largest magnitude over the run, which falls as
// dt^2: measured ratios 4.05 and 3.65 (t_c/20 -> /40 -> /80), 3.65..3.8 further on.
TEST_CASE("a driven wall grain's work closes the energy ledger to O(dt^2)", "[engine]") {
    const Material mat = paper_material();
    const double d = mat.diameter, tc = collision_time(mat);
    Scene s = empty_scene(4, cube(10 * d, {true, true, true}), mat, 0.0);
    s.grains.role[0] = Role::driven;
    s.grains.x.col(0) = Eigen::Vector3d(1 * d, 5 * d, 5 * d);
    s.grains.v.col(0) = Eigen::Vector3d(0.3, 0.0, 0.0);  // m/s
    // Slightly off the line so the collisions are oblique.
    for (Eigen::Index i = 1; i < 4; ++i)
        s.grains.x.col(i) = Eigen::Vector3d((1.0 + 1.5 * static_cast<double>(i)) * d,
                                            5 * d + 0.1 * d * static_cast<double>(i % 2),
                                            5 * d - 0.07 * d * static_cast<double>(i));
    double worst[3] = {};
    for (int k = 0; k < 3; ++k) {
        const int per_tc = 20 << k;
        Engine e(s, settings(tc / per_tc, 0.2 * d, 0.2));
        const auto steps = static_cast<std::int64_t>(std::lround(0.02 / (tc / per_tc)));
        for (std::int64_t n = 0; n < steps; ++n) {
            e.step();
            worst[k] = std::max(worst[k], std::abs(e.ledger().residual()));
        }
        const EnergyLedger& l = e.ledger();
        INFO("dt = t_c/" << per_tc << ": W_driven " << l.work_driven << " J, D " << l.drag_dissipated
                         << " J, kinetic " << l.kinetic << " J, max |residual| " << worst[k] << " J");
        CHECK(l.work_driven > 0.0);
        CHECK(l.drag_dissipated > 0.0);
        // O((omega0 dt)^2) relative to the work done, coefficient below 1
        // (measured: 0.04).
        const double w = std::numbers::pi / per_tc;
        CHECK(worst[k] < w * w * l.work_driven);
    }
    const double r1 = worst[0] / worst[1], r2 = worst[1] / worst[2];
    INFO("max |residual| ratios on halving dt: " << r1 << ", " << r2);
    // Second order; the collision sequence shifts a little between runs: 4 +- 20%.
    CHECK(r1 > 3.2);
    CHECK(r1 < 4.8);
    CHECK(r2 > 3.2);
    CHECK(r2 < 4.8);
}
