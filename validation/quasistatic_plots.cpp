// The quasistatic study's figures (validation/study_quasistatic.cpp).
#include "quasistatic_parts.hpp"

#include <cmath>
#include <fmt/format.h>
#include <string>
#include <vector>

namespace shearcell::validation {

std::vector<Plot> quasistatic_plots(const QuasistaticPlotData& d) {
    const QuasistaticSizes& sz = d.sz;
    const std::vector<Variant>& variants = d.variants;
    const std::size_t nl = d.nl, ns = d.ns, nv = d.nv;
    const auto& res = d.res;
    const std::vector<Measure>& measures = d.measures;
    const std::vector<double>& wl = d.wl;
    const std::vector<double>& kel = d.kel;
    const int relax_shift = d.relax_shift;
    const auto omega_of = [&](const Variant& v) { return std::ldexp(sz.omega, v.shift); };
    std::vector<Plot> out;
    // ---- plots -----------------------------------------------------------------------
    // Error bars are drawn as vertical segments (plot.py draws lines and markers).
    const auto bar = [](double x, double lo, double hi, const std::string& style) {
        return Series{"", {x, x}, {lo, hi}, style};
    };
    // One measure's paired statistics at x: the means (marker style `line`) and
    // +- 2 s.e. bars, in colour C<i>.
    const auto with_bars = [&](Plot& p, std::size_t i, const std::string& name, const std::vector<double>& x,
                               const std::vector<Stats>& st, const std::string& line) {
        const std::string style = fmt::format("C{}", i);
        std::vector<double> y;
        for (const Stats& s : st) y.push_back(s.mean);
        p.series.push_back({name, x, y, style + line});
        for (std::size_t k = 0; k < st.size(); ++k)
            p.series.push_back(bar(x[k], y[k] - 2.0 * st[k].se, y[k] + 2.0 * st[k].se, style + "-"));
    };
    Plot pc{"quasistatic_compaction.png",
            fmt::format("Compaction per cycle (Voronoi phi), A = {}; bars: +- s.e.", sz.amplitude),
            "omega (rad/s)", "Voronoi phi per cycle", true, false, {}};
    {
        const Measure& me = measures[0];
        std::vector<double> m, lo, hi;
        for (std::size_t v = 0; v < nl; ++v) {
            m.push_back(me.comp[v].mean);
            lo.push_back(me.comp[v].mean - me.comp[v].sd);
            hi.push_back(me.comp[v].mean + me.comp[v].sd);
        }
        for (std::size_t s = 0; s < ns; ++s) {
            std::vector<double> y;
            for (std::size_t v = 0; v < nl; ++v) y.push_back(res[v][s].compaction);
            pc.series.push_back({s == 0 ? "seeds" : "", wl, y, "o"});
            pc.series.back().style = "C7o";
        }
        pc.series.push_back({"continuous, rest to rest: mean +- s.e.", wl, m, "k-"});
        for (std::size_t v = 0; v < nl; ++v)
            pc.series.push_back(bar(wl[v], me.comp[v].mean - me.comp[v].se, me.comp[v].mean + me.comp[v].se, "k-"));
        const Measure& sm = measures[2];
        std::vector<double> ms;
        for (std::size_t v = 0; v < nl; ++v) ms.push_back(sm.comp[v].mean);
        std::vector<double> wls;
        for (const double w : wl) wls.push_back(w * 1.04);  // beside the rest-to-rest bars
        pc.series.push_back({"steady (cycles 1 to C, moving): mean +- s.e.", wls, ms, "g-"});
        for (std::size_t v = 0; v < nl; ++v)
            pc.series.push_back(bar(wls[v], sm.comp[v].mean - sm.comp[v].se, sm.comp[v].mean + sm.comp[v].se, "g-"));
        pc.series.push_back({"mean +- spread (sd)", wl, lo, "k:"});
        pc.series.push_back({"", wl, hi, "k:"});
        const double xr = omega_of(variants[nl]) * 1.08;  // beside its continuous partner
        std::vector<double> yr;
        for (std::size_t s = 0; s < ns; ++s) yr.push_back(res[nl][s].compaction);
        pc.series.push_back({fmt::format("relax each cycle (seeds), at {}", rate_name(relax_shift)),
                             std::vector<double>(ns, xr), yr, "rx"});
        pc.series.push_back({"relax each cycle: mean +- s.e.", {xr, xr, xr},
                             {me.comp[nl].mean - me.comp[nl].se, me.comp[nl].mean, me.comp[nl].mean + me.comp[nl].se}, "r_-"});
        // The quasistatic variants have no rate: drawn left of the slowest rung, coarse
        // step first, and the finest as a band across the ladder (mean +- s.e.).
        for (std::size_t v = d.first_qs; v < nv; ++v) {
            const double xq = wl.back() / std::pow(1.5, static_cast<double>(nv - v));
            std::vector<double> yq;
            for (std::size_t s = 0; s < ns; ++s) yq.push_back(res[v][s].compaction);
            pc.series.push_back({v + 1 == nv ? "quasistatic by minimization (seeds), left of the ladder" : "",
                                 std::vector<double>(ns, xq), yq, "b+"});
            pc.series.push_back({v + 1 == nv ? "quasistatic: mean +- s.e. (coarse step left)" : "", {xq, xq, xq},
                                 {me.comp[v].mean - me.comp[v].se, me.comp[v].mean, me.comp[v].mean + me.comp[v].se}, "b_-"});
        }
        if (d.first_qs < nv) {
            const Stats& q = me.comp[nv - 1];
            const std::vector<double> span{wl.back() / 1.6, wl.front() * 1.1};
            pc.series.push_back({"quasistatic limit (finest step): mean +- s.e.", span, {q.mean, q.mean}, "b--"});
            pc.series.push_back({"", span, {q.mean - q.se, q.mean - q.se}, "b:"});
            pc.series.push_back({"", span, {q.mean + q.se, q.mean + q.se}, "b:"});
        }
    }
    out.push_back(std::move(pc));

    // The differences against the rung pair's geometric-mean omega, +- 2 s.e.
    Plot pd{"quasistatic_differences.png",
            "Paired differences of successive rungs, mean +- 2 s.e.",
            "omega of the pair (geometric mean, rad/s)", "D (phi per cycle)", true, false, {}};
    for (std::size_t i = 0; i < measures.size(); ++i) {
        const Measure& me = measures[i];
        std::vector<double> x;
        for (std::size_t k = 0; k < me.diff.size(); ++k)
            x.push_back(std::sqrt(wl[k] * wl[k + 1]) * (0.96 + 0.04 * static_cast<double>(i)));  // side by side
        with_bars(pd, i, me.name, x, me.diff, "o");
    }
    pd.series.push_back({"zero", {wl.back() / 1.2, wl.front() * 1.2}, {0.0, 0.0}, "k:"});
    out.push_back(std::move(pd));

    if (d.first_qs < nv) {
        // Each rung's distance from the quasistatic limit, +- 2 s.e.
        Plot pl{"quasistatic_limit.png",
                fmt::format("Distance from the quasistatic limit ({} steps per cycle), mean +- 2 s.e.",
                            variants.back().quasistatic_steps),
                "omega (rad/s)", "c(omega) - c(quasistatic) (phi per cycle)", true, false, {}};
        for (std::size_t i = 0; i < measures.size(); ++i) {
            const Measure& me = measures[i];
            if (me.limit.empty()) continue;
            std::vector<double> x;
            for (std::size_t k = 0; k < me.limit.size(); ++k) x.push_back(wl[k] * (0.96 + 0.04 * static_cast<double>(i)));
            with_bars(pl, i, me.name, x, me.limit, "o-");
        }
        pl.series.push_back({"zero", {wl.back() / 1.2, wl.front() * 1.2}, {0.0, 0.0}, "k:"});
        out.push_back(std::move(pl));
    }

    Plot pp{"quasistatic_phi.png", "Voronoi phi at the cycle ends, mean over seeds (cycle 0: after compress)", "cycle",
            "phi (Voronoi)", false, false, {}};
    std::vector<double> cyc;
    for (int i = 0; i <= sz.cycles; ++i) cyc.push_back(i);
    for (std::size_t v = 0; v < nv; ++v) {
        std::vector<double> y(cyc.size(), 0.0);
        double fin = 0.0;
        for (std::size_t s = 0; s < ns; ++s) {
            for (std::size_t i = 0; i < cyc.size(); ++i) y[i] += res[v][s].phi_by_cycle[i] / static_cast<double>(ns);
            fin += res[v][s].phi_final / static_cast<double>(ns);
        }
        pp.series.push_back({variants[v].name, cyc, y, fmt::format("C{}o-", v)});
        pp.series.push_back({v + 1 == nv ? "stars: at rest after the last cycle" : "",
                             {static_cast<double>(sz.cycles) + 0.15}, {fin}, fmt::format("C{}*", v)});
    }
    out.push_back(std::move(pp));

    out.push_back({"quasistatic_kinetic.png", "Kinetic energy per grain at the cycle ends (mean over seeds)",
                       "omega (rad/s)", "E_kin per grain (J)", true, true,
                       {{"continuous", wl, kel, "o-"},
                        {"slope 2", {wl.front(), wl.back()}, {kel.front(), kel.front() * std::pow(wl.back() / wl.front(), 2.0)}, "k--"}}});
    return out;
}

}  // namespace shearcell::validation
