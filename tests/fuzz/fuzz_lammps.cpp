// The LAMMPS data reader, with the boundary taken from the file or all periodic.
#include "fuzz_input.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/lammps_data.hpp"

#include <array>
#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::array<bool, 3> periodic{size % 2 == 0, false, true};
    try {
        const shearcell::Snapshot s =
            shearcell::read_lammps_data(shearcell::fuzz::as_file(data, size, ".data"), periodic);
        for (Eigen::Index i = 0; i < s.grains.x.cols(); ++i)
            if (!s.grains.x.col(i).allFinite() || !s.grains.v.col(i).allFinite()) __builtin_trap();
        if (s.diameter < 0.0 || !std::isfinite(s.diameter)) __builtin_trap();
    } catch (const shearcell::InputError&) {
    }
    return 0;
}
