#pragma once
// The one pair loop: any ContactLaw over the Verlet half list. Newton's third law
// is applied pair by pair (f_i += F, f_j -= F), so the total internal force is
// zero to rounding. Wall-wall pairs are not in the list, so they cost nothing here.
#include "shearcell/contact/linear_spring.hpp"
#include "shearcell/core/box.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>

namespace shearcell {

struct ContactStats {
    double energy = 0.0;         // J, sum of pair energies
    double max_overlap = 0.0;    // largest delta over all contacts
    double sum_overlap = 0.0;    // sum of delta over contacts (mean = sum / contacts)
    std::int64_t contacts = 0;   // pairs with delta > 0

    [[nodiscard]] double mean_overlap() const {
        return contacts > 0 ? sum_overlap / static_cast<double>(contacts) : 0.0;
    }
};

// Overwrites f (N) with the contact forces at positions x (m). The inner loop is
// branch-free: listed pairs that do not touch get a zero force from the clamped
// law rather than a mispredicted branch, and a non-periodic axis gets an
// infinite half-length so its minimum-image test never fires.
template <ContactLaw Law>
ContactStats compute_contacts(const Law& law, const Box& box, const VerletList& nl,
                              const Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& f) {
    const Law lw = law;  // a local copy: the compiler cannot assume f does not alias it
    f.setZero(3, x.cols());
    const double* xp = x.data();
    double* fp = f.data();
    const std::uint32_t* nb = nl.neighbors();
    const Eigen::Vector3d len = box.length();
    const double inf = std::numeric_limits<double>::infinity();
    const double Lx = len.x(), Ly = len.y(), Lz = len.z();
    const double Hx = box.periodic[0] ? 0.5 * Lx : inf;
    const double Hy = box.periodic[1] ? 0.5 * Ly : inf;
    const double Hz = box.periodic[2] ? 0.5 * Lz : inf;
    const auto n = static_cast<std::size_t>(x.cols());

    double energy = 0.0, sum_overlap = 0.0, max_overlap = 0.0;
    double contacts = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
        double fxi = 0.0, fyi = 0.0, fzi = 0.0;
        const std::int64_t kend = nl.end(i);
        for (std::int64_t k = nl.begin(i); k < kend; ++k) {
            const std::size_t j = nb[k];
            double dx = xi - xp[3 * j], dy = yi - xp[3 * j + 1], dz = zi - xp[3 * j + 2];
            dx -= Lx * static_cast<double>(static_cast<int>(dx > Hx) - static_cast<int>(dx < -Hx));
            dy -= Ly * static_cast<double>(static_cast<int>(dy > Hy) - static_cast<int>(dy < -Hy));
            dz -= Lz * static_cast<double>(static_cast<int>(dz > Hz) - static_cast<int>(dz < -Hz));
            const PairForce pf = lw(dx * dx + dy * dy + dz * dz);
            const double fx = pf.f_over_r * dx, fy = pf.f_over_r * dy, fz = pf.f_over_r * dz;
            fxi += fx;
            fyi += fy;
            fzi += fz;
            fp[3 * j] -= fx;
            fp[3 * j + 1] -= fy;
            fp[3 * j + 2] -= fz;
            energy += pf.energy;
            sum_overlap += pf.overlap;
            contacts += pf.overlap > 0.0 ? 1.0 : 0.0;  // a masked add, not a branch
            max_overlap = std::max(max_overlap, pf.overlap);
        }
        fp[3 * i] += fxi;
        fp[3 * i + 1] += fyi;
        fp[3 * i + 2] += fzi;
    }
    ContactStats st;
    st.energy = energy;
    st.sum_overlap = sum_overlap;
    st.max_overlap = max_overlap;
    st.contacts = static_cast<std::int64_t>(contacts);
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
