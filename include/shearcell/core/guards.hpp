#pragma once
// Blow-up guards. Each throws BlowUpError naming the step, the time, the grain
// (by id) and the quantity, so a user knows what went wrong and where.
#include "shearcell/contact/pair_loop.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/integrate/ledger.hpp"

#include <cstdint>
#include <string>

namespace shearcell {

struct StepClock {
    std::int64_t step;
    double time;  // s
};

// Called when a finiteness check failed: finds the first grain with a NaN or inf
// in position, velocity, acceleration or force and reports it.
[[noreturn]] void report_non_finite(const Grains& g, StepClock when);

// Overlap past the hard bound (in units of d) between grains with ids id_i, id_j;
// `who` says what each is and where (Engine::describe_grain), appended.
[[noreturn]] void report_overlap(double overlap, std::int64_t id_i, std::int64_t id_j, double hard_bound,
                                 StepClock when, const std::string& who = {});

// Energy created without a source: the ledger residual (positive: energy appeared)
// exceeds `growth` times the run's energy scale (J). The message names the
// fastest free grain, where an instability usually starts.
void check_energy(const EnergyLedger& ledger, const Grains& g, double energy_scale, double growth, StepClock when);

}  // namespace shearcell
