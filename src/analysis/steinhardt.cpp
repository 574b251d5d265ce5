#include "shearcell/analysis/steinhardt.hpp"

#include "shearcell/core/threads.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

namespace shearcell::analysis {

namespace {

double factorial(int n) {
    double f = 1.0;
    for (int k = 2; k <= n; ++k) f *= k;
    return f;
}

// Wigner 3j (l l l; m1 m2 -m1-m2) for one l, indexed [m1 + l][m2 + l].
struct ThreeJ {
    int l;
    std::vector<double> table;
    explicit ThreeJ(int l_) : l(l_), table(static_cast<std::size_t>((2 * l_ + 1) * (2 * l_ + 1))) {
        for (int m1 = -l; m1 <= l; ++m1)
            for (int m2 = -l; m2 <= l; ++m2)
                table[static_cast<std::size_t>((m1 + l) * (2 * l + 1) + m2 + l)] = wigner_3j(l, l, l, m1, m2, -m1 - m2);
    }
    [[nodiscard]] double operator()(int m1, int m2) const {
        return table[static_cast<std::size_t>((m1 + l) * (2 * l + 1) + m2 + l)];
    }
};

const ThreeJ& three_j(int l) {
    static const ThreeJ j4(4), j6(6);
    return l == 4 ? j4 : j6;
}

// Full q_lm for m = -l .. l from a weighted sum over the neighbours.
template <int L>
void accumulate(const NeighborList& nb, std::size_t k, std::complex<double>* qlm) {
    std::complex<double> y[L + 1];
    for (int m = 0; m <= 2 * L; ++m) qlm[m] = 0.0;
    for (std::size_t e = nb.offset[k]; e < nb.offset[k + 1]; ++e) {
        spherical_harmonics(L, nb.direction[e], y);
        const double w = nb.weight[e];
        for (int m = 0; m <= L; ++m) qlm[L + m] += w * y[m];
    }
    // q_l,-m = (-1)^m conj(q_lm), as for each Y_lm.
    for (int m = 1; m <= L; ++m) qlm[L - m] = (m % 2 == 0 ? 1.0 : -1.0) * std::conj(qlm[L + m]);
}

}  // namespace

namespace {

// N_lm = sqrt((2l + 1) / (4 pi) (l - m)! / (l + m)!) for l, m <= 6, at [l][m].
struct Norms {
    double n[7][7]{};
    Norms() {
        for (int l = 0; l <= 6; ++l)
            for (int m = 0; m <= l; ++m)
                n[l][m] = std::sqrt((2.0 * l + 1.0) / (4.0 * std::numbers::pi) * factorial(l - m) / factorial(l + m));
    }
};

double norm_lm(int l, int m) {
    static const Norms table;
    if (l <= 6) return table.n[l][m];
    return std::sqrt((2.0 * l + 1.0) / (4.0 * std::numbers::pi) * factorial(l - m) / factorial(l + m));
}

}  // namespace

void spherical_harmonics(int l, const Eigen::Vector3d& u, std::complex<double>* out) {
    // Y_lm = N_lm Ptilde_l^m(z) (x + i y)^m, where Ptilde = P_l^m / (1 - z^2)^(m/2)
    // is a polynomial in z (same three-term recurrence as P_l^m), so no angle
    // and no pole singularity is needed.
    const double z = u.z();
    const std::complex<double> xy(u.x(), u.y());
    std::complex<double> power(1.0, 0.0);  // (x + i y)^m
    double pmm = 1.0;                      // Ptilde_m^m = (-1)^m (2m - 1)!!
    for (int m = 0; m <= l; ++m) {
        if (m > 0) pmm *= -(2.0 * m - 1.0);
        double p = pmm;  // Ptilde_m^m
        if (l > m) {
            double prev = pmm;
            double cur = z * (2.0 * m + 1.0) * pmm;  // Ptilde_{m+1}^m
            for (int ll = m + 2; ll <= l; ++ll) {
                const double next = ((2.0 * ll - 1.0) * z * cur - (ll + m - 1.0) * prev) / (ll - m);
                prev = cur;
                cur = next;
            }
            p = cur;
        }
        out[m] = norm_lm(l, m) * p * power;
        power *= xy;
    }
}

double wigner_3j(int j1, int j2, int j3, int m1, int m2, int m3) {
    if (m1 + m2 + m3 != 0) return 0.0;
    if (j3 < std::abs(j1 - j2) || j3 > j1 + j2) return 0.0;
    if (std::abs(m1) > j1 || std::abs(m2) > j2 || std::abs(m3) > j3) return 0.0;
    const double delta = factorial(j1 + j2 - j3) * factorial(j1 - j2 + j3) * factorial(-j1 + j2 + j3) /
                         factorial(j1 + j2 + j3 + 1);
    const double pre = std::sqrt(delta * factorial(j1 + m1) * factorial(j1 - m1) * factorial(j2 + m2) *
                                 factorial(j2 - m2) * factorial(j3 + m3) * factorial(j3 - m3));
    const int kmin = std::max({0, j2 - j3 - m1, j1 - j3 + m2});
    const int kmax = std::min({j1 + j2 - j3, j1 - m1, j2 + m2});
    double sum = 0.0;
    for (int k = kmin; k <= kmax; ++k)
        sum += ((k % 2 == 0) ? 1.0 : -1.0) /
               (factorial(k) * factorial(j3 - j2 + k + m1) * factorial(j3 - j1 + k - m2) *
                factorial(j1 + j2 - j3 - k) * factorial(j1 - k - m1) * factorial(j2 - k + m2));
    const int phase = j1 - j2 - m3;
    return ((phase % 2 == 0) ? 1.0 : -1.0) * pre * sum;
}

double steinhardt_q(int l, const std::complex<double>* qlm) {
    double s = 0.0;
    for (int m = 0; m <= 2 * l; ++m) s += std::norm(qlm[m]);
    return std::sqrt(4.0 * std::numbers::pi / (2.0 * l + 1.0) * s);
}

double steinhardt_w(int l, const std::complex<double>* qlm) {
    const ThreeJ& tj = three_j(l);
    double s = 0.0;
    for (int m = 0; m <= 2 * l; ++m) s += std::norm(qlm[m]);
    if (s == 0.0) return std::numeric_limits<double>::quiet_NaN();
    std::complex<double> w = 0.0;
    for (int m1 = -l; m1 <= l; ++m1)
        for (int m2 = std::max(-l, -l - m1); m2 <= std::min(l, l - m1); ++m2) {
            const int m3 = -m1 - m2;
            w += tj(m1, m2) * qlm[m1 + l] * qlm[m2 + l] * qlm[m3 + l];
        }
    return w.real() / std::pow(s, 1.5);
}

BondOrder bond_order(const NeighborList& nb, std::size_t min_neighbors) {
    const std::size_t n = nb.size();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    BondOrder out;
    out.q4.assign(n, nan);
    out.q6.assign(n, nan);
    out.w4.assign(n, nan);
    out.w6.assign(n, nan);
    out.q6m.assign(n, Q6{});
    std::int64_t undefined = 0;
    // Each grain's values depend on its own bonds only: any thread count gives
    // the same bits (core/threads.hpp's count).
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : undefined) num_threads(default_threads())
    for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (nb.count(k) < std::max<std::size_t>(min_neighbors, 1)) {
            ++undefined;
            for (auto& c : out.q6m[k]) c = nan;
            continue;
        }
        std::complex<double> q4m[9];
        accumulate<4>(nb, k, q4m);
        accumulate<6>(nb, k, out.q6m[k].data());
        out.q4[k] = steinhardt_q(4, q4m);
        out.q6[k] = steinhardt_q(6, out.q6m[k].data());
        out.w4[k] = steinhardt_w(4, q4m);
        out.w6[k] = steinhardt_w(6, out.q6m[k].data());
    }
    out.undefined += static_cast<std::size_t>(undefined);
    return out;
}

}  // namespace shearcell::analysis
