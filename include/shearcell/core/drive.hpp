#pragma once
// Prescribed motion of the driven grains (the shear cell's moving walls). With a
// Drive, the engine does not move driven grains itself: once per step, after the
// drift of the free grains, it calls place() with the step-end time t_{n+1}, and
// the drive sets the exact position and velocity of every driven grain. The
// velocities feed the energy ledger (work of the driven grains). One virtual
// call per step; nothing per grain is virtual.
#include "shearcell/core/grains.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

namespace shearcell {

// What a drive's own flat walls did at one step end (see Drive::add_forces).
struct DriveForces {
    double energy = 0.0;       // J, their spring energy
    double power = 0.0;        // W, sum F . u: the power the moving walls deliver to the grains
    double max_overlap = 0.0;  // largest overlap with a wall, in d
    std::int64_t grain = -1;   // id of the grain with that overlap (-1: none)
};

class Drive {
public:
    virtual ~Drive() = default;
    // Sets x (m) and v (m/s) of every driven grain of g for the step end t (s).
    // Grains are reordered by the engine: a drive finds them by Grains::id. At
    // the call, free grains are at x_{n+1} and still carry v_n and a_n, so
    // x_n = x_{n+1} - v_n dt - a_n dt^2 / 2 (dt in s; 0 for the placement at the
    // start, before the first list build, when `nl` is empty). `nl` is the
    // current Verlet list: a drive with a load law finds the wall's contacts in it.
    virtual void place(double t, double dt, Grains& g, const VerletList& nl) = 0;

    // Adds to f (N) the forces that walls of the drive other than its grains
    // (the shear cell's backstop planes) exert on the free grains at the step
    // end t (s), after the pair loop. The default has none.
    // The affine fluid's shear rate (1/s) at time t (s), for a scene whose fluid
    // follows the drive's walls (the shear cell: theta_dot / cos^2 theta). The
    // engine asks only when the scene's fluid model is affine.
    [[nodiscard]] virtual double fluid_shear_rate(double t) const {
        (void)t;
        return 0.0;
    }

    virtual DriveForces add_forces(double t, const Grains& g, Eigen::Matrix3Xd& f) {
        (void)t, (void)g, (void)f;
        return {};
    }
};

}  // namespace shearcell
