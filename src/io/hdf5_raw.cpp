#include "hdf5_raw.hpp"

#include <hdf5.h>

#include <cstring>
#include <deque>
#include <fcntl.h>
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
    explicit RawFile(const std::filesystem::path& path) : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {}
    ~RawFile() {
        if (fd_ >= 0) ::close(fd_);
    }
    RawFile(const RawFile&) = delete;
    RawFile& operator=(const RawFile&) = delete;
    [[nodiscard]] bool ok() const { return fd_ >= 0; }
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
};

// The file's base address and the sizes of its addresses and lengths (the superblock's).
struct Layout {
    std::uint64_t base = 0;
    std::size_t sizeof_addr = 8, sizeof_size = 8;
};

std::optional<Layout> layout_of(hid_t loc) {
    const hid_t file = H5Iget_file_id(loc);
    if (file < 0) return std::nullopt;
    const hid_t fcpl = H5Fget_create_plist(file);
    Layout l;
    hsize_t userblock = 0;
    const bool ok = fcpl >= 0 && H5Pget_userblock(fcpl, &userblock) >= 0 &&
                    H5Pget_sizes(fcpl, &l.sizeof_addr, &l.sizeof_size) >= 0;
    if (fcpl >= 0) H5Pclose(fcpl);
    H5Fclose(file);
    if (!ok || l.sizeof_addr < 2 || l.sizeof_addr > 8 || l.sizeof_size < 2 || l.sizeof_size > 8) return std::nullopt;
    l.base = userblock;
    return l;
}

// The attribute message's data, if it is the attribute `name` (the message
// formats of versions 1 to 3): the first 4 bytes of its raw value.
std::optional<std::uint32_t> attribute_length(const unsigned char* d, std::size_t size, const std::string& name) {
    if (size < 8) return std::nullopt;
    const unsigned version = d[0];
    const std::size_t name_size = le(d + 2, 2), type_size = le(d + 4, 2), space_size = le(d + 6, 2);
    const auto pad8 = [&](std::size_t n) { return version == 1 ? (n + 7) / 8 * 8 : n; };
    std::size_t at = 0;
    if (version == 1 || version == 2) at = 8;
    else if (version == 3) at = 9;  // the name's character set
    else return std::nullopt;
    if (name_size != name.size() + 1 || at + name_size > size) return std::nullopt;
    if (std::memcmp(d + at, name.data(), name.size()) != 0) return std::nullopt;
    at += pad8(name_size) + pad8(type_size) + pad8(space_size);
    if (at + 4 > size) return std::nullopt;
    return static_cast<std::uint32_t>(le(d + at, 4));
}

}  // namespace

std::optional<std::uint32_t> vlen_attr_length(std::int64_t loc, const std::string& object, const std::string& name,
                                              const std::filesystem::path& file) {
    H5O_info_t info{};
    if (H5Oget_info_by_name2(loc, object.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
        H5Eclear2(H5E_DEFAULT);
        return std::nullopt;
    }
    const std::optional<Layout> l = layout_of(loc);
    const RawFile f(file);
    if (!l || !f.ok() || info.addr == HADDR_UNDEF) {
        H5Eclear2(H5E_DEFAULT);
        return std::nullopt;
    }
    const std::uint64_t start = l->base + info.addr;

    // The first chunk, after the header's prefix.
    std::deque<std::pair<std::uint64_t, std::uint64_t>> pending;  // continuation blocks: address, length
    bool v2 = false, creation_order = false;
    const std::optional<Bytes> head = f.read(start, 4);
    if (!head) return std::nullopt;
    if (std::memcmp(head->data(), "OHDR", 4) == 0) {
        // The prefix: at most 34 bytes (a small header may end the file sooner).
        const std::optional<Bytes> p = f.read(start, 4 + 1 + 1 + 16 + 4 + 8, true);
        if (!p || p->size() < 7 || (*p)[4] != 2) return std::nullopt;
        const unsigned flags = (*p)[5];
        v2 = true;
        creation_order = (flags & 0x04U) != 0;
        std::size_t at = 6 + ((flags & 0x20U) ? 16 : 0) + ((flags & 0x10U) ? 4 : 0);
        const std::size_t width = std::size_t{1} << (flags & 0x03U);
        if (at + width > p->size()) return std::nullopt;
        const std::uint64_t size = le(p->data() + at, width);
        at += width;
        pending.emplace_back(start + at, size);
    } else if ((*head)[0] == 1) {
        const std::optional<Bytes> p = f.read(start, 16);
        if (!p) return std::nullopt;
        pending.emplace_back(start + 16, le(p->data() + 8, 4));
    } else {
        return std::nullopt;
    }

    bool first_block = true;
    for (int n = 0; n < max_chunks && !pending.empty(); ++n) {
        const auto [at, length] = pending.front();
        pending.pop_front();
        const std::optional<Bytes> b = f.read(at, length);
        if (!b) return std::nullopt;
        std::size_t pos = 0, end = b->size();
        if (v2 && !first_block) {  // "OCHK", the messages, a checksum
            if (end < 8 || std::memcmp(b->data(), "OCHK", 4) != 0) return std::nullopt;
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
            if (type == 0x10 && size >= l->sizeof_addr + l->sizeof_size)
                pending.emplace_back(l->base + le(b->data() + data, l->sizeof_addr),
                                     le(b->data() + data + l->sizeof_addr, l->sizeof_size));
            if (type == 0x0C && (flags & 0x02U) == 0)
                if (const auto len = attribute_length(b->data() + data, size, name)) return len;
            pos = data + size;
        }
    }
    return std::nullopt;
}

}  // namespace shearcell::h5::raw
