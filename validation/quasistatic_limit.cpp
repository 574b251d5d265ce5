// The quasistatic study against quasistatic shear by minimization: its report
// section and criteria (study_quasistatic.cpp runs and pairs the variants).
#include "quasistatic_parts.hpp"

#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

namespace shearcell::validation {

namespace {

std::string limit_name(const std::vector<Variant>& variants, std::size_t k) {
    return fmt::format("c({}) - c(quasistatic, {})", rate_name(variants[k].shift), variants.back().quasistatic_steps);
}
// The step-size check: the two finest quasistatic variants (each step half the last's).
std::string step_name(const std::vector<Variant>& variants) {
    return fmt::format("c(quasistatic, {}) - c(quasistatic, {})", variants[variants.size() - 2].quasistatic_steps,
                       variants.back().quasistatic_steps);
}

}  // namespace

std::string quasistatic_limit_section(const QuasistaticSizes& sz, const std::vector<Variant>& variants, std::size_t nl,
                                      std::size_t first_qs, const std::vector<std::vector<RunResult>>& res,
                                      const std::vector<Measure>& measures) {
    const std::size_t nv = variants.size(), ns = res.front().size();
    const double edge_d = sz.edge;
    std::string steps_text;
    std::vector<std::vector<std::string>> rows;
    for (std::size_t v = first_qs; v < nv; ++v) {
        const int n = variants[v].quasistatic_steps;
        const double dtheta = sz.amplitude * 2.0 * std::sin(std::numbers::pi / n);  // largest |theta_k - theta_k-1|
        double steps = 0.0, secs = 0.0;
        for (const RunResult& o : res[v]) {
            steps += o.steps / static_cast<double>(ns * static_cast<std::size_t>(sz.cycles));
            secs += o.seconds / static_cast<double>(ns);
        }
        rows.push_back({variants[v].name, fmt::format("{:.4f}", dtheta), fmt::format("{:.3f}", dtheta * edge_d),
                        fmt::format("{:.0f}", steps), fmt::format("{:.0f}", steps / n), fmt::format("{:.1f}", secs),
                        pm(measures[0].comp[v]), pm(measures[2].comp[v])});
    }
    std::string out = fmt::format(
        "\n**Against quasistatic shear by minimization (the omega -> 0 end, run directly).** From the same "
        "compressed state, {} cycles in which the sidewalls' tilt steps through theta_k = A sin(2 pi k / N), k = 1 "
        "... N per cycle: at each step the free grains move affinely with the cell (each keeps its coordinates along "
        "e_x and along the sidewall direction n(theta) from the hinge line, as the walls' grains do), and then, "
        "with the walls held and the load on, FIRE relaxes them to the protocol's rest criterion (kinetic energy per "
        "grain below scene.cell.settle m g d, the bottom wall in force balance within 1e-3 P L^2; "
        "`quasistatic_step`, validation/cell_fixture.hpp). Every cycle end is at rest at theta = 0, so the two "
        "rest-to-rest measures and the steady one all read packings at rest. Step sizes each half the last show the "
        "limit's own convergence in the step (the check: the two finest). Cost: engine steps per cycle, relaxations included (the slowest continuous rung "
        "takes {} per cycle), and seconds per run of {} cycles:\n\n",
        sz.cycles, steps_of(sz, variants[nl - 1]), sz.cycles);
    out += md_table({"variant", "largest tilt step (rad)", "its affine move at the bottom (d)", "engine steps/cycle",
                     "per tilt step", "s per run", "Voronoi: compaction/cycle", "steady: compaction/cycle"},
                    rows);
    std::vector<std::vector<std::string>> lim_rows;
    for (const Measure& me : measures) {
        if (me.limit.empty()) continue;
        for (std::size_t k = 0; k < nl; ++k)
            lim_rows.push_back({me.key, limit_name(variants, k), e3(me.limit[k].mean), e3(me.limit[k].sd),
                                e3(me.limit[k].se), fmt::format("{:.2f}", std::abs(me.limit[k].mean) / me.limit[k].se),
                                resolved(me.limit[k]) ? "yes" : "no"});
        lim_rows.push_back({me.key, step_name(variants) + " (the step-size check)", e3(me.step.mean),
                            e3(me.step.sd), e3(me.step.se), fmt::format("{:.2f}", std::abs(me.step.mean) / me.step.se),
                            resolved(me.step) ? "yes" : "no"});
    }
    out += "\nThe distance of each rung from the quasistatic limit (the finest step), paired per seed, and the "
           "step-size check:\n\n";
    out += md_table({"measure", "difference", "mean", "spread (sd)", "s.e.", "abs(mean)/s.e.", "resolved"}, lim_rows);
    for (const Measure& me : measures) {
        if (me.limit.empty() || !me.criteria) continue;
        std::string dist;
        for (std::size_t k = 0; k < nl; ++k) dist += fmt::format("{}{:.2e}", k ? ", " : "", me.limit[k].mean);
        const Stats& l0 = me.limit.front();
        const Stats& ll = me.limit.back();
        out += fmt::format(
            "\n**{}**: the distance from the quasistatic limit down the ladder is {} per cycle. At the fast end, {} = "
            "{}; at the slow end, {} = {}. The distance shrinks from the fast end to the slow end by "
            "abs(first) - abs(last) = {}{}. The step-size check {} = {} ({}).",
            me.name, dist, limit_name(variants, 0), pm(l0), limit_name(variants, nl - 1), pm(ll), pm(me.limit_shrink),
            (l0.mean >= 0.0) == (ll.mean >= 0.0)
                ? " (both distances have the same sign, so per seed this is the ladder's whole change c(fastest) - "
                  "c(slowest), signed towards the limit: the limit enters through the direction only)"
                : " (the two distances have opposite signs: the slowest rung lies beyond the limit)",
            step_name(variants), pm(me.step),
            resolved(me.step) ? "resolved: the limit is not converged in the tilt step, so the distances above carry "
                                "that step's error"
                              : fmt::format("not resolved: a step-size error above {:.2e} per cycle is excluded",
                                            std::abs(me.step.mean) + 2.0 * me.step.se));
        if (resolved(l0) && me.limit_shrink.mean > 2.0 * me.limit_shrink.se)
            out += resolved(ll) ? " So the ladder approaches the quasistatic limit (the distance shrinks by more than "
                                  "2 s.e.) but has not reached it at its slowest rung.\n"
                                : " So the compaction per cycle converges to the quasistatic limit as omega falls: the "
                                  "distance is resolved at the fast end, shrinks by more than 2 s.e. of that "
                                  "comparison, and at the slowest rung is within its noise.\n";
        else if (resolved(l0))
            out += " So the fast end is resolved from the limit, but the shrinking of the distance is not "
                   "established at these sizes.\n";
        else
            out += " Even the fastest rung is not resolved from the limit at these sizes.\n";
    }
    return out;
}

void quasistatic_limit_criteria(StudyResult& r, const Measure& me, const std::vector<Variant>& variants, std::size_t nl) {
    if (me.limit.empty()) return;
    constexpr double inf = std::numeric_limits<double>::infinity();
    r.check(me.key + ".limit_resolved", fmt::format("{}: {} in units of its paired s.e. (the fast end's distance from the quasistatic limit)", me.key,
                        limit_name(variants, 0)),
            std::abs(me.limit.front().mean) / me.limit.front().se, 2.0, inf, ">= 2 (resolved)",
            "convergence to the omega -> 0 limit must first be seen as a resolved distance where it is largest (the "
            "fastest rung); below twice its standard error it cannot be told from seed noise");
    r.check(me.key + ".limit_shrinks", fmt::format("{}: abs({}) - abs({}) in units of its paired s.e. (the distance from the quasistatic limit "
                        "shrinks as omega falls)",
                        me.key, limit_name(variants, 0), limit_name(variants, nl - 1)),
            me.limit_shrink.mean / me.limit_shrink.se, 2.0, inf, ">= 2 (shrunk)",
            "convergence as omega -> 0, measured against the limit itself: the slowest rung must be closer to it than "
            "the fastest by more than twice the standard error of that comparison (per seed, so the correlation of "
            "the two distances, which share the quasistatic run, is in it)");
    r.check(me.key + ".limit_step_converged", fmt::format("{}: {} in units of its paired s.e. (the quasistatic limit converged in the tilt step; a "
                        "difference above 2 s.e. = {:.2e} per cycle would be detected)",
                        me.key, step_name(variants), 2.0 * me.step.se),
            std::abs(me.step.mean) / me.step.se, 0.0, 2.0, "<= 2 (agree)",
            "the limit is only a reference if halving its tilt step changes it by less than the noise; agreement "
            "within 2 s.e. says only that no larger step-size error is present");
}

}  // namespace shearcell::validation
