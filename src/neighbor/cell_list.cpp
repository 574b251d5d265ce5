#include "shearcell/neighbor/cell_list.hpp"

#include <algorithm>
#include <cmath>

namespace shearcell {

CellList::CellList(const Eigen::Matrix3Xd& x, const Box& box, double radius) : periodic_(box.periodic) {
    const Eigen::Vector3d len = box.length();
    for (int a = 0; a < 3; ++a)
        n_[static_cast<std::size_t>(a)] = std::max(1, static_cast<int>(std::floor(len[a] / radius)));
    const auto cells = static_cast<std::size_t>(n_[0]) * static_cast<std::size_t>(n_[1]) *
                       static_cast<std::size_t>(n_[2]);
    const auto n = static_cast<std::size_t>(x.cols());
    cell_of_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        std::size_t c = 0;
        for (int a = 2; a >= 0; --a) {
            const auto ua = static_cast<std::size_t>(a);
            const double s = (x(a, static_cast<Eigen::Index>(i)) - box.lo[a]) / len[a];
            const int k = std::clamp(static_cast<int>(std::floor(s * n_[ua])), 0, n_[ua] - 1);
            c = c * static_cast<std::size_t>(n_[ua]) + static_cast<std::size_t>(k);
        }
        cell_of_[i] = c;
    }
    // Counting sort: start_[c] is the first slot of cell c in order_.
    start_.assign(cells + 1, 0);
    for (std::size_t c : cell_of_) ++start_[c + 1];
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    order_.resize(n);
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
}

int CellList::neighbors(std::size_t c, Neighbor* out, bool half) const {
    const int kx = static_cast<int>(c % static_cast<std::size_t>(n_[0]));
    const int ky = static_cast<int>((c / static_cast<std::size_t>(n_[0])) % static_cast<std::size_t>(n_[1]));
    const int kz = static_cast<int>(c / (static_cast<std::size_t>(n_[0]) * static_cast<std::size_t>(n_[1])));
    // Per axis: the neighbour index along it and its image, or skip.
    auto axis = [this](int k, int d, std::size_t a, int& m, int& s) {
        m = k + d;
        s = 0;
        if (m < 0 || m >= n_[a]) {
            if (!periodic_[a]) return false;
            s = m < 0 ? -1 : 1;
            m = m < 0 ? m + n_[a] : m - n_[a];
        }
        return true;
    };
    // With one cell along an axis, only the offset 0 exists (the scene check
    // guarantees two cells on periodic axes).
    const int rx = n_[0] > 1 ? 1 : 0, ry = n_[1] > 1 ? 1 : 0, rz = n_[2] > 1 ? 1 : 0;
    int count = 0;
    if (half) out[count++] = {static_cast<std::uint32_t>(c), 13};
    for (int dz = -rz; dz <= rz; ++dz) {
        int mz, sz;
        if (!axis(kz, dz, 2, mz, sz)) continue;
        for (int dy = -ry; dy <= ry; ++dy) {
            int my, sy;
            if (!axis(ky, dy, 1, my, sy)) continue;
            for (int dx = -rx; dx <= rx; ++dx) {
                const bool forward = dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx > 0)));
                if (half && !forward) continue;
                int mx, sx;
                if (!axis(kx, dx, 0, mx, sx)) continue;
                out[count++] = {static_cast<std::uint32_t>(mx + n_[0] * (my + n_[1] * mz)),
                                static_cast<std::uint8_t>((sx + 1) + 3 * (sy + 1) + 9 * (sz + 1))};
            }
        }
    }
    return count;
}

}  // namespace shearcell
