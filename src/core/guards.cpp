#include "shearcell/core/guards.hpp"

#include "shearcell/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace shearcell {

void report_non_finite(const Grains& g, StepClock when) {
    struct Field {
        const Eigen::Matrix3Xd* m;
        const char* name;
    };
    const Field fields[] = {{&g.x, "position"}, {&g.v, "velocity"}, {&g.a, "acceleration"}, {&g.f, "force"}};
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        for (const Field& fd : fields)
            for (int c = 0; c < 3; ++c)
                if (!std::isfinite((*fd.m)(c, i)))
                    throw BlowUpError(fmt::format(
                        "step {} (t = {:.6g} s): grain {} ({}) has a non-finite {} ({} = {}); "
                        "the run is stopped before anything non-finite is written",
                        when.step, when.time, g.id[static_cast<std::size_t>(i)],
                        role_name(g.role[static_cast<std::size_t>(i)]), fd.name, "xyz"[c], (*fd.m)(c, i)));
    throw BlowUpError(fmt::format("step {} (t = {:.6g} s): a non-finite value was detected", when.step, when.time));
}

void report_overlap(double overlap, std::int64_t id_i, std::int64_t id_j, double hard_bound, StepClock when,
                    const std::string& who) {
    throw BlowUpError(fmt::format(
        "step {} (t = {:.6g} s): overlap {:.4g} d between grains {} and {} exceeds the hard bound {:.4g} d "
        "(guard.hard_overlap){}; the time step is too large for this stiffness, the load is too high, or the "
        "walls squeeze the grain",
        when.step, when.time, overlap, id_i, id_j, hard_bound, who.empty() ? "" : ": " + who));
}

void check_energy(const EnergyLedger& ledger, const Grains& g, double energy_scale, double growth, StepClock when) {
    const double r = ledger.residual();
    if (!(r > growth * energy_scale)) return;
    Eigen::Index fastest = 0;
    double v2max = -1.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        if (g.role[static_cast<std::size_t>(i)] == Role::free && g.v.col(i).squaredNorm() > v2max) {
            v2max = g.v.col(i).squaredNorm();
            fastest = i;
        }
    throw BlowUpError(fmt::format(
        "step {} (t = {:.6g} s): kinetic energy is rising without a source: the energy ledger residual "
        "{:.4g} J exceeds {:.3g} of the run's energy scale {:.4g} J (guard.energy_growth); "
        "kinetic {:.4g} J, spring {:.4g} J; fastest grain {} at {:.4g} m/s. The time step is likely above "
        "the stability limit",
        when.step, when.time, r, growth, energy_scale, ledger.kinetic, ledger.spring,
        g.id[static_cast<std::size_t>(fastest)], std::sqrt(std::max(v2max, 0.0))));
}

}  // namespace shearcell
