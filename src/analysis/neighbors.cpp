#include "shearcell/analysis/neighbors.hpp"

#include "shearcell/core/error.hpp"

#include <cmath>
#include <fmt/format.h>

namespace shearcell::analysis {

void NeighborDefinition::validate() const {
    if (kind == NeighborKind::cutoff && !(std::isfinite(cutoff) && cutoff > 0.0))
        throw InputError(fmt::format("analysis: neighbour cutoff R = {} d must be positive", cutoff));
    if (kind == NeighborKind::nearest && count < 1)
        throw InputError("analysis: nearest:K needs K >= 1");
}

std::string to_string(const NeighborDefinition& def) {
    switch (def.kind) {
    case NeighborKind::voronoi_weighted: return "voronoi-weighted";
    case NeighborKind::voronoi: return "voronoi";
    case NeighborKind::cutoff: return fmt::format("cutoff:{}", def.cutoff);
    case NeighborKind::nearest: return fmt::format("nearest:{}", def.count);
    }
    return "?";
}

NeighborList make_neighbors(const NeighborDefinition& def, const VoronoiCells& cells, const SpatialGrid& grid,
                            double diameter) {
    def.validate();
    NeighborList out;
    out.offset.reserve(cells.size() + 1);
    out.offset.push_back(0);
    const bool voronoi = def.kind == NeighborKind::voronoi_weighted || def.kind == NeighborKind::voronoi;
    std::vector<Neighbor> found;
    for (std::size_t k = 0; k < cells.size(); ++k) {
        if (voronoi) {
            double total = 0.0;
            for (std::size_t f = cells.offset[k]; f < cells.offset[k + 1]; ++f) total += cells.area[f];
            const double n = static_cast<double>(cells.offset[k + 1] - cells.offset[k]);
            for (std::size_t f = cells.offset[k]; f < cells.offset[k + 1]; ++f) {
                out.neighbor.push_back(cells.neighbor[f]);
                out.weight.push_back(def.kind == NeighborKind::voronoi_weighted ? cells.area[f] / total : 1.0 / n);
                out.direction.push_back(cells.normal[f]);
            }
        } else {
            if (def.kind == NeighborKind::cutoff)
                grid.within(cells.grain[k], def.cutoff * diameter, found);
            else
                grid.nearest(cells.grain[k], def.count, found);
            const double w = 1.0 / static_cast<double>(found.size());
            for (const auto& nb : found) {
                out.neighbor.push_back(nb.index);
                out.weight.push_back(w);
                out.direction.push_back(nb.dr / std::sqrt(nb.r2));
            }
        }
        out.offset.push_back(out.neighbor.size());
    }
    return out;
}

}  // namespace shearcell::analysis
