#include "shearcell/neighbor/verlet_list.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/neighbor/cell_list.hpp"

#include <fmt/format.h>

#include <algorithm>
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
    // Rows are searched in the fixed blocks of core/threads.hpp, each into its
    // own buffer, and joined in block order: the same list for every thread count.
    const std::size_t blocks = (n + grain_block - 1) / grain_block;
    rows_.resize(blocks);
    const double* xp = g.x.data();
    const Role* role = g.role.data();
    (void)blocked<int>(n, threads_, [&](std::size_t lo, std::size_t hi) {
        Rows& out = rows_[lo / grain_block];
        out.neighbors.clear();
        out.codes.clear();
        out.shifted.resize(hi - lo);
        out.end.resize(hi - lo);
        // Cells are visited in order; with the spatial sort their grains are
        // contiguous, so both loops below walk memory mostly forwards.
        CellList::Neighbor around[27];
        int count = 0;
        std::size_t around_cell = cells.cell_count();  // none yet
        // Grain i's candidates that pass, inside the box and across a face,
        // in the order they are met. Each candidate is written and the count
        // moves on only if it is within the radius: no branch on the distance,
        // which is taken for about one candidate in five.
        std::vector<std::uint32_t> inside;
        std::vector<std::pair<std::uint32_t, std::uint8_t>> across;
        for (std::size_t i = lo; i < hi; ++i) {
            // Half stencil: grain i's own cell (partners j > i) and the 13 forward
            // cells (all partners), so each pair is examined once. Grains of
            // one cell are consecutive, and share it.
            const std::size_t cell = cells.cell_of(i);
            if (cell != around_cell) {
                count = cells.neighbors(cell, around, true);
                around_cell = cell;
            }
            std::size_t candidates = 0;
            for (int q = 0; q < count; ++q) candidates += cells.start(around[q].cell + 1) - cells.start(around[q].cell);
            if (inside.size() < candidates) inside.resize(candidates);
            if (across.size() < candidates) across.resize(candidates);
            const bool i_free = role[i] == Role::free;
            const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
            std::size_t n_in = 0, n_across = 0;
            for (int q = 0; q < count; ++q) {
                const std::uint8_t code = around[q].code;
                const double* sh = shift_table_.data() + 3 * code;
                const bool own = q == 0;
                for (std::uint32_t s = cells.start(around[q].cell); s < cells.start(around[q].cell + 1); ++s) {
                    const std::uint32_t j = cells.order()[s];
                    if (own && j <= i) continue;
                    if (!i_free && role[j] != Role::free) continue;  // wall-wall: never computed
                    const double dx = xi - xp[3 * j] - sh[0], dy = yi - xp[3 * j + 1] - sh[1],
                                 dz = zi - xp[3 * j + 2] - sh[2];
                    const bool near = dx * dx + dy * dy + dz * dz < r2max;
                    if (code == 13) {
                        inside[n_in] = j;
                        n_in += near;
                    } else {
                        across[n_across] = {j, code};
                        n_across += near;
                    }
                }
            }
            out.neighbors.insert(out.neighbors.end(), inside.begin(), inside.begin() + static_cast<std::ptrdiff_t>(n_in));
            out.codes.insert(out.codes.end(), n_in, std::uint8_t{13});
            out.shifted[i - lo] = static_cast<std::int64_t>(out.neighbors.size());
            for (std::size_t a = 0; a < n_across; ++a) {
                out.neighbors.push_back(across[a].first);
                out.codes.push_back(across[a].second);
            }
            out.end[i - lo] = static_cast<std::int64_t>(out.neighbors.size());
        }
        return 0;
    });
    offsets_.assign(n + 1, 0);
    shifted_.assign(n, 0);
    std::size_t total = 0;
    for (const Rows& r : rows_) total += r.neighbors.size();
    neighbors_.resize(total);
    codes_.resize(total);
    std::int64_t base = 0;
    for (std::size_t b = 0; b < blocks; ++b) {
        const Rows& r = rows_[b];
        std::copy(r.neighbors.begin(), r.neighbors.end(), neighbors_.begin() + base);
        std::copy(r.codes.begin(), r.codes.end(), codes_.begin() + base);
        for (std::size_t k = 0; k < r.end.size(); ++k) {
            shifted_[b * grain_block + k] = base + r.shifted[k];
            offsets_[b * grain_block + k + 1] = base + r.end[k];
        }
        base += static_cast<std::int64_t>(r.neighbors.size());
    }
    since_build_.setZero(3, g.cols());
    reference_ = g.x;
    ++builds_;
}

void VerletList::rebuild_from(Grains& g, const Box& box, const Eigen::Matrix3Xd& reference,
                              const Eigen::Matrix3Xd& displacement) {
    if (reference.cols() != g.cols() || displacement.cols() != g.cols())
        throw InputError(fmt::format("neighbour list: a saved list state for {} and {} grains, but there are {}",
                                     reference.cols(), displacement.cols(), g.cols()));
    // The build as it was: the same positions in the same order (already
    // wrapped and sorted then, so neither changes them now).
    Eigen::Matrix3Xd now = std::move(g.x);
    g.x = reference;
    const Eigen::Matrix3Xi images = g.image;
    build(g, box, false);
    const bool moved = g.image != images;
    g.x = std::move(now);
    g.image = images;
    if (moved)
        throw InputError("neighbour list: the saved reference positions are not inside the periodic box");
    since_build_ = displacement;
}

}  // namespace shearcell
