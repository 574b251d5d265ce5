#pragma once
// Fixtures shared by the run-output tests (test_hdf5.cpp, test_xdmf.cpp).
#include "shearcell/core/grains.hpp"
#include "shearcell/io/run_output.hpp"

#include <Eigen/Core>
#include <limits>

namespace shearcell::test {

inline shearcell::RunOutputInfo small_info() {
    return {"[run]\nsteps = 10 # ü\n", {"time", "energy", "pressure"}, {"s", "J", "Pa"}};
}

// Five grains with awkward values (negative zero, a subnormal, extremes), then
// permuted so that storage order differs from id order.
inline shearcell::Grains scrambled_grains(shearcell::Grains& original) {
    original.resize(5);
    for (Eigen::Index j = 0; j < 5; ++j)
        for (Eigen::Index c = 0; c < 3; ++c) {
            original.x(c, j) = 0.1 * static_cast<double>(j) + 1e-3 * static_cast<double>(c) + 1.0 / 3.0;
            original.v(c, j) = -0.7 * static_cast<double>(j * 3 + c);
            original.image(c, j) = static_cast<int>(j - 2 + c);
        }
    original.x(0, 1) = -0.0;
    original.x(1, 2) = std::numeric_limits<double>::denorm_min();
    original.v(2, 3) = std::numeric_limits<double>::max();
    original.role = {shearcell::Role::free, shearcell::Role::fixed, shearcell::Role::driven, shearcell::Role::free,
                     shearcell::Role::fixed};
    original.type = {1, 2, 3, 1, 7};
    shearcell::Grains g = original;
    g.permute({3, 0, 4, 2, 1});
    return g;
}

}  // namespace shearcell::test
