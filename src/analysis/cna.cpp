#include "shearcell/analysis/cna.hpp"

#include "shearcell/core/threads.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace shearcell::analysis {

namespace {

struct Signature {
    int cn, b, lcb;
    bool operator==(const Signature&) const = default;
};

// Signature of neighbour j among the n neighbours `dr` of i with bond cutoff rc2 (m^2).
Signature signature(const std::vector<Neighbor>& nb, std::size_t n, std::size_t j, double rc2) {
    std::array<std::size_t, 16> common{};
    int cn = 0;
    for (std::size_t k = 0; k < n; ++k)
        if (k != j && (nb[k].dr - nb[j].dr).squaredNorm() < rc2) {
            if (cn == 16) return {cn + 1, 0, 0};  // beyond any signature we test
            common[static_cast<std::size_t>(cn++)] = k;
        }
    // Bonds among the common neighbours, and the largest bond cluster
    // (bonds sharing a grain are connected), by union-find over the atoms.
    std::array<std::pair<int, int>, 120> bonds{};
    int b = 0;
    for (int p = 0; p < cn; ++p)
        for (int q = p + 1; q < cn; ++q)
            if ((nb[common[static_cast<std::size_t>(p)]].dr - nb[common[static_cast<std::size_t>(q)]].dr)
                    .squaredNorm() < rc2)
                bonds[static_cast<std::size_t>(b++)] = {p, q};
    std::array<int, 16> parent{};
    for (int p = 0; p < cn; ++p) parent[static_cast<std::size_t>(p)] = p;
    const auto find = [&](int a) {
        while (parent[static_cast<std::size_t>(a)] != a) a = parent[static_cast<std::size_t>(a)];
        return a;
    };
    for (int e = 0; e < b; ++e) {
        const int ra = find(bonds[static_cast<std::size_t>(e)].first);
        const int rb = find(bonds[static_cast<std::size_t>(e)].second);
        if (ra != rb) parent[static_cast<std::size_t>(ra)] = rb;
    }
    std::array<int, 16> per_root{};
    int lcb = 0;
    for (int e = 0; e < b; ++e) {
        const int r = find(bonds[static_cast<std::size_t>(e)].first);
        lcb = std::max(lcb, ++per_root[static_cast<std::size_t>(r)]);
    }
    return {cn, b, lcb};
}

double mean_distance(const std::vector<Neighbor>& nb, std::size_t from, std::size_t to) {
    double s = 0.0;
    for (std::size_t k = from; k < to; ++k) s += std::sqrt(nb[k].r2);
    return s / static_cast<double>(to - from);
}

Structure classify(const std::vector<Neighbor>& nb) {
    const double factor = 0.5 * (1.0 + std::sqrt(2.0));
    {
        const double rc = factor * mean_distance(nb, 0, 12);
        int n421 = 0, n422 = 0;
        for (std::size_t j = 0; j < 12; ++j) {
            const Signature s = signature(nb, 12, j, rc * rc);
            if (s == Signature{4, 2, 1}) ++n421;
            else if (s == Signature{4, 2, 2}) ++n422;
            else break;
        }
        if (n421 == 12) return Structure::fcc;
        if (n421 == 6 && n422 == 6) return Structure::hcp;
    }
    const double rc = factor * 0.5 * (2.0 / std::sqrt(3.0) * mean_distance(nb, 0, 8) + mean_distance(nb, 8, 14));
    int n666 = 0, n444 = 0;
    for (std::size_t j = 0; j < 14; ++j) {
        const Signature s = signature(nb, 14, j, rc * rc);
        if (s == Signature{6, 6, 6}) ++n666;
        else if (s == Signature{4, 4, 4}) ++n444;
        else break;
    }
    return (n666 == 8 && n444 == 6) ? Structure::bcc : Structure::other;
}

}  // namespace

std::vector<Structure> classify_cna(const SpatialGrid& grid, const std::vector<std::uint32_t>& grains) {
    std::vector<Structure> out(grains.size(), Structure::other);
    const auto n = static_cast<std::int64_t>(grains.size());
    // Each grain's label depends on its own neighbours only: any thread count
    // gives the same labels (core/threads.hpp's count).
#pragma omp parallel num_threads(default_threads())
    {
        std::vector<Neighbor> nb;  // this thread's scratch
#pragma omp for schedule(dynamic, 256)
        for (std::int64_t k = 0; k < n; ++k) {
            const auto u = static_cast<std::size_t>(k);
            // Too few grains around (a tiny frame): no structure to recognise.
            if (grid.try_nearest(grains[u], 14, nb)) out[u] = classify(nb);
        }
    }
    return out;
}

}  // namespace shearcell::analysis
