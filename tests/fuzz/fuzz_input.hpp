#pragma once
// Shared by the libFuzzer targets (tests/fuzz/README.md): the input as a file
// (the readers take paths), and the rule every target follows: an InputError
// is the reader doing its job; anything else escaping (a logic_error, a
// bad_alloc, a crash, a sanitizer report) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace shearcell::fuzz {

// The bytes written to a file of this process's own, named with `extension`
// (the readers pick the format from it); rewritten for every input.
inline std::filesystem::path as_file(const std::uint8_t* data, std::size_t size, const char* extension) {
    static const std::filesystem::path dir = [] {
        std::filesystem::path d = std::filesystem::temp_directory_path() / ("shearcell_fuzz_" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        return d;
    }();
    const std::filesystem::path file = dir / (std::string("input") + extension);
    std::FILE* f = std::fopen(file.c_str(), "wb");
    if (f == nullptr) __builtin_trap();  // the harness itself failed
    if (size > 0 && std::fwrite(data, 1, size, f) != size) __builtin_trap();
    std::fclose(f);
    return file;
}

}  // namespace shearcell::fuzz
