#pragma once
// Wall kinematics of the shear cell under theta(t) = A sin(omega t) (spec.md 1,
// "Shear"; notes/cell-geometry.md). Cell frame of cell/geometry.hpp; all motion
// is in the x-y plane, z of every wall grain is constant.
//
// Sidewall direction (unit, along the wall, pointing up towards the hinge):
//     n(theta) = (sin theta, cos theta, 0),  dn/dtheta = m(theta) = (cos theta, -sin theta, 0)
// R(theta) is the rotation in x-y that maps y-hat to n:  R = [[c, s], [-s, c]].
//
// top     : fixed,  r = r0,  v = 0.
// left/right sidewall, hinge point H (x_h, y_h) with y_h = Ly - t - c (c the corner blocks' height,
// cell/geometry.hpp), x_h = t or Lx - t:
//     r = H + R(theta) (r0 - H) + xi e n,    xi = (y0 - y_h) / s0  (0 at the hinge, ~1 at the bottom)
//     v = theta_dot R'(theta) (r0 - H) + xi (e_dot n + e theta_dot m),
//     R' = dR/dtheta = [[-s, c], [-c, -s]]
//     (a rigid rotation about the hinge line: the inner face x = x_h becomes the
//     line H + l n; plus a stretch along n by the corner offset e = CellState::stretch:
//     with e = s - s0, the grains at the bottom's reference height move along
//     the wall with the bottom, those at the hinge stay, so the bottom does not
//     slide past the sidewalls as the packing compacts; e = 0 is the plain rigid
//     rotation, with the bottom sliding between the sidewalls.)
// bottom  : rigid translation of its reference point r_b = H_mid + s n(theta),
//     H_mid = (Lx/2, y_h), s the signed distance from the hinge axis along n
//     (s < 0: the bottom lies below the hinge); at the cut r_b0 = H_mid + s0 y-hat:
//     r = r0 + s n(theta) - s0 y-hat,      v = s_dot n + s theta_dot m,
//     dr/ds = n  (the same for every bottom grain; the load law's dr_j/ds).
// The sidewalls stay parallel and their horizontal distance is constant, so the
// translated bottom stays attached: at the reference height every bottom grain
// keeps its horizontal offset from both sidewall lines.
//
// Affine (simple-shear) fluid: the flow v_x = gamma_dot (y - y_h), v_y = v_z = 0 that
// carries both sidewall lines x = x_h + (y - y_h) tan theta onto themselves:
//     gamma_dot = theta_dot / cos^2 theta     (1/s)
// Its velocity normal to a sidewall equals the wall's (theta_dot l at distance l
// along n from the hinge); it vanishes at the top wall's inner face y = y_h.
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/geometry.hpp"

#include <Eigen/Core>
#include <cmath>
#include <span>

namespace shearcell {

// theta(t) = A sin(omega t): amplitude A in rad, angular frequency omega in rad/s.
struct ShearDrive {
    double amplitude = 0.0;  // A, rad
    double omega = 0.0;      // rad/s
    [[nodiscard]] double theta(double t) const;      // rad, t in s
    [[nodiscard]] double theta_dot(double t) const;  // A omega cos(omega t), rad/s
    [[nodiscard]] double period() const;             // 2 pi / omega, s
};

// The walls' generalized coordinates and velocities at one instant.
struct CellState {
    double theta = 0.0;      // sidewall tilt, rad
    double theta_dot = 0.0;  // rad/s
    double s = 0.0;          // bottom reference point along n from the hinge axis, m (< 0)
    double s_dot = 0.0;      // m/s
    // The sidewalls' stretch along n at the bottom's reference height (the
    // corner offset e), m, and its rate, m/s: 0 for rigid sidewalls; s - s0 and
    // ds/dt with fixed corners (core/cell_drive.hpp).
    double stretch = 0.0;
    double stretch_dot = 0.0;
};

[[nodiscard]] Eigen::Vector3d sidewall_direction(double theta);  // n(theta), unitless

// A CellState with the cosine and sine of its tilt, computed once: the
// per-grain kinematics take it, so a loop over the wall grains pays for one
// sincos, not two per grain. Converts implicitly from a CellState.
struct CellPose {
    CellState q;
    double cos_theta, sin_theta;
    CellPose(const CellState& state)  // NOLINT(google-explicit-constructor): a CellState is a pose
        : q(state), cos_theta(std::cos(state.theta)), sin_theta(std::sin(state.theta)) {}
};

// A wall grain's reference position in the terms its motion uses, taken once
// (at a list build) for a pass that places the wall's grains at every step:
// its offset from its sidewall's hinge and its depth share dy / s0.
struct WallPoint {
    WallId wall;
    Eigen::Vector3d r0;             // m, the reference position (theta = 0, s = s0)
    double hx = 0, hy = 0;          // m, the sidewall's hinge (sidewalls only)
    double dx = 0, dy = 0, xi = 0;  // m, m: r0 - hinge; xi = dy / s0 (sidewalls only)
};

class CellKinematics {
public:
    // s0: the bottom wall's s at the cut (theta = 0), m; negative.
    CellKinematics(const CellGeometry& geo, double s0);

    // s0 from the bottom wall grains' mean height y_b0: s0 = y_b0 - y_h; with
    // corner blocks (geo.c > 0), s0 = (t + c) - y_h, the seam where the feet
    // meet the sidewalls. Throws InputError when there is no bottom grain.
    // `x`: cell-frame positions (m).
    [[nodiscard]] static CellKinematics from_cut(const CellGeometry& geo, std::span<const WallId> wall,
                                                 const Eigen::Matrix3Xd& x);

    [[nodiscard]] const CellGeometry& geometry() const { return geo_; }
    [[nodiscard]] double s0() const { return s0_; }  // m

    // The hinge point (z = 0) of the left or right sidewall, m.
    [[nodiscard]] Eigen::Vector3d hinge(WallId side) const;
    // r_b = H_mid + s n(theta), m.
    [[nodiscard]] Eigen::Vector3d bottom_reference(double theta, double s) const;

    // Position (m) and exact velocity (m/s) of a grain of wall w whose reference
    // (theta = 0, s = s0) position is r0 (m). w = none returns r0 and zero.
    [[nodiscard]] Eigen::Vector3d position(WallId w, const Eigen::Vector3d& r0, const CellPose& p) const;
    // position(WallId::bottom, r0, p), inline for the load law's pair loop.
    [[nodiscard]] Eigen::Vector3d bottom_position(const Eigen::Vector3d& r0, const CellPose& p) const {
        return {r0.x() + p.q.s * p.sin_theta, r0.y() + p.q.s * p.cos_theta - s0_, r0.z()};
    }
    [[nodiscard]] Eigen::Vector3d velocity(WallId w, const Eigen::Vector3d& r0, const CellPose& p) const;
    // The same from a grain's WallPoint (position() and velocity() above call
    // these: the formulas are written here only).
    [[nodiscard]] WallPoint wall_point(WallId w, const Eigen::Vector3d& r0) const;
    [[nodiscard]] Eigen::Vector3d position(const WallPoint& a, const CellPose& p) const {
        const double c = p.cos_theta, sn = p.sin_theta;
        switch (a.wall) {
            case WallId::left:
            case WallId::right: {
                const double along = a.xi * p.q.stretch;  // xi e
                return {a.hx + c * a.dx + sn * a.dy + along * sn, a.hy - sn * a.dx + c * a.dy + along * c, a.r0.z()};
            }
            case WallId::bottom: return bottom_position(a.r0, p);
            case WallId::none:
            case WallId::top: break;
        }
        return a.r0;
    }
    [[nodiscard]] static Eigen::Vector3d velocity(const WallPoint& a, const CellPose& p) {
        const CellState& q = p.q;
        const double c = p.cos_theta, sn = p.sin_theta;
        switch (a.wall) {
            case WallId::left:
            case WallId::right:
                return {q.theta_dot * (-sn * a.dx + c * a.dy) + a.xi * (q.stretch_dot * sn + q.stretch * q.theta_dot * c),
                        q.theta_dot * (-c * a.dx - sn * a.dy) + a.xi * (q.stretch_dot * c - q.stretch * q.theta_dot * sn),
                        0.0};
            case WallId::bottom:
                return {q.s_dot * sn + q.s * q.theta_dot * c, q.s_dot * c - q.s * q.theta_dot * sn, 0.0};
            case WallId::none:
            case WallId::top: break;
        }
        return Eigen::Vector3d::Zero();
    }
    // xi = (y0 - y_h) / s0 of a sidewall grain with reference position r0: its
    // depth below the hinge over the bottom reference's (the share of the corner
    // offset it moves by).
    [[nodiscard]] double depth_share(const Eigen::Vector3d& r0) const { return (r0.y() - geo_.hinge_height()) / s0_; }
    // dr/ds, unitless: n(theta) for the bottom, zero for every other wall.
    [[nodiscard]] Eigen::Vector3d d_position_ds(WallId w, const CellState& q) const;

    // Positions and velocities of all wall grains: column i of x, v is set from
    // column i of ref for every i with wall[i] != none; free columns are untouched.
    void place(const Eigen::Matrix3Xd& ref, std::span<const WallId> wall, const CellState& q,
               Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& v) const;

    // Affine fluid: shear rate gamma_dot = theta_dot / cos^2 theta (1/s), at rest at
    // y_ref = y_h; velocity at a cell-frame point r (m) is (gamma_dot (y - y_h), 0, 0) m/s.
    [[nodiscard]] double affine_shear_rate(const CellState& q) const;
    [[nodiscard]] double affine_reference_height() const { return geo_.hinge_height(); }
    [[nodiscard]] Eigen::Vector3d affine_velocity(const Eigen::Vector3d& r, const CellState& q) const;

    // True when r (cell frame, m) lies within the walls' outer faces in state q:
    //     y < Ly,   y >= s cos(theta) - s0   (the bottom's outer face y = 0, translated),
    //     below the hinges (y < y_h): m . (r - H_left) >= -t,  m . (r - H_right) < t
    //     (the sidewalls' rotated outer faces);  in the top wall's slab: 0 <= x < Lx.
    // The x-y region a free grain may never leave (the containment guard's test).
    [[nodiscard]] bool contains(const Eigen::Vector3d& r, const CellPose& p) const;

private:
    CellGeometry geo_;
    double s0_;
};

}  // namespace shearcell
