#pragma once
// The one pair loop: any ContactLaw over the Verlet half list. Newton's third law
// is applied pair by pair (f_i += F, f_j -= F), so the total internal force is
// zero to rounding. Wall-wall pairs are not in the list, so they cost nothing here.
#include "shearcell/contact/contact_law.hpp"
#include "shearcell/contact/wide_pass.hpp"
#include "shearcell/core/box.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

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
    double energy = 0.0;  // summed row by row, as the threaded pass below does
    for (std::size_t i = 0; i < n; ++i) {
        const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
        acc.fxi = acc.fyi = acc.fzi = 0.0;
        acc.energy = 0.0;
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
        energy += acc.energy;
    }
    ContactStats st;
    st.energy = energy;
    st.max_overlap = acc.max_overlap;
    return st;
}

namespace detail {
// One chunk of rows' pairs, pair k of the chunk at k - k0: first the
// separations, then what the law gives. Small enough to stay in the L1 cache.
struct PairScratch {
    static constexpr std::size_t rows = 64;  // rows per chunk: about 300 pairs, 19 KB of scratch
    std::int64_t k0 = 0;
    std::vector<double> dx, dy, dz, fx, fy, fz, energy, overlap;

    // Rows [r0, r1): the separations row by row (the image shift of every pair
    // subtracted: code 13, the pairs inside the box, is the zero shift, and
    // x - 0 is x to the bit), then the law over the chunk's pairs as one flat
    // loop, four pairs at a time (AVX, wide_pass.hpp) or two (SSE2) for a
    // PairedContactLaw: no row boundary and no
    // loop-carried sum in it, so the square roots and divisions of
    // neighbouring pairs overlap.
    template <class Law>
    void evaluate(const Law& law, const VerletList& nl, const double* xp, std::size_t r0, std::size_t r1) {
        const auto m = static_cast<std::size_t>(nl.end(r1 - 1) - nl.begin(r0));
        if (fx.size() < m)
            for (auto* v : {&fx, &fy, &fz, &energy, &overlap}) v->resize(m);
        evaluate_into(law, nl, xp, r0, r1, fx.data(), fy.data(), fz.data(), energy.data(), overlap.data());
    }

    // The same with the law's results written to the given arrays (pair k of
    // the chunk at k - k0), e.g. a buffer of every pair of the list.
    template <class Law>
    void evaluate_into(const Law& law, const VerletList& nl, const double* xp, std::size_t r0, std::size_t r1,
                       double* ox, double* oy, double* oz, double* ou, double* ov) {
        const Law lw = law;  // a local copy: the stores below cannot alias it, so its constants stay in registers
        k0 = nl.begin(r0);
        const auto m = static_cast<std::size_t>(nl.end(r1 - 1) - k0);
        if (dx.size() < m)
            for (auto* v : {&dx, &dy, &dz}) v->resize(m);
        double *const sx = dx.data(), *const sy = dy.data(), *const sz = dz.data();
        const std::uint32_t* nb = nl.neighbors();
        const std::uint8_t* codes = nl.codes();
        const double* shift = nl.shift_table();
        for (std::size_t i = r0; i < r1; ++i) {
            const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
            for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
                const std::size_t j = nb[k], q = static_cast<std::size_t>(k - k0);
                const double* sh = shift + 3 * codes[k];
                sx[q] = xi - xp[3 * j] - sh[0];
                sy[q] = yi - xp[3 * j + 1] - sh[1];
                sz[q] = zi - xp[3 * j + 2] - sh[2];
            }
        }
        std::size_t q = 0;
        if constexpr (PairedContactLaw<Law>) {
            q = evaluate_wide(lw, PairArrays{sx, sy, sz, ox, oy, oz, ou, ov}, m);
            for (; q + 1 < m; q += 2) {
                const simd::D2 x = simd::D2::load(sx + q), y = simd::D2::load(sy + q), z = simd::D2::load(sz + q);
                const BasicPairForce<simd::D2> p = lw(x * x + y * y + z * z);
                (p.f_over_r * x).store(ox + q);
                (p.f_over_r * y).store(oy + q);
                (p.f_over_r * z).store(oz + q);
                p.energy.store(ou + q);
                p.overlap.store(ov + q);
            }
        }
        for (; q < m; ++q) {
            const PairForce p = lw(sx[q] * sx[q] + sy[q] * sy[q] + sz[q] * sz[q]);
            ox[q] = p.f_over_r * sx[q];
            oy[q] = p.f_over_r * sy[q];
            oz[q] = p.f_over_r * sz[q];
            ou[q] = p.energy;
            ov[q] = p.overlap;
        }
    }
};

// The calling thread's scratch, allocated on its first use and kept (about
// 19 KB), so the per-step pass allocates nothing.
inline PairScratch& thread_scratch() {
    static thread_local PairScratch s;
    return s;
}
}  // namespace detail

// The buffers of the pass for more than one thread (rebuilt with the list):
// the law's results per pair in list order, each grain's pairs as the partner
// (grain g's entries contiguous, in ascending pair order), and each row's sums.
struct ContactBuffers {
    std::vector<double> pair_fx, pair_fy, pair_fz, pair_energy, pair_overlap;  // per listed pair, in list order
    std::vector<std::int64_t> partner_pairs;  // grain g's pairs as the partner, from partner_begin[g], ascending
    std::vector<double> row_force;            // 3 per grain: the sum over its own row
    std::vector<double> row_energy, row_overlap;
    std::vector<std::int64_t> pair_slot;      // pair k -> its entry in partner_pairs
    std::vector<std::int64_t> partner_begin;  // n + 1: grain g's entries as the partner
    std::vector<std::int64_t> partner_split;  // n: the first of them in a row after g's own
    std::int64_t build = -1;                  // the list build the index belongs to

    void index(const VerletList& nl, std::size_t n) {
        const std::uint32_t* nb = nl.neighbors();
        const auto pairs = static_cast<std::int64_t>(nl.pairs());
        partner_begin.assign(n + 1, 0);
        for (std::int64_t k = 0; k < pairs; ++k) ++partner_begin[nb[k] + 1];
        for (std::size_t g = 0; g < n; ++g) partner_begin[g + 1] += partner_begin[g];
        pair_slot.resize(static_cast<std::size_t>(pairs));
        partner_split.assign(n, -1);
        std::vector<std::int64_t> next(partner_begin.begin(), partner_begin.end() - 1);
        std::size_t row = 0;
        for (std::int64_t k = 0; k < pairs; ++k) {
            while (k >= nl.end(row)) ++row;
            const std::uint32_t g = nb[k];
            // Pairs come in ascending k: the first of g's in a row after g's own starts the second part.
            if (partner_split[g] < 0 && row > g) partner_split[g] = next[g];
            pair_slot[static_cast<std::size_t>(k)] = next[g]++;
        }
        for (std::size_t g = 0; g < n; ++g)
            if (partner_split[g] < 0) partner_split[g] = partner_begin[g + 1];
        partner_pairs.resize(static_cast<std::size_t>(pairs));
        for (std::int64_t k = 0; k < pairs; ++k) partner_pairs[static_cast<std::size_t>(pair_slot[static_cast<std::size_t>(k)])] = k;
        for (auto* v : {&pair_fx, &pair_fy, &pair_fz, &pair_energy, &pair_overlap}) v->resize(static_cast<std::size_t>(pairs));
        row_force.resize(3 * n);
        row_energy.resize(n);
        row_overlap.resize(n);
        build = nl.builds();
    }
};

// compute_contacts with the same result to the bit as the row-by-row loop
// above, on `threads` threads. Every count evaluates the law in chunks of rows
// (PairScratch: one flat loop, on vector registers). One thread adds each
// chunk's forces in the row loop's order at once. More threads take the
// chunks in parallel, the law's results into per-pair arrays of the whole
// list and each row's sums; then each grain gathers its forces in the order
// the serial loop adds them (the partners' rows before its own, its own row's
// sum, the rows after), and the energy is summed over rows in order.
// (Before 2026-12-18 the threaded pass evaluated the law pair by pair inline,
// scalar, into a buffer by partner: 2-6 % slower on two threads in the L = 13
// cell and in bench; notes/performance.md.) Needs OpenMP for more than one
// thread; without it this runs on one.
template <ContactLaw Law>
ContactStats compute_contacts(const Law& law, const VerletList& nl, const Eigen::Matrix3Xd& x,
                              Eigen::Matrix3Xd& f, ContactBuffers& buf, int threads) {
    const Law lw = law;
    threads = std::max(threads, 1);
    const auto n = static_cast<std::int64_t>(x.cols());
    if (threads == 1) {
        f.setZero(3, x.cols());
        const double* xp = x.data();
        double* fp = f.data();
        const std::uint32_t* nb = nl.neighbors();
        detail::PairScratch& s = detail::thread_scratch();
        double energy = 0.0, max_overlap = 0.0;
        const auto rows = static_cast<std::size_t>(n);
        for (std::size_t r0 = 0; r0 < rows; r0 += detail::PairScratch::rows) {
            const std::size_t r1 = std::min(r0 + detail::PairScratch::rows, rows);
            s.evaluate(lw, nl, xp, r0, r1);
            for (std::size_t i = r0; i < r1; ++i) {
                double fxi = 0.0, fyi = 0.0, fzi = 0.0, e = 0.0;
                for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
                    const std::size_t j = nb[k], q = static_cast<std::size_t>(k - s.k0);
                    fxi += s.fx[q];
                    fyi += s.fy[q];
                    fzi += s.fz[q];
                    fp[3 * j] -= s.fx[q];
                    fp[3 * j + 1] -= s.fy[q];
                    fp[3 * j + 2] -= s.fz[q];
                    e += s.energy[q];
                    max_overlap = max_overlap > s.overlap[q] ? max_overlap : s.overlap[q];
                }
                fp[3 * i] += fxi;
                fp[3 * i + 1] += fyi;
                fp[3 * i + 2] += fzi;
                energy += e;
            }
        }
        ContactStats st;
        st.energy = energy;
        st.max_overlap = max_overlap;
        return st;
    }
    if (buf.build != nl.builds() || buf.row_energy.size() != static_cast<std::size_t>(n) ||
        buf.pair_fx.size() != nl.pairs())
        buf.index(nl, static_cast<std::size_t>(n));
    f.resize(3, x.cols());
    double* fp = f.data();
    double* rf = buf.row_force.data();
    const auto chunks = static_cast<std::int64_t>((static_cast<std::size_t>(n) + detail::PairScratch::rows - 1) /
                                                  detail::PairScratch::rows);
#pragma omp parallel num_threads(threads)
    {
        detail::PairScratch& s = detail::thread_scratch();
        double *const px = buf.pair_fx.data(), *const py = buf.pair_fy.data(), *const pz = buf.pair_fz.data();
        double *const pu = buf.pair_energy.data(), *const pv = buf.pair_overlap.data();
        // The chunks of rows in parallel: the law into the per-pair arrays, then
        // each row's sums in the row loop's order.
#pragma omp for schedule(static)
        for (std::int64_t c = 0; c < chunks; ++c) {
            const auto r0 = static_cast<std::size_t>(c) * detail::PairScratch::rows;
            const std::size_t r1 = std::min(r0 + detail::PairScratch::rows, static_cast<std::size_t>(n));
            const std::int64_t k0 = nl.begin(r0);
            s.evaluate_into(lw, nl, x.data(), r0, r1, px + k0, py + k0, pz + k0, pu + k0, pv + k0);
            for (std::size_t i = r0; i < r1; ++i) {
                double fxi = 0.0, fyi = 0.0, fzi = 0.0, e = 0.0, mo = 0.0;
                for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
                    fxi += px[k];
                    fyi += py[k];
                    fzi += pz[k];
                    e += pu[k];
                    mo = mo > pv[k] ? mo : pv[k];
                }
                rf[3 * i] = fxi;
                rf[3 * i + 1] = fyi;
                rf[3 * i + 2] = fzi;
                buf.row_energy[i] = e;
                buf.row_overlap[i] = mo;
            }
        }
        // Each grain gathers its forces in the order the serial loop adds them.
        const std::int64_t* pp = buf.partner_pairs.data();
#pragma omp for schedule(static)
        for (std::int64_t g = 0; g < n; ++g) {
            const auto ug = static_cast<std::size_t>(g);
            double fx = 0.0, fy = 0.0, fz = 0.0;
            for (std::int64_t p = buf.partner_begin[ug]; p < buf.partner_split[ug]; ++p) {
                const std::int64_t k = pp[p];
                fx -= px[k];
                fy -= py[k];
                fz -= pz[k];
            }
            fx += rf[3 * g];
            fy += rf[3 * g + 1];
            fz += rf[3 * g + 2];
            for (std::int64_t p = buf.partner_split[ug]; p < buf.partner_begin[ug + 1]; ++p) {
                const std::int64_t k = pp[p];
                fx -= px[k];
                fy -= py[k];
                fz -= pz[k];
            }
            fp[3 * g] = fx;
            fp[3 * g + 1] = fy;
            fp[3 * g + 2] = fz;
        }
    }
    ContactStats st;
    for (std::int64_t i = 0; i < n; ++i) {
        st.energy += buf.row_energy[static_cast<std::size_t>(i)];
        st.max_overlap = std::max(st.max_overlap, buf.row_overlap[static_cast<std::size_t>(i)]);
    }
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
