#pragma once
// Raw reads of an HDF5 file's bytes, for the checks HDF5 1.10 itself does not
// make before it allocates what a damaged file claims or reads past its own
// buffers (found by fuzzing; notes/reliability.md). Where a layout is one
// these walks do not follow (a shared or densely stored attribute, a header
// or heap they cannot parse) they report nothing, and HDF5 reads as before.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace shearcell::h5::raw {

struct Check {
    std::string damage;                   // empty: nothing found wrong
    std::optional<std::uint32_t> length;  // the stored length of a variable-length value
};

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

// The variable-length value whose raw descriptor (a 4-byte length, a global
// heap address and an index) lies at the absolute file offset `at`, as a
// contiguous dataset's raw data do: its length, and its heap object as above.
[[nodiscard]] Check check_vlen_at(std::int64_t loc, std::uint64_t at, const std::filesystem::path& file);

}  // namespace shearcell::h5::raw
