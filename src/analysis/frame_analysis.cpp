#include "shearcell/analysis/frame_analysis.hpp"

#include "shearcell/analysis/spatial_grid.hpp"
#include "shearcell/analysis/steinhardt.hpp"
#include "shearcell/analysis/voronoi.hpp"
#include "shearcell/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

namespace shearcell::analysis {

void AnalysisOptions::validate() const {
    if (!(std::isfinite(diameter) && diameter > 0.0))
        throw InputError(fmt::format("analysis: grain diameter d = {} m must be positive", diameter));
    neighbors.validate();
    crystal.validate();
    if (min_neighbors < 1) throw InputError("analysis: min_neighbors must be at least 1");
    if (neighbors.kind == NeighborKind::nearest && neighbors.count < min_neighbors)
        throw InputError(fmt::format("analysis: nearest:{} gives fewer than min_neighbors = {} neighbours, so no "
                                     "grain would have q_l",
                                     neighbors.count, min_neighbors));
    phi_bins.validate();
    q6_bins.validate();
    if (!(std::isfinite(duplicate_distance) && duplicate_distance > 0.0 && duplicate_distance < 1.0))
        throw InputError(fmt::format("analysis: duplicate distance {} d must lie in (0, 1)", duplicate_distance));
}

namespace {

const char* axis_name(int a) { return a == 0 ? "x" : (a == 1 ? "y" : "z"); }

// Positions wrapped into [lo, hi) on periodic axes (the engine wraps only at
// neighbour rebuilds, so its grains may stand a little outside); on an open
// axis a grain outside [lo, hi] is an error, since the box bounds the cells.
Eigen::Matrix3Xd wrapped_positions(const Grains& g, const Box& box) {
    Eigen::Matrix3Xd x = g.x;
    const Eigen::Vector3d len = box.length();
    for (std::size_t i = 0; i < g.size(); ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        for (int a = 0; a < 3; ++a) {
            double& v = x(a, c);
            if (!std::isfinite(v))
                throw InputError(fmt::format("analysis: grain id {} has a non-finite position", g.id[i]));
            if (box.periodic[static_cast<std::size_t>(a)]) {
                v -= std::floor((v - box.lo[a]) / len[a]) * len[a];
                if (v >= box.hi[a]) v = box.lo[a];  // rounding of a value just below lo
            } else if (v < box.lo[a] || v > box.hi[a]) {
                throw InputError(fmt::format(
                    "analysis: grain id {} at ({}, {}, {}) m lies outside the box along {} ([{}, {}] m, not periodic)",
                    g.id[i], g.x(0, c), g.x(1, c), g.x(2, c), axis_name(a), box.lo[a], box.hi[a]));
            }
        }
    }
    return x;
}

double mean_finite(const std::vector<double>& v) {
    double s = 0.0;
    std::size_t n = 0;
    for (const double x : v)
        if (!std::isnan(x)) {
            s += x;
            ++n;
        }
    return n > 0 ? s / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

FrameAnalysis analyze_frame(const Grains& g, const Box& box, const AnalysisOptions& opt) {
    opt.validate();
    FrameAnalysis out;
    out.options = opt;
    out.n_grains = g.size();
    std::vector<std::uint32_t> free;
    for (const std::size_t i : g.id_order())
        if (g.role[i] == Role::free) free.push_back(static_cast<std::uint32_t>(i));
    if (free.empty())
        throw InputError(fmt::format("analysis: the frame has no free grain ({} grains, all walls)", g.size()));
    out.n_free = free.size();
    const Eigen::Matrix3Xd x = wrapped_positions(g, box);

    const double d = opt.diameter;
    const double spacing = std::cbrt(box.volume() / static_cast<double>(g.size()));
    const SpatialGrid grid(x, box, spacing);

    // Coincident grains (checked for all, walls too: voro++ cannot separate
    // them) and the largest overlap of each free grain with any grain.
    std::vector<std::int64_t> local(g.size(), -1);
    for (std::size_t k = 0; k < free.size(); ++k) local[free[k]] = static_cast<std::int64_t>(k);
    std::vector<Neighbor> found;
    const double dup2 = std::pow(opt.duplicate_distance * d, 2);
    out.delta_max.assign(free.size(), 0.0);
    for (std::size_t i = 0; i < g.size(); ++i) {
        grid.within(i, d, found);
        double rmin2 = std::numeric_limits<double>::infinity();
        std::uint32_t jmin = 0;
        for (const auto& nb : found)
            if (nb.r2 < rmin2) {
                rmin2 = nb.r2;
                jmin = nb.index;
            }
        if (rmin2 < dup2)
            throw InputError(fmt::format("analysis: grains id {} and id {} coincide ({} m apart, below {} d)",
                                         g.id[i], g.id[jmin], std::sqrt(rmin2), opt.duplicate_distance));
        if (local[i] >= 0 && std::isfinite(rmin2))
            out.delta_max[static_cast<std::size_t>(local[i])] = std::max(0.0, 1.0 - std::sqrt(rmin2) / d);
    }

    const VoronoiCells cells = voronoi_cells(x, g.id, box, free, d);
    const NeighborList nb = make_neighbors(opt.neighbors, cells, grid, d);
    const BondOrder order = bond_order(nb, opt.min_neighbors);
    const Crystallinity cryst = crystallinity(nb, order, local, opt.crystal);
    out.structure = classify_cna(grid, free);

    const double v0 = std::numbers::pi * d * d * d / 6.0;
    double sum_grain = 0.0, sum_cell = 0.0, sum_phi = 0.0;
    out.id.resize(free.size());
    out.grain_volume.resize(free.size());
    out.phi_local.resize(free.size());
    out.faces.resize(free.size());
    out.neighbors.resize(free.size());
    out.solid_bonds.resize(free.size());
    out.voronoi_offset.push_back(0);
    for (std::size_t k = 0; k < free.size(); ++k) {
        out.id[k] = g.id[free[k]];
        out.grain_volume[k] = v0 * std::pow(1.0 - out.delta_max[k], 3);
        out.phi_local[k] = out.grain_volume[k] / cells.volume[k];
        sum_grain += out.grain_volume[k];
        sum_cell += cells.volume[k];
        sum_phi += out.phi_local[k];
        out.faces[k] = cells.faces[k];
        out.neighbors[k] = static_cast<std::int64_t>(nb.count(k));
        out.solid_bonds[k] = cryst.solid_bonds[k];
        for (std::size_t f = cells.offset[k]; f < cells.offset[k + 1]; ++f) {
            out.voronoi_neighbor.push_back(g.id[cells.neighbor[f]]);
            out.face_area.push_back(cells.area[f]);
        }
        out.voronoi_offset.push_back(static_cast<std::int64_t>(out.voronoi_neighbor.size()));
    }
    out.cell_volume = cells.volume;
    out.q4 = order.q4;
    out.q6 = order.q6;
    out.w4 = order.w4;
    out.w6 = order.w6;
    out.n_undefined = order.undefined;
    out.crystalline = cryst.crystalline;
    out.crystallite = cryst.crystallite;
    out.crystallite_sizes = cryst.sizes;

    const double n = static_cast<double>(free.size());
    out.phi_mean = sum_phi / n;
    out.phi_weighted = sum_grain / sum_cell;
    out.q4_mean = mean_finite(out.q4);
    out.q6_mean = mean_finite(out.q6);
    out.w6_mean = mean_finite(out.w6);
    out.n_crystalline = cryst.n_crystalline;
    out.crystalline_fraction = static_cast<double>(cryst.n_crystalline) / n;
    for (std::size_t k = 0; k < free.size(); ++k) {
        if (!out.crystalline[k]) continue;
        out.n_fcc += out.structure[k] == Structure::fcc ? 1 : 0;
        out.n_hcp += out.structure[k] == Structure::hcp ? 1 : 0;
        out.n_bcc += out.structure[k] == Structure::bcc ? 1 : 0;
    }
    out.fcc_fraction = static_cast<double>(out.n_fcc) / n;
    out.hcp_fraction = static_cast<double>(out.n_hcp) / n;
    out.bcc_fraction = static_cast<double>(out.n_bcc) / n;
    out.phi_pdf = distribution(out.phi_local, opt.phi_bins);
    out.q6_pdf = distribution(out.q6, opt.q6_bins);
    return out;
}

std::vector<SummaryValue> summary(const FrameAnalysis& a) {
    const auto count = [](std::size_t v) { return static_cast<double>(v); };
    return {
        {"n_grains", "1", count(a.n_grains)},
        {"n_free", "1", count(a.n_free)},
        {"n_q_undefined", "1", count(a.n_undefined)},
        {"phi_mean", "1", a.phi_mean},
        {"phi_weighted", "1", a.phi_weighted},
        {"phi_sigma", "1", a.phi_pdf.sigma},
        {"phi_fit_mean", "1", a.phi_pdf.fit.mean},
        {"phi_fit_sigma", "1", a.phi_pdf.fit.sigma},
        {"q4_mean", "1", a.q4_mean},
        {"q6_mean", "1", a.q6_mean},
        {"w6_mean", "1", a.w6_mean},
        {"q6_sigma", "1", a.q6_pdf.sigma},
        {"q6_fit_mean", "1", a.q6_pdf.fit.mean},
        {"q6_fit_sigma", "1", a.q6_pdf.fit.sigma},
        {"n_crystalline", "1", count(a.n_crystalline)},
        {"crystalline_fraction", "1", a.crystalline_fraction},
        {"largest_crystallite", "1", count(a.largest_crystallite())},
        {"n_crystallites", "1", count(a.crystallite_sizes.size())},
        {"fcc_fraction", "1", a.fcc_fraction},
        {"hcp_fraction", "1", a.hcp_fraction},
        {"bcc_fraction", "1", a.bcc_fraction},
        {"diameter", "m", a.options.diameter},
        {"bond_threshold", "1", a.options.crystal.bond_threshold},
        {"min_bonds", "1", count(a.options.crystal.min_bonds)},
        {"min_neighbors", "1", count(a.options.min_neighbors)},
    };
}

}  // namespace shearcell::analysis
