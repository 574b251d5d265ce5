// Crystallinity (ten Wolde-Frenkel bonds), crystallites and the a-CNA labels:
// perfect and jittered lattices, the unweighted-Voronoi degeneracy, a random
// dense packing and an FCC block embedded in one.
#include "analysis/lattices.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include "shearcell/analysis/frame_analysis.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <set>

using namespace shearcell;
using namespace shearcell::analysis;

namespace {

constexpr double d = 3e-3;  // m

AnalysisOptions options(NeighborKind kind = NeighborKind::voronoi_weighted) {
    AnalysisOptions o;
    o.diameter = d;
    o.neighbors.kind = kind;
    return o;
}

struct Case {
    const char* name;
    test::Lattice (*make)();
    double q6;  // spec table, voronoi-weighted
    Structure label;
};

const Case cases[] = {
    {"fcc", [] { return test::fcc(d, 4); }, 0.57452, Structure::fcc},
    {"hcp", [] { return test::hcp(d, 4, 3, 3); }, 0.48476, Structure::hcp},
    {"bcc", [] { return test::bcc(d, 5); }, 0.56694, Structure::bcc},
};

void check_one_crystal(const FrameAnalysis& a, Structure label) {
    CHECK(a.crystalline_fraction == 1.0);
    REQUIRE(a.crystallite_sizes.size() == 1);
    CHECK(a.largest_crystallite() == a.n_free);
    CHECK(a.fcc_fraction == (label == Structure::fcc ? 1.0 : 0.0));
    CHECK(a.hcp_fraction == (label == Structure::hcp ? 1.0 : 0.0));
    CHECK(a.bcc_fraction == (label == Structure::bcc ? 1.0 : 0.0));
}

// The spec's random jammed packing, once for the tests below (FIRE, ~4 s).
const Scene& packing() {
    static const Scene s = test::dense_packing(2000, 0.64, 1e-3, 5);
    return s;
}

}  // namespace

TEST_CASE("Perfect lattices are one crystallite labelled as their own type", "[analysis]") {
    for (const auto& c : cases)
        for (const auto kind : {NeighborKind::voronoi_weighted, NeighborKind::voronoi}) {
            INFO(c.name << " " << to_string(NeighborDefinition{kind, 0.0, 0}));
            const auto l = c.make();
            const auto a = analyze_frame(l.grains, l.box, options(kind));
            check_one_crystal(a, c.label);
            // Every neighbour of a perfect lattice is a solid bond (d6 = 1).
            CHECK(std::all_of(a.solid_bonds.begin(), a.solid_bonds.end(),
                              [&](std::int64_t b) { return b == (c.label == Structure::bcc ? 14 : 12); }));
        }
}

TEST_CASE("Jittered lattices keep q6 within the first-order bound and stay crystalline", "[analysis]") {
    // Tolerance. Each coordinate moves by at most eps d, so a bond vector
    // r_ij (length d) changes by at most 2 sqrt(3) eps d and its direction by
    // |delta r_hat| <= 2 sqrt(3) eps. With sum_j w_ij = 1, the change of the
    // vector (q_lm)_m through the directions is at most max_j |grad Y_l.| |delta r_hat|,
    // and sum_m |grad_Omega Y_lm|^2 = l (l + 1) (2l + 1) / (4 pi) (addition theorem),
    // so |delta q_l| <= sqrt(4 pi / (2l + 1)) sqrt(l (l + 1) (2l + 1) / (4 pi)) 2 sqrt(3) eps
    //              = sqrt(l (l + 1)) 2 sqrt(3) eps = 22.4 eps for l = 6.
    // The area weights move too: faces shift by O(eps d), their relative area
    // by the same order; we allow as much again for that (factor 2), and 1e-5
    // for the table's rounding. Faces born at degenerate vertices have area
    // O((eps d)^2) and enter at second order. Measured coefficients are
    // 0.2-0.6 (notes/analysis.md): the bound is a bound, not an estimate.
    const double c6 = 2.0 * std::sqrt(42.0) * 2.0 * std::sqrt(3.0);
    for (const auto& c : cases)
        for (const double eps : {1e-6, 1e-5, 1e-4, 1e-3, 1e-2}) {
            INFO(c.name << " jitter " << eps << " d");
            auto l = c.make();
            test::jitter(l, d, eps, 3);
            const auto a = analyze_frame(l.grains, l.box, options());
            SHEARCELL_CHECK_CLOSE(a.q6, std::vector<double>(a.n_free, c.q6), c6 * eps + 1e-5);
            check_one_crystal(a, c.label);
        }
}

TEST_CASE("Unweighted Voronoi neighbours are degenerate in a jittered FCC crystal", "[analysis]") {
    // spec.md section 2: at 1e-4 d jitter each of the cell's six 4-fold
    // vertices (octahedral holes) splits, about 14 faces per cell, q6 near
    // 0.45 with unweighted neighbours; the new faces have area O((eps d)^2),
    // so the area-weighted q6 stays 0.5745.
    auto l = test::fcc(d, 4);
    test::jitter(l, d, 1e-4, 3);
    const auto v = analyze_frame(l.grains, l.box, options(NeighborKind::voronoi));
    double faces = 0.0;
    for (const auto f : v.faces) faces += static_cast<double>(f);
    faces /= static_cast<double>(v.n_free);
    CHECK(faces > 13.5);
    CHECK(faces < 14.5);
    CHECK(v.q6_mean > 0.42);
    CHECK(v.q6_mean < 0.48);
    const auto w = analyze_frame(l.grains, l.box, options());
    SHEARCELL_CHECK_CLOSE(w.q6_mean, 0.57452, 1e-4);
}

TEST_CASE("A random dense packing is mostly not crystalline", "[analysis]") {
    // spec.md section 2: jammed frictionless packings have <q6> about 0.40
    // (12 NN), 0.41 (area-weighted) and 0.33 (unweighted Voronoi).
    const Scene& s = packing();
    const auto a = analyze_frame(s.grains, s.box, options());
    CHECK(a.crystalline_fraction < 0.05);
    CHECK(a.largest_crystallite() < 20);
    SHEARCELL_CHECK_CLOSE(a.q6_mean, 0.41, 0.02);
    SHEARCELL_CHECK_CLOSE(analyze_frame(s.grains, s.box, options(NeighborKind::voronoi)).q6_mean, 0.33, 0.02);
    auto o = options(NeighborKind::nearest);
    o.neighbors.count = 12;
    SHEARCELL_CHECK_CLOSE(analyze_frame(s.grains, s.box, o).q6_mean, 0.40, 0.02);
    // Random close packing: phi between 0.62 and 0.66 for this FIRE packing at 0.64.
    CHECK(a.phi_mean > 0.62);
    CHECK(a.phi_mean < 0.66);
}

TEST_CASE("An FCC block embedded in a random packing is found as one crystallite", "[analysis]") {
    // Replace the random grains within R + 0.7 d of the box centre by the FCC
    // sites within R (R = 4 d). Bounds on the crystallite's size:
    //  - at least the block grains within R - 2 d: their cell and those of all
    //    their 12 neighbours are complete lattice cells (a random grain at
    //    > 1.7 d cannot cut a rhombic dodecahedron, whose farthest vertex is
    //    at d / sqrt 2), so they have 12 solid bonds with perfect neighbours;
    //  - at most the block, plus no random grain: a random grain next to the
    //    block has at most half a shell of lattice neighbours.
    // Between the two bounds lie the surface grains, which may or may not keep
    // 7 solid bonds.
    Scene s = packing();
    const Eigen::Vector3d centre = s.box.lo + 0.5 * s.box.length();
    const double radius = 4.0 * d;
    std::vector<Eigen::Vector3d> kept;
    for (Eigen::Index i = 0; i < s.grains.cols(); ++i) {
        const Eigen::Vector3d r = s.box.min_image(Eigen::Vector3d(s.grains.x.col(i) - centre));
        if (r.norm() > radius + 0.7 * d) kept.push_back(s.grains.x.col(i));
    }
    const std::size_t n_random = kept.size();
    std::size_t inner = 0;
    const double a = std::sqrt(2.0) * d;
    for (int i = -4; i <= 4; ++i)
        for (int j = -4; j <= 4; ++j)
            for (int k = -4; k <= 4; ++k)
                for (const Eigen::Vector3d& b : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.5, 0.5, 0),
                                                Eigen::Vector3d(0.5, 0, 0.5), Eigen::Vector3d(0, 0.5, 0.5)}) {
                    const Eigen::Vector3d r = (Eigen::Vector3d(i, j, k) + b) * a;
                    if (r.norm() > radius) continue;
                    kept.push_back(centre + r);
                    inner += r.norm() <= radius - 2.0 * d ? 1 : 0;
                }
    const std::size_t n_block = kept.size() - n_random;
    Grains g;
    g.resize(kept.size());
    for (std::size_t k = 0; k < kept.size(); ++k) g.x.col(static_cast<Eigen::Index>(k)) = kept[k];
    const auto an = analyze_frame(g, s.box, options());
    INFO("block " << n_block << ", inner " << inner << ", largest " << an.largest_crystallite());
    CHECK(an.largest_crystallite() >= inner);
    CHECK(an.largest_crystallite() <= n_block);
    // Its members are block grains (ids >= n_random), and the block is FCC.
    std::size_t outside = 0, fcc = 0;
    for (std::size_t k = 0; k < an.n_free; ++k) {
        if (an.crystallite[k] != 0) continue;
        outside += an.id[k] < static_cast<std::int64_t>(n_random) ? 1 : 0;
        fcc += an.structure[k] == Structure::fcc ? 1 : 0;
    }
    CHECK(outside == 0);
    CHECK(fcc >= inner);
}
