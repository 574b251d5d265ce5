#pragma once
// Eq. 1 of the paper, the linear spring: F_ij = k d delta_ij Theta(delta_ij) r̂_ij,
// delta_ij = 1 - r_ij/d. Energy U = (1/2) k d^2 delta^2. k in N/m, d in m.
// material.contact = "linear" (the default), k = material.stiffness.
#include "shearcell/contact/contact_law.hpp"

#include <cmath>

namespace shearcell {

struct LinearSpring {
    static constexpr std::string_view name = "linear";

    double k;        // N/m
    double d;        // m
    double inv_d;    // 1/m  } derived, kept so the hot loop multiplies
    double half_k;   // N/m  } instead of dividing and recomputing
    double half_kd;  // N    }
    double half_kd2; // J    }

    LinearSpring(double stiffness, double diameter)
        : k(stiffness), d(diameter), inv_d(1.0 / diameter), half_k(0.5 * stiffness),
          half_kd(0.5 * stiffness * diameter), half_kd2(0.5 * stiffness * diameter * diameter) {}

    [[nodiscard]] double diameter() const { return d; }
    [[nodiscard]] double cutoff2() const { return d * d; }
    [[nodiscard]] double scale_stiffness() const { return k; }

    // Written without branches (the pair loop calls it for every listed pair):
    // beyond contact the overlap clamps to 0 and so do force and energy.
    // max(x, 0) is written (x + |x|) / 2, exact for both signs: compilers turn
    // the ternary into an unpredictable branch, and a quarter of the listed
    // pairs do not touch. The force, F/r = k d delta / r = k (d/r - 1), is
    // computed from 1/r in two operations, apart from the overlap, so the
    // dependency chain behind the square root and the division stays short.
    // T is double, or simd::D2 for two pairs (contact_law.hpp).
    template <class T>
    [[nodiscard]] BasicPairForce<T> operator()(T r2) const {
        const T inv_r = T(1.0) / simd::sqrt(r2);
        const T t = half_kd * inv_r - half_k;     // k (d/r - 1) / 2
        const T raw = T(1.0) - r2 * inv_r * inv_d;  // 1 - r/d
        const T delta = T(0.5) * (raw + simd::abs(raw));
        return {t + simd::abs(t), half_kd2 * delta * delta, delta};
    }

    // K = k [r̂ r̂^T + (1 - d/r)(I - r̂ r̂^T)].
    [[nodiscard]] PairStiffness stiffness(double r) const { return {k, 1.0 - d / r}; }

    // F = k d delta, U = (1/4) k d^2 delta^2, delta = 1 - 2h/d.
    [[nodiscard]] PlaneForce plane(double h) const {
        const double delta = 1.0 - h / (0.5 * d);
        return {k * d * delta, 0.5 * half_kd2 * delta * delta, delta};
    }
};

static_assert(PairedContactLaw<LinearSpring>);

}  // namespace shearcell
