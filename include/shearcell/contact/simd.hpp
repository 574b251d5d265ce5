#pragma once
// Two doubles in one register, for the pair loop (pair_loop.hpp): a contact law
// written once as a template over its number type (double, simd::D2, or the
// four-lane AVX type of src/contact/wide_pass.cpp) is evaluated on several
// pairs at a time. Every operation here is the IEEE operation of the scalar
// code lane by lane (add, sub, mul, div, sqrt, and abs as a cleared sign bit),
// so a law gives the same bits either way: only the throughput differs. SSE2
// is part of x86-64, so the portable build uses it; elsewhere D2 is two
// doubles and the compiler pairs what it can.
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace shearcell::simd {

// What a law calls, so one template body serves every number type: a vector
// type provides static sqrt and abs of its own.
[[nodiscard]] inline double sqrt(double x) { return std::sqrt(x); }
[[nodiscard]] inline double abs(double x) { return std::abs(x); }
template <class V>
[[nodiscard]] V sqrt(V x) {
    return V::sqrt(x);
}
template <class V>
[[nodiscard]] V abs(V x) {
    return V::abs(x);
}

#if defined(__SSE2__)
struct D2 {
    __m128d v;
    D2() = default;
    explicit D2(__m128d x) : v(x) {}
    D2(double s) : v(_mm_set1_pd(s)) {}  // NOLINT: a constant of the law, in both lanes
    [[nodiscard]] static D2 load(const double* p) { return D2(_mm_loadu_pd(p)); }
    void store(double* p) const { _mm_storeu_pd(p, v); }
    [[nodiscard]] static D2 sqrt(D2 a) { return D2(_mm_sqrt_pd(a.v)); }
    [[nodiscard]] static D2 abs(D2 a) { return D2(_mm_andnot_pd(_mm_set1_pd(-0.0), a.v)); }
};
[[nodiscard]] inline D2 operator+(D2 a, D2 b) { return D2(_mm_add_pd(a.v, b.v)); }
[[nodiscard]] inline D2 operator-(D2 a, D2 b) { return D2(_mm_sub_pd(a.v, b.v)); }
[[nodiscard]] inline D2 operator*(D2 a, D2 b) { return D2(_mm_mul_pd(a.v, b.v)); }
[[nodiscard]] inline D2 operator/(D2 a, D2 b) { return D2(_mm_div_pd(a.v, b.v)); }
// The larger lane by lane, and the larger lane (for maxima, which are the same
// in any order; not in the laws).
[[nodiscard]] inline D2 max(D2 a, D2 b) { return D2(_mm_max_pd(a.v, b.v)); }
[[nodiscard]] inline double max_lane(D2 a) { return _mm_cvtsd_f64(_mm_max_sd(a.v, _mm_unpackhi_pd(a.v, a.v))); }
#else
struct D2 {
    double l, h;
    D2() = default;
    D2(double s) : l(s), h(s) {}  // NOLINT: as above
    [[nodiscard]] static D2 of(double lo, double hi) {
        D2 r;
        r.l = lo;
        r.h = hi;
        return r;
    }
    [[nodiscard]] static D2 load(const double* p) { return of(p[0], p[1]); }
    void store(double* p) const {
        p[0] = l;
        p[1] = h;
    }
    [[nodiscard]] static D2 sqrt(D2 a) { return of(std::sqrt(a.l), std::sqrt(a.h)); }
    [[nodiscard]] static D2 abs(D2 a) { return of(std::abs(a.l), std::abs(a.h)); }
};
[[nodiscard]] inline D2 operator+(D2 a, D2 b) { return D2::of(a.l + b.l, a.h + b.h); }
[[nodiscard]] inline D2 operator-(D2 a, D2 b) { return D2::of(a.l - b.l, a.h - b.h); }
[[nodiscard]] inline D2 operator*(D2 a, D2 b) { return D2::of(a.l * b.l, a.h * b.h); }
[[nodiscard]] inline D2 operator/(D2 a, D2 b) { return D2::of(a.l / b.l, a.h / b.h); }
[[nodiscard]] inline D2 max(D2 a, D2 b) { return D2::of(a.l > b.l ? a.l : b.l, a.h > b.h ? a.h : b.h); }
[[nodiscard]] inline double max_lane(D2 a) { return a.l > a.h ? a.l : a.h; }
#endif

}  // namespace shearcell::simd
