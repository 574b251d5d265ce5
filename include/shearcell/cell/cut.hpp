#pragma once
// Cut the shear cell out of a packing and classify its wall grains.
//
// A grain is kept when its centre r (packing frame, m) satisfies
//     0 <= r - origin < (Lx, Ly, Lz)      componentwise,
// and is shifted into the cell frame (r - origin). It is a wall grain when its
// centre is closer than the wall thickness t to one of the faces x = 0, x = Lx,
// y = 0, y = Ly. Corner rule (notes/cell-geometry.md), each grain in exactly one wall:
//     top    : Ly - y < t                        (the top owns both top corners)
//     left   : x < t       and not top            (sidewalls own the bottom corners)
//     right  : Lx - x < t  and not top
//     bottom : y < t       and not left or right  (spans the inner width Lx - 2t)
// so the fixed top spans the full width, each sidewall lies wholly below its hinge
// (y_h = Ly - t) and covers the bottom wall's ends over its whole travel along n-hat.
// With corner blocks of height c > 0 (cell/geometry.hpp), first: a sidewall grain
// (x < t or Lx - x < t) with Ly - y < t + c is the top's (the head), one with
// y < t + c the bottom's (the foot); the hinge is then at y_h = Ly - t - c.
//
// z is not wrapped: the packing is expected to be periodic in z with period Lz
// (or to extend past both z faces), so every kept grain has a full set of neighbours.
#include "shearcell/cell/geometry.hpp"
#include "shearcell/core/grains.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace shearcell {

enum class WallId : std::uint8_t {
    none = 0,    // interior (free) grain
    left = 1,    // sidewall at x = 0, hinged at (t, Ly - t - c)
    right = 2,   // sidewall at x = Lx, hinged at (Lx - t, Ly - t - c)
    bottom = 3,  // rigid, moves along n-hat with the one degree of freedom s
    top = 4,     // fixed
};
inline constexpr std::size_t wall_id_count = 5;

[[nodiscard]] const char* wall_name(WallId w);

// The role a grain of wall w has in the engine: free inside, fixed for the top,
// driven (prescribed motion) for the sidewalls and the bottom.
[[nodiscard]] Role wall_role(WallId w);

// r in the cell frame, m. True when 0 <= r < size componentwise.
[[nodiscard]] bool in_cell_box(const CellGeometry& geo, const Eigen::Vector3d& r);

// The wall of a grain at cell-frame position r (m), by the corner rule above.
// Only meaningful for r inside the box.
[[nodiscard]] WallId classify(const CellGeometry& geo, const Eigen::Vector3d& r);

struct CutCell {
    Grains grains;                        // cell frame; ids 0..N-1 in the packing's id order
    std::vector<WallId> wall;             // per grain, same index as `grains`
    std::vector<std::int64_t> source_id;  // packing id of each grain
};

// `origin`: packing-frame position (m) of the cell's corner (0, 0, 0). Wall grains
// get role wall_role(w), zero velocity and acceleration; free grains keep their
// velocity, acceleration and type. Images are reset to zero.
[[nodiscard]] CutCell cut_cell(const Grains& packing, const CellGeometry& geo,
                               const Eigen::Vector3d& origin);

// Grains per wall, indexed by static_cast<std::size_t>(WallId).
[[nodiscard]] std::array<std::size_t, wall_id_count> count_walls(std::span<const WallId> wall);

}  // namespace shearcell
