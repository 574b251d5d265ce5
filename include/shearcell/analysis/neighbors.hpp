#pragma once
// The neighbour definitions of the bond-orientational order (spec.md section 2)
// and the weighted neighbour list they produce for each free grain i:
//
//   voronoi-weighted  j shares a Voronoi face with i;  w_ij = A_ij / sum_j A_ij
//                     (Mickel, Kapfer, Schroeder-Turk, Mecke, J. Chem. Phys. 138,
//                     044501 (2013)): continuous in the positions, so a face that
//                     appears at a degenerate vertex enters with weight ~0;
//   voronoi           j shares a Voronoi face with i;  w_ij = 1 / N_i;
//   cutoff:R          |r_ij| <= R d;                   w_ij = 1 / N_i;
//   nearest:K         the K nearest grains;            w_ij = 1 / K.
//
// Wall (fixed, driven) grains count as neighbours: they are grains the free
// grain touches. The weights of a grain sum to 1.
#include "shearcell/analysis/spatial_grid.hpp"
#include "shearcell/analysis/voronoi.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace shearcell::analysis {

enum class NeighborKind : std::uint8_t { voronoi_weighted, voronoi, cutoff, nearest };

struct NeighborDefinition {
    NeighborKind kind = NeighborKind::voronoi_weighted;
    double cutoff = 0.0;   // R for `cutoff`, in d
    std::size_t count = 0; // K for `nearest`

    // InputError unless R > 0 (cutoff) or K >= 1 (nearest).
    void validate() const;
};

// "voronoi-weighted", "voronoi", "cutoff:R" (R in d), "nearest:K".
[[nodiscard]] std::string to_string(const NeighborDefinition& def);
// The inverse of to_string; InputError starting with `what` (the option or
// key and its value, for the message) when `text` is none of them.
[[nodiscard]] NeighborDefinition parse_neighbor_definition(const std::string& text, const std::string& what);

// Per free grain k (the order of VoronoiCells::grain): entries offset[k] ..
// offset[k+1] give the neighbour's grain index, its weight and the unit vector
// from i to j.
struct NeighborList {
    std::vector<std::size_t> offset;
    std::vector<std::uint32_t> neighbor;
    std::vector<double> weight;
    std::vector<Eigen::Vector3d> direction;

    [[nodiscard]] std::size_t size() const { return offset.empty() ? 0 : offset.size() - 1; }
    [[nodiscard]] std::size_t count(std::size_t k) const { return offset[k + 1] - offset[k]; }
};

// diameter: d, m (the unit of the cutoff).
[[nodiscard]] NeighborList make_neighbors(const NeighborDefinition& def, const VoronoiCells& cells,
                                          const SpatialGrid& grid, double diameter);

}  // namespace shearcell::analysis
