#pragma once
// Import of an initial configuration for the `import` scene. The file (relative
// paths against `base_dir`, the config file's folder) is read in the format of
// scene.import.format, or by extension: .xyz/.extxyz, .data/.lmp/.lammps.
// LAMMPS files take their periodicity from scene.import.periodic.
// Each grain's role comes from scene.import.type_roles, looked up by its label
// (XYZ species, or the type as text) and by its integer type; unlisted grains
// are free. InputError when a type_roles key matches no grain (a typo), when a
// grain's label and type map to different roles, or when no grain is free.
#include "shearcell/io/config.hpp"
#include "shearcell/io/snapshot.hpp"

namespace shearcell {

[[nodiscard]] Snapshot import_configuration(const ImportSceneConfig& cfg,
                                            const std::filesystem::path& base_dir);

}  // namespace shearcell
