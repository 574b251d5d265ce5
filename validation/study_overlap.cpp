// Study 4: overlap bounds. The distribution of contact overlaps during a shear
// run at the paper's parameters against a stated bound, and the hard bound:
// a run whose overlap crosses guard.hard_overlap stops with an error naming
// the pair and the bound. Staged: overlap_runs measures, overlap_analysis
// judges (the runs file DIR/overlap.runs.json).
#include "cell_fixture.hpp"
#include "study.hpp"

#include "shearcell/app/commands.hpp"
#include "shearcell/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <numbers>

namespace shearcell::validation {

namespace {

// Overlaps 1 - r/d (in d) of every listed pair in contact.
void collect_overlaps(const Engine& e, std::vector<double>& out) {
    const Grains& g = e.grains();
    const VerletList& nl = e.neighbors();
    const double d = e.scene().material.diameter;
    const double* table = nl.shift_table();
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::uint32_t j = nl.neighbors()[k];
            const Eigen::Vector3d sh(table + 3 * nl.codes()[k]);
            const double r = (g.x.col(static_cast<Eigen::Index>(i)) - g.x.col(j) - sh).norm();
            if (r < d) out.push_back(1.0 - r / d);
        }
}

}  // namespace

// The runs: the overlaps of one cycle (their statistics and distribution),
// and the two guard stops.
Json overlap_runs(const StudyContext& ctx) {
    const bool q = ctx.quick();
    // The paper's material, P, g and dt (45600 steps per 2 s cycle; the quick
    // cell runs omega = 10 pi with 4560 steps, the same dt, ten times the shear
    // rate: inertial number 6e-3 instead of 6e-4 at A = 0.1, still quasistatic).
    const double edge = q ? 5.0 : 10.0, omega = q ? 10.0 * std::numbers::pi : std::numbers::pi;
    const std::int64_t spc = q ? 4560 : 45600;
    const Config cfg = cell_config(edge, 0.1, omega, spc, 3);
    const CompressedCell cell = compressed_cell(cfg, ctx.work / "compress");
    CellSim sim = shear_from(cell, {});
    std::vector<double> overlaps;
    const int samples = 50;
    double max_seen = 0.0;
    std::vector<double> t_series, max_series, mean_series;
    collect_overlaps(*sim.engine, overlaps);
    const double max_start = overlaps.empty() ? 0.0 : *std::max_element(overlaps.begin(), overlaps.end());
    const std::int64_t shear_start = sim.engine->step_index();
    for (int s = 1; s <= samples; ++s) {
        sim.engine->run(spc / samples);
        const std::size_t before = overlaps.size();
        collect_overlaps(*sim.engine, overlaps);
        double mx = 0.0, sum = 0.0;
        for (std::size_t k = before; k < overlaps.size(); ++k) {
            mx = std::max(mx, overlaps[k]);
            sum += overlaps[k];
        }
        max_seen = std::max(max_seen, mx);
        t_series.push_back(sim.engine->time() * omega / (2.0 * std::numbers::pi));
        max_series.push_back(mx);
        mean_series.push_back(sum / static_cast<double>(std::max<std::size_t>(overlaps.size() - before, 1)));
    }
    double mean = 0.0;
    for (const double v : overlaps) mean += v;
    mean /= static_cast<double>(overlaps.size());
    std::vector<double> sorted = overlaps;
    std::sort(sorted.begin(), sorted.end());
    const double p99 = sorted[static_cast<std::size_t>(0.99 * static_cast<double>(sorted.size() - 1))];
    const double p999 = sorted[static_cast<std::size_t>(0.999 * static_cast<double>(sorted.size() - 1))];

    // PDF on a log-spaced grid (overlaps span decades).
    const int bins = 30;
    const double lo = 1e-6, hi = 0.1;
    std::vector<double> centre, pdf;
    for (int b = 0; b < bins; ++b) {
        const double a = lo * std::pow(hi / lo, static_cast<double>(b) / bins);
        const double z = lo * std::pow(hi / lo, static_cast<double>(b + 1) / bins);
        const auto n = std::count_if(overlaps.begin(), overlaps.end(), [&](double v) { return v >= a && v < z; });
        centre.push_back(std::sqrt(a * z));
        pdf.push_back(static_cast<double>(n) / (static_cast<double>(overlaps.size()) * (z - a)));
    }
    const double pd_k = cfg.scene.cell.pressure * cfg.material.diameter / cfg.material.stiffness;

    // The hard bound in the sheared packing: the same compressed cell sheared
    // again with guard.hard_overlap between the largest overlap at the start
    // of the cycle and the largest during it, so the guard must fire during
    // the shear, on a pair of grains.
    const double bound_shear = 0.5 * (max_start + max_seen);
    std::string stop_shear;
    std::int64_t stop_step = -1;
    {
        CompressedCell guarded = cell;
        guarded.cfg.guard.hard_overlap = bound_shear;
        CellSim g = shear_from(guarded, {});
        try {
            g.engine->run(spc);
        } catch (const BlowUpError& e) {
            stop_shear = e.what();
            stop_step = g.engine->step_index() - shear_start;
        }
    }

    // The same through `shearcell run` from a config: the guard set to half the largest overlap of the cycle.
    // It fires at the first overlap past it, which comes before the cycle (the compressed packing holds more).
    std::string stop;
    {
        const std::filesystem::path dir = ctx.work / "hard";
        std::filesystem::create_directories(dir);
        std::ofstream(dir / "hard.toml") << fmt::format(
            "[scene]\nkind = \"cell\"\n[scene.cell]\nedge = {}\nseed = 3\nomega = {}\nsteps_per_cycle = {}\n"
            "amplitude = 0.1\ncycles = 1\ncheckpoint_every = 0\n[guard]\nhard_overlap = {}\n",
            edge, omega, spc, 0.5 * max_seen);
        RunOptions o;
        o.config = dir / "hard.toml";
        o.out = dir / "out";
        o.force = true;
        try {
            (void)run_command(o);
        } catch (const BlowUpError& e) {
            stop = e.what();
        }
    }
    Json out = Json::object();
    out.set("edge", edge).set("omega", omega).set("steps_per_cycle", spc).set("samples", samples);
    out.set("overlap_scale", pd_k).set("count", static_cast<std::int64_t>(overlaps.size()));
    out.set("mean", mean).set("p99", p99).set("p999", p999).set("max", max_seen).set("max_at_start", max_start);
    out.set("pdf_centre", centre).set("pdf", pdf);
    out.set("cycle", t_series).set("max_by_sample", max_series).set("mean_by_sample", mean_series);
    out.set("shear_hard_bound", bound_shear).set("shear_hard_bound_message", stop_shear);
    out.set("shear_hard_bound_step", stop_step).set("hard_bound_message", stop);
    return out;
}

// The analysis: the bound, the figures and the guard checks from the runs alone.
StudyResult overlap_analysis(const Json& in, const StudyContext&) {
    StudyResult r;
    const double edge = in.at("edge").num(), omega = in.at("omega").num(), pd_k = in.at("overlap_scale").num();
    const auto spc = static_cast<std::int64_t>(in.at("steps_per_cycle").num());
    const int samples = static_cast<int>(in.at("samples").num());
    const auto count = static_cast<std::size_t>(in.at("count").num());
    const double mean = in.at("mean").num(), p99 = in.at("p99").num(), p999 = in.at("p999").num();
    const double max_seen = in.at("max").num(), max_start = in.at("max_at_start").num();
    const std::vector<double> centre = in.at("pdf_centre").nums(), pdf = in.at("pdf").nums();
    const std::vector<double> t_series = in.at("cycle").nums(), max_series = in.at("max_by_sample").nums();
    const std::vector<double> mean_series = in.at("mean_by_sample").nums();
    const double bound_shear = in.at("shear_hard_bound").num();
    const std::string& stop_shear = in.at("shear_hard_bound_message").str();
    const auto stop_step = static_cast<std::int64_t>(in.at("shear_hard_bound_step").num());
    const std::string& stop = in.at("hard_bound_message").str();
    const bool shear_stopped = stop_shear.find("between grains") != std::string::npos &&
                               stop_shear.find("hard bound") != std::string::npos && stop_step > 0 && stop_step <= spc;
    const double bound = 0.05;
    const double pdf_top = *std::max_element(pdf.begin(), pdf.end());
    r.plots.push_back({"overlap_pdf.png", "Contact overlaps over one cycle (paper parameters)", "overlap (d)",
                       "probability density (1/d)", true, true,
                       {{"all contacts, 51 samples", centre, pdf, "o-"},
                        {"stated bound 0.05 d", {bound, bound}, {1e-3, pdf_top}, "r--"},
                        {"P d / k", {pd_k, pd_k}, {1e-3, pdf_top}, "k:"}}});
    r.plots.push_back({"overlap_time.png", "Largest and mean overlap during the cycle", "cycle", "overlap (d)", false,
                       true, {{"max", t_series, max_series, "o-"}, {"mean", t_series, mean_series, "s-"}}});

    r.markdown = fmt::format(
        "A cell of L = {} d at the paper's material, P, g and dt, A = 0.1, compressed and sheared for one cycle "
        "(omega = {:.4g} rad/s); every contact's overlap sampled at {} instants: {} overlaps. P d / k = {:.3g}.\n\n"
        "{}\n"
        "The stated bound is 0.05 d = {:.1f} P d / k: a contact carries a force of order P d^2 (the load over one "
        "grain's area), so overlaps are of order P d / k = {:.2g} d; gravity adds m g / (k d) = 1e-4 d per grain of "
        "depth above. The overlaps' tail falls off exponentially (figure), so the largest of the {} samples is only "
        "{:.1f} times their mean; an overlap past 0.05 d means a force more than ten times the load's share of one "
        "grain, a sign of a wrong dt or k. The default hard bound (guard.hard_overlap = 0.2 d) is four times the "
        "stated one.\n\n"
        "The hard bound, in the sheared packing: the same compressed cell sheared again with guard.hard_overlap = "
        "{:.4g} d, between the largest overlap at the start of the cycle ({:.4g} d) and the largest during it, "
        "stopped {} with: \"{}\"\n\n"
        "The same through `shearcell run`, from a config with guard.hard_overlap = {:.3g} d (half the largest overlap "
        "of the cycle): the guard fires at the first overlap past it, before the cycle begins (the compressed "
        "packing already holds {:.3g} d): \"{}\"\n",
        edge, omega, samples + 1, count, pd_k,
        md_table({"mean", "99 %", "99.9 %", "max"},
                 {{fmt::format("{:.3g} d", mean), fmt::format("{:.3g} d", p99), fmt::format("{:.3g} d", p999),
                   fmt::format("{:.3g} d", max_seen)}}),
        bound / pd_k, pd_k, count, max_seen / mean, bound_shear, max_start,
        stop_step > 0 ? fmt::format("{} steps into the cycle ({:.3f} of it)", stop_step,
                                    static_cast<double>(stop_step) / static_cast<double>(spc))
                      : std::string("(it did not stop)"),
        stop_shear.substr(0, 300), 0.5 * max_seen, max_start, stop.empty() ? "(it did not stop)" : stop.substr(0, 300));
    r.check("largest_overlap", "largest overlap during the cycle (d)", max_seen, 0.0, bound, "< 0.05 d",
            fmt::format("the stated bound, {:.1f} times the overlap scale P d/k at the paper's load: a force past "
                        "ten times the load's share of one grain", bound / pd_k));
    r.check("hard_bound_stop", "sheared packing with the hard bound below its overlaps: stopped during the cycle, naming the pair and "
            "the bound", shear_stopped ? 1.0 : 0.0, 1.0, 1.0, "1",
            "crossing guard.hard_overlap between two grains must stop the run with an error naming it, at the step "
            "it happens");
    r.check("run_command_stop", "run command with the hard bound below its overlaps stopped naming the bound", stop.find("hard bound") != std::string::npos ? 1.0 : 0.0,
            1.0, 1.0, "1", "the config key guard.hard_overlap reaches the guard of a user's run");
    r.json.set("mean", mean).set("p99", p99).set("p999", p999).set("max", max_seen).set("count", static_cast<std::int64_t>(count));
    r.json.set("hard_bound_message", stop).set("shear_hard_bound", bound_shear).set("shear_hard_bound_message", stop_shear);
    r.json.set("shear_hard_bound_step", stop_step).set("max_at_start", max_start);
    return r;
}

}  // namespace shearcell::validation
