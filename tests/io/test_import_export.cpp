// Extended XYZ and LAMMPS data: bit-exact round trips, hand-written files in
// every accepted variant, the error messages a user sees, and the role mapping
// of `import`.
#include "shearcell/core/error.hpp"
#include "shearcell/io/import.hpp"
#include "shearcell/io/lammps_data.hpp"
#include "shearcell/io/text_file.hpp"
#include "shearcell/io/xyz.hpp"
#include "support/messages.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>

using namespace shearcell;
using Catch::Matchers::Contains;
using Catch::Matchers::EndsWith;
namespace fs = std::filesystem;

namespace {

using shearcell::test::input_error;

void write_text(const fs::path& file, const std::string& text) {
    std::ofstream(file, std::ios::binary) << text;
}

std::string read_text(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}


bool same_bits(const Eigen::Matrix3Xd& p, const Eigen::Matrix3Xd& q) {
    if (p.cols() != q.cols()) return false;
    for (Eigen::Index i = 0; i < p.size(); ++i)
        if (std::bit_cast<std::uint64_t>(p.data()[i]) != std::bit_cast<std::uint64_t>(q.data()[i])) return false;
    return true;
}

// Random grains inside `box`, stored in shuffled order so that id order differs
// from storage order (the writers must sort).
Grains random_grains(std::size_t n, const Box& box, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::normal_distribution<double> normal(0.0, 0.3);
    std::uniform_int_distribution<int> pick_role(0, 2), pick_type(1, 4), pick_image(-3, 3);
    Grains g;
    g.resize(n);
    for (Eigen::Index k = 0; k < g.cols(); ++k) {
        for (int a = 0; a < 3; ++a) {
            g.x(a, k) = std::min(box.lo[a] + unit(rng) * (box.hi[a] - box.lo[a]), std::nextafter(box.hi[a], box.lo[a]));
            g.v(a, k) = normal(rng) * std::pow(10.0, pick_image(rng));
            g.image(a, k) = box.periodic[static_cast<std::size_t>(a)] ? pick_image(rng) : 0;
        }
        g.role[static_cast<std::size_t>(k)] = static_cast<Role>(pick_role(rng));
        g.type[static_cast<std::size_t>(k)] = pick_type(rng);
    }
    std::vector<std::size_t> order(n);
    for (std::size_t k = 0; k < n; ++k) order[k] = k;
    std::shuffle(order.begin(), order.end(), rng);
    g.permute(order);
    return g;
}

Grains in_id_order(Grains g) {
    g.permute(g.id_order());
    return g;
}

// Seed 0 gives a box where lo + (hi - lo) != hi in doubles on every axis, so
// Origin and Lattice cannot carry hi exactly.
Box odd_box(std::uint64_t seed) {
    Box box;
    box.periodic = {true, false, true};
    if (seed == 0) {
        box.lo = {0.0052, -0.0093, 0.0091};
        box.hi = {0.0452, 0.0356, 0.0492};
        return box;
    }
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int a = 0; a < 3; ++a) {
        box.lo[a] = 0.01 * u(rng);
        box.hi[a] = box.lo[a] + 0.05 + 0.01 * u(rng);
    }
    return box;
}

}  // namespace

TEST_CASE("xyz: write then read is bit-exact in id order, the box at the origin", "[io][xyz]") {
    // ASE has no box origin, so the file's box is [0, L] and its positions are
    // x - lo: what is read back is exactly that, with the roles and the radius.
    const fs::path dir = test::scratch_dir("xyz_round_trip");
    for (std::uint64_t seed = 0; seed <= 3; ++seed) {
        const Box box = odd_box(seed);
        Grains g = random_grains(64, box, seed + 1);
        g.image.setZero();  // XYZ carries wrapped positions only
        for (std::size_t k = 0; k < g.size(); ++k) g.role[k] = static_cast<Role>(k % 3);
        const double time = 12.345678901234567 * static_cast<double>(seed + 1);
        const fs::path file = dir / "frame.xyz";
        write_xyz(file, g, box, time, 3e-3);
        CHECK_FALSE(fs::exists(dir / "frame.xyz.tmp"));

        const Snapshot s = read_xyz(file);
        Grains want = in_id_order(g);
        want.x.colwise() -= box.lo;
        REQUIRE(s.grains.size() == want.size());
        CHECK(s.box.lo == Eigen::Vector3d::Zero());
        CHECK(s.box.hi == Eigen::Vector3d(box.hi - box.lo));
        CHECK(s.box.periodic == box.periodic);
        CHECK(s.time == time);
        CHECK(s.has_velocities);
        CHECK(s.has_roles);
        CHECK(same_bits(s.grains.x, want.x));
        CHECK(same_bits(s.grains.v, want.v));
        CHECK(s.grains.image.isZero());
        CHECK(s.grains.id == want.id);
        CHECK(s.grains.type == want.type);
        CHECK(s.grains.role == want.role);
        for (std::size_t k = 0; k < want.size(); ++k) CHECK(s.type_label[k] == xyz_species(want.role[k]));
    }
    const std::vector<std::string> lines = textio::read_lines(dir / "frame.xyz");
    CHECK_THAT(lines[1], Contains("Properties=species:S:1:pos:R:3:velo:R:3:role:S:1:type:I:1:id:I:1:radius:R:1"));
    CHECK_THAT(lines[2], EndsWith(" 0.0015"));
}

TEST_CASE("lammps: write then read is bit-exact in id order, roles as types, the boundary stated", "[io][lammps]") {
    const fs::path dir = test::scratch_dir("lammps_round_trip");
    const Material mat;
    for (std::uint64_t seed = 0; seed <= 3; ++seed) {
        const Box box = odd_box(seed == 0 ? 0 : seed + 10);
        Grains g = random_grains(64, box, seed + 1);
        for (std::size_t k = 0; k < g.size(); ++k) g.role[k] = static_cast<Role>((k + seed) % 3);
        const fs::path file = dir / "frame.data";
        write_lammps_data(file, g, box, mat);
        CHECK_FALSE(fs::exists(dir / "frame.data.tmp"));
        CHECK_THAT(textio::read_lines(file)[0], Contains(lammps_boundary(box)));

        // The title's boundary wins over the caller's (here: everything periodic).
        const Snapshot s = read_lammps_data(file, {true, true, true});
        Grains want = in_id_order(g);
        for (std::size_t k = 0; k < want.size(); ++k) {
            want.type[k] = static_cast<int>(want.role[k]) + 1;
            for (Eigen::Index a = 0; a < 3; ++a)
                if (!box.periodic[static_cast<std::size_t>(a)]) want.image(a, static_cast<Eigen::Index>(k)) = 0;
        }
        CHECK(s.has_roles);
        CHECK(s.grains.role == want.role);
        REQUIRE(s.grains.size() == want.size());
        CHECK(s.box.lo == box.lo);
        CHECK(s.box.hi == box.hi);
        CHECK(s.box.periodic == box.periodic);
        CHECK(s.has_velocities);
        CHECK(same_bits(s.grains.x, want.x));
        CHECK(same_bits(s.grains.v, want.v));
        CHECK(s.grains.image == want.image);
        CHECK(s.grains.id == want.id);
        CHECK(s.grains.type == want.type);
        for (std::size_t k = 0; k < want.size(); ++k) CHECK(s.type_label[k] == std::to_string(want.type[k]));
    }
}

TEST_CASE("lammps: written as atom_style sphere with the material's diameter and density", "[io][lammps]") {
    const fs::path file = fs::path(test::scratch_dir("lammps_sphere")) / "one.data";
    Grains g;
    g.resize(1);
    g.x.col(0) << 0.5, 0.5, 0.5;
    Material mat;
    mat.mass = 2e-5;
    mat.diameter = 3e-3;
    write_lammps_data(file, g, Box{}, mat);
    const std::string text = read_text(file);
    REQUIRE_THAT(text, Contains("Atoms # sphere"));
    std::istringstream atoms(text.substr(text.find("Atoms # sphere") + 15));
    std::int64_t tag = 0;
    int type = 0;
    double d = 0, rho = 0;
    atoms >> tag >> type >> d >> rho;
    CHECK(tag == 1);
    CHECK(type == 1);
    CHECK(d == mat.diameter);
    // 2e-5 kg in a sphere of 3 mm: rho = 6 m / (pi d^3) = 1414.7106052612918 kg/m^3
    SHEARCELL_CHECK_CLOSE(rho, 1414.7106052612918, 1e-14);
}

TEST_CASE("xyz: hand-written file with species, velocities, origin and wrapping", "[io][xyz]") {
    const fs::path file = fs::path(test::scratch_dir("xyz_hand")) / "hand.xyz";
    write_text(file,
               "3\n"
               "Lattice=\"2 0 0 0 3 0 0 0 4\" Origin=\"-1 0 0\" pbc=\"T T F\" Time=1.5 "
               "Properties=species:S:1:pos:R:3:velo:R:3\n"
               "A 0.5 1 2 0.1 0.2 0.3\n"
               "B 1.5 -0.5 3 0 0 0\n"
               "A -0.5 2 4 1 2 3\r\n");
    const Snapshot s = read_xyz(file);
    REQUIRE(s.grains.size() == 3);
    CHECK(s.box.lo == Eigen::Vector3d(-1, 0, 0));
    CHECK(s.box.hi == Eigen::Vector3d(1, 3, 4));
    CHECK(s.box.periodic == std::array<bool, 3>{true, true, false});
    CHECK(s.time == 1.5);
    CHECK(s.has_velocities);
    CHECK(s.type_label == std::vector<std::string>{"A", "B", "A"});
    CHECK(s.grains.type == std::vector<int>{1, 2, 1});
    CHECK(s.grains.id == std::vector<std::int64_t>{0, 1, 2});
    CHECK(s.grains.v.col(2) == Eigen::Vector3d(1, 2, 3));
    // Grain 1 lay one box length beyond hi in x and below lo in y: wrapped, and the
    // image counts keep its unwrapped position.
    CHECK(s.grains.x.col(1) == Eigen::Vector3d(-0.5, 2.5, 3));
    CHECK(s.grains.image.col(1) == Eigen::Vector3i(1, -1, 0));
    // On the closed non-periodic axis a grain exactly at hi is inside.
    CHECK(s.grains.x(2, 2) == 4.0);
}

TEST_CASE("xyz: species only, default Properties and case-insensitive keys", "[io][xyz]") {
    const fs::path dir = test::scratch_dir("xyz_species");
    write_text(dir / "s.xyz",
               "2\nlattice=\"1 0 0 0 1 0 0 0 1\" PBC=\"1 1 0\"\nFe 0.1 0.2 0.3\nC 0.4 0.5 0.6\n\n");
    const Snapshot s = read_xyz(dir / "s.xyz");
    CHECK_FALSE(s.has_velocities);
    CHECK(s.grains.v.isZero());
    CHECK(s.box.lo.isZero());
    CHECK(s.box.periodic == std::array<bool, 3>{true, true, false});
    CHECK(s.type_label == std::vector<std::string>{"Fe", "C"});
    CHECK(s.grains.type == std::vector<int>{1, 2});
}

TEST_CASE("xyz: type and id columns, unknown columns skipped", "[io][xyz]") {
    const fs::path dir = test::scratch_dir("xyz_type_id");
    write_text(dir / "t.xyz",
               "2\nLattice=\"1 0 0 0 1 0 0 0 1\" Properties=pos:R:3:mass:R:1:type:I:1:id:I:1\n"
               "0.1 0.2 0.3 9.9 3 10\n0.4 0.5 0.6 9.9 1 4\n");
    const Snapshot s = read_xyz(dir / "t.xyz");
    CHECK(s.type_label == std::vector<std::string>{"3", "1"});
    CHECK(s.grains.type == std::vector<int>{3, 1});
    CHECK(s.grains.id == std::vector<std::int64_t>{10, 4});

    write_text(dir / "dup.xyz",
               "2\nLattice=\"1 0 0 0 1 0 0 0 1\" Properties=pos:R:3:id:I:1\n0.1 0.2 0.3 7\n0.4 0.5 0.6 7\n");
    CHECK_THAT(input_error([&] { (void)read_xyz(dir / "dup.xyz"); }),
               Contains("dup.xyz:4") && Contains("id 7 already used on line 3"));
}

TEST_CASE("xyz: malformed files name the file and the line", "[io][xyz]") {
    const fs::path dir = test::scratch_dir("xyz_errors");
    const auto error_for = [&](const std::string& name, const std::string& text) {
        write_text(dir / name, text);
        return input_error([&] { (void)read_xyz(dir / name); });
    };
    CHECK_THAT(error_for("nolattice.xyz", "1\nProperties=species:S:1:pos:R:3\nA 0 0 0\n"),
               Contains("nolattice.xyz:2") && Contains("Lattice"));
    CHECK_THAT(error_for("skew.xyz", "1\nLattice=\"1 0.5 0 0 1 0 0 0 1\"\nA 0 0 0\n"),
               Contains("skew.xyz:2") && Contains("orthogonal"));
    CHECK_THAT(error_for("cols.xyz", "2\nLattice=\"1 0 0 0 1 0 0 0 1\"\nA 0 0 0\nA 0 0\n"),
               Contains("cols.xyz:4") && Contains("expected 4 columns") && Contains("found 3"));
    CHECK_THAT(error_for("short.xyz", "3\nLattice=\"1 0 0 0 1 0 0 0 1\"\nA 0 0 0\n"),
               Contains("short.xyz") && Contains("1 of 3 grain lines"));
    CHECK_THAT(error_for("nan.xyz", "1\nLattice=\"1 0 0 0 1 0 0 0 1\"\nA 0 nan 0\n"),
               Contains("nan.xyz:3") && Contains("y is not finite"));
    CHECK_THAT(error_for("word.xyz", "1\nLattice=\"1 0 0 0 1 0 0 0 1\"\nA 0 0 zero\n"),
               Contains("word.xyz:3") && Contains("'zero'"));
    CHECK_THAT(error_for("outside.xyz", "2\nLattice=\"1 0 0 0 1 0 0 0 1\" pbc=\"T F T\"\nA 0 0 0\nA 0 1.5 0\n"),
               Contains("outside.xyz:4") && Contains("outside the box") && Contains("non-periodic y"));
    CHECK_THAT(error_for("nopos.xyz", "1\nLattice=\"1 0 0 0 1 0 0 0 1\" Properties=species:S:1\nA\n"),
               Contains("nopos.xyz:2") && Contains("pos:R:3"));
    CHECK_THAT(error_for("vel.xyz", "1\nLattice=\"1 0 0 0 1 0 0 0 1\" Properties=pos:R:3:vel:R:2\n0 0 0 1 1\n"),
               Contains("vel.xyz:2") && Contains("'vel' must be vel:R:3, found vel:R:2"));
    CHECK_THAT(error_for("frames.xyz", "1\nLattice=\"1 0 0 0 1 0 0 0 1\"\nA 0 0 0\n1\nx\nA 0 0 0\n"),
               Contains("frames.xyz:4") && Contains("single-frame"));
    CHECK_THAT(input_error([&] { (void)read_xyz(dir / "missing.xyz"); }), Contains("missing.xyz"));
}

TEST_CASE("lammps: atomic style, atoms out of order, image flags, no velocities", "[io][lammps]") {
    const fs::path file = fs::path(test::scratch_dir("lammps_atomic")) / "atomic.data";
    write_text(file,
               "LAMMPS data file by hand\n\n"
               "3 atoms   # three grains\n2 atom types\n"
               "0 10 xlo xhi\n0 10 ylo yhi\n-5 5 zlo zhi\n\n"
               "Masses\n\n1 1.0\n2 2.0\n\n"
               "Atoms # atomic\n\n"
               "3 2 1.0 2.0 3.0 0 0 1\n"
               "1 1 4.0 5.0 -4.0 1 -1 0  # a trailing comment\n"
               "2 1 7.0 8.0 0.0 0 0 0\n");
    const Snapshot s = read_lammps_data(file, {true, true, false});
    REQUIRE(s.grains.size() == 3);
    CHECK_FALSE(s.has_velocities);
    CHECK(s.box.lo == Eigen::Vector3d(0, 0, -5));
    CHECK(s.box.hi == Eigen::Vector3d(10, 10, 5));
    CHECK(s.box.periodic == std::array<bool, 3>{true, true, false});
    CHECK(s.grains.id == std::vector<std::int64_t>{0, 1, 2});
    CHECK(s.grains.type == std::vector<int>{1, 1, 2});
    CHECK(s.type_label == std::vector<std::string>{"1", "1", "2"});
    CHECK(s.grains.x.col(0) == Eigen::Vector3d(4, 5, -4));
    CHECK(s.grains.x.col(2) == Eigen::Vector3d(1, 2, 3));
    CHECK(s.grains.image.col(0) == Eigen::Vector3i(1, -1, 0));
    CHECK(s.grains.image.col(2) == Eigen::Vector3i(0, 0, 0));  // z is not periodic: flag dropped
}

TEST_CASE("lammps: sphere style told by column count, sparse IDs, velocities in any order", "[io][lammps]") {
    const fs::path file = fs::path(test::scratch_dir("lammps_sphere_cols")) / "in.lmp";
    write_text(file,
               "title\n3 atoms\n1 atom types\n-1 1 xlo xhi\n-1 1 ylo yhi\n-1 1 zlo zhi\n\n"
               "Atoms\n\n"
               "10 1 0.003 1000 0.1 0.2 0.3\n"
               "20 1 0.003 1000 1.5 0.5 0.6\n"
               "5 1 0.003 1000 -0.1 -0.2 -0.3\n\n"
               "Velocities\n\n"
               "20 1 2 3\n5 4 5 6 0 0 0\n10 7 8 9\n");
    const Snapshot s = read_lammps_data(file, {true, true, true});
    REQUIRE(s.grains.size() == 3);
    CHECK(s.has_velocities);
    CHECK(s.grains.id == std::vector<std::int64_t>{0, 1, 2});  // ranks of atom-IDs 5, 10, 20
    CHECK(s.grains.x.col(0) == Eigen::Vector3d(-0.1, -0.2, -0.3));
    CHECK(s.grains.v.col(0) == Eigen::Vector3d(4, 5, 6));
    CHECK(s.grains.v.col(1) == Eigen::Vector3d(7, 8, 9));
    CHECK(s.grains.v.col(2) == Eigen::Vector3d(1, 2, 3));
    CHECK(s.grains.x(0, 2) == -0.5);  // 1.5 wrapped into [-1, 1)
    CHECK(s.grains.image.col(2) == Eigen::Vector3i(1, 0, 0));
}

TEST_CASE("lammps: sphere style from the comment, with image flags", "[io][lammps]") {
    const fs::path file = fs::path(test::scratch_dir("lammps_sphere_comment")) / "in.data";
    write_text(file,
               "title\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n"
               "Atoms # sphere\n\n1 1 0.003 1000 0.25 0.5 0.75 2 -3 4\n");
    const Snapshot s = read_lammps_data(file, {true, true, true});
    CHECK(s.grains.x.col(0) == Eigen::Vector3d(0.25, 0.5, 0.75));
    CHECK(s.grains.image.col(0) == Eigen::Vector3i(2, -3, 4));
}

TEST_CASE("lammps: malformed files name the file and the line", "[io][lammps]") {
    const fs::path dir = test::scratch_dir("lammps_errors");
    const std::string head = "title\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n";  // lines 1-6
    const auto error_for = [&](const std::string& name, const std::string& text) {
        write_text(dir / name, text);
        return input_error([&] { (void)read_lammps_data(dir / name, {true, true, true}); });
    };
    CHECK_THAT(error_for("tri.data", "title\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n0.1 0 0 xy xz yz\n"),
               Contains("tri.data:6") && Contains("triclinic"));
    CHECK_THAT(error_for("cols.data", head + "Atoms # atomic\n\n1 1 0 0 0\n2 1 0 0 0 0\n"),
               Contains("cols.data:10") && Contains("expected 5 or 8 columns"));
    CHECK_THAT(error_for("style.data", head + "Atoms\n\n1 1 0 0 0 0\n2 1 0 0 0 0\n"),
               Contains("style.data:9") && Contains("cannot tell the atom style from 6 columns"));
    CHECK_THAT(error_for("full.data", head + "Atoms # full\n\n1 1 1 0 0 0 0\n2 1 1 0 0 0 0\n"),
               Contains("full.data:7") && Contains("'full' is not supported"));
    CHECK_THAT(error_for("bonds.data", head + "Atoms # atomic\n\n1 1 0 0 0\n2 1 0 0 0\n\nBonds\n\n1 1 1 2\n"),
               Contains("bonds.data:12") && Contains("section 'Bonds' is not supported"));
    CHECK_THAT(error_for("nbonds.data", "title\n2 atoms\n1 bonds\n"), Contains("nbonds.data:3") && Contains("1 bonds"));
    CHECK_THAT(error_for("count.data", head + "Atoms # atomic\n\n1 1 0 0 0\n"),
               Contains("count.data:7") && Contains("has 1 lines; the header says 2 atoms"));
    CHECK_THAT(error_for("dup.data", head + "Atoms # atomic\n\n1 1 0 0 0\n1 1 0.5 0 0\n"),
               Contains("dup.data:10") && Contains("atom-ID 1 appears twice (lines 9 and 10)"));
    CHECK_THAT(error_for("vel.data", head + "Atoms # atomic\n\n1 1 0 0 0\n2 1 0 0 0\n\nVelocities\n\n1 0 0 0\n3 0 0 0\n"),
               Contains("vel.data:15") && Contains("atom-ID 3"));
    CHECK_THAT(error_for("nobox.data", "title\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n"),
               Contains("nobox.data") && Contains("'zlo zhi'"));
    write_text(dir / "outside.data", head + "Atoms # atomic\n\n1 1 0 0 0\n2 1 0 0 1.25\n");
    CHECK_THAT(input_error([&] { (void)read_lammps_data(dir / "outside.data", {true, true, false}); }),
               Contains("outside.data:10") && Contains("non-periodic z"));
    CHECK_THAT(input_error([&] { (void)read_lammps_data(dir / "missing.data", {true, true, true}); }),
               Contains("missing.data"));
}

TEST_CASE("writers refuse non-finite values and leave no file behind", "[io][xyz][lammps]") {
    const fs::path dir = test::scratch_dir("nonfinite");
    const Box box;
    Grains g = random_grains(8, box, 5);
    const std::size_t bad = 3;
    g.v(1, static_cast<Eigen::Index>(bad)) = NAN;
    const std::string id = std::to_string(g.id[bad]);

    CHECK_THAT(input_error([&] { write_xyz(dir / "bad.xyz", g, box); }),
               Contains("bad.xyz") && Contains("grain id " + id) && Contains("velocity"));
    CHECK_THAT(input_error([&] { write_lammps_data(dir / "bad.data", g, box, Material{}); }),
               Contains("bad.data") && Contains("grain id " + id) && Contains("velocity"));
    CHECK(fs::is_empty(dir));

    // An existing file is kept as it was when the new write fails.
    write_text(dir / "kept.xyz", "old\n");
    g.v(1, static_cast<Eigen::Index>(bad)) = 0.0;
    g.x(2, 0) = INFINITY;
    CHECK_THAT(input_error([&] { write_xyz(dir / "kept.xyz", g, box); }), Contains("position"));
    CHECK(read_text(dir / "kept.xyz") == "old\n");
    CHECK_FALSE(fs::exists(dir / "kept.xyz.tmp"));
}

TEST_CASE("import: roles from type_roles, paths relative to the config", "[io][import]") {
    const fs::path dir = test::scratch_dir("import_roles");
    fs::create_directories(dir / "in");
    write_text(dir / "in" / "cell.data",
               "title\n4 atoms\n3 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n"
               "Atoms # atomic\n\n1 1 0.1 0.1 0.1\n2 2 0.2 0.2 0.2\n3 3 0.3 0.3 0.3\n4 1 0.4 0.4 0.4\n");
    ImportSceneConfig cfg;
    cfg.file = "in/cell.data";
    cfg.periodic = {true, false, true};
    cfg.type_roles = {{"2", Role::fixed}, {"3", Role::driven}};
    const Snapshot s = import_configuration(cfg, dir);
    CHECK(s.grains.role == std::vector<Role>{Role::free, Role::fixed, Role::driven, Role::free});
    CHECK(s.box.periodic == cfg.periodic);

    SECTION("a label that matches no grain is reported with the labels present") {
        cfg.type_roles = {{"7", Role::fixed}};
        CHECK_THAT(input_error([&] { (void)import_configuration(cfg, dir); }),
                   Contains("scene.import.type_roles") && Contains("'7'") && Contains("cell.data") &&
                       Contains("'1', '2', '3'"));
    }
    SECTION("no free grain left is an error") {
        cfg.type_roles = {{"1", Role::fixed}, {"2", Role::fixed}, {"3", Role::fixed}};
        CHECK_THAT(input_error([&] { (void)import_configuration(cfg, dir); }),
                   Contains("cell.data") && Contains("free"));
    }
}

TEST_CASE("import: xyz species or type numbers select roles, format by extension or config", "[io][import]") {
    const fs::path dir = test::scratch_dir("import_xyz");
    const std::string text =
        "3\nLattice=\"1 0 0 0 1 0 0 0 1\" pbc=\"T T F\"\n"
        "grain 0.1 0.1 0.1\nwall 0.2 0.2 0.0\ngrain 0.3 0.3 0.3\n";
    write_text(dir / "a.extxyz", text);
    write_text(dir / "a.txt", text);
    ImportSceneConfig cfg;
    cfg.file = dir / "a.extxyz";  // absolute: base_dir is not used
    cfg.type_roles = {{"wall", Role::fixed}};
    Snapshot s = import_configuration(cfg, "/nonexistent");
    CHECK(s.grains.role == std::vector<Role>{Role::free, Role::fixed, Role::free});
    CHECK(s.box.periodic == std::array<bool, 3>{true, true, false});  // from the file, not cfg.periodic

    cfg.type_roles = {{"2", Role::driven}};  // "wall" is type 2, first seen second
    s = import_configuration(cfg, "/nonexistent");
    CHECK(s.grains.role == std::vector<Role>{Role::free, Role::driven, Role::free});

    cfg.type_roles = {{"wall", Role::fixed}, {"2", Role::driven}};
    CHECK_THAT(input_error([&] { (void)import_configuration(cfg, "/"); }), Contains("give it one role"));

    cfg.type_roles = {{"Wall", Role::fixed}};
    CHECK_THAT(input_error([&] { (void)import_configuration(cfg, "/"); }),
               Contains("'Wall'") && Contains("typo") && Contains("'wall'"));

    cfg.type_roles.clear();
    cfg.file = dir / "a.txt";
    CHECK_THAT(input_error([&] { (void)import_configuration(cfg, "/"); }),
               Contains("a.txt") && Contains("scene.import.format"));
    cfg.format = FileFormat::xyz;
    CHECK(import_configuration(cfg, "/").grains.size() == 3);

    cfg.file = "missing.xyz";
    CHECK_THAT(input_error([&] { (void)import_configuration(cfg, dir); }), Contains("missing.xyz"));
}
