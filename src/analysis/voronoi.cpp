// voro++ is used through one container owned by a unique_ptr; its cells are
// value objects, so nothing leaks when a check below throws.
#include "shearcell/analysis/voronoi.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/core/threads.hpp"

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

    // The cells are independent: each thread computes them with its own
    // voro_compute (the search state voro++'s container keeps in one; built
    // as the container builds its own) and its own cell, over fixed blocks of
    // the free grains, each block into its own buffers, which are joined in
    // block order. So the result is the same for every thread count.
    struct Block {
        std::vector<double> volume;
        std::vector<int> faces;
        std::vector<std::size_t> count;  // faces kept per grain (not on an open side)
        std::vector<std::uint32_t> neighbor;
        std::vector<double> area;
        std::vector<Eigen::Vector3d> normal;
        std::int64_t failed = -1;  // a grain whose cell voro++ could not compute
    };
    constexpr std::size_t block_size = 256;
    const std::size_t n_free = free_grains.size();
    if (static_cast<std::size_t>(order.op - order.o) != 2 * n_free)
        throw InputError(fmt::format("analysis: voro++ computed {} of {} free grains' cells (a grain outside the box?)",
                                     (order.op - order.o) / 2, n_free));
    std::vector<Block> blocks_out((n_free + block_size - 1) / block_size);
    const auto n_blocks = static_cast<std::int64_t>(blocks_out.size());
    bool out_of_order = false;
#pragma omp parallel num_threads(default_threads())
    {
        voro::voro_compute<voro::container> vc(*con, box.periodic[0] ? 2 * blocks[0] + 1 : blocks[0],
                                               box.periodic[1] ? 2 * blocks[1] + 1 : blocks[1],
                                               box.periodic[2] ? 2 * blocks[2] + 1 : blocks[2]);
        voro::voronoicell_neighbor cell;
        std::vector<int> nb;
        std::vector<double> areas, normals;
#pragma omp for schedule(dynamic, 1)
        for (std::int64_t b = 0; b < n_blocks; ++b) {
            Block& o = blocks_out[static_cast<std::size_t>(b)];
            const std::size_t k0 = static_cast<std::size_t>(b) * block_size, k1 = std::min(k0 + block_size, n_free);
            o.volume.reserve(k1 - k0);
            o.faces.reserve(k1 - k0);
            o.count.reserve(k1 - k0);
            o.neighbor.reserve(16 * (k1 - k0));  // a dense packing's cell has about 14 faces
            o.area.reserve(16 * (k1 - k0));
            o.normal.reserve(16 * (k1 - k0));
            for (std::size_t k = k0; k < k1 && o.failed < 0; ++k) {
                const int ijk = order.o[2 * k], q = order.o[2 * k + 1];
                if (static_cast<std::uint32_t>(con->id[ijk][q]) != free_grains[k]) {
#pragma omp atomic write
                    out_of_order = true;
                    break;
                }
                const int kz = ijk / con->nxy, rest = ijk - con->nxy * kz, ky = rest / con->nx, kx = rest - ky * con->nx;
                if (!vc.compute_cell(cell, ijk, q, kx, ky, kz)) {
                    o.failed = static_cast<std::int64_t>(k);
                    break;
                }
                o.volume.push_back(cell.volume() * volume_unit);
                cell.neighbors(nb);
                cell.face_areas(areas);
                cell.normals(normals);
                o.faces.push_back(static_cast<int>(nb.size()));
                std::size_t kept = 0;
                for (std::size_t f = 0; f < nb.size(); ++f) {
                    if (nb[f] < 0) continue;  // a face on the box's open side (voro++ wall ids are negative)
                    o.neighbor.push_back(static_cast<std::uint32_t>(nb[f]));
                    o.area.push_back(areas[f] * area_unit);
                    o.normal.emplace_back(normals[3 * f], normals[3 * f + 1], normals[3 * f + 2]);
                    ++kept;
                }
                o.count.push_back(kept);
            }
        }
    }
    if (out_of_order) throw std::logic_error("analysis: voro++ returned the cells out of order");
    VoronoiCells out;
    out.grain = free_grains;
    out.volume.reserve(n_free);
    out.faces.reserve(n_free);
    out.offset.reserve(n_free + 1);
    out.offset.push_back(0);
    // Sized once: no growth copies of the face arrays (millions of entries).
    std::size_t n_faces = 0;
    for (const Block& o : blocks_out) n_faces += o.neighbor.size();
    out.neighbor.reserve(n_faces);
    out.area.reserve(n_faces);
    out.normal.reserve(n_faces);
    for (const Block& o : blocks_out) {
        if (o.failed >= 0)
            throw InputError(fmt::format("analysis: voro++ could not compute the Voronoi cell of grain id {}",
                                         id[free_grains[static_cast<std::size_t>(o.failed)]]));
        out.volume.insert(out.volume.end(), o.volume.begin(), o.volume.end());
        out.faces.insert(out.faces.end(), o.faces.begin(), o.faces.end());
        out.neighbor.insert(out.neighbor.end(), o.neighbor.begin(), o.neighbor.end());
        out.area.insert(out.area.end(), o.area.begin(), o.area.end());
        out.normal.insert(out.normal.end(), o.normal.begin(), o.normal.end());
        for (const std::size_t c : o.count) out.offset.push_back(out.offset.back() + c);
    }
    return out;
}

}  // namespace shearcell::analysis
