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
};

}  // namespace shearcell
