#pragma once
// Steinhardt bond-orientational order (Steinhardt, Nelson, Ronchetti, Phys.
// Rev. B 28, 784 (1983)) with weighted neighbours (spec.md section 2):
//
//   q_lm(i) = sum_j w_ij Y_lm(r_ij / |r_ij|),           sum_j w_ij = 1
//   q_l(i)  = sqrt( 4 pi / (2l + 1) sum_m |q_lm(i)|^2 )
//   w_l(i)  = sum_{m1+m2+m3=0} (l l l; m1 m2 m3) q_lm1 q_lm2 q_lm3 / (sum_m |q_lm|^2)^(3/2)
//
// (l l l; m1 m2 m3) the Wigner 3j symbol; w_l is the normalized "W-hat" of
// Steinhardt et al. Y_lm with the Condon-Shortley phase; q_l, w_l and the
// ten Wolde bond product do not depend on that phase. All dimensionless.
#include "shearcell/analysis/neighbors.hpp"

#include <Eigen/Core>
#include <array>
#include <complex>
#include <vector>

namespace shearcell::analysis {

using Q6 = std::array<std::complex<double>, 13>;  // q_6m for m = -6 .. 6 at index m + 6

struct BondOrder {
    // Per free grain (NeighborList order); NaN for a grain with fewer than
    // min_neighbors neighbours.
    std::vector<double> q4, q6, w4, w6;
    std::vector<Q6> q6m;
    std::size_t undefined = 0;  // grains with NaN
};

// min_neighbors >= 1.
[[nodiscard]] BondOrder bond_order(const NeighborList& nb, std::size_t min_neighbors);

// Y_lm(u) for m = 0 .. l at out[m] (u a unit vector; Y_l,-m = (-1)^m conj Y_lm).
void spherical_harmonics(int l, const Eigen::Vector3d& u, std::complex<double>* out);

// Wigner 3j symbol (j1 j2 j3; m1 m2 m3) for integer arguments (Racah's formula);
// 0 unless m1 + m2 + m3 = 0 and the triangle condition holds.
[[nodiscard]] double wigner_3j(int j1, int j2, int j3, int m1, int m2, int m3);

// q_l and w_l of one set of q_lm (m = -l .. l at index m + l).
[[nodiscard]] double steinhardt_q(int l, const std::complex<double>* qlm);
[[nodiscard]] double steinhardt_w(int l, const std::complex<double>* qlm);

}  // namespace shearcell::analysis
