// Steinhardt order of perfect lattices against the spec's table (spec.md
// section 2, "checked with scipy"; FCC/HCP/BCC-14 also Steinhardt, Nelson,
// Ronchetti, PRB 28, 784 (1983), Table I), and the pieces it is built from.
#include "analysis/lattices.hpp"
#include "support/tolerance.hpp"

#include "shearcell/analysis/frame_analysis.hpp"
#include "shearcell/analysis/steinhardt.hpp"

#include <catch2/catch.hpp>
#include <numbers>

using namespace shearcell;
using namespace shearcell::analysis;

namespace {

constexpr double d = 3e-3;  // m

AnalysisOptions options(NeighborKind kind, double cutoff = 0.0, std::size_t count = 0) {
    AnalysisOptions o;
    o.diameter = d;
    o.neighbors.kind = kind;
    o.neighbors.cutoff = cutoff;
    o.neighbors.count = count;
    return o;
}

// Every grain of a perfect lattice is equivalent: check all of them.
void check_all(const FrameAnalysis& a, double q4, double q6, double tol) {
    const std::vector<double> want4(a.n_free, q4), want6(a.n_free, q6);
    SHEARCELL_CHECK_CLOSE(a.q4, want4, tol);
    SHEARCELL_CHECK_CLOSE(a.q6, want6, tol);
}

}  // namespace

TEST_CASE("Wigner 3j symbols match hand values", "[analysis]") {
    // (1 1 0; 1 -1 0) = 1/sqrt 3; (2 2 2; 0 0 0) = -sqrt(2/35) (Edmonds' table).
    SHEARCELL_CHECK_CLOSE(wigner_3j(1, 1, 0, 1, -1, 0), 1.0 / std::sqrt(3.0), 1e-14);
    SHEARCELL_CHECK_CLOSE(wigner_3j(2, 2, 2, 0, 0, 0), -std::sqrt(2.0 / 35.0), 1e-14);
    CHECK(wigner_3j(6, 6, 6, 1, 1, 1) == 0.0);
    // Orthogonality: sum_{m1 m2} (l l l; m1 m2 m3)^2 = 1 / (2l + 1) for each m3.
    for (int m3 = -6; m3 <= 6; ++m3) {
        double s = 0.0;
        for (int m1 = -6; m1 <= 6; ++m1) s += std::pow(wigner_3j(6, 6, 6, m1, -m1 - m3, m3), 2);
        SHEARCELL_CHECK_CLOSE(s, 1.0 / 13.0, 1e-13);
    }
}

TEST_CASE("Spherical harmonics are normalized and match closed forms", "[analysis]") {
    // Y_60 on the z axis = sqrt(13 / 4 pi); Y_66(x axis) = (1/64) sqrt(3003 / pi).
    std::complex<double> y[7];
    spherical_harmonics(6, Eigen::Vector3d(0, 0, 1), y);
    SHEARCELL_CHECK_CLOSE(y[0].real(), std::sqrt(13.0 / (4.0 * std::numbers::pi)), 1e-14);
    spherical_harmonics(6, Eigen::Vector3d(1, 0, 0), y);
    SHEARCELL_CHECK_CLOSE(y[6].real(), std::sqrt(3003.0 / std::numbers::pi) / 64.0, 1e-14);
    // Addition theorem: sum_m |Y_lm|^2 = (2l + 1) / 4 pi in any direction.
    const Eigen::Vector3d u = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
    for (const int l : {4, 6}) {
        spherical_harmonics(l, u, y);
        double s = std::norm(y[0]);
        for (int m = 1; m <= l; ++m) s += 2.0 * std::norm(y[m]);
        SHEARCELL_CHECK_CLOSE(s, (2.0 * l + 1.0) / (4.0 * std::numbers::pi), 1e-14);
    }
}

TEST_CASE("FCC q4 q6 w6 match the reference table for every neighbour definition", "[analysis]") {
    const auto l = test::fcc(d, 4);
    for (const auto& o : {options(NeighborKind::voronoi_weighted), options(NeighborKind::voronoi),
                          options(NeighborKind::nearest, 0.0, 12), options(NeighborKind::cutoff, 1.2)}) {
        INFO(to_string(o.neighbors));
        const auto a = analyze_frame(l.grains, l.box, o);
        check_all(a, 0.19094, 0.57452, 1e-4);
        SHEARCELL_CHECK_CLOSE(a.w6_mean, -0.01316, 1e-3, 1e-2);
    }
}

TEST_CASE("HCP q4 q6 w6 match the reference table for every neighbour definition", "[analysis]") {
    const auto l = test::hcp(d, 4, 3, 3);
    for (const auto& o : {options(NeighborKind::voronoi_weighted), options(NeighborKind::voronoi),
                          options(NeighborKind::nearest, 0.0, 12), options(NeighborKind::cutoff, 1.2)}) {
        INFO(to_string(o.neighbors));
        const auto a = analyze_frame(l.grains, l.box, o);
        check_all(a, 0.09722, 0.48476, 1e-4);
        SHEARCELL_CHECK_CLOSE(a.w6_mean, -0.01244, 1e-3, 1e-2);
    }
}

TEST_CASE("BCC q4 q6 match the reference table for each neighbour definition", "[analysis]") {
    const auto l = test::bcc(d, 5);
    // 8 nearest (cube), 14 = unweighted Voronoi (cube + octahedron), area-weighted Voronoi.
    check_all(analyze_frame(l.grains, l.box, options(NeighborKind::nearest, 0.0, 8)), 0.50918, 0.62854, 1e-4);
    check_all(analyze_frame(l.grains, l.box, options(NeighborKind::cutoff, 1.05)), 0.50918, 0.62854, 1e-4);
    const auto v = analyze_frame(l.grains, l.box, options(NeighborKind::voronoi));
    check_all(v, 0.03637, 0.51069, 1e-4);
    SHEARCELL_CHECK_CLOSE(v.w6_mean, 0.01316, 1e-3, 1e-2);
    check_all(analyze_frame(l.grains, l.box, options(NeighborKind::nearest, 0.0, 14)), 0.03637, 0.51069, 1e-4);
    check_all(analyze_frame(l.grains, l.box, options(NeighborKind::voronoi_weighted)), 0.22403, 0.56694, 1e-4);
}

TEST_CASE("Grains with too few neighbours get NaN and are counted apart", "[analysis]") {
    // FCC with cutoff:1.2 d gives 12 neighbours; min_neighbors = 13 leaves every
    // grain undefined; cutoff 0.9 d finds none.
    const auto l = test::fcc(d, 3);
    for (const auto& o : {[] {
                              auto x = options(NeighborKind::cutoff, 1.2);
                              x.min_neighbors = 13;
                              return x;
                          }(),
                          options(NeighborKind::cutoff, 0.9)}) {
        const auto a = analyze_frame(l.grains, l.box, o);
        CHECK(a.n_undefined == a.n_free);
        CHECK(std::all_of(a.q6.begin(), a.q6.end(), [](double q) { return std::isnan(q); }));
        CHECK(std::isnan(a.q6_mean));
        CHECK(a.n_crystalline == 0);
        CHECK(a.q6_pdf.n_nan == a.n_free);
        SHEARCELL_CHECK_CLOSE(a.phi_mean, std::numbers::pi / (3.0 * std::sqrt(2.0)), 1e-10);
    }
}

TEST_CASE("w4 matches Steinhardt's table and flips sign for area-weighted BCC", "[analysis]") {
    // Steinhardt, Nelson, Ronchetti, PRB 28, 784 (1983), Table I: W4-hat =
    // -0.159317 (FCC), 0.134097 (HCP), 0.159317 (BCC, 14 neighbours). Any cluster
    // with cubic symmetry has |W4-hat| = 0.159317 (one l = 4 invariant); with
    // area weights BCC's 8 hexagonal faces outweigh the 6 square ones and its
    // sign becomes FCC's: why the FCC/HCP classifier is not a w4 test
    // (notes/analysis.md).
    const auto check = [](const test::Lattice& l, const AnalysisOptions& o, double w4) {
        const auto a = analyze_frame(l.grains, l.box, o);
        SHEARCELL_CHECK_CLOSE(a.w4, std::vector<double>(a.n_free, w4), 1e-5, 1e-12);
    };
    check(test::fcc(d, 3), options(NeighborKind::voronoi_weighted), -0.159317);
    check(test::hcp(d, 4, 3, 3), options(NeighborKind::voronoi_weighted), 0.134097);
    check(test::bcc(d, 4), options(NeighborKind::voronoi), 0.159317);
    check(test::bcc(d, 4), options(NeighborKind::voronoi_weighted), -0.159317);
}
