#pragma once
// A FrameAnalysis (analysis/frame_analysis.hpp) into an open HDF5 group: the
// per-grain arrays (id order), the Voronoi neighbours with face areas, the
// PDFs of phi_local and q6 with their Gaussian parameters, the crystallite
// sizes, and every scalar of analysis::summary() plus the thresholds as
// attributes. Layout in notes/output-format.md ("Analysis").
// Used by `shearcell analyze --out` and, for run frames, by the run output.
#include "shearcell/analysis/frame_analysis.hpp"
#include "shearcell/io/hdf5_file.hpp"

#include <filesystem>

namespace shearcell {

struct AnalysisWriteOptions {
    bool voronoi_neighbors = true;  // the CSR neighbour lists (about 14 entries per grain)
};

// Writes into `group` (which should be empty); existing names are an InputError.
void write_analysis(const h5::Group& group, const analysis::FrameAnalysis& a,
                    const AnalysisWriteOptions& opt = {});

}  // namespace shearcell
