// voro++ is used through one container owned by a unique_ptr; its cells are
// value objects, so nothing leaks when a check below throws.
#include "shearcell/analysis/voronoi.hpp"

#include "shearcell/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <memory>
#include <stdexcept>
#include <voro++.hh>

namespace shearcell::analysis {

VoronoiCells voronoi_cells(const Eigen::Matrix3Xd& x, const std::vector<std::int64_t>& id, const Box& box,
                           const std::vector<std::uint32_t>& free_grains, double length_scale) {
    const std::size_t n_all = static_cast<std::size_t>(x.cols());
    const double s = 1.0 / length_scale;
    Eigen::Vector3d lo = box.lo * s, hi = box.hi * s;
    // voro++ keeps a particle only inside [lo, hi) and drops the others
    // silently. A grain exactly on (or past) an open side of the box is still
    // a grain of the packing: the container reaches a hair past it.
    for (int a = 0; a < 3; ++a) {
        if (box.periodic[static_cast<std::size_t>(a)] || n_all == 0) continue;
        const double margin = 1e-9 * (hi[a] - lo[a]);
        const double top = s * x.row(a).maxCoeff(), bottom = s * x.row(a).minCoeff();
        if (top >= hi[a]) hi[a] = top + margin;
        if (bottom < lo[a]) lo[a] = bottom - margin;
    }
    const Eigen::Vector3d len = hi - lo;
    // voro++ works best with about 5 particles per block (its documentation).
    const double per_length = std::cbrt(static_cast<double>(std::max<std::size_t>(n_all, 1)) / 5.0 / len.prod());
    int blocks[3];
    for (int a = 0; a < 3; ++a) blocks[a] = std::max(1, static_cast<int>(std::lround(len[a] * per_length)));
    auto con = std::make_unique<voro::container>(lo.x(), hi.x(), lo.y(), hi.y(), lo.z(), hi.z(), blocks[0],
                                                 blocks[1], blocks[2], box.periodic[0], box.periodic[1],
                                                 box.periodic[2], 8);
    std::vector<char> wanted(n_all, 0);
    for (const auto i : free_grains) wanted[i] = 1;
    voro::particle_order order(static_cast<int>(std::max<std::size_t>(free_grains.size(), 1)));
    // Free grains in the order given, so the loop below meets them in that order.
    for (const auto i : free_grains) con->put(order, static_cast<int>(i), s * x(0, i), s * x(1, i), s * x(2, i));
    for (std::size_t i = 0; i < n_all; ++i)
        if (!wanted[i]) {
            const auto c = static_cast<Eigen::Index>(i);
            con->put(static_cast<int>(i), s * x(0, c), s * x(1, c), s * x(2, c));
        }
    const double area_unit = length_scale * length_scale, volume_unit = area_unit * length_scale;

    VoronoiCells out;
    out.grain = free_grains;
    out.volume.reserve(free_grains.size());
    out.faces.reserve(free_grains.size());
    out.offset.reserve(free_grains.size() + 1);
    out.offset.push_back(0);
    voro::voronoicell_neighbor cell;
    voro::c_loop_order loop(*con, order);
    std::vector<int> nb;
    std::vector<double> areas, normals;
    std::size_t k = 0;
    if (loop.start()) do {
            const int pid = loop.pid();
            if (k >= free_grains.size() || static_cast<std::uint32_t>(pid) != free_grains[k])
                throw std::logic_error("analysis: voro++ returned the cells out of order");
            if (!con->compute_cell(cell, loop))
                throw InputError(fmt::format("analysis: voro++ could not compute the Voronoi cell of grain id {}",
                                             id[static_cast<std::size_t>(pid)]));
            out.volume.push_back(cell.volume() * volume_unit);
            cell.neighbors(nb);
            cell.face_areas(areas);
            cell.normals(normals);
            out.faces.push_back(static_cast<int>(nb.size()));
            for (std::size_t f = 0; f < nb.size(); ++f) {
                if (nb[f] < 0) continue;  // a face on the box's open side (voro++ wall ids are negative)
                out.neighbor.push_back(static_cast<std::uint32_t>(nb[f]));
                out.area.push_back(areas[f] * area_unit);
                out.normal.emplace_back(normals[3 * f], normals[3 * f + 1], normals[3 * f + 2]);
            }
            out.offset.push_back(out.neighbor.size());
            ++k;
        } while (loop.inc());
    if (k != free_grains.size())
        throw InputError(fmt::format("analysis: voro++ computed {} of {} free grains' cells (a grain outside the box?)",
                                     k, free_grains.size()));
    return out;
}

}  // namespace shearcell::analysis
