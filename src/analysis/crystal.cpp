#include "shearcell/analysis/crystal.hpp"

#include "shearcell/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numeric>

namespace shearcell::analysis {

namespace {

// Union-find with path halving; crystallites are its components.
struct Components {
    std::vector<std::size_t> parent;
    explicit Components(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), std::size_t{0}); }
    std::size_t find(std::size_t a) {
        while (parent[a] != a) a = parent[a] = parent[parent[a]];
        return a;
    }
    void join(std::size_t a, std::size_t b) {
        a = find(a);
        b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
};

}  // namespace

void CrystalCriteria::validate() const {
    if (!(std::isfinite(bond_threshold) && bond_threshold >= -1.0 && bond_threshold < 1.0))
        throw InputError(fmt::format("analysis: solid-bond threshold {} must lie in [-1, 1)", bond_threshold));
    if (min_bonds < 1) throw InputError("analysis: crystalline grains need min_bonds >= 1");
}

double bond_product(const Q6& a, const Q6& b) {
    double ab = 0.0, aa = 0.0, bb = 0.0;
    for (std::size_t m = 0; m < a.size(); ++m) {
        ab += (a[m] * std::conj(b[m])).real();
        aa += std::norm(a[m]);
        bb += std::norm(b[m]);
    }
    return ab / std::sqrt(aa * bb);
}

Crystallinity crystallinity(const NeighborList& nb, const BondOrder& order, const std::vector<std::int64_t>& local,
                            const CrystalCriteria& criteria) {
    criteria.validate();
    const std::size_t n = nb.size();
    Crystallinity out;
    out.solid_bonds.assign(n, 0);
    out.crystalline.assign(n, 0);
    out.crystallite.assign(n, -1);
    // Solid bonds, edge by edge in i's list; kept to join crystallites below.
    std::vector<std::pair<std::size_t, std::size_t>> bonds;
    for (std::size_t k = 0; k < n; ++k) {
        if (std::isnan(order.q6[k])) continue;
        for (std::size_t e = nb.offset[k]; e < nb.offset[k + 1]; ++e) {
            const std::int64_t j = local[nb.neighbor[e]];
            if (j < 0) continue;  // a wall grain
            const auto ju = static_cast<std::size_t>(j);
            if (std::isnan(order.q6[ju])) continue;
            if (bond_product(order.q6m[k], order.q6m[ju]) > criteria.bond_threshold) {
                ++out.solid_bonds[k];
                bonds.emplace_back(k, ju);
            }
        }
    }
    for (std::size_t k = 0; k < n; ++k)
        if (static_cast<std::size_t>(out.solid_bonds[k]) >= criteria.min_bonds) {
            out.crystalline[k] = 1;
            ++out.n_crystalline;
        }
    Components comp(n);
    for (const auto& [a, b] : bonds)
        if (out.crystalline[a] && out.crystalline[b]) comp.join(a, b);
    // Size per root, then labels by decreasing size (ties: smallest root first).
    std::vector<std::size_t> size(n, 0);
    for (std::size_t k = 0; k < n; ++k)
        if (out.crystalline[k]) ++size[comp.find(k)];
    std::vector<std::size_t> roots;
    for (std::size_t k = 0; k < n; ++k)
        if (size[k] > 0) roots.push_back(k);
    std::stable_sort(roots.begin(), roots.end(), [&](std::size_t a, std::size_t b) { return size[a] > size[b]; });
    std::vector<std::int64_t> label(n, -1);
    for (std::size_t r = 0; r < roots.size(); ++r) {
        label[roots[r]] = static_cast<std::int64_t>(r);
        out.sizes.push_back(size[roots[r]]);
    }
    for (std::size_t k = 0; k < n; ++k)
        if (out.crystalline[k]) out.crystallite[k] = label[comp.find(k)];
    return out;
}

}  // namespace shearcell::analysis
