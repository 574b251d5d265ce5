#pragma once
// A FrameAnalysis (analysis/frame_analysis.hpp) into an open HDF5 group: the
// per-grain arrays (id order), the Voronoi neighbours with face areas, the
// PDFs of phi_local and q6 with their Gaussian parameters, the crystallite
// sizes, and every scalar of analysis::summary() plus the thresholds as
// attributes. Layout in notes/output-format.md ("Analysis").
// Used by `shearcell analyze --out` and, for run frames, by the run output.
#include "shearcell/analysis/frame_analysis.hpp"
#include "shearcell/io/hdf5_file.hpp"

#include <cstdint>
#include <filesystem>
#include <vector>

namespace shearcell {

struct AnalysisWriteOptions {
    bool voronoi_neighbors = true;  // the CSR neighbour lists (about 14 entries per grain)
    // A run frame's grain ids in its row order: if given, the group also gets
    // `all_grains/`, the per-grain arrays a viewer colours by (analysed,
    // phi_local, q6, crystalline, crystallite, structure) over every row of
    // the frame, so the XDMF sidecar can attach them to the frame's points.
    const std::vector<std::int64_t>* frame_ids = nullptr;
};

// Writes into `group` (which should be empty); existing names are an InputError.
void write_analysis(const h5::Group& group, const analysis::FrameAnalysis& a,
                    const AnalysisWriteOptions& opt = {});

}  // namespace shearcell
