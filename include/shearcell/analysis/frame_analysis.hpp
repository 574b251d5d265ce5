#pragma once
// One call that analyses a frame: Voronoi local volume fraction, Steinhardt
// order, ten Wolde-Frenkel crystallinity, a-CNA structure, and the PDFs of
// phi_local and q6 (spec.md section 2; notes/analysis.md).
//
// Per free grain i (delta_max the largest overlap 1 - r_ij/d with any grain):
//   V_grain(i) = (pi d^3 / 6) (1 - delta_max)^3,   phi_local(i) = V_grain(i) / V_cell(i)
// Global: phi_mean = mean_i phi_local(i) (the paper's phi) and
//         phi_weighted = sum_i V_grain(i) / sum_i V_cell(i).
// Reads positions, roles and ids of the grains and the box, nothing else, so it
// runs on run frames and imported files alike.
#include "shearcell/analysis/cna.hpp"
#include "shearcell/analysis/crystal.hpp"
#include "shearcell/analysis/distribution.hpp"
#include "shearcell/analysis/neighbors.hpp"
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace shearcell::analysis {

struct AnalysisOptions {
    double diameter = 0.0;               // d, m (required)
    NeighborDefinition neighbors;        // default voronoi-weighted
    CrystalCriteria crystal;             // 0.7, 7
    std::size_t min_neighbors = 4;       // fewer: q_l = NaN (4 faces is the fewest a bounded cell has)
    Bins phi_bins{0.4, 1.0, 120};        // PDF of phi_local
    Bins q6_bins{0.0, 1.0, 100};         // PDF of q6
    double duplicate_distance = 1e-6;    // in d: closer grains are an input error

    // InputError naming the bad value.
    void validate() const;
};

struct FrameAnalysis {
    AnalysisOptions options;
    std::size_t n_grains = 0, n_free = 0;
    std::size_t n_undefined = 0;  // free grains whose q_l are NaN (too few neighbours)

    double phi_mean = 0.0, phi_weighted = 0.0;
    double q4_mean = 0.0, q6_mean = 0.0, w6_mean = 0.0;  // over grains with q_l defined
    std::size_t n_crystalline = 0;
    double crystalline_fraction = 0.0;         // n_crystalline / n_free
    std::vector<std::size_t> crystallite_sizes;  // largest first
    std::size_t n_fcc = 0, n_hcp = 0, n_bcc = 0;  // crystalline grains a-CNA labels so
    double fcc_fraction = 0.0, hcp_fraction = 0.0, bcc_fraction = 0.0;  // those counts / n_free

    // Per free grain, in id order.
    std::vector<std::int64_t> id;
    std::vector<double> delta_max;     // in d
    std::vector<double> grain_volume;  // m^3
    std::vector<double> cell_volume;   // m^3
    std::vector<double> phi_local;
    std::vector<std::int64_t> faces;       // Voronoi faces (box faces included)
    std::vector<std::int64_t> neighbors;   // neighbours of the chosen definition
    std::vector<double> q4, q6, w4, w6;    // NaN where undefined
    std::vector<std::int64_t> solid_bonds;
    std::vector<std::uint8_t> crystalline;  // 1 crystalline
    std::vector<std::int64_t> crystallite;  // 0 = largest, ...; -1 not crystalline
    std::vector<Structure> structure;       // a-CNA label, every free grain

    // Voronoi neighbours with face areas, of free grain k (id order):
    // entries voronoi_offset[k] .. voronoi_offset[k+1].
    std::vector<std::int64_t> voronoi_offset;
    std::vector<std::int64_t> voronoi_neighbor;  // grain id
    std::vector<double> face_area;               // m^2

    Distribution phi_pdf, q6_pdf;

    [[nodiscard]] std::size_t largest_crystallite() const {
        return crystallite_sizes.empty() ? 0 : crystallite_sizes.front();
    }
};

// InputError (naming ids and values) for: invalid options, no free grain, a
// non-finite position, a grain outside the box [lo, hi] along an axis that is
// not periodic (periodic axes are wrapped first), two grains closer
// than duplicate_distance d, or a search radius beyond half a periodic box.
[[nodiscard]] FrameAnalysis analyze_frame(const Grains& g, const Box& box, const AnalysisOptions& opt);

// The scalar results by name with their unit, one table for the JSON line,
// the HDF5 attributes and the run's time series. Undefined values are NaN.
struct SummaryValue {
    const char* name;
    const char* unit;
    double value;
};
[[nodiscard]] std::vector<SummaryValue> summary(const FrameAnalysis& a);

}  // namespace shearcell::analysis
