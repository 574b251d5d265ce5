#pragma once
// Contact laws as small value types (after HOOMD-blue's EvaluatorPair*): parameters
// in, force and energy out, one call per pair. The pair loop (pair_loop.hpp) is a
// template over any type that satisfies ContactLaw, so there is no virtual call
// inside it.
#include <algorithm>
#include <cmath>
#include <concepts>

namespace shearcell {

// What a contact law reports for one pair at squared distance r2.
struct PairForce {
    double f_over_r;  // |F| / r, N/m: the force on i is f_over_r * (x_i - x_j)
    double energy;    // J
    double overlap;   // dimensionless, delta = 1 - r/d (0 when apart)
};

template <class L>
concept ContactLaw = requires(const L law, double r2) {
    { law.cutoff2() } -> std::convertible_to<double>;   // m^2: no force beyond
    { law(r2) } -> std::same_as<PairForce>;             // any r2 > 0: zero force beyond the cutoff
};

// Eq. 1 of the paper: F_ij = k d delta_ij Theta(delta_ij) r̂_ij, delta_ij = 1 - r_ij/d,
// r̂_ij pointing from j to i. Purely repulsive, frictionless, undamped.
// Energy U = (1/2) k d^2 delta^2. k in N/m, d in m.
struct LinearSpring {
    double k;        // N/m
    double d;        // m
    double inv_d;    // 1/m  } derived, kept so the hot loop multiplies
    double half_k;   // N/m  } instead of dividing and recomputing
    double half_kd;  // N    }
    double half_kd2; // J    }

    LinearSpring(double stiffness, double diameter)
        : k(stiffness), d(diameter), inv_d(1.0 / diameter), half_k(0.5 * stiffness),
          half_kd(0.5 * stiffness * diameter), half_kd2(0.5 * stiffness * diameter * diameter) {}

    [[nodiscard]] double cutoff2() const { return d * d; }

    // Written without branches (the pair loop calls it for every listed pair):
    // beyond contact the overlap clamps to 0 and so do force and energy.
    // max(x, 0) is written (x + |x|) / 2, exact for both signs: compilers turn
    // the ternary into an unpredictable branch, and a quarter of the listed
    // pairs do not touch. The force, F/r = k d delta / r = k (d/r - 1), is
    // computed from 1/r in two operations, apart from the overlap, so the
    // dependency chain behind the square root and the division stays short.
    [[nodiscard]] PairForce operator()(double r2) const {
        const double inv_r = 1.0 / std::sqrt(r2);
        const double t = half_kd * inv_r - half_k;     // k (d/r - 1) / 2
        const double raw = 1.0 - r2 * inv_r * inv_d;  // 1 - r/d
        const double delta = 0.5 * (raw + std::abs(raw));
        return {t + std::abs(t), half_kd2 * delta * delta, delta};
    }
};

static_assert(ContactLaw<LinearSpring>);

}  // namespace shearcell
