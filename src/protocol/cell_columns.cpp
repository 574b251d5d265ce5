#include "shearcell/protocol/cell_columns.hpp"

#include <cmath>
#include <string>
#include <string_view>
#include <utility>

namespace shearcell {

namespace {

using S = CellRowSample;

double ledger(const S& s, double EnergyLedger::*field) { return s.engine.ledger().*field; }
double residual_per_drag(const S& s) {
    const double drag = s.engine.ledger().drag_dissipated - s.drag_before;
    return drag > 0.0 ? (s.engine.ledger().residual() - s.residual_before) / drag : 0.0;
}
double peak_of(const S& s, ContactKind kind) { return s.overlaps.by_kind[static_cast<std::size_t>(kind)].overlap; }

// A summary value of the row's analysis by name. A mean over no defined grain
// is NaN; n_q_undefined = n_free says so, and the column holds 0.
double summary_value(const S& s, std::string_view name) {
    for (const analysis::SummaryValue& v : *s.analysis)
        if (std::string_view(v.name) == name) return std::isfinite(v.value) ? v.value : 0.0;
    return 0.0;
}

}  // namespace

std::vector<CellColumn> cell_columns(const Config& cfg) {
    std::vector<CellColumn> c{
        {"cycle", "1", "shear cycles completed", [](const S& s) { return s.cycle; }},
        {"time", "s", "simulated time since the start of the cut cell (deposit not counted)",
         [](const S& s) { return s.engine.time(); }},
        {"phi_occupied", "1", "free grains' volume over the region between the walls' inner faces (L x L x height)",
         [](const S& s) { return s.phi_occupied; }},
        {"s", "m", "the bottom wall's coordinate along n", [](const S& s) { return s.q.s; }},
        {"s_dot", "m/s", "its rate", [](const S& s) { return s.q.s_dot; }},
        {"bottom_force", "N", "the grains' push on the bottom wall along n (at rest: -(P L^2 - m_b g))",
         [](const S& s) { return s.drive.bottom_contact_force(); }},
        {"kinetic", "J", "as for box runs", [](const S& s) { return ledger(s, &EnergyLedger::kinetic); }},
        {"spring", "J", "as for box runs (the backstop planes included)", [](const S& s) { return ledger(s, &EnergyLedger::spring); }},
        {"gravity", "J", "as for box runs", [](const S& s) { return ledger(s, &EnergyLedger::gravity); }},
        {"work_driven", "J", "cumulative work of the wall grains on the free grains (trapezoid in space)",
         [](const S& s) { return ledger(s, &EnergyLedger::work_driven); }},
        {"drag_dissipated", "J", "as for box runs", [](const S& s) { return ledger(s, &EnergyLedger::drag_dissipated); }},
        {"fluid_work", "J", "the affine fluid's work through drag, 0 for a still fluid",
         [](const S& s) { return ledger(s, &EnergyLedger::fluid_work); }},
        {"quenched", "J",
         "kinetic energy removed by FIRE in relax phases (scene.cell.relax_method = \"fire\"); a sink of the ledger",
         [](const S& s) { return ledger(s, &EnergyLedger::quenched); }},
        {"ledger_residual", "J", "as for box runs, quenched included", [](const S& s) { return s.engine.ledger().residual(); }},
        {"residual_per_drag", "1",
         "the ledger residual's change since the previous row over the drag dissipated in that interval: the "
         "discretization error of the interval's energy balance, relative (0 where nothing was dissipated, b = 0)",
         [](const S& s) { return residual_per_drag(s); }},
        {"max_overlap", "d", "largest delta over contacts between grains at the row's time (a cycle end, theta = 0)",
         [](const S& s) { return s.engine.contacts().max_overlap; }},
        {"mean_overlap", "d", "mean delta over contacts, at the row's time", [](const S& s) { return s.engine.contacts().mean_overlap(); }},
        {"peak_overlap", "d",
         "the largest overlap at any step since the previous row (exact: every step's force loop; grains and the "
         "backstop planes)",
         [](const S& s) { return s.overlaps.peak; }},
        {"peak_free_free", "d",
         "the largest overlap since the previous row between free grains (sampled every 1/456 cycle, 100 steps at "
         "the paper's dt; core/overlap_monitor.hpp)",
         [](const S& s) { return peak_of(s, ContactKind::free_free); }},
        {"peak_free_top", "d", "the same with the fixed top wall", [](const S& s) { return peak_of(s, ContactKind::free_top); }},
        {"peak_free_side", "d", "the same with a driven sidewall", [](const S& s) { return peak_of(s, ContactKind::free_side); }},
        {"peak_free_bottom", "d", "the same with the loaded bottom wall",
         [](const S& s) { return peak_of(s, ContactKind::free_bottom); }},
        {"peak_x", "d",
         "where the largest sampled contact was: its midpoint in the cell's frame with the shear undone, "
         "x - (y - y_h) tan theta, so x near 0 or L + 2d is next to a sidewall at any tilt",
         [](const S& s) { return s.overlaps.largest().place.x(); }},
        {"peak_y", "d", "its y", [](const S& s) { return s.overlaps.largest().place.y(); }},
        {"overlap_warnings", "1",
         "warnings so far that the largest overlap (the exact peak since the previous sample, or the largest "
         "sampled) passed guard.warn_fraction x guard.hard_overlap; each one a line on stderr with the largest pair "
         "at the sample, what its grains are and where",
         [](const S& s) { return static_cast<double>(s.overlaps.warnings); }},
        {"rebuilds", "1", "neighbour-list builds so far",
         [](const S& s) { return static_cast<double>(s.engine.neighbors().builds()); }},
        {"wall_steps", "1", "cumulative CVODE steps of the wall law", [](const S& s) { return static_cast<double>(s.wall.steps); }},
        {"wall_rhs_evals", "1", "cumulative right-hand-side evaluations of the wall law",
         [](const S& s) { return static_cast<double>(s.wall.rhs_evals); }},
        {"wall_jac_evals", "1", "cumulative CVODE Jacobian evaluations of the wall law",
         [](const S& s) { return static_cast<double>(s.wall.jac_evals); }},
        {"wall_error_test_failures", "1", "cumulative wall steps rejected by the error test",
         [](const S& s) { return static_cast<double>(s.wall.error_test_failures); }},
        {"wall_nonlinear_failures", "1", "cumulative Newton convergence failures of the wall",
         [](const S& s) { return static_cast<double>(s.wall.nonlinear_conv_failures); }},
        {"free_inside", "1",
         "free grains within the walls' outer faces at the row's time (constant: the containment guard stops a run "
         "that loses one)",
         [](const S& s) { return static_cast<double>(s.free_inside); }},
        {"backstop_touched", "1",
         "free grains that ever touched a backstop plane (scene.cell.backstops): how porous the random walls are",
         [](const S& s) { return static_cast<double>(s.drive.backstop_touched().size()); }},
    };
    if (cfg.analysis.enabled) {
        // The structure analysis's summary (notes/analysis.md): the Voronoi phi
        // (the paper's; analysis::summary's phi_mean) and the order and
        // crystallinity, by analysis::summary's names (phi_mean written phi). The
        // Gaussian fits and the thresholds go to the frames only.
        static constexpr std::pair<const char*, const char*> entries[] = {
            {"phi_mean", "the Voronoi volume fraction: mean of phi_local over free grains (the paper's)"},
            {"phi_weighted", "sum V_grain / sum V_cell over free grains (notes/analysis.md)"},
            {"q4_mean", "Steinhardt q4, mean over free grains with q defined (0 if none)"},
            {"q6_mean", "Steinhardt q6, the same"},
            {"w6_mean", "Steinhardt w6, the same"},
            {"n_q_undefined", "free grains whose q is not defined (too few neighbours)"},
            {"n_crystalline", "ten Wolde crystalline grains"},
            {"crystalline_fraction", "their share of the free grains"},
            {"largest_crystallite", "grains in the largest crystallite"},
            {"fcc_fraction", "a-CNA FCC share of the free grains"},
            {"hcp_fraction", "a-CNA HCP share of the free grains"},
        };
        for (const auto& [summary, meaning] : entries) {
            const std::string_view name = summary;
            c.push_back({name == "phi_mean" ? "phi" : summary, "1", std::string("(analysis.enabled) ") + meaning,
                         [name](const S& s) { return summary_value(s, name); }});
        }
    }
    if (cfg.time.dt.automatic)
        c.push_back({"dt", "s",
                     "(time.dt = \"auto\") the grain time step: chosen at the compress and at each shear phase's start "
                     "for time.error_target, a whole number of steps per cycle",
                     [](const S& s) { return s.engine.dt(); }});
    if (cfg.scene.cell.error_check_every > 0) {
        c.push_back({"error_cycle", "1",
                     "(scene.cell.error_check_every) the cycle whose start the last error check reran (0: none yet)",
                     [](const S& s) { return s.error_check.cycle; }});
        c.push_back({"error_dx", "d",
                     "its estimate of the position error 10 binary collision times t_c on: max over free grains of "
                     "|x(dt) - x(dt/2)| x 4/3 (Richardson, order 2)",
                     [](const S& s) { return s.error_check.dx; }});
        c.push_back({"error_dx_rms", "d", "the same, rms over the free grains (what time.dt = \"auto\" targets)",
                     [](const S& s) { return s.error_check.dx_rms; }});
        c.push_back({"error_dphi", "1", "the same for phi_occupied: |phi(dt) - phi(dt/2)| x 4/3",
                     [](const S& s) { return s.error_check.dphi; }});
        c.push_back({"error_order", "1",
                     "log2 of rms|x(dt) - x(dt/2)| / rms|x(dt/2) - x(dt/4)| over the free grains: about 2 when dt is "
                     "in the asymptotic "
                     "range, so that error_dx can be trusted",
                     [](const S& s) { return s.error_check.order; }});
    }
    c.push_back({"grain_steps_per_s", "1/s", "throughput of the last cycle (0 in a failed run's last row)",
                 [](const S& s) { return s.grain_steps_per_s; }});
    return c;
}

}  // namespace shearcell
