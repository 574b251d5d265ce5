#pragma once
// Helpers shared by the text formats (extended XYZ, LAMMPS data), internal to io/.
// Reading: whole-file line lists, locale-independent number parsing and errors
// of the form "FILE:LINE: message". Writing: atomic replacement (FILE.tmp, then
// rename) so that a failed or interrupted export never leaves half a file.
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/io/snapshot.hpp"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace shearcell::textio {

// Throws InputError "FILE:LINE: message" (line numbers count from 1).
[[noreturn]] void fail(const std::filesystem::path& file, std::size_t line, std::string_view message);

// The file's lines without their terminators ("\r\n" files too). A file that
// cannot be opened is an InputError naming it.
[[nodiscard]] std::vector<std::string> read_lines(const std::filesystem::path& file);

// Whitespace-separated words; the views point into `text`.
[[nodiscard]] std::vector<std::string_view> split_words(std::string_view text);

// The whole token must be a number; `what` names the quantity in the message.
// Non-finite values (nan, inf) are refused: no physical input is one.
[[nodiscard]] double parse_double(std::string_view token, const std::filesystem::path& file,
                                  std::size_t line, std::string_view what);
[[nodiscard]] std::int64_t parse_int(std::string_view token, const std::filesystem::path& file,
                                     std::size_t line, std::string_view what);

// Brings positions into the box as the engine expects them: on periodic axes
// wrapped into [lo, hi) with Grains::image counting the wraps (so the unwrapped
// position is unchanged); on other axes a grain outside [lo, hi] is an
// InputError naming its line, `line_of_grain[k]` (1-based).
void place_in_box(Snapshot& snap, const std::filesystem::path& file,
                  const std::vector<std::size_t>& line_of_grain);

// InputError, before anything is written, if the box, a position or a
// velocity is not finite; names the grain id and the quantity.
void check_finite(const Grains& grains, const Box& box, const std::filesystem::path& file);

// Runs `body` on FILE.tmp, then renames it over FILE. If `body` throws or any
// write fails, FILE.tmp is removed and FILE is left as it was.
void write_atomically(const std::filesystem::path& file, const std::function<void(std::FILE*)>& body);

}  // namespace shearcell::textio
