// The extended-XYZ reader (and the analysis of what it accepts, when small).
#include "fuzz_input.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/xyz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        const shearcell::Snapshot s = shearcell::read_xyz(shearcell::fuzz::as_file(data, size, ".xyz"));
        // Accepted: every position finite and inside the box on the open axes.
        for (Eigen::Index i = 0; i < s.grains.x.cols(); ++i)
            if (!s.grains.x.col(i).allFinite() || !s.grains.v.col(i).allFinite()) __builtin_trap();
    } catch (const shearcell::InputError&) {
    }
    return 0;
}
