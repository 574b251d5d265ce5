#include "hdf5_raw.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <cstring>
#include <deque>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utility>
#include <vector>

namespace shearcell::h5::raw {

namespace {

using Bytes = std::vector<unsigned char>;

constexpr std::uint64_t max_chunk_bytes = std::uint64_t{1} << 26;  // no real header chunk comes near 64 MiB
constexpr int max_chunks = 256;                                    // a cycle of continuation blocks ends here

// Little-endian unsigned integer of n <= 8 bytes.
std::uint64_t le(const unsigned char* p, std::size_t n) {
    std::uint64_t v = 0;
    for (std::size_t i = n; i-- > 0;) v = (v << 8) | p[i];
    return v;
}

class RawFile {
public:
    explicit RawFile(const std::filesystem::path& path) : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {
        struct stat st {};
        if (fd_ >= 0 && ::fstat(fd_, &st) == 0) size_ = static_cast<std::uint64_t>(st.st_size);
    }
    ~RawFile() {
        if (fd_ >= 0) ::close(fd_);
    }
    RawFile(const RawFile&) = delete;
    RawFile& operator=(const RawFile&) = delete;
    [[nodiscard]] bool ok() const { return fd_ >= 0; }
    [[nodiscard]] std::uint64_t size() const { return size_; }
    // [at, at + n) of the file; nullopt when it is not all there, or (short)
    // as much of it as there is, if any.
    [[nodiscard]] std::optional<Bytes> read(std::uint64_t at, std::uint64_t n, bool short_ok = false) const {
        if (n > max_chunk_bytes || at > (std::uint64_t{1} << 62)) return std::nullopt;
        Bytes b(n);
        std::size_t got = 0;
        while (got < n) {
            const ssize_t r = ::pread(fd_, b.data() + got, n - got, static_cast<off_t>(at + got));
            if (r < 0 || (r == 0 && !short_ok)) return std::nullopt;
            if (r == 0) break;
            got += static_cast<std::size_t>(r);
        }
        if (got == 0) return std::nullopt;
        b.resize(got);
        return b;
    }

private:
    int fd_;
    std::uint64_t size_ = 0;
};

// The file's base address and the sizes of its addresses and lengths (the superblock's).
struct Layout {
    std::uint64_t base = 0;
    std::size_t sizeof_addr = 8, sizeof_size = 8;
};

// Only for a file open read-only: one open for writing is one of ours (new,
// or a copy of a checkpoint already read read-only), and its bytes on disk
// lag what HDF5 holds in memory until it is flushed.
std::optional<Layout> layout_of(hid_t loc) {
    const hid_t file = H5Iget_file_id(loc);
    if (file < 0) return std::nullopt;
    unsigned intent = 0;
    const hid_t fcpl = H5Fget_create_plist(file);
    Layout l;
    hsize_t userblock = 0;
    const bool ok = fcpl >= 0 && H5Fget_intent(file, &intent) >= 0 && (intent & H5F_ACC_RDWR) == 0 &&
                    H5Pget_userblock(fcpl, &userblock) >= 0 && H5Pget_sizes(fcpl, &l.sizeof_addr, &l.sizeof_size) >= 0;
    if (fcpl >= 0) H5Pclose(fcpl);
    H5Fclose(file);
    if (!ok || l.sizeof_addr < 2 || l.sizeof_addr > 8 || l.sizeof_size < 2 || l.sizeof_size > 8) return std::nullopt;
    l.base = userblock;
    return l;
}

// The global-heap collection a variable-length descriptor names, walked as
// HDF5 1.10 decodes it (H5HG__cache_heap_deserialize): "GCOL", version 1, the
// collection's size, then objects of an index, a reference count, a size and
// the data padded to 8 bytes, where index 0 is free space whose size counts
// its own header (section III.E). HDF5 loops forever on a free-space object
// smaller than its header and copies past the collection for an object that
// overruns it; the named object must be there and no larger than the stored
// length, which HDF5 allocates before it copies the object's size in.
std::string heap_damage(const RawFile& f, const Layout& l, const unsigned char* desc) {
    const std::uint64_t length = le(desc, 4), addr = le(desc + 4, l.sizeof_addr);
    const std::uint64_t index = le(desc + 4 + l.sizeof_addr, 4);
    // A null descriptor (address 0) reads nothing. A zero length at an
    // address does: HDF5 1.10.8 still looks the object up by its index (an
    // index past the collection crashed H5HG_read: the run-file fuzzer,
    // 2026-12-18) and copies it into a buffer of the stored length.
    if (addr == 0) return {};
    const std::size_t head = 8 + l.sizeof_size;
    const std::uint64_t at = l.base + addr;
    const std::optional<Bytes> h = f.read(at, head);
    if (!h || std::memcmp(h->data(), "GCOL", 4) != 0 || (*h)[4] != 1)
        return fmt::format("its variable-length value names a global heap collection at {} that is not there", addr);
    const std::uint64_t size = le(h->data() + 8, l.sizeof_size);
    if (size < head || at + size > f.size())
        return fmt::format("the global heap collection at {} claims {} bytes, past the end of the file", addr, size);
    const std::optional<Bytes> c = f.read(at, size);
    if (!c) return {};  // larger than this walk reads: unchecked
    const std::size_t object_head = 8 + l.sizeof_size;
    bool found = false;
    for (std::size_t pos = head; pos < c->size();) {
        if (pos + object_head > c->size()) break;  // a tail too small for a header: free space
        const unsigned char* o = c->data() + pos;
        const std::uint64_t i = le(o, 2), bytes = le(o + 8, l.sizeof_size);
        if (i == 0 && bytes < object_head)
            return fmt::format("the free space of the global heap collection at {} claims {} bytes, less than its "
                               "own header",
                               addr, bytes);
        if (bytes > c->size() - pos - (i == 0 ? 0 : object_head))
            return fmt::format("global heap object {} of the collection at {} claims {} bytes, past the collection",
                               i, addr, bytes);
        if (i != 0 && i == index) {
            if (bytes > length)
                return fmt::format("global heap object {} holds {} bytes, more than the stored length {}", i, bytes,
                                   length);
            found = true;
        }
        pos += i == 0 ? bytes : object_head + (bytes + 7) / 8 * 8;
    }
    if (!found)
        return fmt::format("its variable-length value names global heap object {}, which the collection at {} lacks",
                           index, addr);
    return {};
}

// One attribute message (versions 1 to 3: section IV.A.2.m).
struct Attribute {
    std::string damage;  // the message is not whole
    bool named = false;  // it is the attribute asked for
    bool vlen = false;
    const unsigned char* data = nullptr;  // its raw value, `data_size` bytes
    std::size_t data_size = 0;
};

// A variable-length string's datatype message (section IV.A.2.d): its
// characters, the base type after the vlen type's 8 bytes, are one byte
// each; HDF5 converts through a buffer of the length times their size.
std::string string_type_damage(const unsigned char* type, std::size_t size) {
    const bool vlen_string = size >= 16 && (type[0] & 0x0FU) == 9 && (type[1] & 0x0FU) == 1;
    if (!vlen_string || le(type + 12, 4) == 1) return {};
    return fmt::format("its variable-length string has {}-byte characters, not 1", le(type + 12, 4));
}

// Elements of a dataspace message (versions 1 and 2), or nullopt.
std::optional<std::uint64_t> points_of(const unsigned char* s, std::size_t size, const Layout& l) {
    if (size < 4) return std::nullopt;
    const unsigned version = s[0], rank = s[1];
    std::size_t at = 0;
    if (version == 1) at = 8;
    else if (version == 2) {
        if (s[3] == 0) return 1;  // scalar
        if (s[3] == 2) return 0;  // null
        at = 4;
    } else {
        return std::nullopt;
    }
    if (rank > 32 || at + rank * l.sizeof_size > size) return std::nullopt;
    std::uint64_t n = 1;
    for (unsigned r = 0; r < rank; ++r) {
        const std::uint64_t dim = le(s + at + r * l.sizeof_size, l.sizeof_size);
        if (dim != 0 && n > (std::uint64_t{1} << 62) / dim) return std::nullopt;
        n *= dim;
    }
    return n;
}

Attribute parse_attribute(const unsigned char* d, std::size_t size, unsigned message_flags, const std::string& name,
                          const Layout& l) {
    Attribute a;
    if ((message_flags & 0x02U) != 0) return a;  // stored in the shared-message table: not walked
    const char* whole = "its parts overrun the message";
    if (size < 8) return {whole};
    const unsigned version = d[0];
    const unsigned flags = version == 1 ? 0 : d[1];  // bit 0: shared datatype, bit 1: shared dataspace
    const std::size_t name_size = le(d + 2, 2), type_size = le(d + 4, 2), space_size = le(d + 6, 2);
    const auto pad8 = [&](std::size_t n) { return version == 1 ? (n + 7) / 8 * 8 : n; };
    std::size_t at = 0;
    if (version == 1 || version == 2) at = 8;
    else if (version == 3) at = 9;  // the name's character set
    else return {fmt::format("its version {} is not one HDF5 writes", version)};
    if (name_size == 0 || at + pad8(name_size) + pad8(type_size) + pad8(space_size) > size) return {whole};
    const unsigned char* nm = d + at;
    if (nm[name_size - 1] != 0) return {"its name is not terminated"};
    a.named = name_size == name.size() + 1 && std::memcmp(nm, name.data(), name.size()) == 0;
    const unsigned char* type = nm + pad8(name_size);
    const unsigned char* space = type + pad8(type_size);
    a.data = space + pad8(space_size);
    a.data_size = size - static_cast<std::size_t>(a.data - d);
    if ((flags & 0x03U) != 0 || type_size < 8) return a;  // a shared type or space: its sizes are elsewhere
    a.vlen = (type[0] & 0x0FU) == 9;
    const std::uint64_t element = le(type + 4, 4);
    // HDF5 allocates the value by this size and copies a variable-length
    // value by the descriptor's size (a length, a heap address, an index).
    if (a.vlen && element != 4 + l.sizeof_addr + 4)
        return {fmt::format("its variable-length type gives {} bytes per value, not {}", element,
                            4 + l.sizeof_addr + 4)};
    if (std::string damage = string_type_damage(type, type_size); !damage.empty()) return {std::move(damage)};
    const std::optional<std::uint64_t> points = points_of(space, space_size, l);
    if (points && element != 0 && *points > a.data_size / element)
        return {fmt::format("its value claims {} x {} bytes, more than its message holds ({})", *points, element,
                            a.data_size)};
    return a;
}

// The local heap that a group's symbol-table message names (section III.D:
// "HEAP", a version, 3 reserved bytes, the data segment's size, the free
// list's offset, the data segment's address): HDF5 allocates the data
// segment as large as the heap claims before it reads it, and then follows
// the free list (each free block: the next one's offset, 1 for none, and the
// block's size) with no check for a loop, allocating a node per block: a
// block that names itself takes all memory (the run-file fuzzer, 2026-12-18).
std::string local_heap_damage(const RawFile& f, const Layout& l, const unsigned char* m, std::size_t size) {
    if (size < 2 * l.sizeof_addr) return "is damaged: a group's symbol-table message is too short";
    const std::uint64_t heap = le(m + l.sizeof_addr, l.sizeof_addr);
    const std::size_t ss = l.sizeof_size;
    const std::optional<Bytes> h = f.read(l.base + heap, 8 + 2 * ss + l.sizeof_addr);
    if (!h || std::memcmp(h->data(), "HEAP", 4) != 0) return {};  // HDF5 refuses it on its own
    const std::uint64_t bytes = le(h->data() + 8, ss);
    const std::uint64_t data = le(h->data() + 8 + 2 * ss, l.sizeof_addr);
    if (bytes > f.size() || l.base + data > f.size() - bytes)
        return fmt::format("is damaged: the local heap at {} claims {} bytes at {}, past the end of the file ({} "
                           "bytes)",
                           heap, bytes, data, f.size());
    constexpr std::uint64_t none = 1;  // H5HL_FREE_NULL
    std::uint64_t block = le(h->data() + 8 + ss, ss);
    if (block == none) return {};
    const std::optional<Bytes> segment = f.read(l.base + data, static_cast<std::size_t>(bytes));
    if (!segment) return {};
    // Every block holds two lengths, so a list longer than bytes / (2 ss) visits one twice.
    for (std::uint64_t visited = 0; block != none; ++visited) {
        if (block > bytes || bytes - block < 2 * ss)
            return fmt::format("is damaged: the free list of the local heap at {} names a block at {}, past its "
                               "{} bytes",
                               heap, block, bytes);
        if (visited > bytes / (2 * ss))
            return fmt::format("is damaged: the free list of the local heap at {} loops (block {} again)", heap,
                               block);
        block = le(segment->data() + block, ss);
        if (block == 0) return {};  // HDF5 refuses it on its own ("free block size is zero?")
    }
    return {};
}

// The object header at the absolute offset `start`, walked chunk by chunk
// (versions 1 and 2, continuation blocks included: the HDF5 file format,
// sections IV.A.1.a and IV.A.1.b), calling on_message(type, flags, bytes,
// size) for each message; returns the damage found (HDF5 allocates a chunk's
// claimed size before it reads it, and decodes a continuation's address and
// length from whatever follows a message too short for them). A chunk too
// large for this walk to read is not walked: nothing found.
template <class OnMessage>
std::string walk_header(const RawFile& f, const Layout& l, std::uint64_t start, OnMessage&& on_message) {
    std::deque<std::pair<std::uint64_t, std::uint64_t>> pending;  // chunks: address, length
    bool v2 = false, creation_order = false;
    const std::optional<Bytes> head = f.read(start, 4);
    if (!head) return {};
    if (std::memcmp(head->data(), "OHDR", 4) == 0) {
        // The prefix: at most 34 bytes (a small header may end the file sooner).
        const std::optional<Bytes> p = f.read(start, 4 + 1 + 1 + 16 + 4 + 8, true);
        if (!p || p->size() < 7 || (*p)[4] != 2) return {};
        const unsigned flags = (*p)[5];
        v2 = true;
        creation_order = (flags & 0x04U) != 0;
        std::size_t at = 6 + ((flags & 0x20U) ? 16 : 0) + ((flags & 0x10U) ? 4 : 0);
        const std::size_t width = std::size_t{1} << (flags & 0x03U);
        if (at + width > p->size()) return {};
        const std::uint64_t size = le(p->data() + at, width);
        at += width;
        pending.emplace_back(start + at, size);
    } else if ((*head)[0] == 1) {
        const std::optional<Bytes> p = f.read(start, 16);
        if (!p) return {};
        pending.emplace_back(start + 16, le(p->data() + 8, 4));
    } else {
        return {};
    }

    bool first_block = true;
    for (int n = 0; n < max_chunks && !pending.empty(); ++n) {
        const auto [at, length] = pending.front();
        pending.pop_front();
        if (at > f.size() || length > f.size() - at)
            return fmt::format("is damaged: its object header at {} claims a {}-byte chunk at {}, past the end of "
                               "the file ({} bytes)",
                               start - l.base, length, at - l.base, f.size());
        const std::optional<Bytes> b = f.read(at, length);
        if (!b) return {};
        std::size_t pos = 0, end = b->size();
        if (v2 && !first_block) {  // "OCHK", the messages, a checksum
            if (end < 8 || std::memcmp(b->data(), "OCHK", 4) != 0) return {};
            pos = 4;
            end -= 4;
        }
        first_block = false;
        const std::size_t message_head = v2 ? 4 + (creation_order ? 2 : 0) : 8;
        while (pos + message_head <= end) {
            const unsigned char* m = b->data() + pos;
            const unsigned type = v2 ? m[0] : static_cast<unsigned>(le(m, 2));
            const std::size_t size = v2 ? le(m + 1, 2) : le(m + 2, 2);
            const unsigned flags = v2 ? m[3] : m[4];
            const std::size_t data = pos + message_head;
            if (data + size > end) break;  // a version-2 chunk's gap, or damage
            if (type == 0x10) {
                if (size < l.sizeof_addr + l.sizeof_size)
                    return fmt::format("is damaged: a continuation message of its object header at {} holds {} "
                                       "bytes, less than an address and a length",
                                       start - l.base, size);
                pending.emplace_back(l.base + le(b->data() + data, l.sizeof_addr),
                                     le(b->data() + data + l.sizeof_addr, l.sizeof_size));
            }
            if (type == 0x11) {  // a symbol table: a B-tree and the local heap of the group's names
                std::string damage = local_heap_damage(f, l, b->data() + data, size);
                if (!damage.empty()) return damage;
            }
            std::string damage = on_message(type, flags, b->data() + data, size);
            if (!damage.empty()) return damage;
            pos = data + size;
        }
    }
    return {};
}

// The layout of a file not yet open: the first superblock (at 0, 512, 1024,
// ...: section II.A), its sizes, and the address of the root group's object
// header (versions 0 and 1: in the root's symbol-table entry; 2 and 3: a field).
struct Superblock {
    Layout layout;
    std::uint64_t root = 0;
};

std::optional<Superblock> superblock_of(const RawFile& f) {
    static constexpr unsigned char signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
    for (std::uint64_t at = 0; at + 64 <= f.size(); at = at == 0 ? 512 : 2 * at) {
        const std::optional<Bytes> b = f.read(at, 96, true);
        if (!b || b->size() < 16 || std::memcmp(b->data(), signature, 8) != 0) continue;
        const unsigned char* p = b->data();
        Superblock s;
        s.layout.base = at;
        const unsigned version = p[8];
        std::size_t fields = 0;  // the base address, then three more addresses, then the root
        if (version <= 1) {
            s.layout.sizeof_addr = p[13];
            s.layout.sizeof_size = p[14];
            fields = version == 0 ? 24 : 28;
        } else if (version <= 3) {
            s.layout.sizeof_addr = p[9];
            s.layout.sizeof_size = p[10];
            fields = 12;
        } else {
            return std::nullopt;
        }
        const std::size_t a = s.layout.sizeof_addr;
        if (a < 2 || a > 8 || s.layout.sizeof_size < 2 || s.layout.sizeof_size > 8) return std::nullopt;
        // Versions 0 and 1: four addresses, then the entry's link-name offset.
        const std::size_t root = version <= 1 ? fields + 4 * a + s.layout.sizeof_size : fields + 3 * a;
        if (root + a > b->size()) return std::nullopt;
        s.root = le(p + root, a);
        return s;
    }
    return std::nullopt;
}

}  // namespace

Check check_root(const std::filesystem::path& file) {
    const RawFile f(file);
    if (!f.ok()) return {};
    const std::optional<Superblock> s = superblock_of(f);
    if (!s) return {};
    return {walk_header(f, s->layout, s->layout.base + s->root,
                        [](unsigned, unsigned, const unsigned char*, std::size_t) { return std::string(); }),
            std::nullopt};
}

Check check_link(std::int64_t loc, const std::string& path, const std::filesystem::path& file) {
    const std::optional<Layout> l = layout_of(loc);
    const RawFile f(file);
    if (!l || !f.ok()) {
        H5Eclear2(H5E_DEFAULT);
        return {};
    }
    for (std::size_t pos = 0;;) {  // each object on the way, before HDF5 traverses it
        const std::size_t slash = path.find('/', pos);
        const std::string prefix = path.substr(0, slash);
        H5L_info_t link{};
        if (H5Lget_info(loc, prefix.c_str(), &link, H5P_DEFAULT) < 0 || link.type != H5L_TYPE_HARD ||
            link.u.address == HADDR_UNDEF) {
            H5Eclear2(H5E_DEFAULT);
            return {};  // a missing link is HDF5's to report; soft and external links are not followed here
        }
        std::string damage = walk_header(f, *l, l->base + link.u.address,
                                         [](unsigned, unsigned, const unsigned char*, std::size_t) { return std::string(); });
        if (!damage.empty()) return {std::move(damage), std::nullopt};
        if (slash == std::string::npos) return {};
        pos = slash + 1;
    }
}

Check check_attribute(std::int64_t loc, const std::string& object, const std::string& name,
                      const std::filesystem::path& file) {
    if (object != ".") {  // H5Oget_info reads the member's header
        Check member = check_link(loc, object, file);
        if (!member.damage.empty()) return member;
    }
    H5O_info_t info{};
    if (H5Oget_info_by_name2(loc, object.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
        H5Eclear2(H5E_DEFAULT);
        return {};
    }
    const std::optional<Layout> l = layout_of(loc);
    const RawFile f(file);
    if (!l || !f.ok() || info.addr == HADDR_UNDEF) {
        H5Eclear2(H5E_DEFAULT);
        return {};
    }
    Check out;
    int number = 0;  // attribute messages met
    out.damage = walk_header(f, *l, l->base + info.addr,
                             [&](unsigned type, unsigned flags, const unsigned char* m, std::size_t size) {
                                 if (type != 0x0C) return std::string();
                                 ++number;
                                 const Attribute a = parse_attribute(m, size, flags, name, *l);
                                 if (!a.damage.empty())
                                     return fmt::format("is damaged: attribute message {} of the object's header: {}",
                                                        number, a.damage);
                                 if (a.named && a.vlen && a.data_size >= 4 + l->sizeof_addr + 4) {
                                     out.length = static_cast<std::uint32_t>(le(a.data, 4));
                                     const std::string heap = heap_damage(f, *l, a.data);
                                     if (!heap.empty()) return "is damaged: " + heap;
                                 }
                                 return std::string();
                             });
    if (!out.damage.empty()) out.length.reset();
    return out;
}

Check check_vlen_dataset(std::int64_t dataset, const std::filesystem::path& file) {
    H5O_info_t info{};
    const std::optional<Layout> l = layout_of(dataset);
    const RawFile f(file);
    if (!l || !f.ok() || H5Oget_info2(dataset, &info, H5O_INFO_BASIC) < 0 || info.addr == HADDR_UNDEF) {
        H5Eclear2(H5E_DEFAULT);
        return {};
    }
    // The datatype message, and the raw data's place from the layout message
    // (version 3, section IV.A.2.i): inside it when compact, at an address
    // when contiguous. Chunked strings are not walked.
    const std::size_t descriptor = 4 + l->sizeof_addr + 4;
    std::optional<Bytes> raw;
    std::string damage = walk_header(f, *l, l->base + info.addr,
                                     [&](unsigned type, unsigned, const unsigned char* m, std::size_t size) {
                                         if (type == 0x03) return string_type_damage(m, size);
                                         if (type != 0x08 || size < 2 || m[0] != 3) return std::string();
                                         if (m[1] == 0 && size >= 4 + descriptor) raw = Bytes(m + 4, m + 4 + descriptor);
                                         if (m[1] == 1 && size >= 2 + l->sizeof_addr)
                                             raw = f.read(l->base + le(m + 2, l->sizeof_addr), descriptor);
                                         return std::string();
                                     });
    if (!damage.empty()) return {std::move(damage), std::nullopt};
    if (!raw) return {};
    Check out;
    out.length = static_cast<std::uint32_t>(le(raw->data(), 4));
    const std::string heap = heap_damage(f, *l, raw->data());
    if (!heap.empty()) out.damage = "is damaged: " + heap;
    return out;
}

}  // namespace shearcell::h5::raw
