#pragma once
// The pair loop's widest law pass: four pairs at a time in 256-bit AVX
// registers, where the CPU has AVX (src/contact/wide_pass.cpp is the one file
// compiled with -mavx; the rest of the build stays portable x86-64). The law
// is the same template as for double and simd::D2, and every operation is
// the same IEEE operation lane by lane, so the forces are the same to the bit
// on every CPU; only the speed differs. Used by PairScratch::evaluate
// (pair_loop.hpp) for every law of ContactModel.
#include <cstddef>

namespace shearcell {

// The chunk's per-pair arrays: separations in, the law's results out.
struct PairArrays {
    const double *dx, *dy, *dz;
    double *fx, *fy, *fz, *energy;
};

// The law over pairs [0, m - m % 4) of `a`; returns how many it did (0 where
// the pass is not built or not enabled) and raises max_overlap to their
// largest overlap. Defined for the laws of ContactModel.
template <class Law>
std::size_t evaluate_wide(const Law& law, const PairArrays& a, std::size_t m, double& max_overlap);

// Whether evaluate_wide runs: built (x86-64 with a compiler that takes -mavx),
// the CPU has AVX, and it was not turned off. enable_wide_pass(false) makes
// the pass use SSE2 pairs only (tests compare the two); returns the previous
// setting. The environment variable SHEARCELL_NO_AVX=1 starts it off.
[[nodiscard]] bool wide_pass_enabled();
bool enable_wide_pass(bool on);
// "AVX, 4 pairs" or "SSE2, 2 pairs" (what bench and info print).
[[nodiscard]] const char* pair_pass_name();

}  // namespace shearcell
