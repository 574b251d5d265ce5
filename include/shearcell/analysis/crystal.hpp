#pragma once
// Crystalline grains and crystallites after ten Wolde, Ruiz-Montero and
// Frenkel (J. Chem. Phys. 104, 9932 (1996)), spec.md section 2. Neighbours i,
// j (both free, both with q6 defined) are solid-bonded when
//
//   d6(i, j) = Re sum_m q_6m(i) q_6m(j)* / ( |q6(i)| |q6(j)| ) > bond_threshold,
//   |q6(i)|^2 = sum_m |q_6m(i)|^2,
//
// for j in i's neighbour list (the definition the order parameters use). A
// grain with at least min_bonds solid bonds is crystalline. Crystallites are
// the connected components of crystalline grains over solid bonds (a bond
// found from either side joins). Wall grains carry no q6 and so no bonds.
#include "shearcell/analysis/neighbors.hpp"
#include "shearcell/analysis/steinhardt.hpp"

#include <cstdint>
#include <vector>

namespace shearcell::analysis {

struct CrystalCriteria {
    double bond_threshold = 0.7;  // d6 above this is a solid bond (ten Wolde et al.)
    std::size_t min_bonds = 7;    // solid bonds for a crystalline grain

    // InputError unless -1 <= bond_threshold < 1 and min_bonds >= 1.
    void validate() const;
};

struct Crystallinity {
    // Per free grain (NeighborList order).
    std::vector<int> solid_bonds;
    std::vector<std::uint8_t> crystalline;  // 1 crystalline
    std::vector<std::int64_t> crystallite;  // label 0, 1, ... by decreasing size; -1 if not crystalline
    std::vector<std::size_t> sizes;         // crystallite sizes, largest first
    std::size_t n_crystalline = 0;
};

// `local`: grain index -> free-grain position k in the NeighborList, or -1.
[[nodiscard]] Crystallinity crystallinity(const NeighborList& nb, const BondOrder& order,
                                          const std::vector<std::int64_t>& local, const CrystalCriteria& criteria);

// d6(i, j) as above; NaN when either q6 is undefined.
[[nodiscard]] double bond_product(const Q6& a, const Q6& b);

}  // namespace shearcell::analysis
