#include "shearcell/analysis/spatial_grid.hpp"

#include "shearcell/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

namespace shearcell::analysis {

SpatialGrid::SpatialGrid(const Eigen::Matrix3Xd& x, const Box& box, double spacing) : x_(&x), box_(box) {
    const Eigen::Vector3d len = box.length();
    for (int a = 0; a < 3; ++a) {
        // At most ~N cells along an axis keeps memory linear in N.
        const double cells = std::floor(len[a] / spacing);
        n_[static_cast<std::size_t>(a)] =
            static_cast<int>(std::clamp(cells, 1.0, std::max(1.0, static_cast<double>(x.cols()))));
        h_[a] = len[a] / n_[static_cast<std::size_t>(a)];
    }
    const std::size_t n_cells = static_cast<std::size_t>(n_[0]) * static_cast<std::size_t>(n_[1]) *
                                static_cast<std::size_t>(n_[2]);
    std::vector<std::uint32_t> count(n_cells + 1, 0);
    cell_.resize(static_cast<std::size_t>(x.cols()));
    std::vector<std::size_t> flat(cell_.size());
    for (Eigen::Index i = 0; i < x.cols(); ++i) {
        std::array<int, 3> c{};
        for (int a = 0; a < 3; ++a) {
            const auto au = static_cast<std::size_t>(a);
            const int k = static_cast<int>(std::floor((x(a, i) - box.lo[a]) / h_[a]));
            c[au] = std::clamp(k, 0, n_[au] - 1);
        }
        const auto iu = static_cast<std::size_t>(i);
        cell_[iu] = c;
        flat[iu] = (static_cast<std::size_t>(c[2]) * static_cast<std::size_t>(n_[1]) + static_cast<std::size_t>(c[1])) *
                       static_cast<std::size_t>(n_[0]) +
                   static_cast<std::size_t>(c[0]);
        ++count[flat[iu] + 1];
    }
    for (std::size_t c = 0; c < n_cells; ++c) count[c + 1] += count[c];
    start_ = count;
    order_.resize(cell_.size());
    for (std::size_t i = 0; i < cell_.size(); ++i) order_[count[flat[i]]++] = static_cast<std::uint32_t>(i);
}

double SpatialGrid::max_radius() const {
    double r = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a)
        if (box_.periodic[static_cast<std::size_t>(a)]) r = std::min(r, 0.5 * box_.length()[a]);
    return r;
}

void SpatialGrid::within(std::size_t i, double radius, std::vector<Neighbor>& out) const {
    out.clear();
    if (radius > max_radius())
        throw InputError(fmt::format("analysis: search radius {} m exceeds half the periodic box length {} m; "
                                     "the minimum image would not be unique",
                                     radius, max_radius()));
    // The cell range per axis, as a first cell and a count (wrapped on
    // periodic axes): every cell once when s cells either side of the grain's
    // own cover the axis; otherwise the cells that [x - r, x + r] reaches, a
    // part of those 2 s + 1 in the same order (so the grains come in the same
    // order as from the whole span, and the sums over them round alike), about
    // (2 r / h + 1)^3 cells instead of (2 s + 1)^3.
    std::array<int, 3> first{}, count{};
    for (int a = 0; a < 3; ++a) {
        const auto au = static_cast<std::size_t>(a);
        const int n = n_[au];
        const int s = static_cast<int>(std::ceil(radius / h_[a]));
        const int c = cell_[i][au];
        const double u = ((*x_)(a, static_cast<Eigen::Index>(i)) - box_.lo[a]) / h_[a];
        const double reach = radius / h_[a] + 1e-9;  // the margin, in cells, far above rounding
        const int lo = std::max(c - s, static_cast<int>(std::floor(u - reach)));
        const int hi = std::min(c + s, static_cast<int>(std::floor(u + reach)));
        if (box_.periodic[au]) {
            first[au] = 2 * s + 1 >= n ? 0 : lo;
            count[au] = 2 * s + 1 >= n ? n : hi - lo + 1;
        } else {
            // A grain past an open side is binned into the edge cell
            // (clamped), so the range is clamped the same way: [lo, hi] can
            // lie wholly outside the box for such a grain.
            first[au] = std::clamp(lo, 0, n - 1);
            count[au] = std::clamp(hi, 0, n - 1) - first[au] + 1;
        }
    }
    // The minimum image as a select per axis, with no branch: the shift is
    // -L, +L or -0.0 (x + -0.0 is x for every x, signed zeros too), and
    // x - L is x + (-L), so dr has the bits Box::min_image gives. A closed
    // axis never shifts (its half length is infinite).
    std::array<double, 3> len{}, half{};
    for (int a = 0; a < 3; ++a) {
        const auto au = static_cast<std::size_t>(a);
        len[au] = box_.hi[a] - box_.lo[a];
        half[au] = box_.periodic[au] ? 0.5 * len[au] : std::numeric_limits<double>::infinity();
    }
    const auto wrap = [&](int a, int k) {
        const int n = n_[static_cast<std::size_t>(a)];
        return ((k % n) + n) % n;
    };
    const double* xs = x_->data();
    const double xi0 = xs[3 * i], xi1 = xs[3 * i + 1], xi2 = xs[3 * i + 2];
    const double r2max = radius * radius;
    const auto n0 = n_[0];
    const int f0 = wrap(0, first[0]);
    // The x range of a row of cells is one run of order_ (two where it wraps),
    // visited in the cells' order: the grains come as they did cell by cell.
    const int run1 = std::min(count[0], n0 - f0);
    const int run2 = count[0] - run1;
    std::size_t kept = 0;
    const auto scan = [&](std::uint32_t from, std::uint32_t to) {
        out.resize(kept + (to - from));
        for (std::uint32_t k = from; k < to; ++k) {
            const std::uint32_t j = order_[k];
            const double* xj = xs + 3 * static_cast<std::size_t>(j);
            double d0 = xj[0] - xi0, d1 = xj[1] - xi1, d2 = xj[2] - xi2;
            d0 += d0 > half[0] ? -len[0] : (d0 < -half[0] ? len[0] : -0.0);
            d1 += d1 > half[1] ? -len[1] : (d1 < -half[1] ? len[1] : -0.0);
            d2 += d2 > half[2] ? -len[2] : (d2 < -half[2] ? len[2] : -0.0);
            const double r2 = d0 * d0 + d1 * d1 + d2 * d2;  // Eigen's squaredNorm order
            Neighbor& nb = out[kept];
            nb.index = j;
            nb.dr = Eigen::Vector3d(d0, d1, d2);
            nb.r2 = r2;
            kept += static_cast<std::size_t>((r2 <= r2max) & (j != i));
        }
    };
    for (int kz = 0; kz < count[2]; ++kz)
        for (int ky = 0; ky < count[1]; ++ky) {
            const std::size_t row = (static_cast<std::size_t>(wrap(2, first[2] + kz)) * static_cast<std::size_t>(n_[1]) +
                                     static_cast<std::size_t>(wrap(1, first[1] + ky))) *
                                    static_cast<std::size_t>(n0);
            scan(start_[row + static_cast<std::size_t>(f0)], start_[row + static_cast<std::size_t>(f0 + run1)]);
            if (run2 > 0) scan(start_[row], start_[row + static_cast<std::size_t>(run2)]);
        }
    out.resize(kept);
}

void SpatialGrid::nearest(std::size_t i, std::size_t k, std::vector<Neighbor>& out) const {
    if (!try_nearest(i, k, out))
        throw InputError(fmt::format("analysis: {} nearest neighbours: grain index {} has only {} other grains "
                                     "within reach (at most half a periodic box length)",
                                     k, i, out.size()));
}

bool SpatialGrid::try_nearest(std::size_t i, std::size_t k, std::vector<Neighbor>& out) const {
    const double limit = max_radius();
    // A first radius whose sphere holds about 1.5 k grains at the frame's mean
    // density, then growing by 2^(1/3) (twice the volume) until k are found.
    const double per_grain = h_.prod() * static_cast<double>(start_.size() - 1) / static_cast<double>(size());
    double radius = std::min(limit, std::cbrt(1.5 * static_cast<double>(k) * per_grain * 3.0 / (4.0 * std::numbers::pi)));
    const auto closer = [](const Neighbor& a, const Neighbor& b) {
        return a.r2 < b.r2 || (a.r2 == b.r2 && a.index < b.index);
    };
    for (;;) {
        within(i, radius, out);
        if (out.size() >= k) {
            std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(k), out.end(), closer);
            out.resize(k);
            return true;
        }
        if (radius >= limit || out.size() + 1 >= size()) return false;
        radius = std::min(limit, std::cbrt(2.0) * radius);
    }
}

}  // namespace shearcell::analysis
