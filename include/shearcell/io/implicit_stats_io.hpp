#pragma once
// The integrator's identity and, for cvode-bdf, its work counters, written to a
// run file as attributes of the group /integrator (notes/output-format.md).
#include "shearcell/core/engine.hpp"
#include "shearcell/io/run_output.hpp"

namespace shearcell {

// Writes /integrator: method, dynamics, and with cvode-bdf rtol, atol and every
// ImplicitStats counter. Call before RunOutput::finish().
void write_integrator_stats(const RunOutput& out, const Engine& engine);

}  // namespace shearcell
