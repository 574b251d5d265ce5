// `shearcell convert`: export a run's frame to extended XYZ (OVITO, ASE) or a
// LAMMPS data file, or convert between those two formats.
#include "shearcell/app/commands.hpp"
#include "shearcell/io/lammps_data.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/frame_io.hpp"
#include "shearcell/io/import.hpp"

#include <fmt/format.h>

namespace shearcell {

int convert_command(const ConvertOptions& opt) {
    if (std::filesystem::exists(opt.out) && !opt.force)
        throw InputError(fmt::format("{} exists; use --force to overwrite", opt.out.string()));
    Snapshot snap;
    Material mat;
    if (opt.in.extension() == ".h5") {
        snap = read_run_frame(opt.in, opt.frame);
        mat = read_run_material(opt.in);
    } else {
        ImportSceneConfig imp;
        imp.file = opt.in;
        snap = import_configuration(imp, std::filesystem::current_path());
    }
    write_configuration(opt.out, snap, mat);
    fmt::print("wrote {} grains to {}\n", snap.grains.size(), opt.out.string());
    const std::string ext = opt.out.extension().string();
    if (ext == ".data" || ext == ".lmp" || ext == ".lammps")
        fmt::print("LAMMPS: read it with `units si`, `atom_style sphere`, `{}` (atom types 1 free, 2 fixed, 3 driven)\n",
                   lammps_boundary(snap.box));
    return 0;
}

}  // namespace shearcell
