#pragma once
// The one pair loop: any ContactLaw over the Verlet half list. Newton's third law
// is applied pair by pair (f_i += F, f_j -= F), so the total internal force is
// zero to rounding. Wall-wall pairs are not in the list, so they cost nothing here.
#include "shearcell/contact/contact_law.hpp"
#include "shearcell/contact/wide_pass.hpp"
#include "shearcell/core/box.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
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
// The rows of one chunk of the pass (PairScratch below): the energy is summed
// over a chunk's rows, then over the chunks, in every variant of the pass.
inline constexpr std::size_t chunk_rows = 64;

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
    // The energy is summed row by row within chunks of rows, then over the
    // chunks, as the chunked pass below does.
    double energy = 0.0, chunk_energy = 0.0;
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
        chunk_energy += acc.energy;
        if ((i + 1) % detail::chunk_rows == 0 || i + 1 == n) {
            energy += chunk_energy;
            chunk_energy = 0.0;
        }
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
    static constexpr std::size_t rows = chunk_rows;  // about 300 pairs, 17 KB of scratch
    std::int64_t k0 = 0;
    std::vector<double> dx, dy, dz, fx, fy, fz, energy;

    // Rows [r0, r1): the separations row by row (a row's pairs inside the box
    // first, then those across a face with their image shift subtracted), then
    // the law over the chunk's pairs as one flat loop, four pairs at a time
    // (AVX, wide_pass.hpp) or two (SSE2) for a PairedContactLaw: no row
    // boundary and no loop-carried sum in it, so the square roots and
    // divisions of neighbouring pairs overlap. Returns the chunk's largest
    // overlap (a maximum is the same in any order; the energy's sum is not,
    // so it is left per pair for the rows).
    template <class Law>
    double evaluate(const Law& law, const VerletList& nl, const double* xp, std::size_t r0, std::size_t r1) {
        const auto m = static_cast<std::size_t>(nl.end(r1 - 1) - nl.begin(r0));
        if (fx.size() < m)
            for (auto* v : {&fx, &fy, &fz, &energy}) v->resize(m);
        return evaluate_into(law, nl, xp, r0, r1, fx.data(), fy.data(), fz.data(), energy.data());
    }

    // The same with the law's results written to the given arrays (pair k of
    // the chunk at k - k0). Only evaluate() calls it now (the per-pair buffer
    // of the old threaded pass is gone); the two could be one function, left
    // apart because this pass's speed moved with its inlining (12 % when forced).
    template <class Law>
    double evaluate_into(const Law& law, const VerletList& nl, const double* xp, std::size_t r0, std::size_t r1,
                         double* ox, double* oy, double* oz, double* ou) {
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
            const std::int64_t ks = nl.shifted(i);
            for (std::int64_t k = nl.begin(i); k < ks; ++k) {
                const std::size_t j = nb[k], q = static_cast<std::size_t>(k - k0);
                sx[q] = xi - xp[3 * j];
                sy[q] = yi - xp[3 * j + 1];
                sz[q] = zi - xp[3 * j + 2];
            }
            for (std::int64_t k = ks; k < nl.end(i); ++k) {
                const std::size_t j = nb[k], q = static_cast<std::size_t>(k - k0);
                const double* sh = shift + 3 * codes[k];
                sx[q] = xi - xp[3 * j] - sh[0];
                sy[q] = yi - xp[3 * j + 1] - sh[1];
                sz[q] = zi - xp[3 * j + 2] - sh[2];
            }
        }
        std::size_t q = 0;
        double mo = 0.0;
        if constexpr (PairedContactLaw<Law>) {
            q = evaluate_wide(lw, PairArrays{sx, sy, sz, ox, oy, oz, ou}, m, mo);
            simd::D2 mo2(mo);
            for (; q + 1 < m; q += 2) {
                const simd::D2 x = simd::D2::load(sx + q), y = simd::D2::load(sy + q), z = simd::D2::load(sz + q);
                const BasicPairForce<simd::D2> p = lw(x * x + y * y + z * z);
                (p.f_over_r * x).store(ox + q);
                (p.f_over_r * y).store(oy + q);
                (p.f_over_r * z).store(oz + q);
                p.energy.store(ou + q);
                mo2 = simd::max(mo2, p.overlap);
            }
            mo = simd::max_lane(mo2);
        }
        for (; q < m; ++q) {
            const PairForce p = lw(sx[q] * sx[q] + sy[q] * sy[q] + sz[q] * sz[q]);
            ox[q] = p.f_over_r * sx[q];
            oy[q] = p.f_over_r * sy[q];
            oz[q] = p.f_over_r * sz[q];
            ou[q] = p.energy;
            mo = mo > p.overlap ? mo : p.overlap;
        }
        return mo;
    }
};

// The calling thread's scratch, allocated on its first use and kept (about
// 19 KB), so the per-step pass allocates nothing.
inline PairScratch& thread_scratch() {
    static thread_local PairScratch s;
    return s;
}
}  // namespace detail

namespace detail {
// A grain's contribution kept for later (ContactBuffers below).
struct Kept {
    std::size_t grain;
    double fx, fy, fz;
};

// One chunk of rows [r0, r1) the row loop's way: the law into the scratch,
// then each pair's force added to its row's sum and taken from its partner in
// pair order, and the row's sum added to the row's grain at the row's end.
// With Split, a grain whose first contribution is not this thread's
// (owner[g] != thread) gets its contributions appended to `later` instead, to
// be added after the earlier threads are done, in this order. Returns the
// chunk's energy, its rows' sums added in order.
template <bool Split, class Law>
double scatter_chunk(const Law& law, const VerletList& nl, const double* xp, double* fp, std::size_t r0, std::size_t r1,
                     double& max_overlap, const std::uint16_t* owner, std::uint16_t thread, Kept*& later) {
    PairScratch& s = thread_scratch();
    const double chunk_max = s.evaluate(law, nl, xp, r0, r1);
    max_overlap = max_overlap > chunk_max ? max_overlap : chunk_max;
    const std::uint32_t* nb = nl.neighbors();
    const double *const sx = s.fx.data(), *const sy = s.fy.data(), *const sz = s.fz.data();
    const double *const su = s.energy.data();
    const std::int64_t k0 = s.k0;
    double energy = 0.0;
    for (std::size_t i = r0; i < r1; ++i) {
        double fxi = 0.0, fyi = 0.0, fzi = 0.0, e = 0.0;
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::size_t j = nb[k], q = static_cast<std::size_t>(k - k0);
            fxi += sx[q];
            fyi += sy[q];
            fzi += sz[q];
            // a - b is a + (-b) to the bit, so a contribution kept for later is its negation.
            if (!Split || owner[j] == thread) {
                fp[3 * j] -= sx[q];
                fp[3 * j + 1] -= sy[q];
                fp[3 * j + 2] -= sz[q];
            } else {
                *later++ = {j, -sx[q], -sy[q], -sz[q]};
            }
            e += su[q];
        }
        if (!Split || owner[i] == thread) {
            fp[3 * i] += fxi;
            fp[3 * i + 1] += fyi;
            fp[3 * i + 2] += fzi;
        } else {
            *later++ = {i, fxi, fyi, fzi};
        }
        energy += e;
    }
    return energy;
}
}  // namespace detail

// What the pass on more than one thread needs to know of the list (rebuilt
// with the list or a new thread count). Thread t takes rows [row_begin[t],
// row_begin[t + 1]), whole chunks of PairScratch::rows. A grain's forces are
// added in the row loop's order, rows ascending, so the first thread whose
// rows touch it (its owner) adds its part at once; a later thread's part is
// kept, in order, and added after the barrier. Grains are ordered by cell, so
// those are the grains near the seams between threads' rows: a few per cent.
//
// The first split is the grains of each thread's share of the per-grain
// passes (thread_share, core/threads.hpp), so their positions and forces stay
// in its cache. A later thread's rows cost more (it tests each grain's owner
// and keeps, and the last adds the kept parts), so each index moves the seams
// by the time each share took since the one before: half-way to equal times,
// in whole chunks. The split changes no bit of the result (every chunk is the
// same, only which thread runs it differs).
struct ContactBuffers {
    struct alignas(64) Clock {
        double seconds = 0.0;  // this share's time on its rows (and the last's on the kept parts)
    };
    std::vector<std::size_t> row_begin;     // threads + 1
    std::vector<std::uint16_t> owner;       // per grain: the first thread whose rows touch it
    std::vector<std::uint32_t> owned;       // grains by owner, ascending; thread t's from owned_begin[t]
    std::vector<std::size_t> owned_begin;   // threads + 1
    std::vector<detail::Kept> later;        // the kept contributions, thread by thread
    std::vector<std::size_t> later_begin;   // threads + 1
    std::vector<double> chunk_energy;       // per chunk of rows
    std::vector<Clock> clock;               // per share, since the last index
    std::int64_t build = -1;                // the list build the index belongs to
    int threads = 0;

    // For the list's current build, the split balanced from `clock` (the
    // first split for a new thread count or grain count).
    void index(const VerletList& nl, std::size_t n, int t_count);
    // For a given split (tests): rows[0] = 0, rows[t_count] = n, ascending, the
    // others multiples of PairScratch::rows.
    void index(const VerletList& nl, std::size_t n, int t_count, std::vector<std::size_t> rows);
};

// compute_contacts with the same result to the bit as the row-by-row loop
// above, on `threads` threads. Every count evaluates the law in chunks of rows
// (PairScratch: one flat loop, on vector registers) and adds each chunk's
// forces in the row loop's order at once (detail::scatter_chunk). More threads
// take contiguous runs of chunks; a grain's contributions from a thread after
// its owner (ContactBuffers) are kept and added once the threads are done, and
// the energy is summed over each chunk's rows, then over the chunks.
// (Before 2026-12-18 the threads wrote every pair's force to arrays of the
// whole list, each grain gathered its own through an index, and the energy
// was summed over rows: two threads' contact pass was 1.35 times as fast as
// one thread's at N = 5000, now 1.46; notes/performance.md.) The threads are
// the process's team (run_team, core/threads.hpp).
template <ContactLaw Law>
ContactStats compute_contacts(const Law& law, const VerletList& nl, const Eigen::Matrix3Xd& x,
                              Eigen::Matrix3Xd& f, ContactBuffers& buf, int threads) {
    const Law lw = law;
    const auto n = static_cast<std::size_t>(x.cols());
    constexpr std::size_t chunk = detail::PairScratch::rows;
    threads = std::clamp(threads, 1, static_cast<int>(std::max<std::size_t>((n + chunk - 1) / chunk, 1)));
    const double* xp = x.data();
    ContactStats st;
    if (threads == 1) {
        f.setZero(3, x.cols());
        double* fp = f.data();
        detail::Kept* none = nullptr;
        for (std::size_t r0 = 0; r0 < n; r0 += chunk)
            st.energy += detail::scatter_chunk<false>(lw, nl, xp, fp, r0, std::min(r0 + chunk, n), st.max_overlap,
                                                      nullptr, 0, none);
        return st;
    }
    if (buf.build != nl.builds() || buf.threads != threads || buf.owner.size() != n) buf.index(nl, n, threads);
    f.resize(3, x.cols());
    double* fp = f.data();
    struct alignas(64) Part {
        double energy = 0.0, max_overlap = 0.0;
    };
    std::vector<Part> part(static_cast<std::size_t>(threads));
    run_team(threads, [&](TeamPlace me) {
        const auto [t, team] = me;
        for (std::size_t w = t; w < static_cast<std::size_t>(threads); w += team) {
            for (std::size_t k = buf.owned_begin[w]; k < buf.owned_begin[w + 1]; ++k) {
                double* fg = fp + 3 * static_cast<std::size_t>(buf.owned[k]);
                fg[0] = fg[1] = fg[2] = 0.0;
            }
            const auto start = std::chrono::steady_clock::now();
            double max_overlap = 0.0;
            detail::Kept* later = buf.later.data() + buf.later_begin[w];
            const std::size_t r_end = buf.row_begin[w + 1];
            for (std::size_t r0 = buf.row_begin[w]; r0 < r_end; r0 += chunk) {
                const std::size_t r1 = std::min(r0 + chunk, r_end);
                buf.chunk_energy[r0 / chunk] =
                    w == 0 ? detail::scatter_chunk<false>(lw, nl, xp, fp, r0, r1, max_overlap, nullptr, 0, later)
                           : detail::scatter_chunk<true>(lw, nl, xp, fp, r0, r1, max_overlap, buf.owner.data(),
                                                         static_cast<std::uint16_t>(w), later);
            }
            part[w].max_overlap = max_overlap;
            buf.clock[w].seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        }
        team_barrier();
        // The chunks' energies are a few cache lines; the per-row sums were
        // 8 bytes a row to move between cores, 26 us a step at N = 5000.
        if (t == 0)
            for (const double e : buf.chunk_energy) part[0].energy += e;
        if (t + 1 == team) {
            // The kept contributions, thread after thread, each in its order.
            const auto start = std::chrono::steady_clock::now();
            const std::size_t kept = buf.later_begin[static_cast<std::size_t>(threads)];
            for (std::size_t k = 0; k < kept; ++k) {
                const detail::Kept& c = buf.later[k];
                double* fg = fp + 3 * c.grain;
                fg[0] += c.fx;
                fg[1] += c.fy;
                fg[2] += c.fz;
            }
            buf.clock[static_cast<std::size_t>(threads) - 1].seconds +=
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        }
    });
    st.energy = part[0].energy;
    for (const Part& p : part) st.max_overlap = std::max(st.max_overlap, p.max_overlap);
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
