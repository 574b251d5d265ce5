#pragma once
// How random the cut walls are: the spread of the wall grains' distances from
// their faces, against the same spread in slices of the packing's interior.
//
// A wall grain of the left wall lies at distance x from its face x = 0; of the
// right wall Lx - x, of the bottom y, of the top Ly - y (cell frame). A wall
// cut from the inside of a random packing has these distances spread evenly
// over [0, t) (t the wall thickness; standard deviation t / sqrt(12) = 0.289 t),
// like the distances of grains in a slab of thickness t through the interior
// from the slab's face. A wall that is the monolayer of grains that settled
// against a flat container plane has them all at d/2 (a flat, ordered wall:
// it nucleates crystals, spec.md section 1). The interior references are the
// free grains in the slab [Lx/2, Lx/2 + t) along x (for the sidewalls) and
// [Ly/2, Ly/2 + t) along y (for the bottom and the top). The corner blocks'
// grains (cell/geometry.hpp), which belong to the bottom and the top but lie
// beside the sidewalls, beyond t from their faces, are left out.
//
// roughness(w) = sd(wall w) / sd(its interior slice): about 1 for a random wall,
// 0.2-0.3 for a monolayer (L = 13 d), but with a few tens of grains (small
// cells) its sampling error is 15-20 %. The test for a wall that lies in a
// plane is therefore the share of its grains within 0.02 d of their median
// distance: 0.04 for distances spread evenly over [0, d), 0.85-0.97 for the
// monolayers measured; flat at flat_share or more.
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/geometry.hpp"

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <span>
#include <vector>

namespace shearcell {

// Distances from a face, in d.
struct DistanceSpread {
    std::size_t count = 0;
    double mean = 0.0;           // d
    double sd = 0.0;             // d
    double median = 0.0;         // d
    double near_median = 0.0;    // share of the grains within 0.02 d of the median
    std::vector<std::size_t> histogram;  // bins of width t/10 over [0, t)
};

struct WallRoughness {
    static constexpr double flat_share = 0.4;
    static constexpr std::size_t bins = 10;
    double thickness = 0.0;                  // t, in d (the histograms' range)
    std::array<DistanceSpread, 4> walls;     // left, right, bottom, top (index: wall_index)
    DistanceSpread interior_x, interior_y;   // the vertical and the horizontal interior slice

    [[nodiscard]] static std::size_t wall_index(WallId w);  // left 0, right 1, bottom 2, top 3
    [[nodiscard]] const DistanceSpread& wall(WallId w) const { return walls[wall_index(w)]; }
    [[nodiscard]] const DistanceSpread& interior(WallId w) const;  // its reference slice
    // sd(wall) / sd(interior slice); 0 when either has fewer than 2 grains.
    [[nodiscard]] double roughness(WallId w) const;
    [[nodiscard]] bool flat(WallId w) const { return wall(w).count > 0 && wall(w).near_median >= flat_share; }
};

inline constexpr std::array<WallId, 4> cell_walls{WallId::left, WallId::right, WallId::bottom, WallId::top};

// `x`: cell-frame positions (m) of the cut's grains, `wall` their walls.
[[nodiscard]] WallRoughness wall_roughness(const CellGeometry& geo, std::span<const WallId> wall,
                                           const Eigen::Matrix3Xd& x);

}  // namespace shearcell
