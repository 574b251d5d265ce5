#pragma once
// Raw reads of an HDF5 file's bytes, for the checks HDF5 1.10 itself does not
// make before it allocates what a damaged file claims or reads past its own
// buffers (found by fuzzing; notes/reliability.md). Where a layout is one
// these walks do not follow (a shared or densely stored attribute, a header
// or heap they cannot parse) they report nothing, and HDF5 reads as before.
// They check files open read-only; a file open for writing is one of ours,
// whose bytes on disk lag HDF5's until it is flushed.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace shearcell::h5::raw {

struct Check {
    std::string damage;                   // empty: nothing found wrong
    std::optional<std::uint32_t> length;  // the stored length of a variable-length value
};

// Before H5Fopen: the root group's object header (found through the
// superblock), whose chunks HDF5 allocates as large as they claim to be
// before it finds that they pass the end of the file.
[[nodiscard]] Check check_root(const std::filesystem::path& file);

// Before HDF5 opens `path` below `loc` (a relative path): the object header
// of each hard link on the way, as check_root.
[[nodiscard]] Check check_link(std::int64_t loc, const std::string& path, const std::filesystem::path& file);

// Before the attribute `name` of the object `object` ("." for `loc` itself)
// is opened: HDF5 decodes every attribute message of the object's header to
// find it, so each must be whole (its name, datatype and dataspace inside the
// message, the name NUL-terminated, its data as large as its type and space
// say); for `name` itself, a variable-length value's stored length and its
// global-heap object (inside its collection, no larger than that length).
// The header's chunks (versions 1 and 2, continuation blocks included) are
// read from `file` (the HDF5 file format, sections IV.A.1 and IV.A.2.m).
[[nodiscard]] Check check_attribute(std::int64_t loc, const std::string& object, const std::string& name,
                                    const std::filesystem::path& file);

// Before a scalar variable-length string dataset is read: its characters one
// byte each, and its value's stored length and heap object as above, from
// the raw data's descriptor (a 4-byte length, a global heap address and an
// index), found through the header's layout message (compact or contiguous;
// chunked storage is not walked).
[[nodiscard]] Check check_vlen_dataset(std::int64_t dataset, const std::filesystem::path& file);

}  // namespace shearcell::h5::raw
