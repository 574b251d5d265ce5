#pragma once
// Uniform binning of grains into cells no smaller than a given radius, so that all
// partners within that radius lie in the 27 surrounding cells. On a periodic axis
// the cells wrap; with fewer than 3 cells along an axis the stencil is reduced so
// that no cell is visited twice.
#include "shearcell/core/box.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace shearcell {

class CellList {
public:
    // Bins positions (which must lie in the box on periodic axes; on open axes
    // grains outside are clamped into the end cells).
    CellList(const Eigen::Matrix3Xd& x, const Box& box, double radius);

    [[nodiscard]] std::size_t cell_count() const { return start_.size() - 1; }
    [[nodiscard]] std::size_t cell_of(std::size_t grain) const { return cell_of_[grain]; }
    // Grains of cell c: order()[start(c) .. start(c+1)).
    [[nodiscard]] std::uint32_t start(std::size_t c) const { return start_[c]; }
    [[nodiscard]] const std::vector<std::uint32_t>& order() const { return order_; }
    // The distinct cells around c (c itself included).
    [[nodiscard]] std::vector<std::size_t> stencil(std::size_t c) const;

private:
    std::array<int, 3> n_{};
    std::array<bool, 3> periodic_{};
    std::vector<std::uint32_t> start_, order_;
    std::vector<std::size_t> cell_of_;
};

}  // namespace shearcell
