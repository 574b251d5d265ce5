#pragma once
// Flat repulsive walls: the deposition container (issue 3) and, later, the
// backstops behind the shear cell's random walls. A plane acts on free grains
// only, with the run's contact law against the grain's mirror image (the law's
// plane(h), contact/contact_law.hpp). For eq. 1, a grain whose centre is at
// height h < d/2 in front of the plane feels
//     F = k d delta n,   delta = 1 - 2h/d,   energy U = (1/4) k d^2 delta^2,
// which is the force of an identical grain at the mirror position (r = 2h).
// The energy is half the pair's (1/2) k d^2 delta^2: the mirror moves with the
// grain, so dU/dh = -k d delta needs the factor 1/2 (d delta/dh = -2/d).
// The same formula holds behind the plane (h < 0, delta > 1), so the force is
// conservative everywhere and a grain that crossed is pushed back; the hard
// overlap guard stops a run long before that.
#include "shearcell/core/contact_model.hpp"
#include "shearcell/core/grains.hpp"

#include <Eigen/Core>
#include <span>

namespace shearcell {

struct Plane {
    Eigen::Vector3d normal;  // unit, pointing into the region the grains may occupy
    double offset;           // m: the plane is {x : normal . x = offset}
};

struct PlaneStats {
    double energy = 0.0;       // J
    double max_overlap = 0.0;  // largest delta (in d)
    std::int64_t touching = 0; // free grains touching some plane
    Eigen::Index max_index = 0;  // the grain (current order) with the largest overlap
};

// Adds the plane forces on free grains to f (N).
PlaneStats add_plane_forces(std::span<const Plane> planes, const ContactModel& model, const Grains& g,
                            Eigen::Matrix3Xd& f);

}  // namespace shearcell
