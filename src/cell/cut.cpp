#include "shearcell/cell/cut.hpp"

namespace shearcell {

const char* wall_name(WallId w) {
    switch (w) {
        case WallId::none: return "none";
        case WallId::left: return "left";
        case WallId::right: return "right";
        case WallId::bottom: return "bottom";
        case WallId::top: return "top";
    }
    return "unknown";
}

Role wall_role(WallId w) {
    switch (w) {
        case WallId::none: return Role::free;
        case WallId::top: return Role::fixed;
        case WallId::left:
        case WallId::right:
        case WallId::bottom: return Role::driven;
    }
    return Role::free;
}

bool in_cell_box(const CellGeometry& geo, const Eigen::Vector3d& r) {
    const Eigen::Vector3d size = geo.size();
    for (int k = 0; k < 3; ++k)
        if (!(r[k] >= 0.0 && r[k] < size[k])) return false;
    return true;
}

WallId classify(const CellGeometry& geo, const Eigen::Vector3d& r) {
    if (geo.ly() - r.y() < geo.t) return WallId::top;
    const bool left = r.x() < geo.t, right = geo.lx() - r.x() < geo.t;
    if ((left || right) && geo.c > 0.0) {
        if (geo.ly() - r.y() < geo.t + geo.c) return WallId::top;  // the head
        if (r.y() < geo.t + geo.c) return WallId::bottom;         // the foot
    }
    if (left) return WallId::left;
    if (right) return WallId::right;
    if (r.y() < geo.t) return WallId::bottom;
    return WallId::none;
}

CutCell cut_cell(const Grains& packing, const CellGeometry& geo, const Eigen::Vector3d& origin) {
    std::vector<std::size_t> kept;
    for (const std::size_t k : packing.id_order()) {
        const Eigen::Vector3d r = packing.x.col(static_cast<Eigen::Index>(k)) - origin;
        if (in_cell_box(geo, r)) kept.push_back(k);
    }
    CutCell cut;
    cut.grains.resize(kept.size());
    cut.wall.resize(kept.size());
    cut.source_id.resize(kept.size());
    for (std::size_t n = 0; n < kept.size(); ++n) {
        const auto src = static_cast<Eigen::Index>(kept[n]);
        const auto dst = static_cast<Eigen::Index>(n);
        const Eigen::Vector3d r = packing.x.col(src) - origin;
        const WallId w = classify(geo, r);
        cut.grains.x.col(dst) = r;
        if (w == WallId::none) {
            cut.grains.v.col(dst) = packing.v.col(src);
            cut.grains.a.col(dst) = packing.a.col(src);
        }
        cut.grains.role[n] = wall_role(w);
        cut.grains.type[n] = packing.type[kept[n]];
        cut.wall[n] = w;
        cut.source_id[n] = packing.id[kept[n]];
    }
    return cut;
}

std::array<std::size_t, wall_id_count> count_walls(std::span<const WallId> wall) {
    std::array<std::size_t, wall_id_count> n{};
    for (const WallId w : wall) ++n[static_cast<std::size_t>(w)];
    return n;
}

}  // namespace shearcell
