#pragma once
// The pair loop's widest law passes: four pairs at a time in 256-bit AVX
// registers where the CPU has AVX, eight in 512-bit registers where it has
// AVX-512F (src/contact/wide_pass.cpp and wide_pass512.cpp are the files
// compiled with -mavx and -mavx512f; the rest of the build stays portable
// x86-64). The law is the same template as for double and simd::D2, and every
// operation is the same IEEE operation lane by lane, so the forces are the
// same to the bit on every CPU; only the speed differs. Used by
// PairScratch::evaluate (pair_loop.hpp) for every law of ContactModel.
#include <cstddef>

namespace shearcell {

// The chunk's per-pair arrays: separations in, the law's results out.
struct PairArrays {
    const double *dx, *dy, *dz;
    double *fx, *fy, *fz, *energy;
};

// The law over pairs [0, m - m % 4) of `a`, eight at a time first where the
// pass has eight lanes; returns how many it did (0 where it has fewer than
// four) and raises max_overlap to their largest overlap. Defined for the laws
// of ContactModel.
template <class Law>
std::size_t evaluate_wide(const Law& law, const PairArrays& a, std::size_t m, double& max_overlap);
// The eight-lane part: pairs [0, m - m % 8) (wide_pass512.cpp; defined only
// where it is built, SHEARCELL_WIDE_PASS512).
template <class Law>
std::size_t evaluate_wide8(const Law& law, const PairArrays& a, std::size_t m, double& max_overlap);

// The lanes the law pass uses: 8 (AVX-512F), 4 (AVX) or 2 (SSE2), the widest
// that is built and that the CPU has, unless limited: set_pair_pass_lanes(n)
// uses at most n and returns the previous setting (tests compare them). The
// environment variables SHEARCELL_NO_AVX512=1 (at most 4) and
// SHEARCELL_NO_AVX=1 (2) set the start.
[[nodiscard]] int pair_pass_lanes();
int set_pair_pass_lanes(int lanes);
// "AVX-512, 8 pairs", "AVX, 4 pairs" or "SSE2, 2 pairs" (what bench and info print).
[[nodiscard]] const char* pair_pass_name();

}  // namespace shearcell
