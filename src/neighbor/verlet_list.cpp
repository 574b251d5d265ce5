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
    const Eigen::Vector3d len = box.length();
    for (int code = 0; code < 27; ++code)
        for (int a = 0; a < 3; ++a) {
            const int s = (a == 0 ? code % 3 : a == 1 ? (code / 3) % 3 : code / 9) - 1;
            shift_table_[static_cast<std::size_t>(3 * code + a)] = s * len[a];
        }
    offsets_.assign(n + 1, 0);
    shifted_.assign(n, 0);
    neighbors_.clear();
    codes_.clear();
    neighbors_.reserve(n * 8);
    codes_.reserve(n * 8);

    std::vector<std::vector<std::size_t>> stencils(cells.cell_count());
    std::vector<std::pair<std::uint32_t, std::uint8_t>> across;  // pairs of grain i across a face
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t ci = cells.cell_of(i);
        if (stencils[ci].empty()) stencils[ci] = cells.stencil(ci);
        const bool i_free = g.role[i] == Role::free;
        const Eigen::Vector3d xi = g.x.col(static_cast<Eigen::Index>(i));
        across.clear();
        for (std::size_t c : stencils[ci]) {
            for (std::uint32_t s = cells.start(c); s < cells.start(c + 1); ++s) {
                const std::uint32_t j = cells.order()[s];
                if (j <= i) continue;
                if (!i_free && g.role[j] != Role::free) continue;  // wall-wall: never computed
                const Eigen::Vector3d raw = xi - g.x.col(j);
                const Eigen::Vector3d dr = box.min_image(raw);
                if (dr.squaredNorm() >= r2max) continue;
                // raw - dr is the image shift, a multiple of the box length per axis.
                int code = 0;
                for (int a = 2; a >= 0; --a) code = 3 * code + static_cast<int>(std::lround((raw[a] - dr[a]) / len[a])) + 1;
                if (code == 13) {
                    neighbors_.push_back(j);
                    codes_.push_back(13);
                } else {
                    across.emplace_back(j, static_cast<std::uint8_t>(code));
                }
            }
        }
        shifted_[i] = static_cast<std::int64_t>(neighbors_.size());
        for (const auto& [j, code] : across) {
            neighbors_.push_back(j);
            codes_.push_back(code);
        }
        offsets_[i + 1] = static_cast<std::int64_t>(neighbors_.size());
    }
    since_build_.setZero(3, g.cols());
    ++builds_;
}

}  // namespace shearcell
