#pragma once
// Prescribed motion of the driven grains (the shear cell's moving walls). With a
// Drive, the engine does not move driven grains itself: once per step, after the
// drift of the free grains, it calls place() with the step-end time t_{n+1}, and
// the drive sets the exact position and velocity of every driven grain. The
// velocities feed the energy ledger (work of the driven grains). One virtual
// call per step; nothing per grain is virtual.
#include "shearcell/core/grains.hpp"

namespace shearcell {

class Drive {
public:
    virtual ~Drive() = default;
    // Sets x (m) and v (m/s) of every driven grain of g for time t (s). Grains
    // are reordered by the engine: a drive finds them by Grains::id.
    virtual void place(double t, Grains& g) const = 0;
};

}  // namespace shearcell
