#pragma once
// Uniform binning of grains into cells no smaller than a given radius, so that all
// partners within that radius lie in the 27 surrounding cells. On a periodic axis
// the cells wrap, and each neighbour cell comes with the periodic image it is
// seen through.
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
    // The 27 neighbour cells of c with the periodic image each one is seen
    // through: shift code (sx+1) + 3 (sy+1) + 9 (sz+1), where s = -1 when the
    // cell index wrapped from -1 to n-1 (its grains are seen at x - L), +1 when
    // it wrapped from n to 0. Cells beyond an open face are skipped. With two
    // cells on a periodic axis the same cell appears through both images.
    struct Neighbor {
        std::uint32_t cell;
        std::uint8_t code;
    };
    // Returns the number of entries written to out (at most 27). With `half`,
    // only c itself (first) and the 13 forward offsets (dz > 0, or dz = 0 and
    // dy > 0, or dz = dy = 0 and dx > 0): visiting those from every cell meets
    // each pair of cells once.
    int neighbors(std::size_t c, Neighbor* out, bool half = false) const;

private:
    std::array<int, 3> n_{};
    std::array<bool, 3> periodic_{};
    std::vector<std::uint32_t> start_, order_;
    std::vector<std::size_t> cell_of_;
};

}  // namespace shearcell
