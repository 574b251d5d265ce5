#pragma once
// Raw reads of an HDF5 file's bytes, for the checks HDF5 itself does not make
// before it allocates what a damaged file claims (notes/reliability.md).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace shearcell::h5::raw {

// The sequence length stored in the raw data of the variable-length string
// attribute `name` of the object `object` ("." for `loc` itself): the first
// 4 bytes of the attribute message's data (the HDF5 file format, sections
// IV.A.1 and IV.A.2.m). Found by walking the object's header chunks (version
// 1 and 2, with their continuation blocks) in the file; nullopt where the
// layout is one this walk does not follow (a shared or densely stored
// attribute, a header it cannot parse), so the caller then has nothing to
// check. HDF5's own read allocates and zeroes that length before it looks at
// the global heap, so a damaged file could claim 4 GB.
[[nodiscard]] std::optional<std::uint32_t> vlen_attr_length(std::int64_t loc, const std::string& object,
                                                            const std::string& name,
                                                            const std::filesystem::path& file);

}  // namespace shearcell::h5::raw
