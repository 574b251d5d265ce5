// The hard-sphere limit of what users publish (issue 21): is the paper's k =
// 654 N/m stiff enough for the phi, the compaction per cycle and the
// crystalline fraction of a production run? The cell at A = 0.10, omega = 10 pi
// (the paper's configs) is sheared at k = k_paper x {1, 3, 10, 30} with dt ∝
// 1/sqrt(k) (the paper's 4560 steps per cycle at k_paper, so the steps per
// binary collision stay 21.5), for several seeds. Each seed's cut is shared by
// its k's (deposited at the stiffest k, as in the stiffness study, so the cut
// walls carry no soft-k overlap) and compressed by the protocol at each k
// (`compress_from_cut`). Read at every cycle end (Voronoi analysis, the
// run's own analysis options):
//   - phi: the mean Voronoi local volume fraction with the spec's grain volume
//     (pi d^3/6)(1 - delta_max)^3, and with the nominal pi d^3/6 (the cells alone);
//   - the compaction per cycle: the least-squares slope of phi over cycles 0..C;
//   - the crystalline fraction (ten Wolde bonds) at cycle C.
// Each seed's values are fitted against 1/k and against 1/sqrt(k) (the static
// and the collisional overlap laws); the law with the smaller residual over the
// seed means is used. The bias at k_paper is the fitted X(k_paper) - X(inf),
// one per seed (the k's of a seed share its deposit, so they are paired), given
// as mean and standard error over seeds, and compared with the seed spread (the
// standard deviation over seeds of X at k_paper): what a user's error bar from
// seeds already holds.
#include "cell_fixture.hpp"
#include "stiffness_parts.hpp"
#include "study.hpp"

#include "shearcell/core/error.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <numbers>
#include <string>
#include <vector>

namespace shearcell::validation {
namespace {

struct HardSizes {
    double edge = 5.0;  // L in d
    int cycles = 4;
    std::vector<double> factors{1.0, 3.0, 10.0, 30.0};  // k / k_paper
    std::vector<std::uint64_t> seeds{1, 2, 3};
};
constexpr double amplitude = 0.1, omega = 10.0 * std::numbers::pi;
constexpr std::int64_t base_steps = 4560;  // per cycle at k_paper: the paper's dt

std::int64_t steps_at(double factor) {
    return std::llround(static_cast<double>(base_steps) * std::sqrt(factor));
}

// One seed at one k: the observables at every cycle end (index 0: after compress).
struct HardRun {
    std::vector<double> phi, nominal, crystalline;
    double seconds = 0.0;
    [[nodiscard]] double compaction() const {  // per cycle
        std::vector<double> c(phi.size());
        for (std::size_t i = 0; i < c.size(); ++i) c[i] = static_cast<double>(i);
        return fit_intercept(c, phi, 1).coeffs[1];
    }
};

HardRun run_at(const CompressedCell& c, double factor, double f_dep, int cycles) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::int64_t steps = steps_at(factor);
    CellSimOptions o;
    o.dt = 2.0 * std::numbers::pi / omega / static_cast<double>(steps);
    o.stiffness_factor = factor / f_dep;
    CellSim sim = compress_from_cut(c, o);
    HardRun r;
    const auto read = [&] {
        const VoronoiPhi v = voronoi_phi(sim, c);
        r.phi.push_back(v.phi);
        r.nominal.push_back(v.nominal);
        r.crystalline.push_back(v.crystalline);
    };
    read();
    Engine& e = *sim.engine;
    sim.drive->set_shear(ShearDrive{amplitude, omega}, e.time());
    sim.drive->reinit_wall(e.time());
    for (int cyc = 0; cyc < cycles; ++cyc) {
        e.run(steps);
        sim.drive->reinit_wall(e.time());  // as the protocol does at every cycle end
        read();
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

double mean_of(const std::vector<double>& v) {
    double s = 0.0;
    for (const double x : v) s += x;
    return s / static_cast<double>(v.size());
}
double sd_of(const std::vector<double>& v) {
    if (v.size() < 2) return std::nan("");
    const double m = mean_of(v);
    double s = 0.0;
    for (const double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
}

struct Observable {
    const char* id;    // criterion id stem
    const char* name;  // for the report
    double (*of)(const HardRun&);
};

// One observable's limit: X(k) = X_inf + b x(k), x = (k_paper/k)^p, p = 1 or 1/2.
struct Limit {
    double power = 1.0;                        // the law used
    double residual[2] = {0.0, 0.0};           // rms residual of the seed means' fit, p = 1 and 1/2
    double inf_mean = 0.0, inf_se = 0.0;       // X(k -> inf) over seeds
    double bias_mean = 0.0, bias_se = 0.0;     // X(k_paper) - X(inf), fitted, over seeds
    double at_paper_mean = 0.0, spread = 0.0;  // X at k_paper (measured): mean and sd over seeds
    std::vector<double> means;                 // over seeds, per factor
};

Limit limit_of(const Observable& ob, const std::vector<std::vector<HardRun>>& runs, const HardSizes& sz) {
    Limit l;
    const std::size_t nk = sz.factors.size(), ns = runs.size();
    for (std::size_t k = 0; k < nk; ++k) {
        std::vector<double> v;
        for (std::size_t s = 0; s < ns; ++s) v.push_back(ob.of(runs[s][k]));
        l.means.push_back(mean_of(v));
    }
    const double powers[2] = {1.0, 0.5};
    for (int p = 0; p < 2; ++p) {
        std::vector<double> x;
        for (const double f : sz.factors) x.push_back(std::pow(1.0 / f, powers[p]));
        const Intercept fit = fit_intercept(x, l.means, 1);
        double r2 = 0.0;
        for (std::size_t k = 0; k < nk; ++k) {
            const double e = l.means[k] - (fit.coeffs[0] + fit.coeffs[1] * x[k]);
            r2 += e * e;
        }
        l.residual[p] = std::sqrt(r2 / static_cast<double>(nk));
    }
    l.power = l.residual[1] < l.residual[0] ? 0.5 : 1.0;
    std::vector<double> x, inf, bias, paper;
    for (const double f : sz.factors) x.push_back(std::pow(1.0 / f, l.power));
    for (std::size_t s = 0; s < ns; ++s) {
        std::vector<double> y;
        for (std::size_t k = 0; k < nk; ++k) y.push_back(ob.of(runs[s][k]));
        const Intercept fit = fit_intercept(x, y, 1);
        inf.push_back(fit.coeffs[0]);
        bias.push_back(fit.coeffs[1]);  // x(k_paper) = 1
        paper.push_back(y[0]);
    }
    const double root_n = std::sqrt(static_cast<double>(ns));
    l.inf_mean = mean_of(inf);
    l.inf_se = sd_of(inf) / root_n;
    l.bias_mean = mean_of(bias);
    l.bias_se = sd_of(bias) / root_n;
    l.at_paper_mean = mean_of(paper);
    l.spread = sd_of(paper);
    return l;
}

}  // namespace

// The runs: every seed at every k, what was read at each cycle end.
Json hardsphere_runs(const StudyContext& ctx) {
    HardSizes sz;
    if (!ctx.quick()) {
        sz.edge = 8.0;
        sz.cycles = 30;
        sz.seeds = {1, 2, 3, 4, 5, 6};
    }
    if (sz.factors.front() != 1.0) throw std::logic_error("hardsphere: the first factor must be the paper's k");
    const double f_dep = sz.factors.back();
    Json out = Json::object(), list = Json::array();
    std::vector<double> seeds;
    for (const std::uint64_t s : sz.seeds) seeds.push_back(static_cast<double>(s));
    out.set("edge", sz.edge).set("cycles", sz.cycles).set("factors", sz.factors).set("seeds", seeds);
    std::size_t n_free = 0;
    for (const std::uint64_t seed : sz.seeds) {
        Config cfg = cell_config(sz.edge, amplitude, omega, steps_at(f_dep), seed);
        cfg.material.stiffness *= f_dep;
        const CompressedCell c = compressed_cell(cfg, ctx.work / fmt::format("seed{}", seed));
        for (const Role role : c.state.grains.role) n_free += role == Role::free ? 1 : 0;
        for (const double f : sz.factors) {
            const HardRun h = run_at(c, f, f_dep, sz.cycles);  // a guard's stop fails the study: nothing is left out
            fmt::print("hardsphere: seed {} k = {} k_paper: phi {:.5f} -> {:.5f}, crystalline {:.4f}, {:.1f} s\n", seed,
                       f, h.phi.front(), h.phi.back(), h.crystalline.back(), h.seconds);
            std::fflush(stdout);
            Json j = Json::object();
            j.set("seed", static_cast<std::int64_t>(seed)).set("factor", f).set("phi", h.phi).set("nominal", h.nominal);
            j.set("crystalline", h.crystalline).set("seconds", h.seconds);
            list.push(std::move(j));
        }
    }
    out.set("free_grains", static_cast<double>(n_free) / static_cast<double>(sz.seeds.size()));
    out.set("runs", std::move(list));
    return out;
}

// The analysis: the limits, the biases and the criteria from the runs alone.
StudyResult hardsphere_analysis(const Json& in, const StudyContext& ctx) {
    StudyResult r;
    HardSizes sz;
    sz.edge = in.at("edge").num();
    sz.cycles = static_cast<int>(in.at("cycles").num());
    sz.factors = in.at("factors").nums();
    sz.seeds.clear();
    for (const double s : in.at("seeds").nums()) sz.seeds.push_back(static_cast<std::uint64_t>(s));
    const double n_free = in.at("free_grains").num();
    const double seconds = in.at("seconds").num();
    std::vector<std::vector<HardRun>> runs(sz.seeds.size(), std::vector<HardRun>(sz.factors.size()));  // [seed][factor]
    const Json& list = in.at("runs");
    if (list.size() != sz.seeds.size() * sz.factors.size())
        throw std::runtime_error("hardsphere: the runs file does not hold every seed at every k");
    for (std::size_t i = 0; i < list.size(); ++i) {
        const Json& j = list[i];
        const auto s = static_cast<std::size_t>(std::find(sz.seeds.begin(), sz.seeds.end(),
                                                          static_cast<std::uint64_t>(j.at("seed").num())) - sz.seeds.begin());
        const auto k = static_cast<std::size_t>(std::find(sz.factors.begin(), sz.factors.end(), j.at("factor").num()) -
                                                sz.factors.begin());
        if (s >= sz.seeds.size() || k >= sz.factors.size()) throw std::runtime_error("hardsphere: a run of no listed seed or k");
        runs[s][k] = {j.at("phi").nums(), j.at("nominal").nums(), j.at("crystalline").nums(), j.at("seconds").num()};
    }

    const std::vector<Observable> obs{
        {"phi_compressed", "phi (Voronoi) after compress", [](const HardRun& h) { return h.phi.front(); }},
        {"phi_cycles", "phi (Voronoi) after the cycles", [](const HardRun& h) { return h.phi.back(); }},
        {"phi_nominal_cycles", "phi (Voronoi, grain volume pi d^3/6) after the cycles",
         [](const HardRun& h) { return h.nominal.back(); }},
        {"compaction", "compaction per cycle (slope of phi)", [](const HardRun& h) { return h.compaction(); }},
        {"crystalline", "crystalline fraction after the cycles", [](const HardRun& h) { return h.crystalline.back(); }},
    };
    std::vector<std::vector<std::string>> table, per_k;
    Json limits = Json::object();
    std::vector<Plot> plots;
    for (const Observable& ob : obs) {
        const Limit l = limit_of(ob, runs, sz);
        // No spread and no bias (a fraction that is 0 at every k and seed) is no bias.
        const double ratio = l.bias_mean == 0.0 ? 0.0 : std::abs(l.bias_mean) / l.spread;
        table.push_back({ob.name, l.power == 1.0 ? "1/k" : "1/sqrt(k)", fmt::format("{} / {}", g3(l.residual[0]), g3(l.residual[1])),
                         fmt::format("{} +- {}", g4(l.inf_mean), g3(l.inf_se)), g4(l.at_paper_mean),
                         fmt::format("{} +- {}", g3(l.bias_mean), g3(l.bias_se)), g3(l.spread), fmt::format("{:.2f}", ratio)});
        std::vector<std::string> row{ob.name};
        for (const double m : l.means) row.push_back(g4(m));
        per_k.push_back(std::move(row));
        r.check(fmt::format("{}_bias_within_spread", ob.id),
                fmt::format("|bias at k_paper| / seed spread, {}", ob.name), ratio, 0.0, 1.0, "<= 1",
                "the bias k_paper's softness puts into a published value is smaller than the spread of that value over "
                "seeds, so a user's error bar from seeds already covers it");
        Json j = Json::object();
        j.set("law_power", l.power).set("residual_1_over_k", l.residual[0]).set("residual_1_over_sqrt_k", l.residual[1]);
        j.set("limit", l.inf_mean).set("limit_se", l.inf_se).set("at_k_paper", l.at_paper_mean);
        j.set("bias", l.bias_mean).set("bias_se", l.bias_se).set("seed_spread", l.spread);
        j.set("means", Json::numbers(l.means));
        limits.set(ob.id, std::move(j));
        Plot p{fmt::format("hardsphere_{}.png", ob.id), fmt::format("{} against stiffness", ob.name),
               l.power == 1.0 ? "k_paper / k" : "sqrt(k_paper / k)", ob.name, false, false, {}};
        std::vector<double> x;
        for (const double f : sz.factors) x.push_back(std::pow(1.0 / f, l.power));
        for (std::size_t s = 0; s < runs.size(); ++s) {
            std::vector<double> y;
            for (const HardRun& h : runs[s]) y.push_back(ob.of(h));
            p.series.push_back({fmt::format("seed {}", sz.seeds[s]), x, y, "o:"});
        }
        p.series.push_back({"seed mean", x, l.means, "ks-"});
        p.series.push_back({"limit (fit per seed, mean)", {0.0, 1.0}, {l.inf_mean, l.inf_mean + l.bias_mean}, "r--"});
        plots.push_back(std::move(p));
    }
    r.plots = std::move(plots);
    std::vector<std::string> k_header{"observable (seed mean)"};
    for (const double f : sz.factors) k_header.push_back(fmt::format("k = {} k_paper", f));
    r.markdown = fmt::format(
        "{} mode: cells of L = {} d ({} free grains on average), A = {}, omega = 10 pi rad/s, {} cycles at "
        "k = k_paper x {{{}}} with dt ∝ 1/sqrt(k) ({} steps per cycle at k_paper, so 21.5 steps per binary collision "
        "at every k), seeds {}; each seed's cut is shared by its k's and compressed by the protocol at each. "
        "phi is the mean Voronoi local volume fraction with the spec's grain volume (pi d^3/6)(1 - delta_max)^3, "
        "read after compress (cycle 0) and at every cycle end (and with the nominal grain volume pi d^3/6, the cells "
        "alone: the spec's volume takes about 3 delta_max off every grain, which softens with k too); the compaction per cycle is the least-squares slope "
        "of phi over cycles 0..{}; the crystalline fraction is the ten Wolde one at the last cycle's end. {:.0f} s "
        "in all (the runs).\n\n{}\n"
        "Each seed's values are fitted against x = k_paper/k and against x = sqrt(k_paper/k), X = X_inf + b x; the "
        "law whose fit to the seed means leaves the smaller rms residual is used (both residuals given). The bias "
        "at k_paper is b, the fitted X(k_paper) - X_inf, per seed; mean +- standard error over the seeds. The "
        "seed spread is the standard deviation over seeds of X measured at k_paper, what a user's error bar from "
        "seeds holds. The criterion asks the bias to be within it.\n\n{}\n",
        ctx.quick() ? "Quick" : "Full", sz.edge, n_free, amplitude, sz.cycles, fmt::join(sz.factors, ", "), base_steps,
        fmt::join(sz.seeds, ", "), sz.cycles, seconds, md_table(k_header, per_k),
        md_table({"observable", "law", "rms residual 1/k / 1/sqrt(k)", "limit k -> inf", "at k_paper", "bias at k_paper",
                  "seed spread (sd)", "|bias| / spread"},
                 table));
    r.json.set("limits", std::move(limits)).set("seconds", seconds).set("cycles", sz.cycles).set("edge", sz.edge);
    return r;
}

}  // namespace shearcell::validation
