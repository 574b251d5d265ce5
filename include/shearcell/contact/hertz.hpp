#pragma once
// Hertzian normal contact of two elastic spheres: F = k_h (d - r)^{3/2} r̂_ij for
// r < d, the overlap length d - r = d delta in m, k_h in N/m^{3/2};
// energy U = (2/5) k_h (d - r)^{5/2}. For identical spheres of Young's modulus
// E and Poisson ratio nu, k_h = sqrt(d) E / (3 (1 - nu^2)) (Johnson, Contact
// Mechanics (1985), ch. 4: F = (4/3) E* R*^{1/2} x^{3/2}, R* = d/4, E* = E / (2 (1 - nu^2))). material.contact = "hertz", k_h = material.hertz_stiffness.
//
// Its tangent stiffness dF/d(d - r) = (3/2) k_h (d - r)^{1/2} grows with the
// overlap, so no one k sets the time scales: scale_stiffness() is the tangent
// stiffness at the overlap delta_ref = material.hertz_overlap (in d), which the
// time-step checks, the collision time and the overlap scales use in place of k.
// A plane acts as the grain's mirror image (contact_law.hpp), as for the
// linear law: F = k_h (d - 2h)^{3/2}, U = (1/5) k_h (d - 2h)^{5/2}.
#include "shearcell/contact/contact_law.hpp"

#include <cmath>

namespace shearcell {

struct HertzContact {
    static constexpr std::string_view name = "hertz";

    double k_h;        // N/m^{3/2}
    double d;          // m
    double delta_ref;  // dimensionless: the overlap of scale_stiffness()

    [[nodiscard]] double diameter() const { return d; }
    [[nodiscard]] double cutoff2() const { return d * d; }
    [[nodiscard]] double scale_stiffness() const { return 1.5 * k_h * std::sqrt(delta_ref * d); }

    // Branch-free like LinearSpring: the overlap length clamps to 0 beyond contact.
    template <class T>
    [[nodiscard]] BasicPairForce<T> operator()(T r2) const {
        const T r = simd::sqrt(r2);
        const T raw = d - r;
        const T len = T(0.5) * (raw + simd::abs(raw));  // m, overlap length
        const T root = simd::sqrt(len);
        const T force = k_h * len * root;               // N
        return {force / r, T(0.4) * force * len, len / d};
    }

    // normal = (3/2) k_h (d - r)^{1/2}; ratio = -(F/r)/normal = -(2/3)(d - r)/r.
    [[nodiscard]] PairStiffness stiffness(double r) const {
        const double len = d - r;
        return {1.5 * k_h * std::sqrt(len), -2.0 * len / (3.0 * r)};
    }

    [[nodiscard]] PlaneForce plane(double h) const {
        const double len = d - 2.0 * h;
        const double force = k_h * len * std::sqrt(len);
        return {force, 0.2 * force * len, len / d};
    }
};

static_assert(PairedContactLaw<HertzContact>);

}  // namespace shearcell
