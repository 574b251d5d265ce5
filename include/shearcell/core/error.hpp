#pragma once
// Errors that stop a run. Every message names the cause (key, file, step, grain,
// quantity) so a user can act on it without a debugger.
#include <stdexcept>
#include <string>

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

}  // namespace shearcell
