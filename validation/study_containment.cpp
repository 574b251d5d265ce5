// Containment (spec section 3): at A = 0.10, do free grains escape through the
// random wall layers? The spec's thicknesses 1, 1.25 and 1.5 d, and two thinner,
// porous ones (0.8 and 0.9 d) through which grains do escape, so the guard is
// exercised: without the backstop planes an escape stops the run with the
// containment error, which lists every grain found outside with its position
// (and the run file's /cell/escaped the same); with them none escapes, and the
// study counts the grains that touched a backstop (how porous the walls are).
#include "study.hpp"

#include "shearcell/app/commands.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <limits>

namespace shearcell::validation {

namespace {

// The guard's record of one stopped run, checked against the run file.
struct EscapeRecord {
    std::size_t grains = 0;   // in /cell/escaped
    double cycle = 0.0;       // its `cycle` attribute (6.43: 0.43 into cycle 7)
    double x = 0.0, y = 0.0;  // the first listed grain, d
    bool consistent = false;  // ids and positions those of the frame "failed"
};

// /cell/escaped against the frame "failed" (the state the guard stopped in):
// every listed grain is a free grain of the frame at the listed position (z
// modulo the periodic depth: the frame is wrapped).
EscapeRecord read_escapes(const h5::File& f, double d) {
    EscapeRecord r;
    const h5::Group root = f.root();
    if (!root.exists("cell") || !root.open_group("cell").exists("escaped")) return r;
    const h5::Group g = root.open_group("cell").open_group("escaped");
    const std::vector<std::int64_t> ids = g.read_ints("id");
    const std::vector<double> x = g.read_doubles("position");
    r.grains = ids.size();
    r.cycle = g.attr_double("cycle");
    if (ids.empty() || x.size() != 3 * ids.size()) return r;
    r.x = x[0] / d;
    r.y = x[1] / d;
    const h5::Group fr = root.open_group("frames").open_group("failed");
    const std::vector<std::int64_t> fid = fr.read_ints("id"), role = fr.read_ints("role");
    const std::vector<double> fx = fr.read_doubles("position"), lo = fr.attr_doubles("box_lo"),
                              hi = fr.attr_doubles("box_hi");
    const double depth = hi[2] - lo[2];
    r.consistent = true;
    for (std::size_t k = 0; k < ids.size(); ++k) {
        const auto it = std::find(fid.begin(), fid.end(), ids[k]);
        if (it == fid.end()) return r.consistent = false, r;
        const auto i = static_cast<std::size_t>(it - fid.begin());
        const double dz = std::remainder(x[3 * k + 2] - fx[3 * i + 2], depth);
        if (role[i] != 0 || x[3 * k] != fx[3 * i] || x[3 * k + 1] != fx[3 * i + 1] || std::abs(dz) > 1e-12 * depth)
            return r.consistent = false, r;
    }
    return r;
}

}  // namespace

// The runs: every thickness, with and without backstops, every seed; what
// each run's outcome, time series and escape record say.
Json containment_runs(const StudyContext& ctx) {
    const bool q = ctx.quick();
    const double edge = q ? 5.0 : 8.0, d = 3e-3;
    const int cycles = q ? 5 : 30;  // quick: the escapes and the backstop contacts come within the first cycle
    const std::vector<double> seeds = q ? std::vector<double>{1, 2} : std::vector<double>{1, 2, 3};
    const std::vector<double> thicknesses{0.8, 0.9, 1.0, 1.25, 1.5};
    Json out = Json::object(), runs = Json::array();
    out.set("edge", edge).set("cycles", cycles).set("seeds", seeds).set("thicknesses", thicknesses);
    for (const double t : thicknesses)
        for (const bool backstops : {true, false})
            for (const double seed : seeds) {
                const std::filesystem::path dir = ctx.work / fmt::format("t{}_{}_{}", t, backstops ? "bs" : "open", seed);
                std::filesystem::create_directories(dir);
                std::ofstream(dir / "c.toml") << fmt::format(
                    "[scene]\nkind = \"cell\"\n[scene.cell]\nedge = {}\nseed = {}\nwall_thickness = {}\nbackstops = {}\n"
                    "amplitude = 0.1\nomega = 31.41592653589793\nsteps_per_cycle = 4560\ncycles = {}\n"
                    "checkpoint_every = 0\n[analysis]\nenabled = false\n",
                    edge, seed, t, backstops ? "true" : "false", cycles);
                RunOptions o;
                o.config = dir / "c.toml";
                o.out = dir / "out";
                o.force = true;
                std::string outcome = "completed", message;
                bool guard = false;
                try {
                    (void)run_command(o);
                } catch (const ContainmentError& e) {
                    outcome = "stopped";
                    message = e.what();
                    guard = !e.escaped().empty();
                } catch (const BlowUpError& e) {
                    outcome = "stopped";
                    message = e.what();
                }
                const std::filesystem::path file = dir / "out" / "run.h5";
                double first = 0.0, last = 0.0, touched = 0.0, rows_n = 0.0;
                EscapeRecord esc;
                if (std::filesystem::exists(file)) {
                    const h5::File f(file, h5::File::Mode::read_only);
                    const h5::Group ts = f.root().open_group("timeseries");
                    const std::vector<double> inside = ts.read_doubles("free_inside"), bs = ts.read_doubles("backstop_touched");
                    if (!inside.empty()) {
                        first = inside.front();
                        last = inside.back();
                        touched = bs.back();
                        rows_n = static_cast<double>(inside.size());
                    }
                    if (guard) esc = read_escapes(f, d);
                }
                Json j = Json::object();
                j.set("thickness", t).set("backstops", backstops).set("seed", seed).set("guard", guard);
                j.set("outcome", outcome).set("message", message).set("free_first", first).set("free_last", last);
                j.set("backstop_touched", touched).set("rows", rows_n);
                j.set("escaped", static_cast<double>(esc.grains)).set("escape_cycle", esc.cycle);
                j.set("escape_x", esc.x).set("escape_y", esc.y).set("escape_record_consistent", esc.consistent);
                runs.push(std::move(j));
            }
    out.set("runs", std::move(runs));
    return out;
}

// The analysis: the table and the criteria from the runs alone.
StudyResult containment_analysis(const Json& in, const StudyContext&) {
    StudyResult r;
    const double edge = in.at("edge").num();
    const int cycles = static_cast<int>(in.at("cycles").num());
    const std::vector<double> seeds = in.at("seeds").nums();
    std::vector<std::vector<std::string>> rows;
    int silent_losses = 0, escapes_with_backstops = 0, backstop_runs = 0, backstop_reached = 0;
    int guard_stops = 0, unrecorded = 0, spec_escapes = 0;
    const Json& runs = in.at("runs");
    for (std::size_t i = 0; i < runs.size(); ++i) {
        const Json& j = runs[i];
        const double t = j.at("thickness").num(), first = j.at("free_first").num(), last = j.at("free_last").num();
        const double touched = j.at("backstop_touched").num(), grains = j.at("escaped").num();
        const bool backstops = j.at("backstops").flag(), guard = j.at("guard").flag();
        const bool consistent = j.at("escape_record_consistent").flag();
        const std::string& outcome = j.at("outcome").str();
        const std::string& message = j.at("message").str();
        const bool contained = outcome == "completed" && first == last && first > 0.0;
        if (!contained && !guard) ++silent_losses;
        if (backstops && !contained) ++escapes_with_backstops;
        if (guard) {
            ++guard_stops;
            if (!consistent || grains == 0.0 || message.find(" left the shear cell") == std::string::npos) ++unrecorded;
            if (t >= 1.0) ++spec_escapes;
        }
        backstop_runs += backstops ? 1 : 0;
        backstop_reached += backstops && touched > 0.0 ? 1 : 0;
        const std::string where =
            guard ? fmt::format("{:.0f} grain{}, cycle {:.2f}, first at x = {:.2f} d, y = {:.2f} d{}", grains,
                                grains == 1.0 ? "" : "s", j.at("escape_cycle").num(), j.at("escape_x").num(),
                                j.at("escape_y").num(), consistent ? "" : " (record does not match the frame)")
                  : std::string("-");
        rows.push_back({fmt::format("{} d", t), backstops ? "on" : "off", fmt::format("{}", j.at("seed").num()), outcome,
                        fmt::format("{:.0f} -> {:.0f}", first, last), fmt::format("{:.0f}", touched), where,
                        message.empty() ? "-" : message.substr(0, 160)});
    }
    r.markdown = fmt::format(
        "Cells of L = {} d at A = 0.10, {} cycles each (omega = 10 pi, the paper's dt), for the wall thicknesses "
        "of spec section 3 (1, 1.25, 1.5 d) and two thinner, porous ones (0.8, 0.9 d) that let grains through, with "
        "and without the backstop planes, seeds {}. \"free grains\" is the time series' `free_inside` at the first "
        "and last row; \"touched\" counts the free grains that ever touched a backstop (with backstops off, nothing "
        "counts). A run without backstops either keeps every grain or stops with the containment error, which lists "
        "every free grain found outside the cell with its position and the cycle; \"escaped\" is the run file's "
        "/cell/escaped (the grains, the cycle as cycles run, 0.15 into the first cycle = 0.15; the first grain's "
        "place, the cell spanning 0 to L in x and y), checked against the frame \"failed\".\n\n{}\n"
        "A free grain reached a backstop in {} of the {} runs with backstops; the guard stopped {} runs without "
        "them, {} of them at the spec's thicknesses (1 d and more).{} The planes are also tested on a wall with a hole in it "
        "(tests/core/test_cell_drive.cpp, \"backstop planes move with their walls, stop grains that pass a hole, "
        "and keep the ledger closed\"), and the guard's list on a cell whose bottom is raised past its lowest free "
        "grains (\"a free grain outside the walls' outer faces stops the run naming it\": every grain outside, and "
        "no other, listed at its position).\n",
        edge, cycles, fmt::join(seeds, ", "),
        md_table({"wall", "backstops", "seed", "outcome", "free grains", "touched a backstop", "escaped", "message"}, rows),
        backstop_reached, backstop_runs, guard_stops, spec_escapes,
        spec_escapes == 0 ? " The random walls of 1 d and more held every grain without the planes: this model does "
                            "not leak there, so the guard is exercised on the porous walls."
                          : "");
    r.check("silent_losses", "runs that lost a grain without the containment error", silent_losses, 0.0, 0.0, "0",
            "a free grain outside the cell is an error, never a silent loss");
    r.check("escapes_with_backstops", "runs with backstops in which a grain left", escapes_with_backstops, 0.0, 0.0, "0",
            fmt::format("a grain that reaches a backstop plane is held by it (reached in {} of {} runs here)",
                        backstop_reached, backstop_runs));
    r.check("guard_exercised", "runs without backstops stopped by the containment guard", guard_stops, 1.0, std::numeric_limits<double>::infinity(),
            ">= 1", "the porous walls let grains out, so the guard is shown to stop the run, not only to exist");
    r.check("escapes_recorded", "guard stops whose list of escaped grains is missing or disagrees with the failed frame",
            unrecorded, 0.0, 0.0, "0",
            "every escaped grain is reported with its cycle and its position, in the message and in /cell/escaped");
    r.check("backstops_exercised", "runs with backstops in which a grain reached a backstop", backstop_reached, 1.0,
            std::numeric_limits<double>::infinity(), ">= 1", "the porous walls bring grains to the planes, so holding them is shown, not assumed");
    r.json.set("backstop_runs", backstop_runs).set("backstop_reached", backstop_reached);
    r.json.set("guard_stops", guard_stops).set("guard_stops_spec_thickness", spec_escapes);
    return r;
}

}  // namespace shearcell::validation
