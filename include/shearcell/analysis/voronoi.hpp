#pragma once
// The Voronoi tessellation of a frame (voro++ 0.4.6), spec.md section 2.
// Every grain takes part, wall grains included, so that the cells of free
// grains next to a wall are bounded by the wall grains and not by the box; the
// box is periodic on the axes where Box::periodic says so, elsewhere its faces
// bound the tessellation. Cells are computed and reported for free grains only.
//
// For each free grain: the cell volume V_cell (m^3), its face count (faces on
// the box's open faces included) and, for each face shared with another grain,
// that grain's index, the face area A_ij (m^2) and the outward unit normal,
// which for a Voronoi face is exactly the unit vector r_ij / |r_ij| from i to
// the (image of) j, so no minimum image is needed.
#include "shearcell/core/box.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace shearcell::analysis {

struct VoronoiCells {
    std::vector<std::uint32_t> grain;  // free grain k is grain index grain[k]
    std::vector<double> volume;        // V_cell, m^3
    std::vector<int> faces;            // all faces of the cell
    // Faces with grains, of free grain k: entries offset[k] .. offset[k+1].
    std::vector<std::size_t> offset;
    std::vector<std::uint32_t> neighbor;     // grain index
    std::vector<double> area;                // A_ij, m^2
    std::vector<Eigen::Vector3d> normal;     // unit, from i towards j

    [[nodiscard]] std::size_t size() const { return grain.size(); }
};

// `x`: positions of all grains inside the box, m (analyze_frame wraps and
// checks them first); `id`: their ids, for messages. `free_grains`: indices
// of the grains whose cells are wanted. `length_scale` (m, the grain
// diameter): voro++ works in coordinates divided by it, because its
// geometric tolerance (1e-11) is absolute and assumes lengths of order one.
// A cell voro++ cannot compute throws InputError naming the grain id.
[[nodiscard]] VoronoiCells voronoi_cells(const Eigen::Matrix3Xd& x, const std::vector<std::int64_t>& id,
                                         const Box& box, const std::vector<std::uint32_t>& free_grains,
                                         double length_scale);

}  // namespace shearcell::analysis
