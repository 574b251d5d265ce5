#pragma once
// A configuration read from or written to a file: grains, box and time.
// `type_label[k]` is the label grain k carried in the file (the species name of
// an extended XYZ file, or the integer atom type as text); import maps labels to
// roles through the config (scene.import.type_roles).
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"

#include <string>
#include <vector>

namespace shearcell {

struct Snapshot {
    Grains grains;
    Box box;
    double time = 0.0;                    // s
    std::vector<std::string> type_label;  // one per grain, file order
    bool has_velocities = false;
    bool has_roles = false;               // grains.role came from the file (an XYZ `role` column)
    double diameter = 0.0;                // m: the grains' diameter if the file gives it (LAMMPS sphere
                                          // style, an XYZ radius column; one value for all), else 0
};

}  // namespace shearcell
