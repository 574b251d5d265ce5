// Voronoi cells (voro++) and the local volume fraction: lattices against their
// analytic cells, random periodic configurations against exact identities
// (the cells tile the box; the face relation is symmetric), and bad input.
#include "analysis/lattices.hpp"
#include "support/messages.hpp"
#include "support/tolerance.hpp"

#include "shearcell/analysis/frame_analysis.hpp"
#include "shearcell/analysis/spatial_grid.hpp"
#include "shearcell/analysis/voronoi.hpp"
#include "shearcell/core/threads.hpp"

#include <catch2/catch.hpp>
#include <algorithm>
#include <cstring>
#include <map>
#include <numbers>

using namespace shearcell;
using namespace shearcell::analysis;

namespace {

constexpr double d = 3e-3;  // m

AnalysisOptions options() {
    AnalysisOptions o;
    o.diameter = d;
    return o;
}

// n uniform random points in the box (all free), seeded.
Grains random_points(std::size_t n, const Box& box, std::uint64_t seed) {
    Grains g;
    g.resize(n);
    Random rng(seed);
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        for (int a = 0; a < 3; ++a) g.x(a, i) = box.lo[a] + rng.uniform() * box.length()[a];
    return g;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

Box box_of(const Eigen::Vector3d& hi, std::array<bool, 3> periodic) {
    Box b;
    b.lo.setZero();
    b.hi = hi;
    b.periodic = periodic;
    return b;
}

}  // namespace

TEST_CASE("Lattice cells give the analytic phi_local and face counts", "[analysis]") {
    // Touching grains: FCC and HCP cells are d^3 / sqrt 2 (rhombic dodecahedron
    // and trapezo-rhombic dodecahedron), phi = pi / (3 sqrt 2); BCC cells are
    // a^3 / 2 with a = 2d / sqrt 3 (truncated octahedron), phi = pi sqrt 3 / 8.
    const double close = std::numbers::pi / (3.0 * std::sqrt(2.0));
    const double bcc = std::numbers::pi * std::sqrt(3.0) / 8.0;
    const struct {
        const char* name;
        test::Lattice l;
        double phi;
        std::int64_t faces;
    } cases[] = {{"fcc", test::fcc(d, 4), close, 12}, {"hcp", test::hcp(d, 4, 3, 3), close, 12},
                 {"bcc", test::bcc(d, 5), bcc, 14}};
    for (const auto& c : cases) {
        INFO(c.name);
        const auto a = analyze_frame(c.l.grains, c.l.box, options());
        SHEARCELL_CHECK_CLOSE(a.phi_local, std::vector<double>(a.n_free, c.phi), 1e-10);
        SHEARCELL_CHECK_CLOSE(a.phi_mean, c.phi, 1e-10);
        SHEARCELL_CHECK_CLOSE(a.phi_weighted, c.phi, 1e-10);
        CHECK(std::all_of(a.faces.begin(), a.faces.end(), [&](std::int64_t f) { return f == c.faces; }));
        CHECK(std::all_of(a.delta_max.begin(), a.delta_max.end(), [](double x) { return std::abs(x) < 1e-12; }));
    }
}

TEST_CASE("Random periodic points: cells tile the box and faces are shared symmetrically", "[analysis]") {
    for (const auto periodic : {std::array<bool, 3>{true, true, true}, std::array<bool, 3>{false, false, true},
                                std::array<bool, 3>{true, false, false}}) {
        const Box box = box_of(Eigen::Vector3d(7.0 * d, 5.0 * d, 6.0 * d), periodic);
        const Grains g = random_points(400, box, 11);
        std::vector<std::uint32_t> all(g.size());
        std::iota(all.begin(), all.end(), 0u);
        const VoronoiCells cells = voronoi_cells(g.x, g.id, box, all, d);
        double sum = 0.0;
        for (const double v : cells.volume) sum += v;
        SHEARCELL_CHECK_CLOSE(sum, box.volume(), 1e-10);
        // Face (i, j) appears in j's cell with the same area and the opposite normal;
        // and the normal is the direction to the minimum image of j.
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<double, Eigen::Vector3d>> faces;
        for (std::size_t k = 0; k < cells.size(); ++k)
            for (std::size_t f = cells.offset[k]; f < cells.offset[k + 1]; ++f)
                faces[{cells.grain[k], cells.neighbor[f]}] = {cells.area[f], cells.normal[f]};
        std::size_t asymmetric = 0;
        double worst_area = 0.0, worst_normal = 0.0;
        for (const auto& [ij, face] : faces) {
            const auto back = faces.find({ij.second, ij.first});
            if (back == faces.end()) {
                ++asymmetric;
                continue;
            }
            worst_area = std::max(worst_area, std::abs(face.first - back->second.first) / face.first);
            const Eigen::Vector3d dr = box.min_image(Eigen::Vector3d(g.x.col(ij.second) - g.x.col(ij.first)));
            worst_normal = std::max(worst_normal, (face.second - dr.normalized()).norm());
        }
        CHECK(asymmetric == 0);
        CHECK(worst_area < 1e-8);
        CHECK(worst_normal < 1e-8);
    }
}

TEST_CASE("The largest overlap sets the grain volume", "[analysis]") {
    // Two grains 0.9 d apart in a periodic box of 8 d: delta_max = 0.1 for both,
    // V_grain = (pi d^3 / 6) 0.9^3; two far grains keep delta_max = 0.
    Box box = box_of(Eigen::Vector3d::Constant(8.0 * d), {true, true, true});
    Grains g;
    g.resize(4);
    g.x.col(0) = Eigen::Vector3d(1.0, 1.0, 1.0) * d;
    g.x.col(1) = Eigen::Vector3d(1.9, 1.0, 1.0) * d;
    g.x.col(2) = Eigen::Vector3d(5.0, 5.0, 5.0) * d;
    g.x.col(3) = Eigen::Vector3d(5.0, 1.0, 5.0) * d;
    auto o = options();
    o.neighbors.kind = NeighborKind::voronoi;
    const auto a = analyze_frame(g, box, o);
    SHEARCELL_CHECK_CLOSE(a.delta_max, (std::vector<double>{0.1, 0.1, 0.0, 0.0}), 1e-12);
    const double v0 = std::numbers::pi * d * d * d / 6.0;
    SHEARCELL_CHECK_CLOSE(a.grain_volume[0], v0 * 0.729, 1e-12);
    SHEARCELL_CHECK_CLOSE(a.grain_volume[2], v0, 1e-12);
    double cells = 0.0;
    for (const double v : a.cell_volume) cells += v;
    SHEARCELL_CHECK_CLOSE(cells, box.volume(), 1e-10);
}

TEST_CASE("Wall grains bound free cells and get none of their own", "[analysis]") {
    // An FCC block with its outer layer made walls: only the inner grains are
    // reported, and their cells are the lattice's (the walls take part).
    auto l = test::fcc(d, 4);
    l.box.periodic = {false, false, true};
    const Eigen::Vector3d len = l.box.length();
    std::size_t n_free = 0;
    for (Eigen::Index i = 0; i < l.grains.cols(); ++i) {
        const double x = l.grains.x(0, i), y = l.grains.x(1, i);
        const bool wall = x < 0.6 * d || y < 0.6 * d || x > len.x() - 1.2 * d || y > len.y() - 1.2 * d;
        l.grains.role[static_cast<std::size_t>(i)] = wall ? Role::fixed : Role::free;
        n_free += wall ? 0 : 1;
    }
    const auto a = analyze_frame(l.grains, l.box, options());
    CHECK(a.n_free == n_free);
    CHECK(a.n_grains == l.grains.size());
    SHEARCELL_CHECK_CLOSE(a.phi_local, std::vector<double>(n_free, std::numbers::pi / (3.0 * std::sqrt(2.0))), 1e-10);
}

TEST_CASE("Bad frames give errors that name the grain", "[analysis]") {
    auto l = test::fcc(d, 3);
    l.box.periodic = {true, false, true};
    const auto o = options();
    {
        auto g = l.grains;
        g.x(1, 5) = l.box.hi.y() + 0.5 * d;  // outside along the open axis
        const std::string msg = test::input_error([&] { (void)analyze_frame(g, l.box, o); });
        CHECK_THAT(msg, Catch::Contains("grain id 5") && Catch::Contains("outside the box along y"));
    }
    {
        auto g = l.grains;
        g.x(0, 5) = l.box.hi.x() + 0.5 * d;  // periodic axis: wrapped, not an error
        CHECK_NOTHROW(analyze_frame(g, l.box, o));
    }
    {
        auto g = l.grains;
        g.x.col(7) = g.x.col(3);
        const std::string msg = test::input_error([&] { (void)analyze_frame(g, l.box, o); });
        CHECK_THAT(msg, Catch::Contains("id 7") && Catch::Contains("id 3") && Catch::Contains("coincide"));
    }
    {
        auto g = l.grains;
        for (auto& r : g.role) r = Role::fixed;
        CHECK_THAT(test::input_error([&] { (void)analyze_frame(g, l.box, o); }), Catch::Contains("no free grain"));
    }
    {
        auto g = l.grains;
        g.x(2, 1) = std::numeric_limits<double>::quiet_NaN();
        CHECK_THAT(test::input_error([&] { (void)analyze_frame(g, l.box, o); }),
                   Catch::Contains("grain id 1 has a non-finite position"));
    }
    {
        AnalysisOptions bad = o;
        bad.diameter = 0.0;
        CHECK_THAT(test::input_error([&] { (void)analyze_frame(l.grains, l.box, bad); }),
                   Catch::Contains("diameter"));
        bad = o;
        bad.neighbors = {NeighborKind::cutoff, 10.0, 0};  // beyond half the periodic box
        CHECK_THAT(test::input_error([&] { (void)analyze_frame(l.grains, l.box, bad); }),
                   Catch::Contains("exceeds half the periodic box"));
        bad = o;
        bad.neighbors = {NeighborKind::nearest, 0.0, 3};
        CHECK_THAT(test::input_error([&] { (void)analyze_frame(l.grains, l.box, bad); }),
                   Catch::Contains("min_neighbors"));
    }
}

TEST_CASE("The cells and the per-grain analysis are the same to the bit for every thread count", "[analysis][threads]") {
    // More grains than one block of the threaded tessellation (256), for
    // each kind of box.
    const int before = default_threads();
    for (const auto periodic : {std::array<bool, 3>{true, true, true}, std::array<bool, 3>{false, false, true}}) {
        const Box box = box_of(Eigen::Vector3d(12.0 * d, 10.0 * d, 11.0 * d), periodic);
        const Grains g = random_points(1300, box, 5);
        std::vector<std::uint32_t> all(g.size());
        std::iota(all.begin(), all.end(), 0u);
        set_default_threads(1);
        const VoronoiCells one = voronoi_cells(g.x, g.id, box, all, d);
        const FrameAnalysis a1 = analyze_frame(g, box, options());
        for (const int t : {2, 3}) {
            set_default_threads(t);
            const VoronoiCells many = voronoi_cells(g.x, g.id, box, all, d);
            const FrameAnalysis at = analyze_frame(g, box, options());
            INFO("threads " << t);
            CHECK(same_bits(one.volume, many.volume));
            CHECK(same_bits(one.area, many.area));
            CHECK(one.neighbor == many.neighbor);
            CHECK(one.offset == many.offset);
            CHECK(one.faces == many.faces);
            REQUIRE(one.normal.size() == many.normal.size());
            CHECK(std::memcmp(one.normal.data(), many.normal.data(), one.normal.size() * sizeof(Eigen::Vector3d)) == 0);
            CHECK(same_bits(a1.phi_local, at.phi_local));
            CHECK(same_bits(a1.q6, at.q6));
            CHECK(a1.structure == at.structure);
            CHECK(a1.crystallite == at.crystallite);
        }
    }
    set_default_threads(before);
}

TEST_CASE("The grid's range and nearest searches agree with brute force", "[analysis]") {
    // Random points, some of them past the open sides (binned into the edge
    // cells), for radii from under a cell to several cells.
    for (const auto periodic : {std::array<bool, 3>{true, true, true}, std::array<bool, 3>{false, true, false}}) {
        // k-nearest reaches at most half a periodic length: 16 d on y keeps the
        // outliers' 14 nearest within it.
        const Box box = box_of(Eigen::Vector3d(9.0 * d, 16.0 * d, 10.0 * d), periodic);
        Grains g = random_points(1400, box, 23);
        if (!periodic[0])
            for (Eigen::Index i = 0; i < 12; ++i) {  // a cluster below the box on x and z, one above on x
                g.x(0, i) = -(1.5 + 0.01 * static_cast<double>(i)) * d;
                g.x(2, i) = (i < 6 ? -2.0 : 11.0) * d;
                g.x(0, 12 + i) = (9.5 + 0.02 * static_cast<double>(i)) * d;
            }
        const SpatialGrid grid(g.x, box, std::cbrt(box.volume() / static_cast<double>(g.size())));
        std::vector<Neighbor> found;
        std::size_t mismatches = 0, other_bits = 0;
        for (const double radius : {0.4 * d, 1.0 * d, 1.7 * d, 3.1 * d}) {
            for (std::size_t i = 0; i < g.size(); ++i) {
                grid.within(i, radius, found);
                std::vector<std::uint32_t> got;
                for (const auto& nb : found) {
                    got.push_back(nb.index);
                    // The separation has Box::min_image's bits, and r2 its squared norm's.
                    const Eigen::Vector3d dr = box.min_image(Eigen::Vector3d(
                        g.x.col(static_cast<Eigen::Index>(nb.index)) - g.x.col(static_cast<Eigen::Index>(i))));
                    const double r2 = dr.squaredNorm();
                    other_bits += std::memcmp(dr.data(), nb.dr.data(), sizeof(dr)) == 0 &&
                                          std::memcmp(&r2, &nb.r2, sizeof(r2)) == 0
                                      ? 0
                                      : 1;
                }
                std::sort(got.begin(), got.end());
                std::vector<std::uint32_t> want;
                for (std::size_t j = 0; j < g.size(); ++j) {
                    const Eigen::Vector3d dr = box.min_image(Eigen::Vector3d(g.x.col(static_cast<Eigen::Index>(j)) -
                                                                            g.x.col(static_cast<Eigen::Index>(i))));
                    if (j != i && dr.squaredNorm() <= radius * radius) want.push_back(static_cast<std::uint32_t>(j));
                }
                mismatches += got == want ? 0 : 1;
            }
        }
        CHECK(mismatches == 0);
        CHECK(other_bits == 0);
        for (const std::size_t k : {1, 12, 14}) {
            std::size_t wrong = 0;
            for (std::size_t i = 0; i < g.size(); ++i) {
                grid.nearest(i, k, found);
                std::vector<std::pair<double, std::uint32_t>> all;
                for (std::size_t j = 0; j < g.size(); ++j)
                    if (j != i)
                        all.emplace_back(box.min_image(Eigen::Vector3d(g.x.col(static_cast<Eigen::Index>(j)) -
                                                                      g.x.col(static_cast<Eigen::Index>(i))))
                                             .squaredNorm(),
                                         static_cast<std::uint32_t>(j));
                std::sort(all.begin(), all.end());
                for (std::size_t q = 0; q < k; ++q) wrong += found[q].index == all[q].second ? 0 : 1;
            }
            INFO("k = " << k);
            CHECK(wrong == 0);
        }
    }
}
