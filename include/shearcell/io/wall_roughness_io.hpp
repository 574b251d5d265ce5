#pragma once
// The cut walls' roughness (cell/roughness.hpp) in a run file: the group
// /cell/walls (notes/output-format.md), written once after the cut.
//     attributes: thickness (d), flat_share, deposit_margin (d)
//     left, right, bottom, top, interior_x, interior_y: groups with attributes
//         count, mean, sd, median, near_median (distances from the face, in d),
//         and for the walls roughness (sd / the interior slice's sd) and flat (0/1:
//         near_median >= flat_share);
//         dataset histogram: counts in WallRoughness::bins bins over [0, thickness)
#include "shearcell/cell/roughness.hpp"
#include "shearcell/io/hdf5_file.hpp"

namespace shearcell {

void write_wall_roughness(const h5::Group& root, const WallRoughness& r, double deposit_margin);

// Reads /cell/walls back; throws InputError when the file has none.
struct StoredRoughness {
    WallRoughness roughness;
    double deposit_margin = 0.0;  // d
};
[[nodiscard]] StoredRoughness read_wall_roughness(const h5::Group& root);

}  // namespace shearcell
