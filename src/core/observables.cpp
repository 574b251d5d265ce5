#include "shearcell/core/observables.hpp"

namespace shearcell {

const std::vector<Column>& engine_columns() {
    using S = EngineSample;
    static const std::vector<Column> columns{
        {"step", "1", "step index", [](const S& s) { return static_cast<double>(s.engine.step_index()); }},
        {"time", "s", "step x dt", [](const S& s) { return s.engine.time(); }},
        {"kinetic", "J", "sum (1/2) m v^2 over free grains", [](const S& s) { return s.engine.ledger().kinetic; }},
        {"spring", "J", "sum over contacts of the contact law's energy ((1/2) k d^2 delta^2 for eq. 1), flat walls included",
         [](const S& s) { return s.engine.ledger().spring; }},
        {"gravity", "J", "sum m g y over free grains (unwrapped y)", [](const S& s) { return s.engine.ledger().gravity; }},
        {"work_driven", "J", "cumulative work done on the system by driven grains",
         [](const S& s) { return s.engine.ledger().work_driven; }},
        {"work_load", "J", "cumulative work of external loads (0: no box or import scene has one)",
         [](const S& s) { return s.engine.ledger().work_load; }},
        {"drag_dissipated", "J", "cumulative energy removed by drag, >= 0",
         [](const S& s) { return s.engine.ledger().drag_dissipated; }},
        {"fluid_work", "J", "cumulative work of the moving (affine) fluid through drag",
         [](const S& s) { return s.engine.ledger().fluid_work; }},
        {"ledger_residual", "J", "(E - E0) - (work_driven + work_load + fluid_work - drag_dissipated); O(dt^2)",
         [](const S& s) { return s.engine.ledger().residual(); }},
        {"max_overlap", "d", "largest delta = 1 - r/d over contacts", [](const S& s) { return s.engine.contacts().max_overlap; }},
        {"mean_overlap", "d", "mean delta over contacts", [](const S& s) { return s.engine.contacts().mean_overlap(); }},
        {"contacts", "1", "pairs with delta > 0", [](const S& s) { return static_cast<double>(s.engine.contacts().contacts); }},
        {"rebuilds", "1", "neighbour-list builds so far",
         [](const S& s) { return static_cast<double>(s.engine.neighbors().builds()); }},
        {"grain_steps_per_s", "1/s", "throughput since the previous row (0 in the first row)",
         [](const S& s) { return s.grain_steps_per_s; }},
    };
    return columns;
}

}  // namespace shearcell
