// The run-file and checkpoint readers: a frame, the material, and the
// /checkpoint group, from an HDF5 file (the bytes as a file: HDF5's sec2
// driver, as a user's run directory is read).
#include "fuzz_input.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/frame_io.hpp"
#include "shearcell/io/hdf5_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::filesystem::path file = shearcell::fuzz::as_file(data, size, ".h5");
    try {
        (void)shearcell::read_run_material(file);
    } catch (const shearcell::InputError&) {
    }
    try {
        (void)shearcell::read_run_frame(file, "final");
    } catch (const shearcell::InputError&) {
    }
    try {
        const shearcell::h5::File f(file, shearcell::h5::File::Mode::read_only);
        (void)shearcell::read_checkpoint(f.root());
    } catch (const shearcell::InputError&) {
    }
    return 0;
}
