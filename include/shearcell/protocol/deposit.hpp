#pragma once
// Gravitational deposition (spec section 1, "Initial packing"): grains are poured
// into a static container - flat walls at x = 0, x = W and a floor at y = 0,
// periodic in z with the cell's period - and settle under gravity and drag until
// at rest. The container walls are a force term of this phase only (Scene::planes);
// the packing that comes out has none. Each seed gives a different, reproducible
// packing: the seed sets the jitter of the initial loose lattice and the initial
// velocities.
#include "shearcell/core/box.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/core/material.hpp"

#include <cstdint>

namespace shearcell {

struct DepositSettings {
    std::size_t grains = 0;          // free grains to pour
    double width = 0.0;              // m, container inner width W along x
    double depth = 0.0;              // m, periodic length along z
    std::uint64_t seed = 1;
    double initial_speed = 0.01;     // m/s, rms of the random initial velocities
    double settle_fraction = 1e-6;   // settled when kinetic energy per grain < this * m g d
    std::int64_t check_every = 200;  // steps between settle checks
    std::int64_t max_steps = 2000000;
};

struct DepositResult {
    Grains grains;         // the packing, free grains; positions in the container frame
    Box box;               // [0, W) x [0, top + d) x [0, depth), periodic in z only
    std::int64_t steps;    // steps until settled
    double kinetic_per_grain;  // J, at the end
    double top;            // m, highest grain centre
};

// Throws BlowUpError if the packing does not settle within max_steps (naming the
// kinetic energy reached), InputError for a container too small for one grain
// across. gravity in m/s^2 (> 0), settings in EngineSettings as for any run.
[[nodiscard]] DepositResult deposit(const Material& mat, double gravity, const EngineSettings& engine,
                                    const DepositSettings& s);

}  // namespace shearcell
