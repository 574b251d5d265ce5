// evaluate_wide (contact/wide_pass.hpp). With SHEARCELL_WIDE_PASS this file is
// compiled with -mavx: keep it to the law's four-lane instantiation and the
// AVX type, which exist only here (an inline function of a shared header used
// here could be emitted with AVX code and picked by the linker for every
// caller; tests/cli/wide_pass_symbols.sh checks). The CPU test and the switch
// are in wide_pass_switch.cpp, the eight-lane pass in wide_pass512.cpp.
#include "shearcell/contact/wide_pass.hpp"

#include "shearcell/core/contact_model.hpp"

#include <tuple>
#include <variant>

#if defined(SHEARCELL_WIDE_PASS)
#include <immintrin.h>

namespace shearcell {
namespace {

// Four doubles: what contact/simd.hpp's D2 offers.
struct D4 {
    __m256d v;
    D4() = default;
    explicit D4(__m256d x) : v(x) {}
    D4(double s) : v(_mm256_set1_pd(s)) {}  // NOLINT: a constant of the law, in every lane
    static D4 sqrt(D4 a) { return D4(_mm256_sqrt_pd(a.v)); }
    static D4 abs(D4 a) { return D4(_mm256_andnot_pd(_mm256_set1_pd(-0.0), a.v)); }
};
D4 operator+(D4 a, D4 b) { return D4(_mm256_add_pd(a.v, b.v)); }
D4 operator-(D4 a, D4 b) { return D4(_mm256_sub_pd(a.v, b.v)); }
D4 operator*(D4 a, D4 b) { return D4(_mm256_mul_pd(a.v, b.v)); }
D4 operator/(D4 a, D4 b) { return D4(_mm256_div_pd(a.v, b.v)); }
}  // namespace

template <class Law>
std::size_t evaluate_wide(const Law& law, const PairArrays& a, std::size_t m, double& max_overlap) {
    const int lanes = pair_pass_lanes();
    if (lanes < 4) return 0;
    const Law lw = law;
#if defined(SHEARCELL_WIDE_PASS512)
    const std::size_t q8 = lanes >= 8 ? evaluate_wide8(lw, a, m, max_overlap) : 0;
#else
    const std::size_t q8 = 0;
#endif
    const std::size_t n4 = m - m % 4;
    __m256d mo = _mm256_set1_pd(max_overlap);
    for (std::size_t q = q8; q < n4; q += 4) {
        const D4 x(_mm256_loadu_pd(a.dx + q)), y(_mm256_loadu_pd(a.dy + q)), z(_mm256_loadu_pd(a.dz + q));
        const auto p = lw(x * x + y * y + z * z);
        _mm256_storeu_pd(a.fx + q, (p.f_over_r * x).v);
        _mm256_storeu_pd(a.fy + q, (p.f_over_r * y).v);
        _mm256_storeu_pd(a.fz + q, (p.f_over_r * z).v);
        _mm256_storeu_pd(a.energy + q, p.energy.v);
        mo = _mm256_max_pd(mo, p.overlap.v);
    }
    const __m128d two = _mm_max_pd(_mm256_castpd256_pd128(mo), _mm256_extractf128_pd(mo, 1));
    max_overlap = _mm_cvtsd_f64(_mm_max_sd(two, _mm_unpackhi_pd(two, two)));
    _mm256_zeroupper();
    return n4;
}

}  // namespace shearcell
#else
namespace shearcell {
template <class Law>
std::size_t evaluate_wide(const Law&, const PairArrays&, std::size_t, double&) {
    return 0;
}
}  // namespace shearcell
#endif

namespace shearcell {
// One instantiation per law of ContactModel: a law added to the variant gets
// its wide pass with no line here.
template <class V>
struct InstantiateWide;
template <class... L>
struct InstantiateWide<std::variant<L...>> {
    static constexpr auto table = std::tuple{&evaluate_wide<L>...};
};
template struct InstantiateWide<ContactModel>;
}  // namespace shearcell
