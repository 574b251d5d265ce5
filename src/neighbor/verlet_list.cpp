#include "shearcell/neighbor/verlet_list.hpp"

#include "shearcell/neighbor/cell_list.hpp"

#include <cmath>

namespace shearcell {

VerletList::VerletList(double diameter, double skin) : radius_(diameter + skin), skin_(skin) {}


void VerletList::build(Grains& g, const Box& box, bool reorder) {
    wrap_positions(g, box);
    {
        const CellList cells(g.x, box, radius_);
        if (reorder) {
            std::vector<std::size_t> order(cells.order().begin(), cells.order().end());
            g.permute(order);
        }
    }
    const CellList cells(g.x, box, radius_);  // cheap; indices now match the new order
    const std::size_t n = g.size();
    const double r2max = radius_ * radius_;
    offsets_.assign(n + 1, 0);
    neighbors_.clear();
    neighbors_.reserve(n * 8);

    std::vector<std::vector<std::size_t>> stencils(cells.cell_count());
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t ci = cells.cell_of(i);
        if (stencils[ci].empty()) stencils[ci] = cells.stencil(ci);
        const bool i_free = g.role[i] == Role::free;
        const Eigen::Vector3d xi = g.x.col(static_cast<Eigen::Index>(i));
        for (std::size_t c : stencils[ci]) {
            for (std::uint32_t s = cells.start(c); s < cells.start(c + 1); ++s) {
                const std::uint32_t j = cells.order()[s];
                if (j <= i) continue;
                if (!i_free && g.role[j] != Role::free) continue;  // wall-wall: never computed
                const Eigen::Vector3d dr = box.min_image(Eigen::Vector3d(xi - g.x.col(j)));
                if (dr.squaredNorm() < r2max) neighbors_.push_back(j);
            }
        }
        offsets_[i + 1] = static_cast<std::int64_t>(neighbors_.size());
    }
    since_build_.setZero(3, g.cols());
    ++builds_;
}

}  // namespace shearcell
