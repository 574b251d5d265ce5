#pragma once
// Errors that stop a run. Every message names the cause (key, file, step, grain,
// quantity) so a user can act on it without a debugger.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace shearcell {

// Bad input: config keys, files, command-line values.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// The simulation left its valid state: NaN/inf, overlap past the hard bound,
// energy created without a source. Raised by the guards (core/guards.hpp).
class BlowUpError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Free grains found outside the shear cell (CellDrive's containment guard):
// every one found at that check, with its position. The cell protocol adds the
// cycle to the message and writes the list to the run file's /cell/escaped.
class ContainmentError : public BlowUpError {
public:
    struct Escape {
        std::int64_t id = 0;
        std::array<double, 3> x{};  // m
    };
    ContainmentError(const std::string& what, double t, std::vector<Escape> escaped)
        : BlowUpError(what), t_(t), escaped_(std::move(escaped)) {}
    [[nodiscard]] double time() const { return t_; }
    [[nodiscard]] const std::vector<Escape>& escaped() const { return escaped_; }

private:
    double t_;
    std::vector<Escape> escaped_;
};

}  // namespace shearcell
