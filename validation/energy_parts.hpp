#pragma once
// The energy study's data (study_energy.cpp runs it, energy_analysis.cpp
// judges it): the ledger's terms along one cycle, one cycle's run, and their
// runs file (DIR/energy.runs.json) as JSON and back.
#include "contact_events.hpp"
#include "json.hpp"

#include <vector>

namespace shearcell::validation {

// Ledger terms at one sample, J, relative to t = 0.
struct Terms {
    double t = 0.0;  // s
    double kinetic = 0.0, spring = 0.0, gravity = 0.0, walls = 0.0, drag = 0.0, fluid = 0.0, residual = 0.0;
};

struct CycleRun {
    std::vector<Terms> at;        // every `every` steps of dt0, and at the cycle's end
    double max_residual = 0.0;    // J: max |residual| over every step of the cycle
    double rms_residual = 0.0;    // J: RMS of the residual over every step of the cycle
    double seconds = 0.0;         // s of stepping
    OnsetCount onsets;
};

// A run's onsets, and a sweep's runs (k = 0, 1, ...), as JSON and back.
[[nodiscard]] Json onsets_json(const OnsetCount& o);
[[nodiscard]] OnsetCount onsets_from(const Json& j);
[[nodiscard]] Json runs_json(const std::vector<CycleRun>& runs);
[[nodiscard]] std::vector<CycleRun> runs_from(const Json& in);

}  // namespace shearcell::validation
