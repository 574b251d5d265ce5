#pragma once
// Generated initial configurations: a random packing of free grains in a
// periodic box (uniform random centres relaxed with FIRE until overlaps are
// small), and random velocities. The random numbers come from mt19937_64 with
// our own conversion to [0, 1), so a seed gives the same packing with any
// standard library.
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/core/material.hpp"

#include <cstdint>
#include <random>

namespace shearcell {

// Portable uniform deviates on [0, 1) and standard normals.
class Random {
public:
    explicit Random(std::uint64_t seed) : gen_(seed) {}
    double uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }
    double normal();
private:
    std::mt19937_64 gen_;
};

// Cubic periodic box holding n grains of diameter d at volume fraction phi.
[[nodiscard]] Box cubic_box(std::size_t n, double diameter, double phi);

struct PackingResult {
    long fire_iterations;
    double max_overlap;  // in d
};

// Places all free grains of g uniformly at random in the box and relaxes them
// (FIRE on the contact energy) until the largest overlap is below max_overlap
// (in d) or the largest force is below force_tolerance k d (a jammed packing
// keeps small overlaps).
// force_tolerance is in units of k d.
PackingResult random_packing(Grains& g, const Box& box, const Material& mat, double max_overlap,
                             std::uint64_t seed, double force_tolerance = 1e-7);

// Gaussian velocities of rms speed `rms` (m/s) on free grains, net momentum zero.
void random_velocities(Grains& g, double rms, std::uint64_t seed);

}  // namespace shearcell
