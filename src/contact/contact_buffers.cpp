// The threaded contact pass's index of the list (contact/pair_loop.hpp): which
// rows each thread takes, which grains it owns, where its kept parts go.
#include "shearcell/contact/pair_loop.hpp"

#include <cmath>

namespace shearcell {

namespace {

constexpr std::size_t chunk = detail::PairScratch::rows;

// The first split: thread t's rows are the grains of its share of the
// per-grain passes.
std::vector<std::size_t> share_rows(std::size_t n, std::size_t nt) {
    std::vector<std::size_t> rows(nt + 1, n);
    const std::size_t blocks = (n + grain_block - 1) / grain_block;
    for (std::size_t t = 0; t < nt; ++t) rows[t] = std::min(n, thread_share(t, nt, blocks).first * grain_block);
    return rows;
}

// The seams moved half-way towards equal times, each share's time taken as
// spread evenly over its rows; whole chunks, each share at least one (where
// there are chunks enough).
std::vector<std::size_t> balanced_rows(const std::vector<std::size_t>& rows,
                                       const std::vector<ContactBuffers::Clock>& clock) {
    const std::size_t nt = rows.size() - 1, n = rows[nt];
    const std::size_t chunks = (n + chunk - 1) / chunk;
    double total = 0.0;
    for (const auto& c : clock) total += c.seconds;
    if (!(total > 0.0) || !std::isfinite(total) || chunks < nt) return rows;
    std::vector<std::size_t> out(rows);
    std::size_t t = 0;
    double before = 0.0;  // the time of the rows before rows[t]
    for (std::size_t w = 1; w < nt; ++w) {
        const double target = total * static_cast<double>(w) / static_cast<double>(nt);
        while (t + 1 < nt && before + clock[t].seconds < target) before += clock[t++].seconds;
        const double span = static_cast<double>(rows[t + 1] - rows[t]);
        const double share = clock[t].seconds > 0.0 ? (target - before) / clock[t].seconds : 0.0;
        const double at = static_cast<double>(rows[t]) + std::clamp(share, 0.0, 1.0) * span;
        const double moved = 0.5 * (static_cast<double>(rows[w]) + at);
        auto c = static_cast<std::size_t>(std::llround(moved / static_cast<double>(chunk)));
        c = std::clamp(c, w, chunks - (nt - w));  // at least a chunk each side
        out[w] = std::max(c * chunk, out[w - 1] + chunk);
    }
    return out;
}

}  // namespace

void ContactBuffers::index(const VerletList& nl, std::size_t n, int t_count) {
    const auto nt = static_cast<std::size_t>(t_count);
    const bool same = threads == t_count && owner.size() == n && row_begin.size() == nt + 1 && clock.size() == nt;
    index(nl, n, t_count, same ? balanced_rows(row_begin, clock) : share_rows(n, nt));
}

void ContactBuffers::index(const VerletList& nl, std::size_t n, int t_count, std::vector<std::size_t> rows) {
    const auto nt = static_cast<std::size_t>(t_count);
    const std::uint32_t* nb = nl.neighbors();
    static_assert(grain_block % chunk == 0);
    row_begin = std::move(rows);
    owner.assign(n, static_cast<std::uint16_t>(nt));
    later_begin.assign(nt + 1, 0);
    for (std::size_t t = 0; t < nt; ++t) {
        const auto th = static_cast<std::uint16_t>(t);
        std::size_t kept = 0;
        for (std::size_t i = row_begin[t]; i < row_begin[t + 1]; ++i) {
            for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
                std::uint16_t& o = owner[nb[k]];
                if (o > th) o = th;
                kept += o != th;
            }
            if (owner[i] > th) owner[i] = th;
            kept += owner[i] != th;
        }
        later_begin[t + 1] = later_begin[t] + kept;
    }
    owned_begin.assign(nt + 1, 0);
    for (std::size_t g = 0; g < n; ++g) ++owned_begin[owner[g] + 1];
    for (std::size_t t = 0; t < nt; ++t) owned_begin[t + 1] += owned_begin[t];
    owned.resize(n);
    std::vector<std::size_t> next(owned_begin.begin(), owned_begin.end() - 1);
    for (std::size_t g = 0; g < n; ++g) owned[next[owner[g]]++] = static_cast<std::uint32_t>(g);
    later.resize(later_begin[nt]);
    chunk_energy.resize((n + chunk - 1) / chunk);
    clock.assign(nt, Clock{});
    build = nl.builds();
    threads = t_count;
}

}  // namespace shearcell
