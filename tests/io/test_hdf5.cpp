// The HDF5 layer (io/hdf5_file) and the run file (io/run_output): every kind
// of dataset and attribute round-trips bit-for-bit, refusals leave files
// untouched, and bad files fail with the file name.
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/run_output.hpp"
#include "io/run_output_fixtures.hpp"
#include "support/messages.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using shearcell::InputError;
using shearcell::h5::File;

namespace {

using shearcell::test::scrambled_grains;
using shearcell::test::small_info;

using shearcell::test::input_error;


template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void write_bytes(const fs::path& p, const std::string& bytes) {
    std::ofstream out(p, std::ios::binary);
    out << bytes;
}


}  // namespace

TEST_CASE("h5 layer: attributes, strings, arrays and columns round-trip", "[io][hdf5]") {
    const fs::path path = fs::path(shearcell::test::scratch_dir("h5_roundtrip")) / "t.h5";
    const std::string text = "line 1\nünïcødé ✓\n\ttab";
    const std::vector<double> xyz{1.0, -0.0, 1e-310, 4.0, 5.5, std::numeric_limits<double>::max()};
    const std::vector<std::int64_t> ints{std::numeric_limits<std::int64_t>::min(), -1, 0, 1, 2,
                                         std::numeric_limits<std::int64_t>::max()};
    const std::vector<std::uint8_t> bytes{0, 1, 2, 255};
    std::vector<double> long_column(2500);
    for (std::size_t k = 0; k < long_column.size(); ++k) long_column[k] = 0.1 * static_cast<double>(k);
    {
        File f(path, File::Mode::create_truncate);
        const auto root = f.root();
        root.set_attr("s", "first");
        root.set_attr("s", text);  // replaces
        root.set_attr("d", 0.1);
        root.set_attr("i", std::int64_t{-42});
        root.set_attr("small", 7);
        root.set_attr("dv", std::vector<double>{0.5, -0.25, 1e300});
        root.set_attr("uv", std::vector<std::uint8_t>{1, 0, 1});
        const auto g = root.create_group("a/b");  // intermediate group created
        CHECK(g.path() == "/a/b");
        g.write_string("text", text);
        g.write("xyz", xyz, 2, 3);
        g.write("flat", xyz, 6, 1);
        g.write("ints", ints, 3, 2);
        g.write("bytes", bytes);
        g.write("empty", std::vector<double>{}, 0, 3);
        g.set_attr_of("xyz", "unit", "m");
        g.create_column("col", 1024);
        g.append("col", {long_column.begin(), long_column.begin() + 1000});
        g.append("col", {});
        g.append("col", {long_column.begin() + 1000, long_column.end()});  // crosses two chunk boundaries
        CHECK(input_error([&] { g.write("bad", xyz, 4, 2); }).find("/a/b/bad") != std::string::npos);
        f.flush();
    }
    File f(path, File::Mode::read_only);
    const auto root = f.root();
    CHECK(root.attr_string("s") == text);
    CHECK(root.attr_double("d") == 0.1);
    CHECK(root.attr_int("i") == -42);
    CHECK(root.attr_int("small") == 7);
    CHECK(same_bits(root.attr_doubles("dv"), {0.5, -0.25, 1e300}));
    CHECK(root.attr_ints("uv") == std::vector<std::int64_t>{1, 0, 1});
    CHECK(root.exists("a/b/xyz"));
    CHECK_FALSE(root.exists("a/zz/xyz"));  // missing intermediate: false, not an error
    CHECK_FALSE(root.exists("nope"));
    const auto g = root.open_group("a/b");
    CHECK(g.read_string("text") == text);
    CHECK(g.shape("xyz") == std::vector<std::size_t>{2, 3});
    CHECK(g.shape("flat") == std::vector<std::size_t>{6});
    CHECK(same_bits(g.read_doubles("xyz"), xyz));
    CHECK(same_bits(g.read_doubles("flat"), xyz));
    CHECK(g.shape("ints") == std::vector<std::size_t>{3, 2});
    CHECK(g.read_ints("ints") == ints);
    CHECK(g.read_ints("bytes") == std::vector<std::int64_t>{0, 1, 2, 255});
    CHECK(g.shape("empty") == std::vector<std::size_t>{0, 3});
    CHECK(g.read_doubles("empty").empty());
    CHECK(g.attr_string_of("xyz", "unit") == "m");
    CHECK(g.shape("col") == std::vector<std::size_t>{2500});
    CHECK(same_bits(g.read_doubles("col"), long_column));

    // Errors name the file and the object, and carry HDF5's reason.
    const std::string missing = input_error([&] { (void)g.read_doubles("missing"); });
    CHECK(missing.find(path.string()) != std::string::npos);
    CHECK(missing.find("/a/b/missing") != std::string::npos);
    CHECK(missing.find("HDF5:") != std::string::npos);
    CHECK(input_error([&] { (void)g.read_ints("xyz"); }).find("not an integer") != std::string::npos);
    CHECK(input_error([&] { (void)g.read_string("xyz"); }).find("not a string") != std::string::npos);
    CHECK(input_error([&] { (void)root.attr_double("dv"); }).find("/@dv") != std::string::npos);
    CHECK(input_error([&] { (void)root.attr_string("none"); }).find("@none") != std::string::npos);
    CHECK(input_error([&] { root.set_attr("x", 1.0); }).find(path.string()) != std::string::npos);  // read-only
}

TEST_CASE("h5 layer: unreadable files fail with the file name", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("h5_bad_files");
    const fs::path garbage = dir / "garbage.h5";
    write_bytes(garbage, std::string(4096, 'x'));
    const fs::path good = dir / "good.h5";
    {
        File f(good, File::Mode::create_truncate);
        f.root().write("data", std::vector<double>(10000, 1.5), 10000, 1);
    }
    const std::string all = shearcell::test::file_bytes(good);
    const fs::path truncated = dir / "truncated.h5";
    write_bytes(truncated, all.substr(0, all.size() / 2));
    const fs::path empty = dir / "empty.h5";
    write_bytes(empty, "");

    for (const fs::path& p : {garbage, truncated, empty}) {
        for (const auto mode : {File::Mode::read_only, File::Mode::read_write}) {
            const std::string msg = input_error([&] { File f(p, mode); });
            INFO(msg);
            CHECK(msg.find(p.string()) != std::string::npos);
            CHECK(msg.find("not a readable HDF5 file") != std::string::npos);
        }
    }
    const std::string msg = input_error([&] { File f(dir / "absent.h5", File::Mode::read_only); });
    CHECK(msg.find("absent.h5: no such file") != std::string::npos);
    CHECK(input_error([&] { File f(dir / "no/such/dir/x.h5", File::Mode::create_truncate); })
              .find("no/such/dir/x.h5") != std::string::npos);
}

TEST_CASE("RunOutput writes the documented layout, bit-identical and in id order", "[io][hdf5]") {
    const fs::path dir = fs::path(shearcell::test::scratch_dir("run_output_layout")) / "out";  // created by RunOutput
    const auto info = small_info();
    shearcell::Grains original;
    const shearcell::Grains grains = scrambled_grains(original);
    shearcell::Box box;
    box.lo = {-1.0, 0.0, 0.25};
    box.hi = {1.0, 2.0, 1.0 / 3.0};
    box.periodic = {false, true, true};

    std::vector<std::vector<double>> cols(3);
    {
        shearcell::RunOutput out(dir, info, false);
        CHECK(fs::exists(dir / "run.h5.tmp"));
        for (int r = 0; r < 150; ++r) {  // crosses the 64-row flush twice, leaves some pending
            const std::vector<double> row{1e-4 * r, std::sqrt(2.0) * r, -0.0 - r / 7.0};
            for (std::size_t k = 0; k < 3; ++k) cols[k].push_back(row[k]);
            out.append_row(row);
        }
        out.write_frame("initial", grains, box, 1234, 0.125);
        CHECK(out.finish("completed") == dir / "run.h5");
        CHECK_THROWS_AS(out.append_row({1, 2, 3}), std::logic_error);
    }
    CHECK_FALSE(fs::exists(dir / "run.h5.tmp"));

    File f(dir / "run.h5", File::Mode::read_only);
    const auto root = f.root();
    CHECK(root.attr_string("format") == "shearcell-run");
    CHECK(root.attr_int("format_version") == 1);
    CHECK_FALSE(root.attr_string("program_version").empty());
    const std::string created = root.attr_string("created");
    CHECK(created.size() == 20);
    CHECK(created.back() == 'Z');
    CHECK(root.attr_string("status") == "completed");
    CHECK(root.read_string("config") == info.resolved_config);

    const auto ts = root.open_group("timeseries");
    CHECK(ts.attr_string("columns") == "time,energy,pressure");
    for (std::size_t k = 0; k < 3; ++k) {
        INFO(info.columns[k]);
        CHECK(ts.attr_string_of(info.columns[k], "unit") == info.units[k]);
        CHECK(same_bits(ts.read_doubles(info.columns[k]), cols[k]));
    }

    const auto fr = root.open_group("frames/initial");
    CHECK(fr.attr_int("step") == 1234);
    CHECK(fr.attr_double("time") == 0.125);
    CHECK(same_bits(fr.attr_doubles("box_lo"), {-1.0, 0.0, 0.25}));
    CHECK(same_bits(fr.attr_doubles("box_hi"), {1.0, 2.0, 1.0 / 3.0}));
    CHECK(fr.attr_ints("periodic") == std::vector<std::int64_t>{0, 1, 1});
    CHECK(fr.read_ints("id") == std::vector<std::int64_t>{0, 1, 2, 3, 4});
    CHECK(fr.read_ints("role") == std::vector<std::int64_t>{0, 1, 2, 0, 1});
    CHECK(fr.attr_string_of("role", "legend") == "0 free, 1 fixed, 2 driven");
    CHECK(fr.read_ints("type") == std::vector<std::int64_t>{1, 2, 3, 1, 7});
    CHECK(fr.shape("position") == std::vector<std::size_t>{5, 3});
    CHECK(fr.shape("image") == std::vector<std::size_t>{5, 3});
    // Matrix3Xd is column-major with one column per grain: exactly N x 3 row-major.
    const std::vector<double> x0(original.x.data(), original.x.data() + 15);
    const std::vector<double> v0(original.v.data(), original.v.data() + 15);
    const std::vector<std::int64_t> i0(original.image.data(), original.image.data() + 15);
    CHECK(same_bits(fr.read_doubles("position"), x0));
    CHECK(same_bits(fr.read_doubles("velocity"), v0));
    CHECK(fr.read_ints("image") == i0);
}

TEST_CASE("RunOutput refuses to overwrite run.h5 without force", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("run_output_force");
    const std::string sentinel = "not touched\n";
    write_bytes(dir / "run.h5", sentinel);

    const std::string msg = input_error([&] { shearcell::RunOutput out(dir, small_info(), false); });
    CHECK(msg == (dir / "run.h5").string() + " exists; use --force to overwrite");
    CHECK(shearcell::test::file_bytes(dir / "run.h5") == sentinel);
    CHECK_FALSE(fs::exists(dir / "run.h5.tmp"));

    {
        shearcell::RunOutput out(dir, small_info(), true);
        out.append_row({1.0, 2.0, 3.0});
        CHECK(shearcell::test::file_bytes(dir / "run.h5") == sentinel);  // still the old file until finish
        out.finish("completed");
    }
    File f(dir / "run.h5", File::Mode::read_only);
    CHECK(f.root().open_group("timeseries").read_doubles("energy") == std::vector<double>{2.0});
}

TEST_CASE("RunOutput refuses non-finite values and malformed rows", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("run_output_nan");
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    shearcell::RunOutput out(dir, small_info(), false);
    out.append_row({0.0, 1.0, 2.0});

    CHECK(input_error([&] { out.append_row({0.0, nan, 2.0}); }).find("column 'energy' is nan (row 1)") !=
          std::string::npos);
    CHECK(input_error([&] { out.append_row({0.0, 1.0, -inf}); }).find("'pressure' is -inf") != std::string::npos);
    CHECK(input_error([&] { out.append_row({0.0, 1.0}); }).find("has 2 values, expected 3") != std::string::npos);

    shearcell::Grains original;
    shearcell::Grains grains = scrambled_grains(original);
    // Storage index 3 holds the grain with id 2.
    REQUIRE(grains.id[3] == 2);
    grains.v(1, 3) = nan;
    shearcell::Box box;
    const std::string msg = input_error([&] { out.write_frame("f1", grains, box, 7, 1.0); });
    CHECK(msg.find("grain id 2 has non-finite velocity") != std::string::npos);
    grains.v(1, 3) = 0.0;
    grains.x(0, 0) = inf;  // id 3
    CHECK(input_error([&] { out.write_frame("f1", grains, box, 7, 1.0); }).find("grain id 3 has non-finite position") !=
          std::string::npos);
    grains.x(0, 0) = 0.5;
    out.write_frame("f1", grains, box, 7, 1.0);
    CHECK(input_error([&] { out.write_frame("f1", grains, box, 8, 2.0); }).find("already written") != std::string::npos);
    CHECK(input_error([&] { out.write_frame("a/b", grains, box, 8, 2.0); }).find("bad frame name") != std::string::npos);
    out.finish("completed");

    File f(dir / "run.h5", File::Mode::read_only);
    CHECK(f.root().open_group("timeseries").read_doubles("energy") == std::vector<double>{1.0});
    CHECK(f.root().open_group("frames").exists("f1"));
}

TEST_CASE("RunOutput rejects bad column definitions before creating anything", "[io][hdf5]") {
    const fs::path dir = fs::path(shearcell::test::scratch_dir("run_output_columns")) / "out";
    auto info = small_info();
    info.units.pop_back();
    CHECK(input_error([&] { shearcell::RunOutput out(dir, info, false); }).find("3 time-series columns but 2 units") !=
          std::string::npos);
    info = small_info();
    info.columns[1] = "time";
    CHECK(input_error([&] { shearcell::RunOutput out(dir, info, false); }).find("'time' appears twice") !=
          std::string::npos);
    info.columns[1] = "a,b";
    CHECK(input_error([&] { shearcell::RunOutput out(dir, info, false); }).find("bad time-series column name") !=
          std::string::npos);
    CHECK_FALSE(fs::exists(dir));
}

TEST_CASE("RunOutput destroyed without finish leaves only run.h5.tmp", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("run_output_unwind");
    try {
        shearcell::RunOutput out(dir, small_info(), false);
        for (int r = 0; r < 10; ++r) out.append_row({1.0 * r, 2.0, 3.0});  // below the flush threshold
        throw std::runtime_error("engine failed");
    } catch (const std::runtime_error&) {
    }
    CHECK_FALSE(fs::exists(dir / "run.h5"));
    REQUIRE(fs::exists(dir / "run.h5.tmp"));
    File f(dir / "run.h5.tmp", File::Mode::read_only);
    CHECK(f.root().attr_string("status").rfind("interrupted", 0) == 0);
    CHECK(f.root().open_group("timeseries").shape("time") == std::vector<std::size_t>{10});
}

TEST_CASE("A killed run leaves a readable run.h5.tmp", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("run_output_killed");
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        // The child dies with the RunOutput alive, as if killed: no destructor runs.
        try {
            shearcell::RunOutput out(dir, small_info(), false);
            for (int r = 0; r < 100; ++r) out.append_row({1.0 * r, 2.0, 3.0});
            std::_Exit(0);
        } catch (...) {
            std::_Exit(2);
        }
    }
    int wstatus = 0;
    REQUIRE(waitpid(pid, &wstatus, 0) == pid);
    REQUIRE(WIFEXITED(wstatus));
    REQUIRE(WEXITSTATUS(wstatus) == 0);
    CHECK_FALSE(fs::exists(dir / "run.h5"));
    File f(dir / "run.h5.tmp", File::Mode::read_only);
    CHECK(f.root().attr_string("status") == "running");
    const auto ts = f.root().open_group("timeseries");
    CHECK(ts.shape("time") == std::vector<std::size_t>{shearcell::RunOutput::flush_every_rows});
    CHECK(ts.read_doubles("time")[63] == 63.0);
}

namespace {

// The positions of the variable-length descriptors (a 4-byte length, then a
// global-heap collection address and an index) whose length is `length` and
// whose address points at a collection ("GCOL"): HDF5's file format, section
// III.E. Addresses are 8 bytes (HDF5's default).
std::vector<std::size_t> vlen_descriptors(const std::string& bytes, std::uint32_t length) {
    std::vector<std::size_t> at;
    for (std::size_t i = 0; i + 12 <= bytes.size(); ++i) {
        std::uint32_t n = 0;
        std::uint64_t heap = 0;
        std::memcpy(&n, bytes.data() + i, 4);
        std::memcpy(&heap, bytes.data() + i + 4, 8);
        if (n == length && heap + 4 <= bytes.size() && bytes.compare(heap, 4, "GCOL") == 0) at.push_back(i);
    }
    return at;
}

}  // namespace

// HDF5's metadata checksum (Jenkins' lookup3), exported by libhdf5 but not in
// its public headers: a hostile file carries valid checksums, so the damaged
// version-2 header below is given one.
extern "C" std::uint32_t H5_checksum_metadata(const void* data, std::size_t len, std::uint32_t initval);

namespace {

// Recomputes the checksum of every version-2 object header's first chunk
// ("OHDR", flags, optional times and attribute limits, the chunk's size, its
// messages, the checksum: HDF5's file format, section IV.A.1.b).
void rechecksum_headers(std::string& bytes) {
    for (std::size_t h = bytes.find("OHDR"); h != std::string::npos; h = bytes.find("OHDR", h + 4)) {
        const auto flags = static_cast<unsigned char>(bytes[h + 5]);
        const std::size_t at = h + 6 + ((flags & 0x20U) ? 16 : 0) + ((flags & 0x10U) ? 4 : 0);
        const std::size_t width = std::size_t{1} << (flags & 0x03U);
        std::uint64_t size = 0;
        std::memcpy(&size, bytes.data() + at, width);
        const std::size_t end = at + width + size;
        REQUIRE(end + 4 <= bytes.size());
        const std::uint32_t sum = H5_checksum_metadata(bytes.data() + h, end - h, 0);
        std::memcpy(bytes.data() + end, &sum, 4);
    }
}

// The message with which reading `p` by `read(root group)` is refused; it
// must name the file.
template <class Read>
std::string refusal(const fs::path& p, const Read& read) {
    const std::string msg = input_error([&] {
        const File f(p, File::Mode::read_only);
        (void)read(f.root());
    });
    INFO(msg);
    CHECK(msg.find(p.string()) != std::string::npos);
    return msg;
}

// `bytes` changed by `edit(std::string&)`, written to `p`.
template <class Edit>
fs::path damaged_copy(std::string bytes, const fs::path& p, const Edit& edit) {
    edit(bytes);
    write_bytes(p, bytes);
    return p;
}

// A copy of `good` whose descriptor of length `length` claims 1 GiB instead.
fs::path claim_a_gigabyte(const fs::path& good, std::uint32_t length, const std::string& name) {
    std::string bytes = shearcell::test::file_bytes(good);
    const std::vector<std::size_t> at = vlen_descriptors(bytes, length);
    REQUIRE(at.size() == 1);
    const std::uint32_t huge = 1U << 30;
    std::memcpy(bytes.data() + at.front(), &huge, 4);
    rechecksum_headers(bytes);
    const fs::path bad = good.parent_path() / name;
    write_bytes(bad, bytes);
    return bad;
}

}  // namespace

// A damaged length in a variable-length string's raw data made HDF5 allocate
// and zero what it claims (found by fuzzing, notes/reliability.md): the
// length is checked against the file's size first, for datasets and for
// attributes (found in the object header, its continuation blocks included),
// in object headers of version 1 (our files, h5py's default) and 2 (HDF5's
// latest format, h5py's track_order).
TEST_CASE("h5 layer: a variable-length string claiming more than the file holds is refused", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("h5_vlen_claims");
    const std::string label(37, 'L'), text(41, 'T'), unit(43, 'U');
    const fs::path good = dir / "good.h5";
    {
        File f(good, File::Mode::create_truncate);
        // Enough attributes before "label" that it lands in a continuation block.
        for (int i = 0; i < 24; ++i) f.root().set_attr("a" + std::to_string(i), std::string(20, 'x'));
        f.root().set_attr("label", label);
        f.root().write_string("text", text);
        f.root().write("col", std::vector<double>{1.0, 2.0}, 2, 1);
        f.root().set_attr_of("col", "unit", unit);
    }
    {
        const File f(good, File::Mode::read_only);
        CHECK(f.root().attr_string("label") == label);
        CHECK(f.root().read_string("text") == text);
        CHECK(f.root().attr_string_of("col", "unit") == unit);
    }
    const auto refused = [](const fs::path& p, const auto& read, const std::string& object) {
        const std::string msg = refusal(p, read);
        CHECK(msg.find(object) != std::string::npos);
        CHECK(msg.find("claims 1.07e+09 bytes") != std::string::npos);
    };
    using shearcell::h5::Group;
    refused(claim_a_gigabyte(good, 37, "label.h5"), [](const Group& g) { return g.attr_string("label"); }, "@label");
    refused(claim_a_gigabyte(good, 41, "text.h5"), [](const Group& g) { return g.read_string("text"); }, "/text");
    refused(claim_a_gigabyte(good, 43, "unit.h5"), [](const Group& g) { return g.attr_string_of("col", "unit"); },
            "col@unit");
    // The other strings of a damaged file still read.
    {
        const File f(dir / "label.h5", File::Mode::read_only);
        CHECK(f.root().attr_string_of("col", "unit") == unit);
    }

    // Version-2 object headers (HDF5's latest format), written with the C API.
    const fs::path latest = dir / "latest.h5";
    {
        const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
        REQUIRE(H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST) >= 0);
        const hid_t file = H5Fcreate(latest.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
        REQUIRE(file >= 0);
        const hid_t type = H5Tcopy(H5T_C_S1);
        H5Tset_size(type, H5T_VARIABLE);
        const hid_t space = H5Screate(H5S_SCALAR);
        const hid_t attr = H5Acreate2(file, "label", type, space, H5P_DEFAULT, H5P_DEFAULT);
        const char* p = label.c_str();
        REQUIRE(H5Awrite(attr, type, &p) >= 0);
        H5Aclose(attr);
        H5Sclose(space);
        H5Tclose(type);
        H5Fclose(file);
        H5Pclose(fapl);
    }
    REQUIRE(shearcell::test::file_bytes(latest).find("OHDR") != std::string::npos);
    REQUIRE(shearcell::test::file_bytes(good).find("OHDR") == std::string::npos);
    {
        const File f(latest, File::Mode::read_only);
        CHECK(f.root().attr_string("label") == label);
    }
    refused(claim_a_gigabyte(latest, 37, "latest_label.h5"), [](const Group& g) { return g.attr_string("label"); },
            "@label");
}

// Damage that made HDF5 1.10 itself read past its buffers (the run-file
// fuzzer's findings of 2026-12-18, notes/reliability.md): an attribute name
// without its NUL, a global-heap object larger than the value's stored
// length, a value naming a heap object that is not there. Each is refused
// with the damage named, before HDF5 decodes it.
TEST_CASE("h5 layer: a damaged attribute message or global heap object is refused before HDF5 reads it",
          "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("h5_damaged_heap");
    const std::string label(37, 'L'), text(41, 'T');
    const fs::path good = dir / "good.h5";
    {
        File f(good, File::Mode::create_truncate);
        f.root().set_attr("other", std::string(3, 'o'));
        f.root().set_attr("label", label);
        f.root().write_string("text", text);
    }
    const std::string bytes = shearcell::test::file_bytes(good);
    const auto damaged = [&](const std::string& name, const auto& edit) { return damaged_copy(bytes, dir / name, edit); };
    const auto refused = [](const fs::path& p, const auto& read, const std::string& what) {
        CHECK(refusal(p, read).find(what) != std::string::npos);
    };
    using shearcell::h5::Group;
    const auto read_label = [](const Group& g) { return g.attr_string("label"); };
    const auto read_other = [](const Group& g) { return g.attr_string("other"); };
    const auto read_text = [](const Group& g) { return g.read_string("text"); };

    // The name "label" loses its NUL: every attribute of the group is refused
    // (HDF5 decodes them all to find one).
    const fs::path unterminated = damaged("unterminated.h5", [](std::string& b) {
        const std::size_t at = b.find(std::string("label\0", 6));
        REQUIRE(at != std::string::npos);
        b[at + 5] = 'X';
    });
    refused(unterminated, read_other, "attribute message 2 of the object's header: its name is not terminated");

    // The heap object holding the label claims 40 bytes, the stored length 37;
    // then its index is one the collection lacks.
    const std::size_t label_at = bytes.find(label);
    REQUIRE(label_at != std::string::npos);
    REQUIRE(label_at >= 16);
    const fs::path larger = damaged("larger.h5", [&](std::string& b) {
        const std::uint64_t forty = 40;
        std::memcpy(b.data() + label_at - 8, &forty, 8);  // the object's size, just before its data
    });
    refused(larger, read_label, "holds 40 bytes, more than the stored length 37");
    const std::vector<std::size_t> label_desc = vlen_descriptors(bytes, 37);
    REQUIRE(label_desc.size() == 1);
    const fs::path missing = damaged("missing.h5", [&](std::string& b) {
        const std::uint32_t index = 999;
        std::memcpy(b.data() + label_desc.front() + 12, &index, 4);
    });
    refused(missing, read_label, "names global heap object 999, which the collection");
    // The same for a dataset's value.
    const std::vector<std::size_t> text_desc = vlen_descriptors(bytes, 41);
    REQUIRE(text_desc.size() == 1);
    const fs::path missing_text = damaged("missing_text.h5", [&](std::string& b) {
        const std::uint32_t index = 999;
        std::memcpy(b.data() + text_desc.front() + 12, &index, 4);
    });
    refused(missing_text, read_text, "names global heap object 999");
    // Undamaged parts still read.
    {
        const File f(larger, File::Mode::read_only);
        CHECK(f.root().attr_string("other") == "ooo");
        CHECK(f.root().read_string("text") == text);
    }
}

// More of the run-file fuzzer's findings in HDF5 1.10 (notes/reliability.md):
// it allocates an object header's chunk as large as the header claims before
// it finds the chunk past the end of the file (4-8 GB at H5Fopen); it decodes
// a continuation's address and length from whatever follows a continuation
// message too short to hold them; and it converts a string through a buffer
// of its length times its characters' size, which a damaged base type makes
// megabytes per character; and it allocates a group's local heap as large as
// the heap claims. Each is refused with the damage named.
TEST_CASE("h5 layer: a damaged object header or string type is refused before HDF5 reads it", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("h5_damaged_header");
    const std::string label(37, 'L'), text(41, 'T');
    const fs::path good = dir / "good.h5";
    {
        File f(good, File::Mode::create_truncate);
        // Enough attributes that the root's header has a continuation block.
        for (int i = 0; i < 24; ++i) f.root().set_attr("a" + std::to_string(i), std::string(20, 'x'));
        f.root().set_attr("label", label);
        f.root().write_string("text", text);
        f.root().create_group("g").set_attr("n", 3.0);
        f.root().set_attr_of("g", "unit", "m");
    }
    const std::string bytes = shearcell::test::file_bytes(good);
    std::uint64_t group_at = 0;  // the address of g's object header
    {
        const File f(good, File::Mode::read_only);
        CHECK(f.root().attr_string("label") == label);
        CHECK(f.root().read_string("text") == text);
        CHECK(f.root().open_group("g").attr_double("n") == 3.0);
        H5L_info_t link{};
        REQUIRE(H5Lget_info(f.root().id(), "g", &link, H5P_DEFAULT) >= 0);
        group_at = link.u.address;
    }
    const auto damaged = [&](const std::string& name, const auto& edit) { return damaged_copy(bytes, dir / name, edit); };
    using shearcell::h5::Group;
    const auto nothing = [](const Group&) { return 0; };

    // Our files have a version-0 superblock, whose root entry holds the root
    // header's address at byte 64; version-1 headers give their first
    // chunk's size at byte 8 (the file format, sections II.A and IV.A.1.a).
    REQUIRE(bytes[8] == 0);
    std::uint64_t root_at = 0;
    std::memcpy(&root_at, bytes.data() + 64, 8);
    REQUIRE(bytes.at(root_at) == 1);
    const std::uint32_t huge = 1U << 31;
    const fs::path root = damaged("root.h5", [&](std::string& b) { std::memcpy(b.data() + root_at + 8, &huge, 4); });
    CHECK(refusal(root, nothing).find("claims a 2147483648-byte chunk") != std::string::npos);
    REQUIRE(bytes.at(group_at) == 1);
    const fs::path group = damaged("group.h5", [&](std::string& b) { std::memcpy(b.data() + group_at + 8, &huge, 4); });
    CHECK(refusal(group, [](const Group& g) { return g.open_group("g").attr_double("n"); })
              .find("claims a 2147483648-byte chunk") != std::string::npos);
    CHECK(refusal(group, [](const Group& g) { return g.attr_string_of("g", "unit"); })
              .find("claims a 2147483648-byte chunk") != std::string::npos);

    // Every group's local heap (its members' names: "HEAP", a version, 3
    // reserved bytes, then the data segment's size, section III.D) claims 2 GB.
    const fs::path heaps = damaged("heaps.h5", [&](std::string& b) {
        const std::uint64_t claim = huge;
        int n = 0;
        for (std::size_t at = b.find("HEAP"); at != std::string::npos; at = b.find("HEAP", at + 4), ++n)
            std::memcpy(b.data() + at + 8, &claim, 8);
        REQUIRE(n >= 2);  // the root's and g's
    });
    CHECK(refusal(heaps, nothing).find("the local heap at") != std::string::npos);

    // The root's continuation message (type 0x10, 16 bytes of an address and
    // a length, in a version-1 message header) says it holds none.
    std::uint32_t chunk = 0;
    std::memcpy(&chunk, bytes.data() + root_at + 8, 4);
    const std::size_t cont = bytes.find(std::string("\x10\0\x10\0", 4), root_at + 16);
    REQUIRE(cont < root_at + 16 + chunk);
    const fs::path short_cont = damaged("continuation.h5", [&](std::string& b) { b[cont + 2] = 0; });
    CHECK(refusal(short_cont, nothing).find("a continuation message of its object header") != std::string::npos);

    // The strings' datatype: a variable-length (class 9, version 1) string of
    // 16 bytes per value, whose base type's size (bytes 12-15) is 1.
    const std::string vlen_string("\x19\x01", 2);
    std::vector<std::size_t> types;
    for (std::size_t at = bytes.find(vlen_string); at != std::string::npos; at = bytes.find(vlen_string, at + 1))
        if (bytes.compare(at + 4, 4, std::string("\x10\0\0\0", 4)) == 0 && bytes[at + 12] == 1) types.push_back(at);
    REQUIRE(types.size() >= 2);  // the attributes' and the dataset's
    const fs::path wide = damaged("wide.h5", [&](std::string& b) {
        const std::uint32_t mega = 1U << 20;
        for (const std::size_t at : types) std::memcpy(b.data() + at + 12, &mega, 4);
    });
    CHECK(refusal(wide, [](const Group& g) { return g.attr_string("label"); }).find("1048576-byte characters") !=
          std::string::npos);
    CHECK(refusal(wide, [](const Group& g) { return g.read_string("text"); }).find("1048576-byte characters") !=
          std::string::npos);
}
