#pragma once
// Local crystal structure by adaptive common-neighbour analysis (a-CNA):
// Honeycutt and Andersen, J. Phys. Chem. 91, 4950 (1987), with the per-grain
// cutoff of Stukowski, Modelling Simul. Mater. Sci. Eng. 20, 045021 (2012)
// (the method of OVITO's "Common neighbor analysis", adaptive mode).
//
// FCC/HCP: the 12 nearest grains of i are its neighbours; two of them are
// bonded when closer than r_c = (1 + sqrt 2)/2 * mean(r_1 .. r_12). For each
// neighbour j the signature (n_cn, n_b, n_lcb) counts the common neighbours of
// i and j, the bonds among them and the bonds in their longest connected chain.
//   FCC: 12 x (4,2,1);   HCP: 6 x (4,2,1) and 6 x (4,2,2).
// BCC: the 14 nearest, r_c = (1 + sqrt 2)/2 * [ (2/sqrt 3) mean(r_1..r_8) + mean(r_9..r_14) ] / 2;
//   BCC: 8 x (6,6,6) and 6 x (4,4,4).
// Anything else is `other`. The classifier only looks at positions, so it is
// independent of the Steinhardt neighbour definition; it is applied to every
// free grain, wall grains taking part as neighbours.
#include "shearcell/analysis/spatial_grid.hpp"

#include <cstdint>
#include <vector>

namespace shearcell::analysis {

enum class Structure : std::uint8_t { other = 0, fcc = 1, hcp = 2, bcc = 3 };

// One label per entry of `grains` (indices into the grid's positions); `other`
// where fewer than 14 grains lie within reach (half a periodic box).
[[nodiscard]] std::vector<Structure> classify_cna(const SpatialGrid& grid, const std::vector<std::uint32_t>& grains);

}  // namespace shearcell::analysis
