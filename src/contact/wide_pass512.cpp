// evaluate_wide8 (contact/wide_pass.hpp): the law on eight pairs at a time.
// With SHEARCELL_WIDE_PASS512 this file is compiled with -mavx512f, and like
// wide_pass.cpp it holds only the law's eight-lane instantiation and its
// register type (tests/cli/wide_pass_symbols.sh checks); evaluate_wide calls
// it where pair_pass_lanes() is 8. Without SHEARCELL_WIDE_PASS512 it is empty
// (and nothing calls it).
#include "shearcell/contact/wide_pass.hpp"

#include "shearcell/core/contact_model.hpp"

#include <tuple>
#include <variant>

#if defined(SHEARCELL_WIDE_PASS512)
// GCC 12's AVX-512 intrinsics start their results from _mm512_undefined_pd(),
// which its own -Wuninitialized then reports (GCC bug 105593) at every use.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>

namespace shearcell {
namespace {

// Eight doubles: what contact/simd.hpp's D2 offers.
struct D8 {
    __m512d v;
    D8() = default;
    explicit D8(__m512d x) : v(x) {}
    D8(double s) : v(_mm512_set1_pd(s)) {}  // NOLINT: a constant of the law, in every lane
    static D8 sqrt(D8 a) { return D8(_mm512_sqrt_pd(a.v)); }
    static D8 abs(D8 a) { return D8(_mm512_abs_pd(a.v)); }
};
D8 operator+(D8 a, D8 b) { return D8(_mm512_add_pd(a.v, b.v)); }
D8 operator-(D8 a, D8 b) { return D8(_mm512_sub_pd(a.v, b.v)); }
D8 operator*(D8 a, D8 b) { return D8(_mm512_mul_pd(a.v, b.v)); }
D8 operator/(D8 a, D8 b) { return D8(_mm512_div_pd(a.v, b.v)); }
}  // namespace

template <class Law>
std::size_t evaluate_wide8(const Law& law, const PairArrays& a, std::size_t m, double& max_overlap) {
    const Law lw = law;
    const std::size_t n8 = m - m % 8;
    __m512d mo = _mm512_set1_pd(max_overlap);
    for (std::size_t q = 0; q < n8; q += 8) {
        const D8 x(_mm512_loadu_pd(a.dx + q)), y(_mm512_loadu_pd(a.dy + q)), z(_mm512_loadu_pd(a.dz + q));
        const auto p = lw(x * x + y * y + z * z);
        _mm512_storeu_pd(a.fx + q, (p.f_over_r * x).v);
        _mm512_storeu_pd(a.fy + q, (p.f_over_r * y).v);
        _mm512_storeu_pd(a.fz + q, (p.f_over_r * z).v);
        _mm512_storeu_pd(a.energy + q, p.energy.v);
        mo = _mm512_max_pd(mo, p.overlap.v);
    }
    max_overlap = _mm512_reduce_max_pd(mo);
    _mm256_zeroupper();
    return n8;
}

// One instantiation per law of ContactModel, as in wide_pass.cpp.
template <class V>
struct InstantiateWide8;
template <class... L>
struct InstantiateWide8<std::variant<L...>> {
    static constexpr auto table = std::tuple{&evaluate_wide8<L>...};
};
template struct InstantiateWide8<ContactModel>;

}  // namespace shearcell
#endif
