#pragma once
// The time-series columns of every run kind as named tables: one entry per
// column with its name, unit and meaning and how to read it from what a row is
// sampled from (`Source`). Box and import runs sample an EngineSample
// (engine_columns(), observables.cpp); cell runs a CellRowSample
// (protocol/cell_columns.hpp). The same table gives the HDF5 columns and their
// @unit (RunOutputInfo::set_columns), the row (sample_row) and the column
// tables of notes/output-format.md (columns_markdown): nothing is matched by
// position. Adding an observable is adding a line to a table (notes/ARCHITECTURE.md).
#include "shearcell/core/engine.hpp"

#include <functional>
#include <string>
#include <vector>

namespace shearcell {

template <class Source>
struct Observable {
    std::string name;
    std::string unit;     // "s", "J", "1" (dimensionless), "d" (multiples of the grain diameter) ...
    std::string meaning;  // one line, for the documentation
    std::function<double(const Source&)> get;
};

// One row of `columns` read from `source`, in the table's order.
template <class Source>
[[nodiscard]] std::vector<double> sample_row(const std::vector<Observable<Source>>& columns, const Source& source) {
    std::vector<double> row;
    row.reserve(columns.size());
    for (const Observable<Source>& c : columns) row.push_back(c.get(source));
    return row;
}

// The markdown table "| column | unit | meaning |" of `columns`, in row order.
template <class Source>
[[nodiscard]] std::string columns_markdown(const std::vector<Observable<Source>>& columns) {
    std::string md = "| column | unit | meaning |\n|---|---|---|\n";
    for (const Observable<Source>& c : columns) md += "| " + c.name + " | " + c.unit + " | " + c.meaning + " |\n";
    return md;
}

// What a box or import run's row reads: the engine after a step, and the
// throughput since the previous row.
struct EngineSample {
    const Engine& engine;
    double grain_steps_per_s;  // 1/s, 0 in the first row
};
using Column = Observable<EngineSample>;

[[nodiscard]] const std::vector<Column>& engine_columns();

}  // namespace shearcell
