// write_analysis: the per-grain arrays, PDFs and summary attributes of a
// FrameAnalysis read back from HDF5 as written (id order, units, thresholds).
#include "analysis/lattices.hpp"
#include "support/tolerance.hpp"

#include "shearcell/io/analysis_io.hpp"

#include <catch2/catch.hpp>
#include <filesystem>

using namespace shearcell;

TEST_CASE("An analysed frame round-trips through HDF5", "[analysis][io]") {
    const double d = 3e-3;
    auto l = test::fcc(d, 3);
    test::jitter(l, d, 1e-3, 1);
    l.grains.role[0] = Role::fixed;  // one wall grain: 107 free of 108
    analysis::AnalysisOptions o;
    o.diameter = d;
    const auto a = analysis::analyze_frame(l.grains, l.box, o);
    const std::filesystem::path file = std::filesystem::path(test::scratch_dir("analysis_io")) / "a.h5";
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
