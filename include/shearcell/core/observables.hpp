#pragma once
// The time-series columns: one row per sample, one entry here per column. Adding
// an observable to the run output is adding a line to the table in
// observables.cpp (see notes/ARCHITECTURE.md).
#include "shearcell/core/engine.hpp"

#include <string>
#include <vector>

namespace shearcell {

struct Column {
    std::string name;
    std::string unit;
    double (*get)(const Engine&);
};

[[nodiscard]] const std::vector<Column>& engine_columns();

}  // namespace shearcell
