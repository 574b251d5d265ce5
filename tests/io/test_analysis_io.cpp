// write_analysis: the per-grain arrays, PDFs and summary attributes of a
// FrameAnalysis read back from HDF5 as written (id order, units, thresholds).
#include "analysis/lattices.hpp"
#include "support/tolerance.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/analysis_io.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <vector>

using namespace shearcell;

TEST_CASE("An analysed frame round-trips through HDF5", "[analysis][io]") {
    const double d = 3e-3;
    auto l = test::fcc(d, 3);
    test::jitter(l, d, 1e-3, 1);
    l.grains.role[0] = Role::fixed;  // one wall grain: 107 free of 108
    analysis::AnalysisOptions o;
    o.diameter = d;
    const auto a = analysis::analyze_frame(l.grains, l.box, o);
    const std::filesystem::path file = std::filesystem::path(test::scratch_dir("analysis_io_frame")) / "a.h5";
    {
        const h5::File f(file, h5::File::Mode::create_truncate);
        write_analysis(f.root().create_group("analysis"), a);
    }
    const h5::File f(file, h5::File::Mode::read_only);
    const h5::Group g = f.root().open_group("analysis");
    CHECK(g.attr_string("neighbors") == "voronoi-weighted");
    CHECK(g.attr_double("n_free") == 107.0);
    CHECK(g.attr_double("bond_threshold") == 0.7);
    CHECK(g.attr_double("min_bonds") == 7.0);
    SHEARCELL_CHECK_CLOSE(g.attr_double("phi_mean"), a.phi_mean, 0.0);
    const auto id = g.read_ints("id");
    REQUIRE(id.size() == 107);
    CHECK(id.front() == 1);
    CHECK(std::is_sorted(id.begin(), id.end()));
    SHEARCELL_CHECK_CLOSE(g.read_doubles("q6"), a.q6, 0.0);
    CHECK(g.attr_string_of("cell_volume", "unit") == "m^3");
    const auto offset = g.read_ints("voronoi/offset");
    CHECK(offset.size() == 108);
    CHECK(static_cast<std::size_t>(offset.back()) == g.read_doubles("voronoi/face_area").size());
    CHECK(g.read_doubles("pdf_q6/bin_edges").size() == 101);
    CHECK(g.open_group("pdf_phi_local").attr_int("n_values") == 107);
    CHECK(g.read_ints("crystallite_sizes") == std::vector<std::int64_t>{107});
}

TEST_CASE("A run frame's analysis also covers every row of the frame, for the viewer", "[analysis][io]") {
    // The XDMF sidecar attaches analysis/all_grains/ to the frame's points:
    // one value per row of the frame (here the ids in reverse), the free
    // grains' values at their rows and fill values at the wall grain's.
    const double d = 3e-3;
    auto l = test::fcc(d, 3);
    test::jitter(l, d, 1e-3, 2);
    l.grains.role[5] = Role::fixed;
    analysis::AnalysisOptions o;
    o.diameter = d;
    const auto a = analysis::analyze_frame(l.grains, l.box, o);
    std::vector<std::int64_t> rows(l.grains.id.rbegin(), l.grains.id.rend());
    const std::filesystem::path file = std::filesystem::path(test::scratch_dir("analysis_io_rows")) / "rows.h5";
    {
        const h5::File f(file, h5::File::Mode::create_truncate);
        write_analysis(f.root().create_group("analysis"), a, {.frame_ids = &rows});
    }
    const h5::File f(file, h5::File::Mode::read_only);
    const h5::Group g = f.root().open_group("analysis/all_grains");
    const auto analysed = g.read_ints("analysed");
    const auto phi = g.read_doubles("phi_local");
    const auto q6 = g.read_doubles("q6");
    const auto crystallite = g.read_ints("crystallite");
    const auto structure = g.read_ints("structure");
    REQUIRE(analysed.size() == rows.size());
    std::size_t k = 0;  // the analysis is in id order, the rows in reverse
    for (std::size_t r = rows.size(); r-- > 0;) {
        if (rows[r] == l.grains.id[5]) {
            CHECK(analysed[r] == 0);
            CHECK(std::isnan(phi[r]));
            CHECK(std::isnan(q6[r]));
            CHECK(crystallite[r] == -1);
            CHECK(structure[r] == 0);
            continue;
        }
        REQUIRE(k < a.id.size());
        CHECK(a.id[k] == rows[r]);
        CHECK(analysed[r] == 1);
        CHECK(phi[r] == a.phi_local[k]);
        CHECK(q6[r] == a.q6[k]);
        CHECK(crystallite[r] == a.crystallite[k]);
        CHECK(structure[r] == static_cast<std::int64_t>(a.structure[k]));
        ++k;
    }
    CHECK(k == a.id.size());
    // A frame that lacks one of the analysed grains is refused.
    rows.pop_back();
    const h5::File bad(std::filesystem::path(test::scratch_dir("analysis_io_short")) / "short.h5",
                       h5::File::Mode::create_truncate);
    CHECK_THROWS_AS(write_analysis(bad.root().create_group("analysis"), a, {.frame_ids = &rows}), InputError);
}
