#pragma once
// LAMMPS data files (https://docs.lammps.org/read_data.html), orthogonal boxes.
// Header: "N atoms", "N atom types", "xlo xhi", "ylo yhi", "zlo zhi"; a triclinic
// "xy xz yz" line, or a nonzero count of bonds/angles/..., is an InputError.
// Sections: Masses (skipped: mass comes from [material]), Atoms and Velocities;
// any other is an InputError. Atoms styles: `sphere` (id type diameter density
// x y z [ix iy iz]) and `atomic` (id type x y z [ix iy iz]); the style comes from
// the "Atoms # style" comment, else from the column count. Velocities:
// id vx vy vz [wx wy wz] (angular part ignored). Grains are stored sorted by
// atom-ID with id = rank (so atom-IDs 1..N give id = atom-ID - 1); type_label is
// the type as text. Image flags fill Grains::image on periodic axes (reset to 0
// on the others, as LAMMPS does). Errors name the file and line.
#include "shearcell/core/material.hpp"
#include "shearcell/io/snapshot.hpp"

#include <array>
#include <filesystem>
#include <string>

namespace shearcell {

// `periodic`: LAMMPS data files do not carry the boundary style, so the caller
// says; except for a file written by shearcell, whose title states it (and
// maps its types 1, 2, 3 to the roles free, fixed, driven: Snapshot::has_roles).
[[nodiscard]] Snapshot read_lammps_data(const std::filesystem::path& file,
                                        const std::array<bool, 3>& periodic);

// Writes atom_style sphere (diameter and density from `mat`) with a Velocities
// section; grains in id order, atom-ID = id + 1, atom-type = role + 1 (1 free,
// 2 fixed, 3 driven: "3 atom types"), density = mass / (pi d^3 / 6) in kg/m^3,
// image flags on the periodic axes only. The title line states the boundary
// ("boundary f f p", lammps_boundary) and the type map; read_lammps_data takes
// both back from it. Same refusal of non-finite values and atomic FILE.tmp +
// rename as write_xyz.
void write_lammps_data(const std::filesystem::path& file, const Grains& grains, const Box& box,
                       const Material& mat);
// The LAMMPS `boundary` command for the box: "boundary f f p".
[[nodiscard]] std::string lammps_boundary(const Box& box);

}  // namespace shearcell
