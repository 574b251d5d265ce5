#pragma once
// What every contact law provides (after HOOMD-blue's EvaluatorPair*): small value
// types, parameters in, force, energy and stiffness out, one call per pair. The
// pair loop (pair_loop.hpp), the flat walls (core/planes.hpp), the cell's
// backstops and bottom-wall load (core/cell_drive.cpp) and the implicit
// Jacobian (integrate/grain_system.cpp) are templates over any type that
// satisfies ContactLaw, so there is no virtual call inside a pair loop. The laws
// in use are listed in contact_model.hpp.
//
// A law acts along the centre line of a pair at distance r (m) with the
// dimensionless overlap delta = 1 - r/d; it is purely repulsive and
// frictionless: F_ij = F(r) r̂_ij, r̂_ij from j to i, zero for r >= d.
#include "shearcell/contact/simd.hpp"

#include <concepts>
#include <string_view>

namespace shearcell {

// What a contact law reports for one pair at squared distance r2; T is double,
// or simd::D2 for two pairs at once (the pair loop's fast path).
template <class T>
struct BasicPairForce {
    T f_over_r;  // |F| / r, N/m: the force on i is f_over_r * (x_i - x_j)
    T energy;    // J
    T overlap;   // dimensionless, delta = 1 - r/d (0 when apart)
};
using PairForce = BasicPairForce<double>;

// The pair's stiffness block, -dF_i/dx_i for a touching pair (r < d), in N/m:
//     K = normal [r̂ r̂^T + ratio (I - r̂ r̂^T)],
// normal = -dF/dr along the line of centres, and normal * ratio = -F/r the
// transverse part (negative: a compressed contact is soft sideways). Written as
// normal and ratio so that the linear law's K keeps its one multiplication by k.
struct PairStiffness {
    double normal;  // N/m
    double ratio;   // dimensionless
};

// A grain against a flat plane, its centre at height h < d/2 in front of it: the
// law against the grain's mirror image (r = 2h), with half the pair's energy (the
// mirror moves with the grain). See core/planes.hpp.
struct PlaneForce {
    double force;    // N, along the plane's normal
    double energy;   // J
    double overlap;  // dimensionless, delta = 1 - 2h/d
};

template <class L>
concept ContactLaw = requires(const L law, double r2, double r, double h) {
    { L::name } -> std::convertible_to<std::string_view>;  // the value of material.contact
    { law.diameter() } -> std::convertible_to<double>;     // m
    { law.cutoff2() } -> std::convertible_to<double>;      // m^2: no force beyond
    // N/m: the stiffness that stands for the law in time scales and time-step checks.
    { law.scale_stiffness() } -> std::convertible_to<double>;
    { law(r2) } -> std::same_as<PairForce>;                 // any r2 > 0: zero force beyond the cutoff
    { law.stiffness(r) } -> std::same_as<PairStiffness>;    // 0 < r < d
    { law.plane(h) } -> std::same_as<PlaneForce>;           // h < d/2
};

// A law whose operator() is a template over its number type (written with
// simd::sqrt and simd::abs) is also evaluated two pairs at a time; the pair
// loop then takes that path, with the same bits. A law that is not still works.
template <class L>
concept PairedContactLaw = ContactLaw<L> && requires(const L law, simd::D2 r2) {
    { law(r2) } -> std::same_as<BasicPairForce<simd::D2>>;
};

}  // namespace shearcell
