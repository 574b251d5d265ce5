#pragma once
// Frames between formats: read a frame of a run file (HDF5), and write any
// configuration as extended XYZ or LAMMPS data by the output file's extension.
// Used by `shearcell convert`.
#include "shearcell/core/material.hpp"
#include "shearcell/io/snapshot.hpp"

#include <filesystem>
#include <string>

namespace shearcell {

// /frames/NAME of a run file, grains in id order, roles as stored.
[[nodiscard]] Snapshot read_run_frame(const std::filesystem::path& file, const std::string& name);

// The material a run file was made with (from its stored resolved config).
[[nodiscard]] Material read_run_material(const std::filesystem::path& file);

// .xyz/.extxyz -> extended XYZ, .data/.lmp/.lammps -> LAMMPS data; else InputError.
void write_configuration(const std::filesystem::path& file, const Snapshot& snap, const Material& mat);

}  // namespace shearcell
