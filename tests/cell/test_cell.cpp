// The shear cell: geometry, cut and wall classification, wall kinematics.
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/geometry.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/core/error.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

using namespace shearcell;
using namespace shearcell::test;

namespace {

constexpr double pi = std::numbers::pi;

// A simple cubic lattice of spacing a = d/2 at r = origin + (0.15 + 0.5 (i, j, k)) d,
// extending `pad` sites past the cell on every side, so that no site lies on a
// classification boundary (all boundaries are multiples of 0.25 d here).
Grains lattice(const CellGeometry& geo, const Eigen::Vector3d& origin, int pad) {
    const double d = geo.d, a = 0.5 * d;
    const int nx = 24, ny = 34, nz = 20;  // sites inside the L = 10 d cell, see below
    std::vector<Eigen::Vector3d> r;
    for (int i = -pad; i < nx + pad; ++i)
        for (int j = -pad; j < ny + pad; ++j)
            for (int k = -pad; k < nz + pad; ++k)
                r.push_back(origin + Eigen::Vector3d(0.15 * d + a * i, 0.15 * d + a * j, 0.15 * d + a * k));
    Grains g;
    g.resize(r.size());
    for (std::size_t n = 0; n < r.size(); ++n) {
        g.x.col(static_cast<Eigen::Index>(n)) = r[n];
        g.v.col(static_cast<Eigen::Index>(n)) = Eigen::Vector3d(1.0, 2.0, 3.0);
    }
    return g;
}

// Random grain centres filling the cell box of `geo`, cut and classified.
CutCell random_cell(const CellGeometry& geo, std::size_t n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Grains g;
    g.resize(n);
    for (std::size_t k = 0; k < n; ++k)
        g.x.col(static_cast<Eigen::Index>(k)) =
            Eigen::Vector3d(u(rng) * geo.lx(), u(rng) * geo.ly(), u(rng) * geo.lz());
    return cut_cell(g, geo, Eigen::Vector3d::Zero());
}

// The paper's grain, a small cell: L = 8 d, d = 3 mm, walls of thickness d.
CellGeometry small_cell() { return CellGeometry::make(8 * 3e-3, 3e-3); }

bool is_side(WallId w) { return w == WallId::left || w == WallId::right; }

}  // namespace

TEST_CASE("cell box is (L + 2d) x 1.675 L x L, periodic in z only", "[cell]") {
    const CellGeometry geo = CellGeometry::make(13 * 3e-3, 3e-3);
    CHECK(geo.t == 3e-3);
    SHEARCELL_CHECK_CLOSE(geo.lx(), 15 * 3e-3, 1e-15);
    SHEARCELL_CHECK_CLOSE(geo.ly(), 1.675 * 13 * 3e-3, 1e-15);
    SHEARCELL_CHECK_CLOSE(geo.lz(), 13 * 3e-3, 1e-15);
    SHEARCELL_CHECK_CLOSE(geo.inner_width(), 13 * 3e-3, 1e-15);
    const Box box = geo.box();
    CHECK(box.lo.isZero());
    CHECK(box.hi == geo.size());
    CHECK(!box.periodic[0]);
    CHECK(!box.periodic[1]);
    CHECK(box.periodic[2]);
    CHECK(CellGeometry::make(13 * 3e-3, 3e-3, 4.5e-3).t == 4.5e-3);
    CHECK_THROWS_AS(CellGeometry::make(13 * 3e-3, 3e-3, 0.0), InputError);
    CHECK_THROWS_AS(CellGeometry::make(1 * 3e-3, 3e-3, 3e-3), InputError);  // no interior
    CHECK_THROWS_AS(CellGeometry::make(13 * 3e-3, -1.0), InputError);
}

TEST_CASE("cut keeps the grains inside the cell and classifies walls by the corner rule", "[cell]") {
    // d = 1, L = 10: Lx = 12, Ly = 16.75, Lz = 10, t = 1. Sites at 0.15 + 0.5 i:
    // x: 24 columns, 2 within t of x = 0 (0.15, 0.65), 2 of x = 12 (11.15, 11.65);
    // y: 34 rows (up to 16.65), 2 within t of y = 0, 2 of y = 16.75 (16.15, 16.65);
    // z: 20 layers. Hence top 24*2*20 = 960, left = right = 2*32*20 = 1280 (they own
    // the bottom corners), bottom (24 - 4)*2*20 = 800, free 20*30*20 = 12000.
    const CellGeometry geo = CellGeometry::make(10.0, 1.0);
    const Eigen::Vector3d origin(5.0, -2.0, 3.0);
    const Grains packing = lattice(geo, origin, 4);
    const CutCell cut = cut_cell(packing, geo, origin);

    REQUIRE(cut.grains.size() == 24u * 34u * 20u);
    REQUIRE(cut.wall.size() == cut.grains.size());
    const auto n = count_walls(cut.wall);
    CHECK(n[static_cast<std::size_t>(WallId::top)] == 960u);
    CHECK(n[static_cast<std::size_t>(WallId::left)] == 1280u);
    CHECK(n[static_cast<std::size_t>(WallId::right)] == 1280u);
    CHECK(n[static_cast<std::size_t>(WallId::bottom)] == 800u);
    CHECK(n[static_cast<std::size_t>(WallId::none)] == 12000u);

    // Grains outside the cell are dropped: the kept ones are exactly the packing's in-box ones.
    std::size_t inside = 0;
    for (Eigen::Index k = 0; k < packing.cols(); ++k) inside += in_cell_box(geo, packing.x.col(k) - origin);
    CHECK(inside == cut.grains.size());
    CHECK(packing.size() > cut.grains.size());

    for (std::size_t i = 0; i < cut.grains.size(); ++i) {
        const Eigen::Vector3d r = cut.grains.x.col(static_cast<Eigen::Index>(i));
        const auto src = static_cast<Eigen::Index>(cut.source_id[i]);
        REQUIRE(in_cell_box(geo, r));
        CHECK((packing.x.col(src) - origin - r).norm() < 1e-12);
        CHECK(cut.grains.id[i] == static_cast<std::int64_t>(i));
        // Exactly one wall, and one whose face the grain is near; interior grains near none.
        const bool near_l = r.x() < geo.t, near_r = geo.lx() - r.x() < geo.t;
        const bool near_b = r.y() < geo.t, near_t = geo.ly() - r.y() < geo.t;
        const WallId w = cut.wall[i];
        CHECK((w == WallId::none) == !(near_l || near_r || near_b || near_t));
        if (w == WallId::left) CHECK((near_l && !near_t));
        if (w == WallId::right) CHECK((near_r && !near_t));
        if (w == WallId::bottom) CHECK((near_b && !near_l && !near_r));
        if (w == WallId::top) CHECK(near_t);
        CHECK(cut.grains.role[i] == wall_role(w));
        const Eigen::Vector3d v = cut.grains.v.col(static_cast<Eigen::Index>(i));
        CHECK(v == (w == WallId::none ? Eigen::Vector3d(1.0, 2.0, 3.0) : Eigen::Vector3d::Zero()));
    }
    CHECK(wall_role(WallId::top) == Role::fixed);
    CHECK(wall_role(WallId::left) == Role::driven);
    CHECK(wall_role(WallId::bottom) == Role::driven);
    CHECK(wall_role(WallId::none) == Role::free);
    // Corners, by the rule: top owns the top corners, the sidewalls the bottom ones.
    CHECK(classify(geo, {0.5, 16.5, 1.0}) == WallId::top);
    CHECK(classify(geo, {11.5, 16.5, 1.0}) == WallId::top);
    CHECK(classify(geo, {0.5, 0.5, 1.0}) == WallId::left);
    CHECK(classify(geo, {11.5, 0.5, 1.0}) == WallId::right);
}

// Corner blocks of c = 1 d (cell/geometry.hpp) on the same lattice: the sidewall
// columns' rows within t + c of the top or the bottom face go to those walls.
// Rows at y = 0.15 + 0.5 j: within 2 of y = 0, j = 0..3 (4 rows); of y = 16.75,
// y > 14.75: 14.65 is out, 15.15 ... 16.65 in (4 rows). So the top gains
// 2 columns x 2 sides x (4 - 2) rows x 20 = 160 (1120), the bottom 2 x 2 x 4 x 20
// = 320 (1120), each sidewall keeps 2 x (34 - 8) x 20 = 1040; and the hinge
// moves down by c, the bottom's reference point is the seam at t + c.
TEST_CASE("corner blocks give the sidewalls' ends to the top and the bottom", "[cell][corners]") {
    const CellGeometry geo = CellGeometry::make(10.0, 1.0, 1.0, 1.0);
    CHECK(geo.hinge_height() == Approx(16.75 - 2.0));
    CHECK(geo.seam_height() == 2.0);
    CHECK(geo.top_inner() == Approx(15.75));
    const Eigen::Vector3d origin(5.0, -2.0, 3.0);
    const CutCell cut = cut_cell(lattice(geo, origin, 4), geo, origin);
    const auto n = count_walls(cut.wall);
    CHECK(n[static_cast<std::size_t>(WallId::top)] == 1120u);
    CHECK(n[static_cast<std::size_t>(WallId::bottom)] == 1120u);
    CHECK(n[static_cast<std::size_t>(WallId::left)] == 1040u);
    CHECK(n[static_cast<std::size_t>(WallId::right)] == 1040u);
    CHECK(n[static_cast<std::size_t>(WallId::none)] == 12000u);  // the interior is the same
    CHECK(classify(geo, {0.5, 1.5, 1.0}) == WallId::bottom);  // a foot
    CHECK(classify(geo, {11.5, 15.5, 1.0}) == WallId::top);   // a head
    CHECK(classify(geo, {0.5, 2.5, 1.0}) == WallId::left);
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    CHECK(kin.s0() == Approx(2.0 - 14.75));
    // The seam point of the left sidewall line is a material point of both the
    // sidewall and the bottom body at any theta and s (the joint).
    for (const double theta : {-0.1, 0.05, 0.1})
        for (const double ds : {-0.3, 0.0, 0.4}) {
            const CellState q{theta, 0.0, kin.s0() + ds, 0.0, ds, 0.0};  // corner offset e = s - s0 (caught up)
            const Eigen::Vector3d seam(geo.t, geo.seam_height(), 1.0);
            const Eigen::Vector3d on_side = kin.position(WallId::left, seam, q);
            const Eigen::Vector3d on_bottom = kin.position(WallId::bottom, seam, q);
            CHECK((on_side - on_bottom).norm() < 1e-12);
        }
    CHECK_THROWS_AS(CellGeometry::make(3.0, 1.0, 1.0, 2.0), InputError);  // no sidewall left between the blocks
}

TEST_CASE("sidewall grains keep their distance to the hinge line at every theta", "[cell]") {
    const CellGeometry geo = small_cell();
    const CutCell cut = random_cell(geo, 3000, 1);
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    std::size_t n_side = 0;
    for (const double theta : {-0.1, -0.0667, -0.03, 0.0, 0.01, 0.05, 0.1, 0.3}) {
        const CellState q{theta, 0.7, kin.s0(), 0.0};
        for (std::size_t i = 0; i < cut.wall.size(); ++i) {
            const WallId w = cut.wall[i];
            if (!is_side(w)) continue;
            ++n_side;
            const Eigen::Vector3d r0 = cut.grains.x.col(static_cast<Eigen::Index>(i));
            const Eigen::Vector3d r = kin.position(w, r0, q);
            Eigen::Vector3d h = kin.hinge(w);
            h.z() = r0.z();  // the hinge is a line along z
            SHEARCELL_CHECK_CLOSE((r - h).norm(), (r0 - h).norm(), 1e-13);
            CHECK(r.z() == r0.z());
            // The rotation is by theta: the grain's angle about the hinge changes by -theta.
            const double a0 = std::atan2(r0.y() - h.y(), r0.x() - h.x());
            const double a1 = std::atan2(r.y() - h.y(), r.x() - h.x());
            SHEARCELL_CHECK_CLOSE(std::remainder(a0 - a1, 2 * pi), theta, 1e-11, 1e-3);
            // Each sidewall lies wholly below its hinge.
            CHECK(r0.y() <= geo.hinge_height());
        }
    }
    CHECK(n_side > 100u);
    // The inner face x = x_h becomes the line through the hinge along n.
    const double theta = 0.08;
    const Eigen::Vector3d on_face(geo.t, 0.3 * geo.ly(), 0.0);
    const Eigen::Vector3d r = kin.position(WallId::left, on_face, CellState{theta, 0.0, kin.s0(), 0.0});
    const Eigen::Vector3d m(std::cos(theta), -std::sin(theta), 0.0);
    CHECK(std::abs(m.dot(r - kin.hinge(WallId::left))) < 1e-15);
}

TEST_CASE("the bottom wall stays attached to the sidewalls at every theta and s", "[cell]") {
    const CellGeometry geo = small_cell();
    const CutCell cut = random_cell(geo, 3000, 2);
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    const double s0 = kin.s0(), y_h = geo.hinge_height(), y_b0 = y_h + s0;
    CHECK(s0 < 0.0);
    CHECK(y_b0 > 0.0);
    CHECK(y_b0 < geo.t);
    // Horizontal offset of a point from a sidewall line (through hinge H along n), at its height.
    const auto offset = [&](const Eigen::Vector3d& r, WallId side, double theta) {
        const Eigen::Vector3d h = kin.hinge(side);
        return r.x() - (h.x() + (r.y() - h.y()) * std::tan(theta));
    };
    std::size_t n_bottom = 0;
    for (const double theta : {-0.1, -0.05, 0.0, 0.03, 0.1}) {
        for (const double ds : {-0.5 * geo.d, 0.0, 0.5 * geo.d, 3.0 * geo.d}) {
            const CellState q{theta, -0.4, s0 + ds, 0.2};
            // The reference point moves along the cell's mid-line, centred between the sidewalls.
            const Eigen::Vector3d rb = kin.bottom_reference(theta, q.s);
            SHEARCELL_CHECK_CLOSE(offset(rb, WallId::left, theta), 0.5 * geo.inner_width(), 1e-13);
            SHEARCELL_CHECK_CLOSE(offset(rb, WallId::right, theta), -0.5 * geo.inner_width(), 1e-13);
            SHEARCELL_CHECK_CLOSE((rb - geo.hinge_mid()).dot(sidewall_direction(theta)), q.s, 1e-13);
            for (std::size_t i = 0; i < cut.wall.size(); ++i) {
                if (cut.wall[i] != WallId::bottom) continue;
                ++n_bottom;
                const Eigen::Vector3d r0 = cut.grains.x.col(static_cast<Eigen::Index>(i));
                const Eigen::Vector3d r = kin.position(WallId::bottom, r0, q);
                // Translated, not rotated: every grain moves by the reference point's move.
                CHECK((r - r0 - (rb - kin.bottom_reference(0.0, s0))).norm() < 1e-15);
                // Offsets from both sidewall lines change by the same -(y0 - y_b0) tan theta,
                // independently of s: zero at the reference height, at most t tan|theta|.
                const double shift = -(r0.y() - y_b0) * std::tan(theta);
                for (const WallId side : {WallId::left, WallId::right})
                    SHEARCELL_CHECK_CLOSE(offset(r, side, theta) - offset(r0, side, 0.0), shift, 1e-9, 1e-3);
            }
            // At s = s0 the interior's bottom corner at the reference height is one material
            // point of the sidewall and of the bottom wall.
            if (ds == 0.0)
                for (const WallId side : {WallId::left, WallId::right}) {
                    const Eigen::Vector3d corner(kin.hinge(side).x(), y_b0, 0.0);
                    CHECK((kin.position(side, corner, q) - kin.position(WallId::bottom, corner, q)).norm() <
                          1e-15);
                }
        }
    }
    CHECK(n_bottom > 100u);
    CHECK_THROWS_AS(CellKinematics::from_cut(geo, std::vector<WallId>(3, WallId::left), Eigen::Matrix3Xd::Zero(3, 3)),
                    InputError);
}

TEST_CASE("wall positions return to their start after a full cycle", "[cell]") {
    const CellGeometry geo = small_cell();
    const CutCell cut = random_cell(geo, 2000, 3);
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    const ShearDrive drive{0.1, pi};
    const double T = drive.period();
    // s oscillates too (as a loaded wall would): s = s0 + 0.2 d sin(2 omega t).
    const auto state = [&](double t) {
        return CellState{drive.theta(t), drive.theta_dot(t),
                         kin.s0() + 0.2 * geo.d * std::sin(2 * drive.omega * t), 0.0};
    };
    Eigen::Matrix3Xd x0 = cut.grains.x, v0 = Eigen::Matrix3Xd::Zero(3, cut.grains.cols());
    kin.place(cut.grains.x, cut.wall, state(0.0), x0, v0);
    CHECK((x0 - cut.grains.x).cwiseAbs().maxCoeff() < 1e-16);
    for (const int cycles : {1, 7}) {
        Eigen::Matrix3Xd x = cut.grains.x, v = v0;
        kin.place(cut.grains.x, cut.wall, state(0.3 * T), x, v);  // somewhere mid-cycle first
        CHECK((x - x0).cwiseAbs().maxCoeff() > 1e-2 * geo.d);
        kin.place(cut.grains.x, cut.wall, state(cycles * T), x, v);
        const std::span<const double> a(x.data(), static_cast<std::size_t>(x.size()));
        const std::span<const double> b(x0.data(), static_cast<std::size_t>(x0.size()));
        SHEARCELL_CHECK_CLOSE(a, b, 1e-13, geo.ly());
    }
    // Free grains are never touched by place().
    Eigen::Matrix3Xd x = Eigen::Matrix3Xd::Constant(3, cut.grains.cols(), -7.0), v = x;
    kin.place(cut.grains.x, cut.wall, state(0.3 * T), x, v);
    for (std::size_t i = 0; i < cut.wall.size(); ++i)
        if (cut.wall[i] == WallId::none) CHECK(x(0, static_cast<Eigen::Index>(i)) == -7.0);
}

TEST_CASE("wall velocities are the time derivatives of the positions (O(h^2))", "[cell]") {
    const CellGeometry geo = small_cell();
    const CutCell cut = random_cell(geo, 2000, 4);
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    const ShearDrive drive{0.1, pi};
    const double w2 = 2.3 * drive.omega, ds = 0.3 * geo.d;
    // With fixed corners (core/cell_drive.hpp) the sidewalls' stretch is the
    // bottom's travel e = s - s0, and its rate ds/dt.
    bool fixed = false;
    const auto state = [&](double t) {
        const double s = ds * std::sin(w2 * t + 0.4), s_dot = ds * w2 * std::cos(w2 * t + 0.4);
        return CellState{drive.theta(t), drive.theta_dot(t), kin.s0() + s, s_dot, fixed ? s : 0.0, fixed ? s_dot : 0.0};
    };
    const double t0 = 0.37 * drive.period();
    const auto worst_error = [&](double h) {
        double worst = 0.0;
        for (std::size_t i = 0; i < cut.wall.size(); ++i) {
            const WallId w = cut.wall[i];
            const Eigen::Vector3d r0 = cut.grains.x.col(static_cast<Eigen::Index>(i));
            const Eigen::Vector3d fd = (kin.position(w, r0, state(t0 + h)) - kin.position(w, r0, state(t0 - h))) / (2 * h);
            worst = std::max(worst, (fd - kin.velocity(w, r0, state(t0))).norm());
        }
        return worst;
    };
    const double v_scale = drive.amplitude * drive.omega * geo.ly();  // m/s
    for (const bool f : {false, true}) {
        fixed = f;
        const double e1 = worst_error(1e-3), e2 = worst_error(5e-4);
        INFO((f ? "fixed" : "sliding") << " corners: errors " << e1 << ", " << e2 << " m/s at velocity scale "
                                       << v_scale);
        CHECK(e1 < 1e-5 * v_scale);
        CHECK(e1 / e2 > 3.8);  // second order: halving h divides the error by 4
        CHECK(e1 / e2 < 4.2);
    }
    fixed = false;

    // dr/ds = n for the bottom (exact: positions are linear in s), zero elsewhere.
    const CellState q = state(t0);
    for (std::size_t i = 0; i < cut.wall.size(); ++i) {
        const WallId w = cut.wall[i];
        const Eigen::Vector3d r0 = cut.grains.x.col(static_cast<Eigen::Index>(i));
        CellState qp = q, qm = q;
        qp.s += 1e-4;
        qm.s -= 1e-4;
        const Eigen::Vector3d fd = (kin.position(w, r0, qp) - kin.position(w, r0, qm)) / 2e-4;
        CHECK((fd - kin.d_position_ds(w, q)).norm() < 1e-9);
    }
    CHECK((kin.d_position_ds(WallId::bottom, q) - sidewall_direction(q.theta)).norm() == 0.0);
    CHECK(kin.velocity(WallId::top, Eigen::Vector3d(1e-3, geo.ly() - 1e-3, 0.0), q).isZero());
}

TEST_CASE("the affine fluid moves with the sidewalls and rests at the top wall", "[cell]") {
    const CellGeometry geo = small_cell();
    const CellKinematics kin(geo, -geo.ly() + 1.5 * geo.d);
    const ShearDrive drive{0.1, pi};
    for (const double t : {0.0, 0.2, 0.61, 1.3}) {
        const CellState q{drive.theta(t), drive.theta_dot(t), kin.s0(), 0.0};
        const Eigen::Vector3d m(std::cos(q.theta), -std::sin(q.theta), 0.0);
        CHECK(kin.affine_velocity(Eigen::Vector3d(0.01, geo.hinge_height(), 0.0), q).isZero());
        for (const WallId side : {WallId::left, WallId::right})
            for (const double y0 : {0.0, 0.2 * geo.ly(), 0.7 * geo.ly(), geo.hinge_height()}) {
                // A point of the sidewall's inner face: the fluid there has the wall's normal velocity ...
                const Eigen::Vector3d r0(kin.hinge(side).x(), y0, 0.0);
                const Eigen::Vector3d r = kin.position(side, r0, q);
                const Eigen::Vector3d vf = kin.affine_velocity(r, q);
                SHEARCELL_CHECK_CLOSE(vf.dot(m), kin.velocity(side, r0, q).dot(m), 1e-12, 1e-6);
                CHECK(vf.y() == 0.0);
                // ... and at fixed height moves in x exactly with the sidewall line
                // x(y, t) = x_h + (y - y_h) tan theta(t) (central difference in t, h = 1e-5 s).
                const double h = 1e-5;
                const auto x_line = [&](double tt) {
                    return kin.hinge(side).x() + (r.y() - geo.hinge_height()) * std::tan(drive.theta(tt));
                };
                SHEARCELL_CHECK_CLOSE(vf.x(), (x_line(t + h) - x_line(t - h)) / (2 * h), 1e-8, 1e-4);
            }
        CHECK(kin.affine_shear_rate(q) == q.theta_dot / (std::cos(q.theta) * std::cos(q.theta)));
        CHECK(kin.affine_reference_height() == geo.hinge_height());
    }
}

TEST_CASE("the cell's outer faces bound the region free grains may occupy", "[cell]") {
    const CellGeometry geo = small_cell();
    const CutCell cut = random_cell(geo, 3000, 5);
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    const double eps = 1e-9;
    for (const double theta : {-0.1, 0.0, 0.07}) {
        const CellState q{theta, 0.0, kin.s0() + 0.4 * geo.d, 0.0};
        // Every grain of the cut, free or wall, is inside at theta = 0, s = s0, and the
        // moved sidewall and top grains stay inside (bottom grains ride with their face).
        for (std::size_t i = 0; i < cut.wall.size(); ++i) {
            const Eigen::Vector3d r0 = cut.grains.x.col(static_cast<Eigen::Index>(i));
            CHECK(kin.contains(r0, CellState{0.0, 0.0, kin.s0(), 0.0}));
            if (cut.wall[i] == WallId::bottom || cut.wall[i] == WallId::top) CHECK(kin.contains(kin.position(cut.wall[i], r0, q), q));
            if (is_side(cut.wall[i]) && r0.y() > 2 * geo.d) CHECK(kin.contains(kin.position(cut.wall[i], r0, q), q));
        }
        // Just inside / just outside each outer face, from the faces' moved material points.
        const Eigen::Vector3d mid(0.5 * geo.lx(), 0.5 * geo.ly(), 0.0);
        const Eigen::Vector3d left = kin.position(WallId::left, {0.0, 0.5 * geo.ly(), 0.0}, q);
        const Eigen::Vector3d right = kin.position(WallId::right, {geo.lx(), 0.5 * geo.ly(), 0.0}, q);
        const Eigen::Vector3d bottom = kin.position(WallId::bottom, {0.5 * geo.lx(), 0.0, 0.0}, q);
        const Eigen::Vector3d top(0.5 * geo.lx(), geo.ly(), 0.0);
        for (const Eigen::Vector3d& face : {left, right, bottom, top}) {
            const Eigen::Vector3d inward = (mid - face).normalized();
            CHECK(kin.contains(face + eps * inward, q));
            CHECK(!kin.contains(face - eps * inward, q));
        }
    }
}
