#include "shearcell/analysis/neighbors.hpp"

#include "shearcell/core/error.hpp"

#include <charconv>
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

NeighborDefinition parse_neighbor_definition(const std::string& text, const std::string& what) {
    NeighborDefinition def;
    const auto number = [&](std::size_t from) {
        const std::string t = text.substr(from);
        double v = 0.0;
        const auto* end = t.data() + t.size();
        const auto r = std::from_chars(t.data(), end, v);
        if (t.empty() || r.ec != std::errc{} || r.ptr != end)
            throw InputError(fmt::format("{}: '{}' is not a number", what, t));
        return v;
    };
    if (text == "voronoi-weighted") {
        def.kind = NeighborKind::voronoi_weighted;
    } else if (text == "voronoi") {
        def.kind = NeighborKind::voronoi;
    } else if (text.rfind("cutoff:", 0) == 0) {
        def.kind = NeighborKind::cutoff;
        def.cutoff = number(7);
    } else if (text.rfind("nearest:", 0) == 0) {
        def.kind = NeighborKind::nearest;
        const double k = number(8);
        if (!(k >= 1.0 && k == std::floor(k) && k < 1e9))
            throw InputError(fmt::format("{}: '{}' must be a positive integer", what, text.substr(8)));
        def.count = static_cast<std::size_t>(k);
    } else {
        throw InputError(fmt::format("{}: expected voronoi-weighted, voronoi, cutoff:R (R in d) or nearest:K", what));
    }
    def.validate();
    return def;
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
