#pragma once
// The process's thread count for the engine's threaded passes (the contact
// forces, contact/pair_loop.hpp). Results do not depend on it, to the bit, so
// it is not a config key: a run resumed on another machine size continues the
// same trajectory. `--threads T` (run, validate, bench) sets it; otherwise
// OMP_NUM_THREADS if it holds a positive integer; otherwise 1.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>


namespace shearcell {

[[nodiscard]] int default_threads();
// Sets the count for engines made from now on (EngineSettings::threads = 0);
// InputError unless 1 <= n <= 1024.
void set_default_threads(int n);

// Whether engines made from now on choose each step pass's thread count from
// its timings (core/pass_threads.hpp; on unless set off: `--fixed-threads`).
[[nodiscard]] bool adaptive_threads();
void set_adaptive_threads(bool on);

// The grains per block of a per-grain pass (blocked() below).
inline constexpr std::size_t grain_block = 512;

// The blocks [first, last) that share t of `threads` takes of `blocks`:
// contiguous runs, the first blocks % threads shares one block longer. Every
// threaded per-grain pass splits its grains so (blocked() below, the contact
// pass of contact/pair_loop.hpp), so each thread finds the grains it handles in
// its own cache.
inline std::pair<std::size_t, std::size_t> thread_share(std::size_t t, std::size_t threads, std::size_t blocks) {
    const std::size_t q = blocks / threads, r = blocks % threads;
    const std::size_t first = t * q + std::min(t, r);
    return {first, first + q + (t < r ? 1 : 0)};
}

// The process's team of threads for the engine's passes. OpenMP's regions
// cost about 3 us each on the 2-core VM this was measured on (libgomp: the
// team's start and join), and a step has several (drift, contacts, kick, the
// cell drive's passes); the team's threads instead wait for the next pass
// spinning (yielding the core between looks) for a while
// (team_spin_seconds), then asleep, and a pass starts
// by bumping one counter (notes/performance.md, "One team for the run").
//
// Where a pass runs: this thread's number and the team's size ({0, 1}
// outside a pass). A pass asked for T threads does shares t, t + team, ...
// on thread t, so a smaller team gives the same result: a pass started inside
// another, or while another thread of the process runs one, runs on its
// caller alone (team {0, 1}).
struct TeamPlace {
    std::size_t thread = 0, team = 1;
};
[[nodiscard]] TeamPlace team_place();

namespace detail {
struct TeamJob {
    void (*call)(void* context, TeamPlace place);
    void* context;
};
void run_team(int threads, TeamJob job);
}  // namespace detail

// body(TeamPlace) on `threads` threads at once (the caller is thread 0);
// returns when every thread is done. body must not throw on a team thread
// other than 0 (as in an OpenMP region, that ends the process).
template <class Fn>
void run_team(int threads, Fn&& body) {
    using F = std::remove_reference_t<Fn>;
    detail::run_team(threads, {[](void* c, TeamPlace p) { (*static_cast<F*>(c))(p); }, &body});
}

// Inside run_team's body: waits until every thread of the team has arrived
// here, and makes their writes before it visible to all after it. Nothing on
// a team of one.
void team_barrier();

// How long a team thread waits for the next pass, spinning and yielding,
// before it sleeps.
inline constexpr double team_spin_seconds = 2e-4;

// A per-grain pass over fixed blocks of grain_block grains, on `threads`
// threads: block(lo, hi) handles grains [lo, hi) in grain order and returns
// its sums; the blocks' sums are added in block order. Every thread count (one
// included) so gives the same bits, as long as block() writes only its own
// grains. Thread t takes share t (thread_share). Sums: default-constructible
// with +=.
template <class Sums, class Fn>
Sums blocked(std::size_t n, int threads, Fn&& block) {
    const auto blocks = static_cast<std::int64_t>((n + grain_block - 1) / grain_block);
    auto range = [n](std::int64_t b) {
        const auto lo = static_cast<std::size_t>(b) * grain_block;
        return std::pair{lo, std::min(n, lo + grain_block)};
    };
    Sums total{};
    if (threads <= 1 || blocks <= 1) {
        for (std::int64_t b = 0; b < blocks; ++b) {
            const auto [lo, hi] = range(b);
            total += block(lo, hi);
        }
        return total;
    }
    std::vector<Sums> part(static_cast<std::size_t>(blocks));
    run_team(threads, [&](TeamPlace me) {
        for (std::size_t w = me.thread; w < static_cast<std::size_t>(threads); w += me.team) {
            const auto [first, last] = thread_share(w, static_cast<std::size_t>(threads), static_cast<std::size_t>(blocks));
            for (std::size_t b = first; b < last; ++b) {
                const auto [lo, hi] = range(static_cast<std::int64_t>(b));
                part[b] = block(lo, hi);
            }
        }
    });
    for (const Sums& s : part) total += s;
    return total;
}

// blocked() over the grains of `members` (indices below n, ascending) only:
// each(i, sums) for each of them, block by block in grain order, so the sums
// are those of a blocked() pass that skips the other grains.
template <class Sums, class Fn>
Sums blocked_members(const std::vector<std::size_t>& members, std::size_t n, int threads, Fn&& each) {
    return blocked<Sums>(n, threads, [&](std::size_t lo, std::size_t hi) {
        Sums out{};
        for (auto it = std::lower_bound(members.begin(), members.end(), lo); it != members.end() && *it < hi; ++it)
            each(*it, out);
        return out;
    });
}

// Seconds one blocked() pass with no work costs on `threads` threads (the
// thread team's start and join), the median of 5 sets of `repeats`: what each
// threaded pass of a step pays on this machine before it gains anything.
[[nodiscard]] double region_overhead_seconds(int threads, int repeats = 2000);

}  // namespace shearcell
