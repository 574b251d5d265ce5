#pragma once
// What a failing call says: the tests check that errors name their cause.
#include "shearcell/core/error.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace shearcell::test {

// The message of the `Error` that f() throws, or a marker if it throws none.
template <class Error, class F>
std::string message_of(F&& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "<nothing of the expected kind was thrown>";
}

template <class F>
std::string input_error(F&& f) {
    return message_of<InputError>(f);
}

// A file's bytes, to check that a refused write left it untouched.
inline std::string file_bytes(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace shearcell::test
