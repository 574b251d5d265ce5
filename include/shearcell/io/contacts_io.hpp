#pragma once
// The contact list of a frame, for force-chain studies (output.contacts; like
// LAMMPS's compute pair/local or MercuryDPM's .fstat): every pair of the
// engine's neighbour list closer than d (minimum image), as the group
// FRAME/contacts with one row per contact, sorted by (id_i, id_j), id_i < id_j:
//   id_i, id_j    i64   grain ids
//   overlap       f64   delta = 1 - r/d
//   normal_force  f64   N: |F| of the contact law (material.contact)
//   branch        f64 (M, 3)  m: x_i - x_j (minimum image), along which F pushes i
// Grain-grain contacts only (no flat walls or backstop planes).
#include "shearcell/core/engine.hpp"
#include "shearcell/io/hdf5_file.hpp"

namespace shearcell {

void write_contacts(const h5::Group& frame, const Engine& engine);

}  // namespace shearcell
