#include "shearcell/io/analysis_io.hpp"

#include "shearcell/core/error.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <unordered_map>
#include <string>
#include <vector>

namespace shearcell {

namespace {

void write_column(const h5::Group& g, const std::string& name, const std::vector<double>& v, const char* unit) {
    g.write(name, v, v.size(), 1);
    g.set_attr_of(name, "unit", unit);
}

void write_column(const h5::Group& g, const std::string& name, const std::vector<std::int64_t>& v) {
    g.write(name, v, v.size(), 1);
}

void write_pdf(const h5::Group& parent, const std::string& name, const analysis::Distribution& d) {
    const h5::Group g = parent.create_group(name);
    std::vector<double> edges(d.bins.count + 1);
    for (std::size_t b = 0; b <= d.bins.count; ++b)
        edges[b] = d.bins.lo + static_cast<double>(b) * d.bins.width();
    g.write("bin_edges", edges, edges.size(), 1);
    g.write("density", d.density, d.density.size(), 1);
    std::vector<std::int64_t> counts(d.counts.begin(), d.counts.end());
    g.write("counts", counts, counts.size(), 1);
    g.set_attr("n_values", static_cast<std::int64_t>(d.n_values));
    g.set_attr("n_below", static_cast<std::int64_t>(d.n_below));
    g.set_attr("n_above", static_cast<std::int64_t>(d.n_above));
    g.set_attr("n_nan", static_cast<std::int64_t>(d.n_nan));
    g.set_attr("mean", d.mean);
    g.set_attr("sigma", d.sigma);
    g.set_attr("fit_amplitude", d.fit.amplitude);
    g.set_attr("fit_mean", d.fit.mean);
    g.set_attr("fit_sigma", d.fit.sigma);
    g.set_attr("fit_rms_residual", d.fit.rms_residual);
    g.set_attr("fit_converged", d.fit.converged ? 1 : 0);
}

// The viewer's arrays over every row of a frame: a grain not in the analysis
// (a wall grain) gets NaN, 0 (not crystalline), -1 (no crystallite) and 0
// (structure "other"), and `analysed` says which rows are real.
void write_all_grains(const h5::Group& parent, const analysis::FrameAnalysis& a,
                      const std::vector<std::int64_t>& frame_ids) {
    std::unordered_map<std::int64_t, std::size_t> row_of;
    row_of.reserve(frame_ids.size());
    for (std::size_t r = 0; r < frame_ids.size(); ++r) row_of.emplace(frame_ids[r], r);
    const std::size_t n = frame_ids.size();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::vector<std::uint8_t> analysed(n, 0), crystalline(n, 0), structure(n, 0);
    std::vector<double> phi_local(n, nan), q6(n, nan);
    std::vector<std::int64_t> crystallite(n, -1);
    for (std::size_t k = 0; k < a.id.size(); ++k) {
        const auto it = row_of.find(a.id[k]);
        if (it == row_of.end())
            throw InputError(fmt::format("analysis of grain id {} has no row in the frame", a.id[k]));
        const std::size_t r = it->second;
        analysed[r] = 1;
        phi_local[r] = a.phi_local[k];
        q6[r] = a.q6[k];
        crystalline[r] = a.crystalline[k];
        crystallite[r] = a.crystallite[k];
        structure[r] = static_cast<std::uint8_t>(a.structure[k]);
    }
    const h5::Group g = parent.create_group("all_grains");
    g.write("analysed", analysed);
    g.set_attr_of("analysed", "legend", "1 in the analysis (a free grain), 0 not (its other values are fill)");
    write_column(g, "phi_local", phi_local, "1");
    write_column(g, "q6", q6, "1");
    g.write("crystalline", crystalline);
    write_column(g, "crystallite", crystallite);
    g.set_attr_of("crystallite", "legend", "0 = largest crystallite, 1 = next, ...; -1 not crystalline or not analysed");
    g.write("structure", structure);
    g.set_attr_of("structure", "legend", "a-CNA: 0 other (or not analysed), 1 fcc, 2 hcp, 3 bcc");
}

}  // namespace

void write_analysis(const h5::Group& group, const analysis::FrameAnalysis& a, const AnalysisWriteOptions& opt) {
    using analysis::to_string;
    group.set_attr("neighbors", to_string(a.options.neighbors));
    group.set_attr("fcc_hcp_classifier", "adaptive common-neighbour analysis (Stukowski 2012)");
    for (const auto& s : analysis::summary(a)) group.set_attr(s.name, s.value);

    write_column(group, "id", a.id);
    write_column(group, "delta_max", a.delta_max, "d");
    write_column(group, "grain_volume", a.grain_volume, "m^3");
    write_column(group, "cell_volume", a.cell_volume, "m^3");
    write_column(group, "phi_local", a.phi_local, "1");
    write_column(group, "faces", a.faces);
    write_column(group, "neighbors", a.neighbors);
    write_column(group, "q4", a.q4, "1");
    write_column(group, "q6", a.q6, "1");
    write_column(group, "w4", a.w4, "1");
    write_column(group, "w6", a.w6, "1");
    write_column(group, "solid_bonds", a.solid_bonds);
    group.write("crystalline", a.crystalline);
    write_column(group, "crystallite", a.crystallite);
    group.set_attr_of("crystallite", "legend", "0 = largest crystallite, 1 = next, ...; -1 not crystalline");
    std::vector<std::uint8_t> structure(a.structure.size());
    for (std::size_t k = 0; k < structure.size(); ++k) structure[k] = static_cast<std::uint8_t>(a.structure[k]);
    group.write("structure", structure);
    group.set_attr_of("structure", "legend", "a-CNA: 0 other, 1 fcc, 2 hcp, 3 bcc");
    std::vector<std::int64_t> sizes(a.crystallite_sizes.begin(), a.crystallite_sizes.end());
    write_column(group, "crystallite_sizes", sizes);
    if (opt.voronoi_neighbors) {
        const h5::Group v = group.create_group("voronoi");
        write_column(v, "offset", a.voronoi_offset);
        write_column(v, "neighbor_id", a.voronoi_neighbor);
        write_column(v, "face_area", a.face_area, "m^2");
    }
    write_pdf(group, "pdf_phi_local", a.phi_pdf);
    write_pdf(group, "pdf_q6", a.q6_pdf);
    if (opt.frame_ids) write_all_grains(group, a, *opt.frame_ids);
}

}  // namespace shearcell
