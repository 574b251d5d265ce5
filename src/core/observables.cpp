#include "shearcell/core/observables.hpp"

namespace shearcell {

const std::vector<Column>& engine_columns() {
    static const std::vector<Column> columns{
        {"step", "1", [](const Engine& e) { return static_cast<double>(e.step_index()); }},
        {"time", "s", [](const Engine& e) { return e.time(); }},
        {"kinetic", "J", [](const Engine& e) { return e.ledger().kinetic; }},
        {"spring", "J", [](const Engine& e) { return e.ledger().spring; }},
        {"gravity", "J", [](const Engine& e) { return e.ledger().gravity; }},
        {"work_driven", "J", [](const Engine& e) { return e.ledger().work_driven; }},
        {"work_load", "J", [](const Engine& e) { return e.ledger().work_load; }},
        {"drag_dissipated", "J", [](const Engine& e) { return e.ledger().drag_dissipated; }},
        {"fluid_work", "J", [](const Engine& e) { return e.ledger().fluid_work; }},
        {"ledger_residual", "J", [](const Engine& e) { return e.ledger().residual(); }},
        {"max_overlap", "d", [](const Engine& e) { return e.contacts().max_overlap; }},
        {"mean_overlap", "d", [](const Engine& e) { return e.contacts().mean_overlap(); }},
        {"contacts", "1", [](const Engine& e) { return static_cast<double>(e.contacts().contacts); }},
        {"rebuilds", "1", [](const Engine& e) { return static_cast<double>(e.neighbors().builds()); }},
    };
    return columns;
}

}  // namespace shearcell
