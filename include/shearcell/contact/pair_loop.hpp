#pragma once
// The one pair loop: any ContactLaw over the Verlet half list. Newton's third law
// is applied pair by pair (f_i += F, f_j -= F), so the total internal force is
// zero to rounding. Wall-wall pairs are not in the list, so they cost nothing here.
#include "shearcell/contact/contact_law.hpp"
#include "shearcell/core/box.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>

namespace shearcell {

// What the per-step force loop reports (energy for the ledger, the largest
// overlap for the guard) and, from contact_statistics() at sampling time only,
// the contact count and mean overlap, which the hot loop does not pay for.
struct ContactStats {
    double energy = 0.0;         // J, sum of pair energies
    double max_overlap = 0.0;    // largest delta over all contacts
    double sum_overlap = 0.0;    // sum of delta over contacts (mean = sum / contacts); 0 from the force loop
    std::int64_t contacts = 0;   // pairs with delta > 0; 0 from the force loop

    [[nodiscard]] double mean_overlap() const {
        return contacts > 0 ? sum_overlap / static_cast<double>(contacts) : 0.0;
    }
};

namespace detail {
// One listed pair: the law, Newton's third law, and the statistics. Separate so
// the two loops below (inside the box / across a face) share it.
struct PairAccumulator {
    double energy = 0.0, max_overlap = 0.0;
    double fxi = 0.0, fyi = 0.0, fzi = 0.0;

    template <class Law>
    void add(const Law& law, double dx, double dy, double dz, double* fj) {
        const PairForce pf = law(dx * dx + dy * dy + dz * dz);
        const double fx = pf.f_over_r * dx, fy = pf.f_over_r * dy, fz = pf.f_over_r * dz;
        fxi += fx;
        fyi += fy;
        fzi += fz;
        fj[0] -= fx;
        fj[1] -= fy;
        fj[2] -= fz;
        energy += pf.energy;
        max_overlap = max_overlap > pf.overlap ? max_overlap : pf.overlap;
    }
};
}  // namespace detail

// Overwrites f (N) with the contact forces at positions x (m), which must be the
// positions the list was built from plus moves since (not re-wrapped); the box
// is not needed, the list carries each pair's periodic image. Pairs that do not
// touch get a zero force from the clamped law rather than a branch.
template <ContactLaw Law>
ContactStats compute_contacts(const Law& law, const VerletList& nl,
                              const Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& f) {
    const Law lw = law;  // a local copy: the compiler cannot assume f does not alias it
    f.setZero(3, x.cols());
    const double* xp = x.data();
    double* fp = f.data();
    const std::uint32_t* nb = nl.neighbors();
    const std::uint8_t* codes = nl.codes();
    const double* shift = nl.shift_table();
    const auto n = static_cast<std::size_t>(x.cols());

    detail::PairAccumulator acc;
    for (std::size_t i = 0; i < n; ++i) {
        const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
        acc.fxi = acc.fyi = acc.fzi = 0.0;
        const std::int64_t kshift = nl.shifted(i), kend = nl.end(i);
        for (std::int64_t k = nl.begin(i); k < kshift; ++k) {
            const std::size_t j = nb[k];
            acc.add(lw, xi - xp[3 * j], yi - xp[3 * j + 1], zi - xp[3 * j + 2], fp + 3 * j);
        }
        for (std::int64_t k = kshift; k < kend; ++k) {
            const std::size_t j = nb[k];
            const double* s = shift + 3 * codes[k];
            acc.add(lw, xi - xp[3 * j] - s[0], yi - xp[3 * j + 1] - s[1], zi - xp[3 * j + 2] - s[2], fp + 3 * j);
        }
        fp[3 * i] += acc.fxi;
        fp[3 * i + 1] += acc.fyi;
        fp[3 * i + 2] += acc.fzi;
    }
    ContactStats st;
    st.energy = acc.energy;
    st.max_overlap = acc.max_overlap;
    return st;
}

// Every statistic of the contacts (count and mean overlap included), read-only.
// For samples and tests; the per-step loop above skips the count.
template <ContactLaw Law>
ContactStats contact_statistics(const Law& law, const Box& box, const VerletList& nl, const Eigen::Matrix3Xd& x) {
    ContactStats st;
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::uint32_t j = nl.neighbors()[k];
            const Eigen::Vector3d dr = box.min_image(Eigen::Vector3d(x.col(static_cast<Eigen::Index>(i)) - x.col(j)));
            const PairForce pf = law(dr.squaredNorm());
            if (pf.overlap <= 0.0) continue;
            st.energy += pf.energy;
            st.sum_overlap += pf.overlap;
            st.max_overlap = std::max(st.max_overlap, pf.overlap);
            ++st.contacts;
        }
    return st;
}

// The listed pair with the largest overlap (slow path, for error messages).
template <ContactLaw Law>
std::pair<std::uint32_t, std::uint32_t> largest_overlap_pair(const Law& law, const Box& box,
                                                              const VerletList& nl,
                                                              const Eigen::Matrix3Xd& x) {
    double best = -1.0;
    std::pair<std::uint32_t, std::uint32_t> out{0, 0};
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::uint32_t j = nl.neighbors()[k];
            const Eigen::Vector3d dr = box.min_image(Eigen::Vector3d(x.col(static_cast<Eigen::Index>(i)) - x.col(j)));
            const double ov = law(dr.squaredNorm()).overlap;
            if (ov > best) {
                best = ov;
                out = {static_cast<std::uint32_t>(i), j};
            }
        }
    return out;
}

}  // namespace shearcell
