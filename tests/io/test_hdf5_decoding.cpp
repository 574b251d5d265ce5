// Parts of a file that HDF5 1.10.8 decodes without checking them, each
// refused before HDF5 reads it (the run-file fuzzer's findings of
// 2026-12-18, kept as seeds in tests/fuzz/corpus/run_file/):
// - a stored number's type whose bits lie outside its bytes: HDF5 converts
//   by the type's precision and offset, and an 8-byte integer attribute of
//   65535 bits at bit 65535 made H5T__bit_find read far past its buffer
//   (regression_integer_bits_past_size.h5);
// - a group's local heap whose free list loops: HDF5 follows it allocating
//   a node per block until memory runs out (regression_heap_free_list_loop.h5);
// - a variable-length string of length 0 whose descriptor names a heap
//   object the collection lacks: HDF5 looks the index up anyway, and
//   H5HG_read crashed (regression_empty_string_bad_index.h5);
// - a compact dataset whose layout message holds fewer bytes than its
//   dataspace needs: HDF5 copies from the message's buffer anyway, and a
//   null one crashed H5D__select_read (regression_compact_size.h5).
// The other damaged parts are in test_hdf5.cpp.
#include "shearcell/io/hdf5_file.hpp"
#include "support/messages.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using shearcell::h5::File;
using shearcell::h5::Group;

namespace {

// The file format's datatype messages, version 1 (HDF5 file format
// specification, section IV.A.2.d): class and version, three bytes of class
// flags, the size (4 bytes), then the class's properties. A little-endian
// signed 8-byte integer: flags 0x08, bit offset 0, precision 64. An IEEE
// little-endian double: flags 0x20 0x3f, offset 0, precision 64, exponent at
// bit 52 of 11 bits, mantissa at 0 of 52 bits, bias 1023.
const std::string int64_type("\x10\x08\x00\x00\x08\x00\x00\x00\x00\x00\x40\x00", 12);
const std::string double_type("\x11\x20\x3f\x00\x08\x00\x00\x00\x00\x00\x40\x00\x34\x0b\x00\x34", 16);

// `good`'s bytes with the only copy of `type` after `after` edited by `edit`
// (given the type's first byte), written to `p`.
template <class Edit>
fs::path damaged(const fs::path& good, const fs::path& p, const std::string& type, const std::string& after,
                 const Edit& edit) {
    std::string bytes = shearcell::test::file_bytes(good);
    const std::size_t from = bytes.find(after);
    REQUIRE(from != std::string::npos);
    const std::size_t at = bytes.find(type, from);
    REQUIRE(at != std::string::npos);
    REQUIRE(bytes.find(type, at + 1) == std::string::npos);
    edit(bytes.data() + at);
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
}

// The InputError of reading `p` with read(root), which must name the file.
template <class Read>
std::string refusal(const fs::path& p, const Read& read) {
    const std::string msg = shearcell::test::input_error([&] {
        const File f(p, File::Mode::read_only);
        (void)read(f.root());
    });
    INFO(msg);
    CHECK(msg.find(p.string()) != std::string::npos);
    return msg;
}

// The refusal's words for a free list at `heap` that returns to `block`.
std::string fmt_loop(std::size_t heap, std::uint64_t block) {
    return "the free list of the local heap at " + std::to_string(heap) + " loops (block " + std::to_string(block) +
           " again)";
}

double read_count(const Group& g) { return static_cast<double>(g.attr_int("count")); }
double read_values(const Group& g) { return g.read_doubles("values").at(1); }

}  // namespace

TEST_CASE("h5 layer: a number type whose bits lie outside its bytes is refused before HDF5 converts it",
          "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("h5_number_bits");
    const fs::path good = dir / "good.h5";
    {
        const File f(good, File::Mode::create_truncate);
        f.root().set_attr("count", std::int64_t{7});
        f.root().write("values", std::vector<double>{0.5, 2.0}, 2, 1);
    }
    {
        const File f(good, File::Mode::read_only);
        REQUIRE(read_count(f.root()) == 7.0);
        REQUIRE(read_values(f.root()) == 2.0);
    }
    const auto u16 = [](char* at, std::uint16_t v) { std::memcpy(at, &v, 2); };

    // The fuzzer's integer: 65535 bits at bit 65535 of 8 bytes.
    const fs::path wide = damaged(good, dir / "wide.h5", int64_type, "count", [&](char* t) {
        u16(t + 8, 65535);
        u16(t + 10, 65535);
    });
    CHECK(refusal(wide, read_count).find("8-byte numbers of 65535 bits at bit 65535") != std::string::npos);
    // In range each, past the end together: 40 bits at bit 32.
    const fs::path shifted = damaged(good, dir / "shifted.h5", int64_type, "count", [&](char* t) {
        u16(t + 8, 32);
        u16(t + 10, 40);
    });
    CHECK(refusal(shifted, read_count).find("of 40 bits at bit 32") != std::string::npos);
    // A double whose exponent runs past its 64 bits (52 + 48).
    const fs::path exponent = damaged(good, dir / "exponent.h5", double_type, "", [](char* t) { t[13] = 48; });
    CHECK(refusal(exponent, read_values).find("exponent or mantissa bits lie outside their 64 bits") !=
          std::string::npos);
}

TEST_CASE("h5 layer: a group whose local heap's free list loops is refused before HDF5 follows it", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("h5_heap_free_list");
    const fs::path good = dir / "good.h5";
    {
        const File f(good, File::Mode::create_truncate);
        f.root().create_group("a").set_attr("n", 1.0);
    }
    std::string bytes = shearcell::test::file_bytes(good);
    // The root group's local heap comes first (section III.D): "HEAP", its
    // version and 3 reserved bytes, then the data segment's size, the free
    // list's head and the segment's address (8 bytes each in our files). A
    // free block starts with the next block's offset (1: none).
    const std::size_t heap = bytes.find("HEAP");
    REQUIRE(heap != std::string::npos);
    std::uint64_t size = 0, head = 0, data = 0, next = 0;
    std::memcpy(&size, bytes.data() + heap + 8, 8);
    std::memcpy(&head, bytes.data() + heap + 16, 8);
    std::memcpy(&data, bytes.data() + heap + 24, 8);
    REQUIRE(head < size);
    std::memcpy(&next, bytes.data() + data + head, 8);
    REQUIRE(next == 1);
    std::memcpy(bytes.data() + data + head, &head, 8);  // the block names itself
    const fs::path loop = dir / "loop.h5";
    std::ofstream(loop, std::ios::binary) << bytes;
    // Refused on opening: the root group's header is walked before H5Fopen.
    CHECK(refusal(loop, [](const Group&) { return 0; }).find(fmt_loop(heap, head)) != std::string::npos);
}

TEST_CASE("h5 layer: an empty string reads back, and one naming a missing heap object is refused", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("h5_empty_string");
    const fs::path good = dir / "good.h5";
    {
        const File f(good, File::Mode::create_truncate);
        f.root().set_attr("empty", std::string());
        f.root().write_string("nothing", "");
        f.root().write_string("text", "abc");
    }
    std::uint64_t at = 0;  // the raw data of "text": its descriptor (length, collection, index)
    {
        const File f(good, File::Mode::read_only);
        CHECK(f.root().attr_string("empty").empty());
        CHECK(f.root().read_string("nothing").empty());
        CHECK(f.root().read_string("text") == "abc");
        const hid_t d = H5Dopen2(f.root().id(), "text", H5P_DEFAULT);
        REQUIRE(d >= 0);
        at = H5Dget_offset(d);
        H5Dclose(d);
    }
    REQUIRE(at != HADDR_UNDEF);
    std::string bytes = shearcell::test::file_bytes(good);
    const std::uint32_t zero = 0, index = 999;
    std::memcpy(bytes.data() + at, &zero, 4);
    std::memcpy(bytes.data() + at + 12, &index, 4);
    const fs::path bad = dir / "bad_index.h5";
    std::ofstream(bad, std::ios::binary) << bytes;
    CHECK(refusal(bad, [](const Group& g) { return g.read_string("text"); })
              .find("names global heap object 999, which the collection at") != std::string::npos);
}

TEST_CASE("h5 layer: a compact dataset holding fewer bytes than its values is refused before HDF5 copies them",
          "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("h5_compact_size");
    const fs::path good = dir / "good.h5";
    const std::vector<std::int64_t> values{0x1111111111111111, 0x2222222222222222, 0x3333333333333333};
    {
        // shearcell writes contiguous datasets; h5py and others may write compact ones.
        const hid_t f = H5Fcreate(good.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
        const hsize_t n = values.size();
        const hid_t space = H5Screate_simple(1, &n, nullptr);
        const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
        H5Pset_layout(plist, H5D_COMPACT);
        const hid_t d = H5Dcreate2(f, "id", H5T_STD_I64LE, space, H5P_DEFAULT, plist, H5P_DEFAULT);
        REQUIRE(d >= 0);
        H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
        H5Dclose(d);
        H5Pclose(plist);
        H5Sclose(space);
        H5Fclose(f);
    }
    {
        const File f(good, File::Mode::read_only);
        CHECK(f.root().read_ints("id") == values);
    }
    // The layout message, version 3, compact (section IV.A.2.i): 3, 0, the
    // data's size (2 bytes), then the data.
    std::string bytes = shearcell::test::file_bytes(good);
    const std::size_t data = bytes.find(std::string(8, '\x11'));
    REQUIRE(data != std::string::npos);
    REQUIRE(data >= 4);
    REQUIRE(bytes.compare(data - 4, 4, std::string("\x03\x00\x18\x00", 4)) == 0);
    bytes[data - 2] = 8;  // one value's bytes for three values
    const fs::path bad = dir / "short.h5";
    std::ofstream(bad, std::ios::binary) << bytes;
    CHECK(refusal(bad, [](const Group& g) { return g.read_ints("id"); })
              .find("its compact storage holds 8 bytes, less than its 3 values of 8 bytes") != std::string::npos);
}
