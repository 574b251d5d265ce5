#pragma once
// Perfect lattices of touching grains (nearest-neighbour distance d) filling a
// periodic box, and a seeded jitter, for the analysis tests.
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/core/packing.hpp"

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace shearcell::test {

struct Lattice {
    Grains grains;
    Box box;
};

// Cells of edge `cell` (m) with fractional basis positions, repeated n times per axis.
inline Lattice make_lattice(const Eigen::Vector3d& cell, const std::vector<Eigen::Vector3d>& basis,
                            const std::array<int, 3>& n) {
    Lattice l;
    l.box.lo.setZero();
    l.box.hi = cell.cwiseProduct(Eigen::Vector3d(n[0], n[1], n[2]));
    l.box.periodic = {true, true, true};
    l.grains.resize(basis.size() * static_cast<std::size_t>(n[0] * n[1] * n[2]));
    Eigen::Index k = 0;
    for (int i = 0; i < n[0]; ++i)
        for (int j = 0; j < n[1]; ++j)
            for (int m = 0; m < n[2]; ++m)
                for (const auto& b : basis)
                    // A shift of 0.01 cell keeps grains off the box faces.
                    l.grains.x.col(k++) = (Eigen::Vector3d(i, j, m) + b + Eigen::Vector3d::Constant(0.01))
                                              .cwiseProduct(cell);
    return l;
}

// FCC: cubic cell a = sqrt(2) d, 4 grains per cell.
inline Lattice fcc(double d, int n) {
    return make_lattice(Eigen::Vector3d::Constant(std::sqrt(2.0) * d),
                        {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}}, {n, n, n});
}

// HCP (ABAB along z): orthorhombic cell d x sqrt(3) d x sqrt(8/3) d, 4 grains.
inline Lattice hcp(double d, int nx, int ny, int nz) {
    return make_lattice(Eigen::Vector3d(d, std::sqrt(3.0) * d, std::sqrt(8.0 / 3.0) * d),
                        {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 5.0 / 6.0, 0.5}, {0, 1.0 / 3.0, 0.5}}, {nx, ny, nz});
}

// BCC: cubic cell a = 2 d / sqrt(3), 2 grains per cell.
inline Lattice bcc(double d, int n) {
    return make_lattice(Eigen::Vector3d::Constant(2.0 / std::sqrt(3.0) * d), {{0, 0, 0}, {0.5, 0.5, 0.5}},
                        {n, n, n});
}

// Each coordinate displaced by a uniform deviate in [-eps d, eps d), wrapped.
inline void jitter(Lattice& l, double d, double eps, std::uint64_t seed) {
    Random rng(seed);
    const Eigen::Vector3d len = l.box.length();
    for (Eigen::Index i = 0; i < l.grains.x.cols(); ++i)
        for (int a = 0; a < 3; ++a) {
            double& x = l.grains.x(a, i);
            x += eps * d * (2.0 * rng.uniform() - 1.0);
            x -= std::floor((x - l.box.lo[a]) / len[a]) * len[a];
        }
}

}  // namespace shearcell::test
