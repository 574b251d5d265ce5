// Containment (spec section 3): at A = 0.10, do free grains escape through the
// random wall layers of thickness 1, 1.25 and 1.5 d? With the backstop planes
// none can: the study counts the grains that touched a backstop (how porous
// the walls are). Without them, a grain that leaves stops the run with the
// containment error, and the table says which happened.
#include "study.hpp"

#include "shearcell/app/commands.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"

#include <fmt/format.h>
#include <fstream>

namespace shearcell::validation {

StudyResult study_containment(const StudyContext& ctx) {
    StudyResult r;
    const bool q = ctx.quick();
    const double edge = q ? 5.0 : 8.0;
    const int cycles = q ? 10 : 30;
    const std::vector<std::uint64_t> seeds = q ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2, 3};
    std::vector<std::vector<std::string>> rows;
    Json runs = Json::array();
    int silent_losses = 0, escapes_with_backstops = 0, backstop_runs = 0, backstop_reached = 0;
    for (const double t : {1.0, 1.25, 1.5})
        for (const bool backstops : {true, false})
            for (const std::uint64_t seed : seeds) {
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
                try {
                    (void)run_command(o);
                } catch (const BlowUpError& e) {
                    outcome = "stopped";
                    message = e.what();
                }
                const std::filesystem::path file = dir / "out" / "run.h5";
                double first = 0.0, last = 0.0, touched = 0.0, rows_n = 0.0;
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
                }
                const bool contained = outcome == "completed" && first == last && first > 0.0;
                const bool named = outcome == "stopped" && message.find("has left the shear cell") != std::string::npos;
                if (!contained && !named) ++silent_losses;
                if (backstops && !contained) ++escapes_with_backstops;
                backstop_runs += backstops ? 1 : 0;
                backstop_reached += backstops && touched > 0.0 ? 1 : 0;
                rows.push_back({fmt::format("{} d", t), backstops ? "on" : "off", fmt::format("{}", seed), outcome,
                                fmt::format("{:.0f} -> {:.0f}", first, last), fmt::format("{:.0f}", touched),
                                message.empty() ? "-" : message.substr(0, 160)});
                Json j = Json::object();
                j.set("thickness", t).set("backstops", backstops).set("seed", static_cast<std::int64_t>(seed));
                j.set("outcome", outcome).set("message", message).set("free_first", first).set("free_last", last);
                j.set("backstop_touched", touched).set("rows", rows_n);
                runs.push(std::move(j));
            }
    r.markdown = fmt::format(
        "Cells of L = {} d at A = 0.10, {} cycles each (omega = 10 pi, the paper's dt), for the wall thicknesses "
        "of spec section 3, with and without the backstop planes, seeds {}. \"free grains\" is the time series' "
        "`free_inside` at the first and last row; \"touched\" counts the free grains that ever touched a backstop "
        "(with backstops off, nothing counts). A run without backstops either keeps every grain or stops with the "
        "containment error naming the grain.\n\n{}\n"
        "A free grain reached a backstop in {} of the {} runs with backstops{}. The planes themselves are tested on "
        "a wall with a hole in it (tests/core/test_cell_drive.cpp, \"backstop planes move with their walls, stop "
        "grains that pass a hole, and keep the ledger closed\": without them the grains run out and the "
        "containment guard stops the run; with them every grain stays in and is pushed back).\n",
        edge, cycles, fmt::join(seeds, ", "),
        md_table({"wall", "backstops", "seed", "outcome", "free grains", "touched a backstop", "message"}, rows),
        backstop_reached, backstop_runs,
        backstop_reached == 0 ? ": the random walls alone held every grain, so the second criterion below is not "
                                "exercised by these runs"
                              : "");
    r.check("silent_losses", "runs that lost a grain without the containment error", silent_losses, 0.0, 0.0, "0",
            "a free grain outside the cell is an error, never a silent loss");
    r.check("escapes_with_backstops", "runs with backstops in which a grain left", escapes_with_backstops, 0.0, 0.0, "0",
            fmt::format("a grain that reaches a backstop plane is held by it (reached in {} of {} runs here; the "
                        "planes' own test is named in the text)", backstop_reached, backstop_runs));
    r.json.set("backstop_runs", backstop_runs).set("backstop_reached", backstop_reached);
    r.json.set("runs", std::move(runs));
    return r;
}

}  // namespace shearcell::validation
