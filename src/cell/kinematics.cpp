#include "shearcell/cell/kinematics.hpp"

#include "shearcell/core/error.hpp"

#include <cmath>
#include <numbers>

namespace shearcell {

double ShearDrive::theta(double t) const { return amplitude * std::sin(omega * t); }
double ShearDrive::theta_dot(double t) const { return amplitude * omega * std::cos(omega * t); }
double ShearDrive::period() const { return 2.0 * std::numbers::pi / omega; }

Eigen::Vector3d sidewall_direction(double theta) {
    return {std::sin(theta), std::cos(theta), 0.0};
}

CellKinematics::CellKinematics(const CellGeometry& geo, double s0) : geo_(geo), s0_(s0) {}

CellKinematics CellKinematics::from_cut(const CellGeometry& geo, std::span<const WallId> wall,
                                        const Eigen::Matrix3Xd& x) {
    double sum_y = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < wall.size(); ++i) {
        if (wall[i] != WallId::bottom) continue;
        sum_y += x(1, static_cast<Eigen::Index>(i));
        ++n;
    }
    if (n == 0) throw InputError("cell: the cut has no bottom-wall grain, so the bottom wall cannot move");
    // With corner blocks the bottom's reference point is the seam, where its
    // feet meet the sidewalls: the point of the sidewall line it keeps.
    if (geo.c > 0.0) return {geo, geo.seam_height() - geo.hinge_height()};
    return {geo, sum_y / static_cast<double>(n) - geo.hinge_height()};
}

Eigen::Vector3d CellKinematics::hinge(WallId side) const {
    const double xh = side == WallId::right ? geo_.right_hinge_x() : geo_.left_hinge_x();
    return {xh, geo_.hinge_height(), 0.0};
}

Eigen::Vector3d CellKinematics::bottom_reference(double theta, double s) const {
    return geo_.hinge_mid() + s * sidewall_direction(theta);
}

WallPoint CellKinematics::wall_point(WallId w, const Eigen::Vector3d& r0) const {
    WallPoint a{w, r0};
    if (w == WallId::left || w == WallId::right) {
        const Eigen::Vector3d h = hinge(w);
        a.hx = h.x();
        a.hy = h.y();
        a.dx = r0.x() - h.x();
        a.dy = r0.y() - h.y();
        a.xi = a.dy / s0_;
    }
    return a;
}

Eigen::Vector3d CellKinematics::position(WallId w, const Eigen::Vector3d& r0, const CellPose& p) const {
    return position(wall_point(w, r0), p);
}

Eigen::Vector3d CellKinematics::velocity(WallId w, const Eigen::Vector3d& r0, const CellPose& p) const {
    return velocity(wall_point(w, r0), p);
}

Eigen::Vector3d CellKinematics::d_position_ds(WallId w, const CellState& q) const {
    if (w == WallId::bottom) return sidewall_direction(q.theta);
    return Eigen::Vector3d::Zero();
}

void CellKinematics::place(const Eigen::Matrix3Xd& ref, std::span<const WallId> wall, const CellState& q,
                           Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& v) const {
    const CellPose pose(q);
    for (std::size_t k = 0; k < wall.size(); ++k) {
        if (wall[k] == WallId::none) continue;
        const auto i = static_cast<Eigen::Index>(k);
        const Eigen::Vector3d r0 = ref.col(i);
        x.col(i) = position(wall[k], r0, pose);
        v.col(i) = velocity(wall[k], r0, pose);
    }
}

double CellKinematics::affine_shear_rate(const CellState& q) const {
    const double c = std::cos(q.theta);
    return q.theta_dot / (c * c);
}

Eigen::Vector3d CellKinematics::affine_velocity(const Eigen::Vector3d& r, const CellState& q) const {
    return {affine_shear_rate(q) * (r.y() - geo_.hinge_height()), 0.0, 0.0};
}

bool CellKinematics::contains(const Eigen::Vector3d& r, const CellPose& p) const {
    const CellState& q = p.q;
    const double c = p.cos_theta, sn = p.sin_theta;
    const Eigen::Vector3d m(c, -sn, 0.0);
    if (!(r.y() < geo_.ly() && r.y() >= q.s * c - s0_)) return false;
    if (r.y() >= geo_.hinge_height()) return r.x() >= 0.0 && r.x() < geo_.lx();  // the top wall's slab
    return m.dot(r - hinge(WallId::left)) >= -geo_.t && m.dot(r - hinge(WallId::right)) < geo_.t;
}

}  // namespace shearcell
