// The time-series tables (core/observables.hpp): one named entry per column, so
// a row, its HDF5 columns and the documentation come from the same table.
#include "shearcell/core/observables.hpp"
#include "shearcell/protocol/cell_columns.hpp"

#include <catch2/catch.hpp>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

using namespace shearcell;

namespace {

template <class Table>
std::set<std::string> names(const Table& t) {
    std::set<std::string> out;
    for (const auto& c : t) out.insert(c.name);
    return out;
}

}  // namespace

TEST_CASE("every column table names each column once, with a unit and a meaning", "[observables]") {
    Config with, without;
    without.analysis.enabled = false;
    const std::vector<CellColumn> cell = cell_columns(with), bare = cell_columns(without);
    CHECK(names(engine_columns()).size() == engine_columns().size());
    CHECK(names(cell).size() == cell.size());
    for (const auto& c : cell) {
        INFO(c.name);
        CHECK(!c.unit.empty());
        CHECK(!c.meaning.empty());
    }
    // Without analysis the table loses exactly the 11 analysis columns and keeps its order.
    REQUIRE(bare.size() + 11 == cell.size());
    for (std::size_t i = 0; i + 1 < bare.size(); ++i) CHECK(bare[i].name == cell[i].name);
    CHECK(bare.back().name == "grain_steps_per_s");
    CHECK(cell.back().name == "grain_steps_per_s");
    CHECK(names(cell).count("phi") == 1);
    CHECK(names(bare).count("phi") == 0);
}

// notes/output-format.md's column tables are the tables themselves (shearcell
// columns prints them), so the documented order is the row order.
TEST_CASE("notes/output-format.md holds the current column tables", "[observables]") {
    std::ifstream in(std::string(SHEARCELL_SOURCE_DIR) + "/notes/output-format.md");
    REQUIRE(in.good());
    const std::string doc{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    INFO("regenerate the tables in notes/output-format.md from `shearcell columns`");
    CHECK(doc.find(columns_markdown(engine_columns())) != std::string::npos);
    CHECK(doc.find(columns_markdown(cell_columns(Config{}))) != std::string::npos);
}
