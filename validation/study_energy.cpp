// Study 3: the energy ledger on a shear run (issue 6). The ledger's system is
// the free grains:
//     dE_kin + dE_spring + dE_grav = W_walls - D_drag (+ W_fluid),
// W_walls the work of every wall grain and backstop on them (it includes the
// load's work, which reaches the grains through the bottom wall), D_drag the
// grains' drag dissipation. The residual (EnergyLedger::residual) is the
// balance error; it is measured over one shear cycle against dt, with the
// paper's drag b and with b = 0 for the grains (the wall keeps its drag N_b b),
// and for the plain velocity-Verlet scheme for comparison.
//
// Without drag the residual of one run is a sum of single-event errors: a
// linear spring's force has a kink at delta = 0, so every contact onset and
// release costs an energy error O(dt^2) whose sign and size depend on where in
// the step the event falls (a random phase), and the runs at different dt
// follow different (chaotic) trajectories with different events. One run per
// dt is then one draw per dt, and the order fitted through six draws scatters
// by several tenths. The b = 0 order is therefore taken from an ensemble of
// independently deposited packings (seeds): at each dt the RMS over seeds of
// the run's max |residual| estimates the scale of the distribution, which is
// what goes as dt^2; the single run of seed 2 (the b = paper's packing) is
// still reported, with every seed's own order as the spread.
//
// Staged: energy_runs (here) runs the sweeps and the gas (DIR/energy.runs.json),
// energy_analysis (energy_analysis.cpp) fits and judges them.
#include "energy_parts.hpp"

#include "cell_fixture.hpp"
#include "study.hpp"

#include "shearcell/core/derived.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

namespace shearcell::validation {

namespace {

CycleRun cycle_run(const CompressedCell& c, CellSimOptions opt, double dt0, std::int64_t steps0, std::int64_t every, int k,
                   bool count_onsets) {
    opt.dt = dt0 / std::ldexp(1.0, k);
    CellSim sim = shear_from(c, opt);
    const EnergyLedger l0 = sim.engine->ledger();
    CycleRun run;
    auto sample = [&] {
        const EnergyLedger& l = sim.engine->ledger();
        run.at.push_back({sim.engine->time(), l.kinetic - l0.kinetic, l.spring - l0.spring, l.gravity - l0.gravity,
                          l.work_driven + l.work_load, l.drag_dissipated, l.fluid_work, l.residual()});
    };
    sample();
    const std::int64_t steps = steps0 << k, per = every << k;
    const auto t0 = std::chrono::steady_clock::now();
    double sum2 = 0.0;
    OnsetCounter counter(c.cfg.material.mass, c.cfg.material.diameter);
    if (count_onsets) counter.after_step(*sim.engine);  // the contacts at the start are not onsets
    for (std::int64_t s = 1; s <= steps; ++s) {
        sim.engine->step();
        if (count_onsets) counter.after_step(*sim.engine);
        const double res = sim.engine->ledger().residual();
        run.max_residual = std::max(run.max_residual, std::abs(res));
        sum2 += res * res;
        if (s % per == 0) sample();
    }
    run.rms_residual = std::sqrt(sum2 / static_cast<double>(steps));
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    run.onsets = counter.count();
    return run;
}

// Contact onsets are counted in the runs k <= count_to_k (-1: none).
std::vector<CycleRun> sweep(const CompressedCell& c, const CellSimOptions& opt, double dt0, std::int64_t steps0,
                            std::int64_t every, int kmax, int count_to_k = -1) {
    std::vector<CycleRun> runs;
    for (int k = 0; k <= kmax; ++k) runs.push_back(cycle_run(c, opt, dt0, steps0, every, k, k <= count_to_k));
    return runs;
}

}  // namespace

// ---- the runs file (DIR/energy.runs.json) ------------------------------------------

namespace {

const std::initializer_list<std::pair<const char*, double Terms::*>> term_fields{
    {"t", &Terms::t},           {"kinetic", &Terms::kinetic}, {"spring", &Terms::spring}, {"gravity", &Terms::gravity},
    {"walls", &Terms::walls},   {"drag", &Terms::drag},       {"fluid", &Terms::fluid},   {"residual", &Terms::residual},
};
const std::initializer_list<std::pair<const char*, double OnsetCount::*>> onset_doubles{
    {"energy", &OnsetCount::energy},   {"energy_free", &OnsetCount::energy_free},
    {"energy2", &OnsetCount::energy2}, {"energy2_free", &OnsetCount::energy2_free},
};

}  // namespace

Json onsets_json(const OnsetCount& o) {
    Json j = Json::object();
    j.set("onsets", o.onsets).set("onsets_free", o.onsets_free);
    for (const auto& [name, m] : onset_doubles) j.set(name, o.*m);
    return j;
}
OnsetCount onsets_from(const Json& j) {
    OnsetCount o;
    o.onsets = static_cast<std::int64_t>(j.at("onsets").num());
    o.onsets_free = static_cast<std::int64_t>(j.at("onsets_free").num());
    for (const auto& [name, m] : onset_doubles) o.*m = j.at(name).num();
    return o;
}

Json runs_json(const std::vector<CycleRun>& runs) {
    Json out = Json::array();
    for (const CycleRun& run : runs) {
        Json j = Json::object();
        for (const auto& [name, m] : term_fields) {
            std::vector<double> v;
            for (const Terms& t : run.at) v.push_back(t.*m);
            j.set(name, v);
        }
        j.set("max_residual", run.max_residual).set("rms_residual", run.rms_residual).set("seconds", run.seconds);
        j.set("onsets", onsets_json(run.onsets));
        out.push(std::move(j));
    }
    return out;
}
std::vector<CycleRun> runs_from(const Json& in) {
    std::vector<CycleRun> out;
    for (std::size_t i = 0; i < in.size(); ++i) {
        const Json& j = in[i];
        CycleRun run;
        run.at.resize(j.at("t").size());
        for (const auto& [name, m] : term_fields) {
            const std::vector<double> v = j.at(name).nums();
            for (std::size_t k = 0; k < run.at.size(); ++k) run.at[k].*m = v.at(k);
        }
        run.max_residual = j.at("max_residual").num();
        run.rms_residual = j.at("rms_residual").num();
        run.seconds = j.at("seconds").num();
        run.onsets = onsets_from(j.at("onsets"));
        out.push_back(std::move(run));
    }
    return out;
}

// The runs: the three sweeps of one cycle, the b = 0 sweep on every seed of the
// ensemble, and the gas (no judgement).
Json energy_runs(const StudyContext& ctx) {
    const double cpu_started = cpu_seconds();
    const bool q = ctx.quick();
    const double omega = 10.0 * std::numbers::pi;  // rad/s: one cycle is 0.2 s
    const std::int64_t per_cycle = 4560;            // the paper's dt, 4.386e-5 s
    const double edge = q ? 5.0 : 8.0, amplitude = 0.1;
    const CompressedCell cell = compressed_cell(cell_config(edge, amplitude, omega, per_cycle, 2), ctx.work / "compress");
    const double dt0 = 2.0 * std::numbers::pi / omega / static_cast<double>(per_cycle);
    const std::int64_t every = 95;  // steps of dt0 between samples: 48 per cycle
    const int kmax = q ? 4 : 5;

    CellSimOptions with_drag;  // the config's wall rtol (1e-7): the ledger books the wall's actual moves
    CellSimOptions no_drag;
    no_drag.drag = false;
    CellSimOptions plain;
    plain.drag_scheme = DragScheme::explicit_half_step;
    Json out = Json::object();
    out.set("edge", edge).set("amplitude", amplitude).set("dt0", dt0).set("kmax", kmax);
    out.set("wall_rtol", cell.cfg.scene.cell.wall_rtol).set("material", material_json(cell.cfg.material));
    out.set("drag", runs_json(sweep(cell, with_drag, dt0, per_cycle, every, kmax)));
    const std::vector<CycleRun> b0 = sweep(cell, no_drag, dt0, per_cycle, every, kmax, 1);
    out.set("no_drag", runs_json(b0));
    out.set("plain", runs_json(sweep(cell, plain, dt0, per_cycle, every, kmax)));
    // The b = 0 ensemble: seed 2 is the sweep above, the others are deposited and compressed as it was.
    const int n_seeds = q ? 6 : 8;
    Json seeds = Json::array();
    for (int i = 1; i <= n_seeds; ++i) {
        const auto seed = static_cast<std::uint64_t>(i);
        Json j = Json::object();
        j.set("seed", static_cast<std::int64_t>(seed));
        if (seed == 2) {
            seeds.push(std::move(j.set("runs", runs_json(b0))));
            continue;
        }
        const CompressedCell other = compressed_cell(cell_config(edge, amplitude, omega, per_cycle, seed),
                                                     ctx.work / fmt::format("compress_seed{}", seed));
        seeds.push(std::move(j.set("runs", runs_json(sweep(other, no_drag, dt0, per_cycle, every, kmax, 1)))));
    }
    out.set("b0_seeds", std::move(seeds));

    // The model's exact case: a gas, where nearly every contact is one binary free-free collision.
    const Material& mat = cell.cfg.material;
    const double n0 = derive(mat, 0.0, dt0, {}).steps_per_collision;  // at dt0
    const std::vector<double> gas_n = q ? std::vector<double>{n0} : std::vector<double>{n0, std::sqrt(2.0) * n0, 2.0 * n0, 25.0};
    const double gas_time = q ? 20.0 : 50.0, gas_phi = 0.2;  // s
    const std::size_t gas_grains = 1000;
    Json gas = Json::array();
    for (const double n : gas_n) {
        const GasCheck g = gas_check(n, gas_phi, gas_time, gas_grains, 7);
        Json x = Json::object();
        x.set("steps_per_collision", g.steps_per_collision).set("phi", g.phi).set("time", g.time);
        x.set("onsets", onsets_json(g.onsets)).set("energy_change", g.energy_change);
        x.set("model_mean", g.model.mean).set("model_rms", g.model.rms).set("coherent", g.coherent).set("random", g.random);
        gas.push(std::move(x));
    }
    out.set("gas", std::move(gas)).set("gas_grains", static_cast<std::int64_t>(gas_grains));
    out.set("cpu_seconds", cpu_seconds() - cpu_started);
    return out;
}

}  // namespace shearcell::validation
