#pragma once
// Extended XYZ (the ASE/OVITO convention):
//   line 1: N
//   line 2: Lattice="Lx 0 0 0 Ly 0 0 0 Lz" Origin="x0 y0 z0" pbc="T T F"
//           Properties=species:S:1:pos:R:3[:velo:R:3][:type:I:1]... Time=...
//   N lines of columns as Properties says.
// Keys of line 2 are case-insensitive; Lattice is required (orthogonal only:
// off-diagonal entries must be 0), Origin defaults to 0, pbc to "T T T" (ASE's
// default; T/F, true/false or 1/0), Properties to species:S:1:pos:R:3.
// Box: lo = Origin, hi = Origin + diag(Lattice).
// On read, a `type:I:1` column gives the integer type; else the species name
// does (types numbered 1.. in order of first appearance); type_label is the
// species if there is one, else the type as text. Velocities come from `velo`
// (or `vel`/`velocities`), roles from a `role:S:1` column (free, fixed,
// driven; Snapshot::has_roles). Grains keep file order; id is the row index unless an
// `id:I:1` column gives (unique) ids. Other columns are skipped. Positions on
// periodic axes are wrapped into [lo, hi) (Grains::image counts the wraps); off
// the box on a non-periodic axis is an error. One frame per file.
#include "shearcell/io/snapshot.hpp"

#include <filesystem>

namespace shearcell {

// Throws InputError naming the file and line on malformed input.
[[nodiscard]] Snapshot read_xyz(const std::filesystem::path& file);

// Writes, grains in id order, what ASE and OVITO read: species, a chemical
// symbol per role (xyz_species: free C, fixed Si, driven O, also stated in the
// comment line's shearcell_species), pos (relative to the box's lower corner:
// the box is written at the origin, as ASE has no origin; shearcell_origin
// records the shift), velo (m/s; OVITO's velocity, ASE's arrays["velo"]),
// role (free, fixed, driven: read back as the grains' roles), type, id and,
// for diameter > 0, radius (d/2, m). Every double with 17 significant digits,
// so reading it back gives x - lo bit for bit. Refuses non-finite values
// (InputError) before writing anything; writes FILE.tmp and renames it, so
// FILE is never left half-written.
void write_xyz(const std::filesystem::path& file, const Grains& grains, const Box& box,
               double time = 0.0, double diameter = 0.0);
[[nodiscard]] const char* xyz_species(Role r);

}  // namespace shearcell
