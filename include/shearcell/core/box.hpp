#pragma once
// The simulation box: an axis-aligned region [lo, hi) with periodicity per axis.
// Box scenes are periodic in x, y and z; the shear cell only in z.
#include <Eigen/Core>
#include <array>
#include <cmath>

namespace shearcell {

struct Box {
    Eigen::Vector3d lo{0.0, 0.0, 0.0};  // m
    Eigen::Vector3d hi{1.0, 1.0, 1.0};  // m
    std::array<bool, 3> periodic{true, true, true};

    [[nodiscard]] Eigen::Vector3d length() const { return hi - lo; }
    [[nodiscard]] double volume() const { return length().prod(); }

    // Minimum-image convention along periodic axes. Assumes |dx| < 1.5 L, which
    // holds for wrapped positions.
    [[nodiscard]] double min_image(double dx, int axis) const {
        if (!periodic[static_cast<std::size_t>(axis)]) return dx;
        const double len = hi[axis] - lo[axis];
        if (dx > 0.5 * len) return dx - len;
        if (dx < -0.5 * len) return dx + len;
        return dx;
    }
    [[nodiscard]] Eigen::Vector3d min_image(const Eigen::Vector3d& dr) const {
        return {min_image(dr.x(), 0), min_image(dr.y(), 1), min_image(dr.z(), 2)};
    }
};

}  // namespace shearcell
