#pragma once
// Range and k-nearest searches over all grains of a frame, for the analysis
// only (neighbour definitions cutoff:R and nearest:K, the largest overlap,
// duplicate detection, the common-neighbour classifier). A uniform grid of
// cells about one grain spacing wide; distances use the minimum image on
// periodic axes, which is exact while the search radius is at most half the
// box length there (checked: a larger radius throws InputError).
#include "shearcell/core/box.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace shearcell::analysis {

struct Neighbor {
    std::uint32_t index;  // grain index into the positions the grid was built on
    Eigen::Vector3d dr;   // minimum-image x_j - x_i, m
    double r2;            // |dr|^2, m^2
};

class SpatialGrid {
public:
    // x: positions inside the box (the caller checks it), m. spacing: the
    // target cell edge, m (a grain spacing: about V/N^(1/3)).
    SpatialGrid(const Eigen::Matrix3Xd& x, const Box& box, double spacing);

    // All grains j != i with |x_j - x_i| <= radius (m), in no particular order.
    void within(std::size_t i, double radius, std::vector<Neighbor>& out) const;

    // The k nearest grains j != i, nearest first (ties broken by index).
    // InputError when fewer than k grains lie within half the periodic box.
    void nearest(std::size_t i, std::size_t k, std::vector<Neighbor>& out) const;
    // The same, but false (and `out` unspecified) where nearest() would throw.
    [[nodiscard]] bool try_nearest(std::size_t i, std::size_t k, std::vector<Neighbor>& out) const;

    [[nodiscard]] std::size_t size() const { return static_cast<std::size_t>(x_->cols()); }

private:
    // Largest radius for which the minimum image is unique, m.
    [[nodiscard]] double max_radius() const;

    const Eigen::Matrix3Xd* x_;
    Box box_;
    std::array<int, 3> n_{};
    Eigen::Vector3d h_;  // cell edge per axis, m
    std::vector<std::uint32_t> start_, order_;
    std::vector<std::array<int, 3>> cell_;  // cell coordinates of each grain
};

}  // namespace shearcell::analysis
