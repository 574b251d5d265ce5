// Study 2: stiffness and the hard-sphere limit. The spring constant k is
// scanned over 2.5 decades around the paper's 654 N/m with dt ∝ 1/sqrt(k)
// (steps per cycle ∝ sqrt(k), rounded to an integer), so every k has the same
// number of steps per binary collision t_c = pi / sqrt(2k/m).
//
// One packing per seed: the deposit and the cut run once, at the stiffest k
// of the scan (`compressed_cell`); at each k a fresh engine takes that cut
// and runs the protocol's compress at its own k and dt (`compress_from_cut`:
// the load ramps to P L^2 over 4 drag times, then at rest), then shear
// cycles, then is brought to rest once more (`settle`). Why not deposit at
// each k: each k would get a different packing, and the seed-to-seed spread of
// phi (several 1e-3 in a small cell) would swamp the softness effect being
// extrapolated. Why the stiffest k: the cut fixes the wall grains where the
// deposit left them, so the deposit's overlaps are frozen into the cell as a
// strain of its fixed walls; compressed at a stiffer k than it was deposited
// at, that strain carries a stress ∝ k on top of the load, and the overlaps
// fall more slowly than 1/k (a deposit at the paper's k gave a slope near
// -0.86 and a virial pressure that grew with k). Deposited at the stiffest k,
// the frozen strain is that of nearly hard spheres, small against every
// load-induced overlap of the scan. (Re-settling the packing compressed at one
// k at the others was tried too and dropped: switching k x 30 on a loaded
// packing turns its overlaps into 30 times the load's forces, and the kicked
// packing resettles looser.)
//
// Why the overlap should scale as 1/k: at rest every contact force is set by
// force balance under the fixed load P L^2 and gravity (contact forces ~ P d^2
// from the load, m g from the weight), independently of k in the hard-sphere
// limit, and a linear spring turns a force F into delta = F / (k d). So the
// mean overlap is P d / k and m g / (k d) up to k-independent factors: slope -1.
//
// During the cycles the study takes the overlap apart by the phase of the
// cycle: at theta = 0 (the walls in the rest geometry and fastest) and at the
// turning points theta = +-A (the walls at rest, the tilt largest), which it
// also quenches (walls held, packing brought to rest), and after the cycles at
// rest. Two parts show: a static one the tilted walls hold (it stays when the
// packing is quenched at a turning point; its ratio to the rest value levels
// off above a few k_paper, and from there it falls as 1/k), and a collisional
// one in the moving packing at theta = 0 that falls more slowly than 1/k
// (collisions at the walls' speed, ∝ k^-1/2, and a k-independent overlap next
// to the hinges), which the time average over the cycles mixes in (so that
// average falls more slowly than 1/k: the criterion on it fails, listed in
// validation/known_failures.txt). The largest overlap over the cycles sits on a
// grain caught next to a hinge.
//
// Staged: stiffness_runs (here) runs every seed and k into the runs file
// DIR/stiffness.runs.json (stiffness_runs.cpp); stiffness_analysis
// (stiffness_analysis.cpp) makes the section and the criteria from it.

#include "study.hpp"

#include "cell_fixture.hpp"
#include "stiffness_parts.hpp"

#include "shearcell/core/error.hpp"

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

namespace shearcell::validation {

namespace {

// Steps per cycle at k = factor x k_paper: ∝ sqrt(k), so dt ∝ 1/sqrt(k).
std::int64_t steps_at(const StiffnessSizes& sz, double factor) {
    return std::max<std::int64_t>(10, std::llround(static_cast<double>(sz.base_steps) * std::sqrt(factor)));
}

// `c` was deposited at k = f_dep x k_paper.
KRun run_k(const CompressedCell& c, const StiffnessSizes& sz, double factor, double f_dep) {
    KRun r;
    r.factor = factor;
    r.omega = sz.omega;
    r.steps_per_cycle = steps_at(sz, factor);
    r.dt = 2.0 * std::numbers::pi / sz.omega / static_cast<double>(r.steps_per_cycle);
    const Material& mat = c.cfg.material;
    r.steps_per_collision = std::numbers::pi / std::sqrt(2.0 * (factor / f_dep) * mat.stiffness / mat.mass) / r.dt;
    const auto t0 = std::chrono::steady_clock::now();
    CellSimOptions o;
    o.dt = r.dt;
    o.stiffness_factor = factor / f_dep;
    // The protocol's compress at this k, from the shared cut.
    CellSim sim = compress_from_cut(c, o);
    r.settle0 = sim.engine->step_index();
    const double drag_time = mat.mass / mat.drag;             // s
    const double period = 2.0 * std::numbers::pi / sz.omega;  // s
    r.rest0 = sample_contacts(sim, c);
    r.phi0 = voronoi_phi(sim, c);

    Engine& e = *sim.engine;
    sim.drive->set_shear(ShearDrive{sz.amplitude, sz.omega}, e.time());
    sim.drive->reinit_wall(e.time());
    constexpr int per_cycle = 8;
    int n = 0;
    for (int cyc = 0; cyc < sz.cycles; ++cyc) {
        for (int j = 0; j < per_cycle; ++j) {
            e.run(r.steps_per_cycle * (j + 1) / per_cycle - r.steps_per_cycle * j / per_cycle);
            const CellSample q = sample_contacts(sim, c);
            r.shear_mean_overlap += q.mean_overlap;
            if (q.max_overlap > r.shear_max_overlap) {
                r.shear_max_overlap = q.max_overlap;
                r.shear_max = q;
            }
            r.shear_kinetic += q.kinetic;
            ++n;
            if (j == 3 || j == 7) {  // theta = 0
                r.zero_mean_overlap += q.mean_overlap / (2.0 * sz.cycles);
                r.zero_kinetic += q.kinetic / (2.0 * sz.cycles);
            } else if (j == 1 || j == 5) {  // theta = +A, -A
                r.turn_mean_overlap[j / 4] += q.mean_overlap / sz.cycles;
                r.turn_kinetic[j / 4] += q.kinetic / sz.cycles;
            }
        }
        sim.drive->reinit_wall(e.time());  // as the protocol does at every cycle end
    }
    r.shear_mean_overlap /= n;
    r.shear_kinetic /= n;
    r.end_cycles = sample(sim, c);
    r.phi_end = voronoi_phi(sim, c);
    r.settle1 = settle(sim, c, 4.0 * drag_time, 200.0 * period);
    r.rest_cycles = sample_contacts(sim, c);
    r.phi_rest = voronoi_phi(sim, c);
    // The turning points quenched: to +A, hold, rest; to -A, hold, rest.
    const std::int64_t quarter = r.steps_per_cycle / 4, half = r.steps_per_cycle / 2;
    sim.drive->set_shear(ShearDrive{sz.amplitude, sz.omega}, e.time());
    sim.drive->reinit_wall(e.time());
    for (int side = 0; side < 2; ++side) {
        e.run(side == 0 ? quarter : half);
        r.arrive[side] = sample(sim, c);
        r.quench_steps[side] = hold_until_rest(sim, c, 4.0 * drag_time, 10.0 * period);
        r.quenched[side] = sample_contacts(sim, c);  // with where its largest overlap sits
        // On from the turning point: theta = A sin(omega (t - t0)) = A at t0 = now - T/4.
        sim.drive->set_shear(ShearDrive{sz.amplitude, sz.omega}, e.time() - 0.25 * period);
        sim.drive->reinit_wall(e.time());
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

}  // namespace

StiffnessSizes stiffness_sizes(bool quick) {
    StiffnessSizes sz;
    if (!quick) {
        sz.edge = 8.0;
        sz.cycles = 3;
        sz.seeds = {1, 2, 3};
        // Up to 300 k_paper: the static overlaps of the sheared packing reach the -1 law only above a few
        // k_paper (its ratio to the rest value levels off there), and the collisional part shows as k^-1/2.
        sz.factors = {0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0};
        // The omega scan on every seed at k_paper and 10 k_paper (issue 21: over at least three seeds; at
        // 100 k_paper, seed 1 alone in the run of 2026-12-18, it cost as much as a seed's whole k scan).
        sz.omega_k = {1.0, 10.0};
        sz.omega_seeds = 3;
    }
    return sz;
}

// The runs: per seed the deposit at the stiffest k, then every k of the scan,
// then (the first omega_seeds seeds) the omega scan; a run a guard stopped is
// kept as its message.
Json stiffness_runs(const StudyContext& ctx) {
    const StiffnessSizes sz = stiffness_sizes(ctx.quick());
    Json runs = Json::array(), omega_runs = Json::array(), stopped = Json::array();
    double deposit_seconds = 0.0;
    std::size_t n_free = 0;
    const auto stop = [&stopped](const std::string& seed, double f, const BlowUpError& err) {
        Json j = Json::object();
        j.set("seed", seed).set("factor", f).set("message", err.what());
        stopped.push(std::move(j));
    };
    for (std::size_t si = 0; si < sz.seeds.size(); ++si) {
        const std::uint64_t seed = sz.seeds[si];
        const auto t0 = std::chrono::steady_clock::now();
        // The deposit at the stiffest k of the scan (see the header comment).
        const double f_dep = sz.factors.back();
        Config cfg = cell_config(sz.edge, 0.0, sz.omega, steps_at(sz, f_dep), seed);
        cfg.material.stiffness *= f_dep;
        const CompressedCell c = compressed_cell(cfg, ctx.work / fmt::format("seed{}", seed));
        deposit_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        for (const Role role : c.state.grains.role) n_free += role == Role::free ? 1 : 0;
        Json per = Json::array();
        for (const double f : sz.factors) {
            KRun k;
            try {
                k = run_k(c, sz, f, f_dep);
            } catch (const BlowUpError& err) {
                // A guard stopped it (at the softest k the overlaps come near the hard bound): it is
                // reported, and left out of the slopes and fits.
                stop(fmt::format("{}", seed), f, err);
                fmt::print("stiffness: seed {} k = {} k_paper: stopped: {}\n", seed, f, err.what());
                continue;
            }
            k.seed = seed;
            fmt::print("stiffness: seed {} k = {} k_paper: {} steps/cycle, phi {:.5f} -> {:.5f}, mean overlap {:.3g}, "
                       "{} contacts, {:.1f} s\n", seed, f, k.steps_per_cycle, k.phi0.phi, k.phi_rest.phi, k.rest0.mean_overlap,
                       k.rest0.contacts, k.seconds);
            std::fflush(stdout);
            per.push(krun_json(k));
        }
        runs.push(std::move(per));
        if (si >= sz.omega_seeds) continue;
        for (const double w : sz.omega_factors)
            for (const double f : sz.omega_k) {
                StiffnessSizes at = sz;
                at.omega = sz.omega * w;
                at.base_steps = std::llround(static_cast<double>(sz.base_steps) / w);  // the same dt
                KRun k;
                try {
                    k = run_k(c, at, f, f_dep);
                } catch (const BlowUpError& err) {
                    stop(fmt::format("{} (omega x {})", seed, w), f, err);
                    continue;
                }
                k.seed = seed;
                fmt::print("stiffness: seed {} k = {} k_paper, omega x {}: mean overlap at theta = 0 {:.3g}, {:.1f} s\n",
                           seed, f, w, k.zero_mean_overlap, k.seconds);
                std::fflush(stdout);
                omega_runs.push(krun_json(k));
            }
    }
    Json out = Json::object();
    out.set("sizes", sizes_json(sz)).set("free_grains", static_cast<double>(n_free) / static_cast<double>(sz.seeds.size()));
    out.set("deposit_seconds", deposit_seconds).set("runs", std::move(runs)).set("omega_runs", std::move(omega_runs));
    out.set("stopped", std::move(stopped));
    return out;
}

}  // namespace shearcell::validation
