#pragma once
// The validation harness (issue 6, notes/validation/): one study per file (or
// two: its runs and its analysis), each in two stages:
//   - its runs, which return everything measured as JSON (no judgement),
//     written to DIR/NAME.runs.json;
//   - its analysis, which turns that JSON into a result: criteria (measured
//     value, bound, pass or fail and the reason for the bound; `--quick` runs
//     fail, exit 1, when one fails), json (the machine-readable results,
//     including the plots as data, {file, title, xlabel, ylabel, xlog, ylog,
//     series: [{label, x, y}]}, which validation/plot.py draws, so every figure
//     comes from the run) and markdown (the study's section of report.md).
// The harness analyses the runs file's text, so `shearcell validate
// --reanalyze` rebuilds a section from the runs of an earlier run into the
// same DIR without running anything again (a changed analysis or criterion on
// hours of full-mode runs) and gets what the run itself wrote.
// Adding a study: write Json NAME_runs(const StudyContext&) and StudyResult
// NAME_analysis(const Json&, const StudyContext&), declare them below and list
// them in studies().
#include "json.hpp"

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace shearcell::validation {

enum class Mode { quick, full };

struct StudyContext {
    Mode mode = Mode::quick;
    std::filesystem::path out;   // DIR: report.md, NAME.json, NAME_*.png
    std::filesystem::path work;  // DIR/work/NAME: scratch runs of this study
    int jobs = 1;                // processes a study may run its independent seeds in (quasistatic)
    bool resume = false;         // keep `work`: a study with independent seeds reuses those an earlier run finished
    [[nodiscard]] bool quick() const { return mode == Mode::quick; }
};

struct Criterion {
    // Stable within its study ("order_positions_max"); study.id names it in
    // validation/known_failures.txt and in the JSON. Never reuse an id for
    // another test.
    std::string id;
    std::string what;    // "observed order of the position error, modified velocity-Verlet"
    double value = 0.0;  // measured
    std::string bound;   // "2 +- 0.3"
    bool pass = false;
    std::string reason;  // why this bound
};

// A plot as data: validation/plot.py draws it into DIR/file.
struct Series {
    std::string label;
    std::vector<double> x, y;
    std::string style = "o-";  // matplotlib format string
};
struct Plot {
    std::string file, title, xlabel, ylabel;
    bool xlog = false, ylog = false;
    std::vector<Series> series;
};

struct StudyResult {
    std::string name, title;
    std::string markdown;
    std::vector<Criterion> criteria;
    std::vector<Plot> plots;
    Json json = Json::object();
    [[nodiscard]] bool passed() const;
    // Adds the criterion `id` (Criterion::id): `value` in [lo, hi]; returns whether it holds.
    bool check(const std::string& id, const std::string& what, double value, double lo, double hi,
               const std::string& bound, const std::string& reason);
};

using StudyRunsFn = Json (*)(const StudyContext&);
using StudyAnalysisFn = StudyResult (*)(const Json& runs, const StudyContext&);
struct Study {
    const char* name;
    const char* title;
    StudyRunsFn runs = nullptr;         // its runs
    StudyAnalysisFn analyze = nullptr;  // and its analysis of them
    bool resumable = false;             // its runs reuse what an interrupted run left in `work` (--resume)
};

Json timestep_runs(const StudyContext&);
StudyResult timestep_analysis(const Json& runs, const StudyContext&);
Json stiffness_runs(const StudyContext&);
StudyResult stiffness_analysis(const Json& runs, const StudyContext&);
Json hardsphere_runs(const StudyContext&);
StudyResult hardsphere_analysis(const Json& runs, const StudyContext&);
Json energy_runs(const StudyContext&);
StudyResult energy_analysis(const Json& runs, const StudyContext&);
Json overlap_runs(const StudyContext&);
StudyResult overlap_analysis(const Json& runs, const StudyContext&);
Json quasistatic_runs(const StudyContext&);
StudyResult quasistatic_analysis(const Json& runs, const StudyContext&);
Json containment_runs(const StudyContext&);
StudyResult containment_analysis(const Json& runs, const StudyContext&);
Json extreme_runs(const StudyContext&);
StudyResult extreme_analysis(const Json& runs, const StudyContext&);

// In report order.
[[nodiscard]] const std::vector<Study>& studies();

// The harness: runs the named studies (all when empty) into `out`, writes
// NAME.runs.json and NAME.json per study and report.md, prints one line per criterion. Returns
// the number of failed criteria. InputError for an unknown study name.
//
// `known_failures` (validation/known_failures.txt): criteria known to fail,
// one per line, "study.id | reason" (Criterion::id, matched exactly; an id
// listed twice is refused). They are still reported as failing, with the
// reason, but not counted in the return value, so CI can run the studies and
// keep an honest failure visible. A listed criterion that passes, or an id no
// study reported, is reported as such, so the line can go.
struct HarnessOptions {
    std::vector<std::string> names;
    Mode mode = Mode::quick;
    std::filesystem::path out = "validation-report";
    std::filesystem::path known_failures;  // empty: every failure counts
    int jobs = 1;                          // StudyContext::jobs
    // Analyse DIR/NAME.runs.json of an earlier run (its mode, not `mode`)
    // instead of running; InputError for a runs file that is missing, is
    // another study's or cannot be analysed (an older format), naming it.
    bool reanalyze = false;
    // Keep DIR/work of an earlier, interrupted run: the quasistatic study
    // reuses the seeds it finished (StudyContext::resume); the other studies
    // run again, as they have no independent units to reuse.
    bool resume = false;
};
int run_harness(const HarnessOptions& opt);

// Markdown helpers for the report sections.
// A markdown table cell: '|' escaped (GitHub's tables end a cell at a bare
// one), newlines folded. md_table applies it to every cell.
[[nodiscard]] std::string md_cell(std::string_view text);
// CPU seconds of this process (all threads), for the quick mode's run-time
// criteria: unlike wall-clock time it does not grow on a loaded machine.
[[nodiscard]] double cpu_seconds();
[[nodiscard]] std::string md_table(const std::vector<std::string>& header,
                                   const std::vector<std::vector<std::string>>& rows);
// y[i] / y[i + 1] for each neighbouring pair, "a, b, ..." to two decimals (the
// ratios of a series at halved dt).
[[nodiscard]] std::string pairwise_ratios(const std::vector<double>& y);
// Three significant digits; "-" for a value that is not finite.
[[nodiscard]] std::string g3(double v);
// Least-squares slope of log2(y) against log2(x): the observed order.
[[nodiscard]] double loglog_slope(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace shearcell::validation
