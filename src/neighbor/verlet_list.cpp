#include "shearcell/neighbor/verlet_list.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/neighbor/cell_list.hpp"

#include <fmt/format.h>

#include <cmath>

namespace shearcell {

VerletList::VerletList(double diameter, double skin) : radius_(diameter + skin), skin_(skin) {}


void VerletList::build(Grains& g, const Box& box, bool reorder) {
    // The cell stencil sees one image per cell offset, which is complete only
    // if a periodic axis holds at least two list radii (minimum image unique).
    for (int a = 0; a < 3; ++a)
        if (box.periodic[static_cast<std::size_t>(a)] && box.length()[a] < 2.0 * radius_)
            throw InputError(fmt::format(
                "neighbour list: the periodic box is {:.4g} m along {}, shorter than two list radii "
                "({:.4g} m = 2 (d + skin)); use a larger box or a smaller skin",
                box.length()[a], "xyz"[a], 2.0 * radius_));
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

    // Cells are visited in order; with the spatial sort their grains are
    // contiguous, so both loops below walk memory mostly forwards.
    CellList::Neighbor around[27];
    std::vector<std::pair<std::uint32_t, std::uint8_t>> across;  // pairs of grain i across a face
    const double* xp = g.x.data();
    for (std::size_t i = 0; i < n; ++i) {
        // Half stencil: grain i's own cell (partners j > i) and the 13 forward
        // cells (all partners), so each pair is examined once.
        const int count = cells.neighbors(cells.cell_of(i), around, true);
        const bool i_free = g.role[i] == Role::free;
        const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
        across.clear();
        for (int q = 0; q < count; ++q) {
            const std::uint8_t code = around[q].code;
            const double* sh = shift_table_.data() + 3 * code;
            const bool own = q == 0;
            for (std::uint32_t s = cells.start(around[q].cell); s < cells.start(around[q].cell + 1); ++s) {
                const std::uint32_t j = cells.order()[s];
                if (own && j <= i) continue;
                if (!i_free && g.role[j] != Role::free) continue;  // wall-wall: never computed
                const double dx = xi - xp[3 * j] - sh[0], dy = yi - xp[3 * j + 1] - sh[1],
                             dz = zi - xp[3 * j + 2] - sh[2];
                if (dx * dx + dy * dy + dz * dz >= r2max) continue;
                if (code == 13) {
                    neighbors_.push_back(j);
                    codes_.push_back(13);
                } else {
                    across.emplace_back(j, code);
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
