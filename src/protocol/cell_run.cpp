#include "shearcell/protocol/cell_run.hpp"

#include "shearcell/analysis/frame_analysis.hpp"
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/geometry.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/cell/roughness.hpp"
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/core/interrupt.hpp"
#include "shearcell/core/overlap_monitor.hpp"
#include "shearcell/io/analysis_io.hpp"
#include "shearcell/io/contacts_io.hpp"
#include "shearcell/io/implicit_stats_io.hpp"
#include "shearcell/io/progress.hpp"
#include "shearcell/io/scene_setup.hpp"
#include "shearcell/io/wall_roughness_io.hpp"
#include "shearcell/protocol/cell_columns.hpp"
#include "shearcell/protocol/deposit.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <string_view>
#include <cstdint>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <memory>
#include <numeric>
#include <optional>

namespace shearcell {

namespace {

using Clock = std::chrono::steady_clock;

analysis::AnalysisOptions analysis_options(const Config& cfg) {
    analysis::AnalysisOptions o;
    o.diameter = cfg.material.diameter;
    o.neighbors = cfg.analysis.neighbors;
    o.crystal.bond_threshold = cfg.analysis.bond_threshold;
    o.crystal.min_bonds = static_cast<std::size_t>(cfg.analysis.min_bonds);
    o.min_neighbors = static_cast<std::size_t>(cfg.analysis.min_neighbors);
    o.validate();
    return o;
}

// One run of the timeline. The phases are methods; the events are the calls at
// the end of each cycle and phase (see cell_run.hpp for their order).
class CellRun {
public:
    CellRun(const Config& cfg, RunOutput& out, const CellRunControl& control)
        : cfg_(cfg), cc_(cfg.scene.cell), out_(out), control_(control), es_(check_cell_config(cfg)),
          geo_(cell_geometry(cfg)), columns_(cell_columns(cfg)),
          analysis_options_(analysis_options(cfg)),
          monitor_(cfg.guard.warn_fraction * cfg.guard.hard_overlap, cc_.steps_per_cycle) {
        set_steps_per_cycle(cc_.steps_per_cycle);
    }

    CellRunEnd run() {
        try {
            return run_timeline();
        } catch (const ContainmentError& e) {
            const std::string why = fmt::format("{}: {}", progress_text(), e.what());
            record_failure(why);
            record_escapes(e);
            throw ContainmentError(why, e.time(), e.escaped());
        } catch (const BlowUpError& e) {
            record_failure(e.what());
            throw;
        }
    }

private:
    CellRunEnd run_timeline() {
        const auto t0 = Clock::now();
        std::size_t phase = 3;        // the phases after deposit, cut, compress
        std::int64_t phase_done = 0;  // cycles of `phase` already run
        if (control_.resume) {
            resume(*control_.resume);
            phase = static_cast<std::size_t>(control_.resume->phase);
            phase_done = control_.resume->phase_cycles;
        } else {
            deposit_and_cut();
            compress();
            if (end_of_phase(phase)) return CellRunEnd::halted;
        }
        for (; phase < cc_.phases.size(); ++phase, phase_done = 0) {
            if (run_phase(phase, phase_done)) return CellRunEnd::halted;
        }
        frame("final");
        write_integrator_stats(out_, *engine_);  // this process's part of the run
        const std::size_t n_free = engine_->grains().count(Role::free);
        if (fewest_inside_ == n_free)
            fmt::print("containment: all {} free grains inside the cell at every row\n", n_free);
        else
            fmt::print("containment: only {} of {} free grains inside the cell at some row\n", fewest_inside_, n_free);
        const EnergyLedger& l = engine_->ledger();
        fmt::print("ledger: residual {:.3g} J against {:.3g} J dissipated by drag since the cut ({:.3g}); the largest "
                   "residual_per_drag of a row after the first cycle{}: {:.3g}\n",
                   l.residual(), l.drag_dissipated, l.drag_dissipated > 0.0 ? l.residual() / l.drag_dissipated : 0.0,
                   control_.resume ? " run by this process" : "", worst_residual_per_drag_);
        if (cc_.error_check_every > 0)
            fmt::print("error checks: {}{}, at 10 t_c from a cycle's start: positions up to {:.3g} d, "
                       "phi_occupied up to {:.3g} (the last observed order {:.2f}; error_* columns)\n",
                       error_checks_, control_.resume ? " by this process" : "", worst_error_dx_, worst_error_dphi_,
                       error_check_.order);
        fmt::print("backstops: {}\n", !cc_.backstops ? std::string("off")
                                    : fmt::format("{} free grains ever touched one", drive_->backstop_touched().size()));
        fmt::print("cell run: {:.1f} s in all\n", std::chrono::duration<double>(Clock::now() - t0).count());
        return CellRunEnd::completed;
    }

    // One phase after the set-up; true when the run halted in it. Exhaustive
    // over PhaseKind (-Wswitch names a new kind left out here): the set-up
    // kinds stand only in the first three places (the config's check), so
    // meeting one later is a bug, not a config error.
    bool run_phase(std::size_t phase, std::int64_t done) {
        const CellPhase& p = cc_.phases[phase];
        switch (p.kind) {
            case PhaseKind::shear: return shear(phase, shear_cycles(cc_, phase), done);
            case PhaseKind::relax: return relax(phase);
            case PhaseKind::deposit:
            case PhaseKind::cut:
            case PhaseKind::compress: break;
        }
        throw std::logic_error(fmt::format("cell run: phase {} ({}) cannot run after the set-up", phase + 1,
                                           static_cast<int>(p.kind)));
    }

    // A guard stopped the run: the state it stopped in, when it is finite, as a
    // last row (its cycle is fractional) and the frame "failed" with its
    // analysis, so the failure can be looked at. What cannot be written is
    // said and skipped; the guard's error goes on.
    void record_failure(const std::string& why) {
        if (!engine_ || !drive_) return;
        const Grains& g = engine_->grains();
        if (!g.x.allFinite() || !g.v.allFinite()) {
            fmt::print(stderr, "shearcell run: the failed state holds non-finite values; no frame \"failed\"\n");
            return;
        }
        try {
            monitor_.sample(*engine_, *drive_, where("failed"), false);  // the guard reports it
            last_sample_step_ = engine_->step_index();
            row(0.0, cycle_position());
            frame("failed", why);
            fmt::print(stderr, "shearcell run: the state at the failure is the frame \"failed\" (step {})\n",
                       engine_->step_index());
        } catch (const std::exception& ex) {
            fmt::print(stderr, "shearcell run: could not write the failed state: {}\n", ex.what());
        }
    }
    // The cycles run, with the part of the current one: 6.43 is 0.43 into cycle 7.
    [[nodiscard]] double cycle_position() const {
        const double part = shearing_ ? static_cast<double>(engine_->step_index() - cycle_start_step_) /
                                            static_cast<double>(steps_per_cycle_)
                                      : 0.0;
        return static_cast<double>(cycle_) + part;
    }
    // Where the timeline is, for a guard's message.
    [[nodiscard]] std::string progress_text() const {
        if (shearing_) return fmt::format("cycle {} ({:.2f} of it run)", cycle_ + 1, cycle_position() - cycle_);
        return cycle_ == 0 ? std::string("compress (before the first cycle)")
                           : fmt::format("at rest after cycle {}", cycle_);
    }
    void record_escapes(const ContainmentError& e) {
        try {
            write_escapes(out_.root(), e, cycle_position(), engine_ ? engine_->step_index() : std::int64_t{0});
        } catch (const std::exception& ex) {
            fmt::print(stderr, "shearcell run: could not write the escaped grains: {}\n", ex.what());
        }
    }
    // ---- phases ------------------------------------------------------------

    void deposit_and_cut() {
        const Material& mat = cfg_.material;
        const double d = mat.diameter;
        // The container is `margin` wider than the cell on each side and the
        // cell's bottom `margin` above its floor; enough grains that the settled
        // packing (phi ~ 0.6) overfills the cell and a margin above it.
        const double margin = cc_.deposit_margin * d;
        DepositSettings ds;
        ds.width = geo_.lx() + 2.0 * margin;
        ds.depth = geo_.lz();
        ds.seed = cc_.seed;
        ds.settle_fraction = cc_.settle;
        ds.grains = deposit_grains(geo_, margin);
        // The pour is preparation: velocity-Verlet always (cvode-bdf does not
        // include the container's flat walls, and a pour is not stiff), at the
        // cell's dt or at most t_c / 8 (t_c the binary collision time).
        EngineSettings pour = es_;
        pour.method = IntegratorMethod::verlet;
        pour.dt = std::min(es_.dt, std::numbers::pi / std::sqrt(2.0 * scale_stiffness(mat) / mat.mass) / 8.0);
        const DepositResult dep = deposit(mat, cfg_.forces.gravity, pour, ds);
        fmt::print("deposit: {} grains in a container {:.4g} d wide settled in {} steps, top at {:.3f} d\n", ds.grains,
                   ds.width / d, dep.steps, dep.top / d);
        if (dep.top < geo_.ly() + 2.0 * margin)
            throw BlowUpError(fmt::format("deposit: the packing's top ({:.3f} d) is below the cell's top and the margin "
                                          "above it ({:.3f} d)",
                                          dep.top / d, (geo_.ly() + 2.0 * margin) / d));

        cut_ = cut_cell(dep.grains, geo_, Eigen::Vector3d(margin, margin, 0.0));
        const auto counts = count_walls(cut_.wall);
        fmt::print("cut: L = {} d, {} d inside the container, {} grains: {} free, walls left {} right {} bottom {} "
                   "top {}\n",
                   cc_.edge, cc_.deposit_margin, cut_.grains.size(), counts[0], counts[1], counts[2], counts[3],
                   counts[4]);
        check_walls();
        make_drive();
        build_engine(cut_.grains, nullptr);
        if (!cc_.gravity_after_deposit) engine_->set_gravity(0.0);
    }

    // The load ramps from what the bottom carries with the wall held up to P L^2.
    void compress() {
        const Material& mat = cfg_.material;
        choose_dt("compress");
        engine_->step();
        const double n_bottom = static_cast<double>(count_walls(cut_.wall)[static_cast<std::size_t>(WallId::bottom)]);
        weight_ = n_bottom * mat.mass * (cc_.gravity_after_deposit ? cfg_.forces.gravity : 0.0);
        ramp_ = {-drive_->bottom_contact_force() + weight_, load(), engine_->time(), cc_.ramp * mat.mass / mat.drag};
        drive_->set_load(make_wall(engine_->time(), {kin_->s0(), 0.0}), BottomLoad{ramp_, weight_});
        shearing_ = false;
        fmt::print("compress: the load ramps to P L^2 over {:.3g} s, then the packing settles\n", ramp_.duration);
        settle("compress", ramp_.t0 + ramp_.duration);
        fmt::print("compress: at rest at step {}: wall carries {:.6g} N of P L^2 - m_b g = {:.6g} N\n",
                   engine_->step_index(), -drive_->bottom_contact_force(), load() - weight_);
        row(0.0);
        if (cc_.frame_every > 0) frame("cycle_0");
    }

    // `cycles` cycles of theta = A sin(omega (t - t_start)), `done` of them
    // already run (a resumed phase keeps its t_start). Returns true on a halt.
    bool shear(std::size_t phase, std::int64_t cycles, std::int64_t done) {
        if (done == 0) {
            choose_dt("shear");
            start_shear();
        }
        for (std::int64_t c = done + 1; c <= cycles; ++c) {
            const auto tc = Clock::now();
            cycle_clock_ = tc;
            in_cycle_ = true;
            shearing_ = true;
            cycle_start_step_ = engine_->step_index();
            cycles_left_ = cycles - c + 1 + shear_cycles_after(phase);
            if (cc_.error_check_every > 0 && (cycle_ + 1) % cc_.error_check_every == 0) error_check();
            if (control_.phases) engine_->time_phases(true);
            const auto t_steps = Clock::now();
            advance(steps_per_cycle_, where("shear"));
            if (control_.phases) print_phases(std::chrono::duration<double>(Clock::now() - t_steps).count());
            ++cycle_;
            shearing_ = false;
            drive_->reinit_wall(engine_->time());
            if (cc_.relax_each_cycle) {
                // theta(T) = 0: hold the walls there (load on) until at rest, then
                // start the next cycle's theta(t) afresh.
                hold_walls();
                settle("relax", engine_->time());
                start_shear();
            }
            const double secs = std::chrono::duration<double>(Clock::now() - tc).count();
            const double rate =
                static_cast<double>(engine_->grains().size() * static_cast<std::size_t>(steps_per_cycle_)) / secs;
            const bool last = c == cycles;
            if (cycle_ % cc_.sample_every == 0 || last) row(rate);
            if (cc_.frame_every > 0 && cycle_ % cc_.frame_every == 0) frame(fmt::format("cycle_{}", cycle_));
            const CellState q = drive_->state(engine_->time());
            // The paper's phi (Voronoi, the rows' `phi`) when this cycle end was
            // analysed; phi_occupied, the cheap proxy, always, named as such.
            const std::string phi = cfg_.analysis.enabled && analysis_step_ == engine_->step_index()
                                        ? fmt::format("phi = {:.4f}, ", analysis_.phi_mean)
                                        : std::string();
            shear_seconds_ += secs;
            ++shear_cycles_run_;
            const std::int64_t left = cycles - c + shear_cycles_after(phase);
            const double per_cycle = shear_seconds_ / static_cast<double>(shear_cycles_run_);
            const std::string eta =
                left > 0 ? fmt::format(" ({} more: about {})", left, duration_text(per_cycle * static_cast<double>(left)))
                         : std::string();
            // A run that fell back to one thread says so (a busy machine: core/pass_threads.hpp).
            const PassThreads& use = engine_->pass_threads();
            const std::string threads =
                use.reduced() ? fmt::format("; passes on fewer threads, as timed: {} (of {})", use.describe(),
                                            engine_->threads())
                              : std::string();
            status_.clear();
            fmt::print("cycle {}: {:.2f} s{}, {}phi_occupied = {:.4f}, s = {:.6g} m, peak overlap {:.4f} d (largest "
                       "sampled: {} at ({:.2f}, {:.2f}) d){}\n",
                       cycle_, secs, eta, phi, occupied_fraction(*engine_, geo_, *kin_, q), q.s, last_row_.peak,
                       contact_kind_name(last_row_.largest_kind()), last_row_.largest().place.x(),
                       last_row_.largest().place.y(), threads);
            in_cycle_ = false;
            if (finishing_ != 0) {
                // A signal came during the cycle: the checkpoint here (whatever
                // checkpoint_every says), then stop as interrupted.
                (void)(last ? checkpoint(phase + 1, 0) : checkpoint(phase, c));
                throw Interrupted(finishing_, fmt::format(" during cycle {}, stopped at its end with a checkpoint",
                                                          cycle_));
            }
            if (last) return end_of_phase(phase + 1);
            if (cc_.checkpoint_every > 0 && cycle_ % cc_.checkpoint_every == 0 && checkpoint(phase, c)) return true;
        }
        return false;
    }

    // --phases: the cycle's steps, per grain step, by part; "the rest" is the
    // cycle's time outside the engine's step (row samples, the overlap
    // monitor, the live status).
    void print_phases(double seconds) {
        const StepPhases& p = engine_->phase_times();
        const double us = 1e6 / static_cast<double>(std::max<std::int64_t>(p.steps, 1));
        const double rest = seconds - p.total();
        status_.clear();
        const PassThreads& use = engine_->pass_threads();
        fmt::print("cycle {} per step ({} threads{}): drift {:.1f} us, wall drive {:.1f} us, list builds {:.1f} us, "
                   "contacts {:.1f} us, kick {:.1f} us, the rest {:.1f} us\n",
                   cycle_ + 1, engine_->threads(), use.adapting() ? "; passes now on " + use.describe() : "",
                   p.drift * us, p.drive * us, p.neighbours * us, p.contacts * us, p.kick * us, rest * us);
    }

    // Shear cycles in the phases after `phase` (for the cycle line's estimate of what is left).
    [[nodiscard]] std::int64_t shear_cycles_after(std::size_t phase) const {
        std::int64_t n = 0;
        for (std::size_t p = phase + 1; p < cc_.phases.size(); ++p) n += shear_cycles(cc_, p);
        return n;
    }

    // Walls held at theta = 0, load on, until at rest. Returns true on a halt.
    bool relax(std::size_t phase) {
        hold_walls();
        settle("relax", engine_->time());
        drive_->reinit_wall(engine_->time());
        fmt::print("relax: at rest at step {}\n", engine_->step_index());
        row(0.0);
        return end_of_phase(phase + 1);
    }

    // The discretization error at this cycle's start (scene.cell.error_check_every,
    // protocol/cell_parts.hpp check_discretization): copies only, the run untouched.
    void error_check() {
        error_check_ = check_discretization({cfg_, cut_, *kin_, geo_, *drive_, *engine_, es_, ramp_, weight_},
                                            static_cast<double>(cycle_ + 1));
        worst_error_dx_ = std::max(worst_error_dx_, error_check_.dx);
        worst_error_dphi_ = std::max(worst_error_dphi_, error_check_.dphi);
        ++error_checks_;
    }

    // Steps n times, the overlap monitor sampling every sample_steps_ steps and at the end.
    void advance(std::int64_t n, const OverlapMonitor::Where& at) {
        for (std::int64_t done = 0; done < n;) {
            poll_interrupt();  // SIGINT, SIGTERM: finish this cycle, or stop now (core/interrupt.hpp)
            const std::int64_t k = std::min(sample_steps_, n - done);
            engine_->run(k);
            done += k;
            monitor_.sample(*engine_, *drive_, at);
            last_sample_step_ = engine_->step_index();
            if (status_.due()) draw_cycle_status(done, n);
        }
        status_.clear();
    }

    // A first SIGINT or SIGTERM during a shear cycle lets the cycle finish (its
    // end is a restart point: the shear loop writes a checkpoint there and
    // stops); one anywhere else, or a second one, stops the run at this step.
    void poll_interrupt() {
        const int sig = interrupt_signal();
        if (sig == 0) return;
        if (!in_cycle_ || finishing_ != 0) throw Interrupted(sig);
        clear_interrupt();
        finishing_ = sig;
        const double per_cycle = shear_cycles_run_ > 0 ? shear_seconds_ / static_cast<double>(shear_cycles_run_) : 0.0;
        status_.clear();
        fmt::print(stderr, "shearcell run: {}: finishing cycle {}{}, then a checkpoint; {} again stops at once (the "
                   "run then resumes from the last checkpoint)\n",
                   signal_name(sig), cycle_ + 1,
                   per_cycle > 0.0 ? fmt::format(" (a cycle takes about {})", duration_text(per_cycle)) : "",
                   signal_name(sig));
    }

    // The terminal's line during a shear cycle: how far into it, and what the
    // run has left at the mean cycle time so far (or at this cycle's pace).
    void draw_cycle_status(std::int64_t done, std::int64_t n) {
        const double fraction = static_cast<double>(done) / static_cast<double>(n);
        const double per_cycle =
            shear_cycles_run_ > 0 ? shear_seconds_ / static_cast<double>(shear_cycles_run_)
                                  : std::chrono::duration<double>(Clock::now() - cycle_clock_).count() / fraction;
        const double left = per_cycle * (static_cast<double>(cycles_left_) - fraction);
        status_.draw(fmt::format("shear: cycle {}, {:.0f} % of it; {} cycle{} left, about {}", cycle_ + 1,
                                 100.0 * fraction, cycles_left_, cycles_left_ == 1 ? "" : "s", duration_text(left)));
    }

    [[nodiscard]] OverlapMonitor::Where where(const char* phase) const { return {phase, cycle_ + 1, cycle_start_step_}; }

    // The cut walls' roughness: printed, written to /cell/walls, and a wall
    // whose grains lie in a plane refused (scene.cell.wall_check).
    void check_walls() {
        const WallRoughness r = wall_roughness(geo_, cut_.wall, cut_.grains.x);
        write_wall_roughness(out_.root(), r, cc_.deposit_margin);
        fmt::print("walls: distances of the wall grains from their faces, sd: left {:.3f} d, right {:.3f} d, bottom "
                   "{:.3f} d, top {:.3f} d; interior slices {:.3f} d (x), {:.3f} d (y) (random: t/sqrt(12) = {:.3f} "
                   "d); within 0.02 d of the median: {:.0f} %, {:.0f} %, {:.0f} %, {:.0f} % (random: 4 %)\n",
                   r.wall(WallId::left).sd, r.wall(WallId::right).sd, r.wall(WallId::bottom).sd, r.wall(WallId::top).sd,
                   r.interior_x.sd, r.interior_y.sd, r.thickness / std::sqrt(12.0),
                   100.0 * r.wall(WallId::left).near_median, 100.0 * r.wall(WallId::right).near_median,
                   100.0 * r.wall(WallId::bottom).near_median, 100.0 * r.wall(WallId::top).near_median);
        for (const WallId w : cell_walls) {
            if (!r.flat(w)) continue;
            const std::string msg = fmt::format(
                "{}: the {} wall's grains lie in a plane: {:.0f} % of them are within 0.02 d of {:.3f} d from its "
                "face ({:.0f} % or more is flat; 4 % if spread evenly), and their distances have sd {:.3f} d "
                "against {:.3f} d in the interior (roughness {:.2f}). They are the monolayer that settled against "
                "the deposit's container (scene.cell.deposit_margin = {} d), a flat wall that nucleates crystals",
                cfg_.source.string(), wall_name(w), 100.0 * r.wall(w).near_median, r.wall(w).median,
                100.0 * WallRoughness::flat_share, r.wall(w).sd, r.interior(w).sd, r.roughness(w),
                cc_.deposit_margin);
            if (cc_.wall_check == WallCheck::refuse)
                throw InputError(msg + "; give scene.cell.deposit_margin a few d, or scene.cell.wall_check = \"warn\" "
                                       "to run with it");
            fmt::print(stderr, "WARNING: {} (scene.cell.wall_check = \"warn\": running with it)\n", msg);
        }
    }

    // ---- events --------------------------------------------------------------

    // The end of a phase: a row was written; a checkpoint, then maybe a halt.
    // `next` is the phase to continue with.
    bool end_of_phase(std::size_t next) {
        if (cc_.checkpoint_every == 0) return false;
        return checkpoint(next, 0) && next < cc_.phases.size();
    }

    // Writes a checkpoint to continue phase `phase` after `phase_cycles` of its
    // cycles. Returns true if the run halts here.
    bool checkpoint(std::size_t phase, std::int64_t phase_cycles) {
        // The restart point: CVODE fresh at this time. The neighbour list is
        // not rebuilt: the checkpoint holds what rebuilds it as it is
        // (EngineState), so writing one does not change the trajectory.
        drive_->reinit_wall(engine_->time());
        CellCheckpoint c;
        c.phase = static_cast<std::int64_t>(phase);
        c.phase_cycles = phase_cycles;
        c.cycle = cycle_;
        c.rows = static_cast<std::int64_t>(out_.rows());
        c.steps_per_cycle = steps_per_cycle_;
        c.grains = engine_->grains();
        c.engine = engine_->state();
        c.cut = cut_;
        c.shear = drive_->shear();
        c.shear_start = drive_->shear_start();
        c.wall = drive_->wall()->state();
        c.wall_time = drive_->wall()->time();
        c.wall_stats = drive_->wall()->stats();
        c.load = ramp_;
        c.wall_weight = weight_;
        c.backstop_touched = drive_->backstop_touched();
        c.overlaps = monitor_.window();
        out_.checkpoint([&](const h5::Group& root) { write_checkpoint(root, c); });
        const bool halt = control_.halt_after_cycle >= 0 && cycle_ >= control_.halt_after_cycle;
        if (halt) fmt::print("halted at cycle {} (step {}), checkpoint written\n", cycle_, engine_->step_index());
        return halt;
    }

    // A time-series row; `cycle` overrides the cycle column (a failed run's
    // last row, within a cycle).
    void row(double rate, double cycle = -1.0) {
        if (engine_->step_index() != last_sample_step_) monitor_.sample(*engine_, *drive_, where("row"));
        last_sample_step_ = engine_->step_index();
        last_row_ = monitor_.take_row();
        const OverlapMonitor::Window& w = last_row_;
        const CellState q = drive_->state(engine_->time());
        const WallStats ws = drive_->wall() ? drive_->wall()->stats() : WallStats{};  // none before compress's load
        const std::size_t inside = free_inside(q);
        fewest_inside_ = std::min(fewest_inside_, inside);
        std::vector<analysis::SummaryValue> summary;
        if (cfg_.analysis.enabled) summary = analysis::summary(analyze());
        const CellRowSample sample{*engine_, *drive_, q, cycle >= 0.0 ? cycle : static_cast<double>(cycle_),
                                   occupied_fraction(*engine_, geo_, *kin_, q), w, ws, inside,
                                   cfg_.analysis.enabled ? &summary : nullptr, rate, row_ledger_.residual,
                                   row_ledger_.drag, error_check_};
        out_.append_row(sample_row(columns_, sample));
        const EnergyLedger& l = engine_->ledger();
        if (shearing_ || cycle_ > 0) {  // the shear cycles' balance, for the summary line
            const double drag = l.drag_dissipated - row_ledger_.drag;
            const double rel = drag > 0.0 ? std::abs(l.residual() - row_ledger_.residual) / drag : 0.0;
            worst_residual_per_drag_ = std::max(worst_residual_per_drag_, rel);
        }
        row_ledger_ = {l.residual(), l.drag_dissipated};
    }

    // The analysis of the current state, computed once per step index (rows
    // and frames at the same cycle end share it).
    const analysis::FrameAnalysis& analyze() {
        if (analysis_step_ != engine_->step_index()) {
            analysis_ = analysis::analyze_frame(engine_->grains(), frame_box(), analysis_options_);
            analysis_step_ = engine_->step_index();
        }
        return analysis_;
    }

    // Free grains within the walls' outer faces now (the containment guard
    // checks at list builds; this counts at every row, independently).
    [[nodiscard]] std::size_t free_inside(const CellState& q) const {
        const Grains& g = engine_->grains();
        std::size_t n = 0;
        for (Eigen::Index i = 0; i < g.cols(); ++i)
            n += g.role[static_cast<std::size_t>(i)] == Role::free && kin_->contains(g.x.col(i), q) ? 1 : 0;
        return n;
    }

    // The box of a frame and of its analysis: the scene's, widened along the
    // open axes to hold every grain (the bottom wall can pass below y = 0 when
    // the packing dilates at fast shear).
    [[nodiscard]] Box frame_box() const { return enclosing_box(engine_->grains(), engine_->box(), geo_.d); }

    // A frame; `why`, if given, is stored as its attribute `stopped_by` (the failed frame).
    void frame(const std::string& name, const std::string& why = {}) {
        Grains copy = engine_->grains();
        const Box box = frame_box();
        wrap_positions(copy, box);
        const analysis::FrameAnalysis* a = cfg_.analysis.enabled ? &analyze() : nullptr;
        out_.write_frame(name, copy, box, engine_->step_index(), engine_->time(), [&](const h5::Group& frame) {
            if (!why.empty()) frame.set_attr("stopped_by", why);
            if (a) {
                // The frame's rows are the grains in id order (RunOutput::write_frame).
                std::vector<std::int64_t> ids(copy.id.begin(), copy.id.end());
                std::sort(ids.begin(), ids.end());
                write_analysis(frame.create_group("analysis"), *a, {.frame_ids = &ids});
            }
            if (cfg_.output.contacts) write_contacts(frame, *engine_);
        });
    }

    // Steps until at rest, after `not_before` (s): kinetic energy per grain
    // below the tolerance, the wall no faster than a grain with that energy,
    // and the wall in force balance (|Q| < 1e-3 P L^2).
    void settle(const char* phase, double not_before) {
        const double n_free = static_cast<double>(engine_->grains().count(Role::free));
        const RestCriterion rest = RestCriterion::of(cfg_);
        const std::int64_t limit = engine_->step_index() + 200 * steps_per_cycle_;
        // FIRE only in relax phases (compress settles under the ramp by the drag).
        const bool fire = cc_.relax_method == RelaxMethod::fire && std::string_view(phase) == "relax";
        Engine::FireState fire_state;
        auto last_line = Clock::now();
        SettleEta eta;
        bool settling = false;  // past not_before: the ETA counts from here
        while (true) {
            poll_interrupt();
            const std::int64_t chunk = std::max<std::int64_t>(steps_per_cycle_ / 100, 10);
            for (std::int64_t k = 0; k < chunk; ++k) {
                engine_->step();
                if (fire) engine_->fire_update(fire_state);
                if ((k + 1) % sample_steps_ == 0 || k + 1 == chunk) {
                    monitor_.sample(*engine_, *drive_, where(phase));
                    last_sample_step_ = engine_->step_index();
                }
            }
            const double residual = load_residual(*drive_, load(), weight_, engine_->time());
            const double ke = engine_->ledger().kinetic / n_free;
            const double v = std::abs(drive_->state(engine_->time()).s_dot);
            if (engine_->time() > not_before && rest.holds(ke, v, residual)) {
                status_.clear();
                return;
            }
            if (!settling && engine_->time() > not_before) {
                settling = true;
                eta.start(engine_->step_index(), ke);
            }
            if (status_.due()) draw_settle_status(phase, not_before, eta, settling, ke, rest.ke_tol);
            if (Clock::now() - last_line > std::chrono::seconds(10)) {  // alive, in a batch log too
                last_line = Clock::now();
                status_.clear();
                fmt::print("{}: step {}, t = {:.4g} s, kinetic energy per grain {:.3g} J (tolerance {:.3g}), "
                           "|Q|/(P L^2) = {:.3g} (tolerance 1e-3)\n",
                           phase, engine_->step_index(), engine_->time(), ke, rest.ke_tol, residual);
            }
            if (engine_->step_index() > limit)
                throw BlowUpError(fmt::format("{}: not at rest after {} steps: kinetic energy per grain {:.3g} J "
                                              "(tolerance {:.3g}), |ds/dt| = {:.3g} m/s (tolerance {:.3g}), "
                                              "|Q|/(P L^2) = {:.3g} (tolerance 1e-3)",
                                              phase, engine_->step_index(), ke, rest.ke_tol, v, rest.v_tol, residual));
        }
    }

    // The terminal's line while settling: the load ramp's share done (compress),
    // then the kinetic energy against its tolerance with the ETA its decay gives.
    void draw_settle_status(const char* phase, double not_before, const SettleEta& eta, bool settling, double ke,
                            double ke_tol) {
        if (!settling) {
            const double f =
                ramp_.duration > 0.0 ? std::clamp((engine_->time() - ramp_.t0) / ramp_.duration, 0.0, 1.0) : 1.0;
            status_.draw(fmt::format("{}: load ramp {:.0f} % (to t = {:.4g} s), then settling", phase, 100.0 * f,
                                     not_before));
            return;
        }
        const double left = eta.seconds_left(engine_->step_index(), ke, ke_tol);
        status_.draw(fmt::format("{}: settling, kinetic energy per grain {:.3g} J, at rest below {:.3g} J; {}", phase,
                                 ke, ke_tol, left >= 0.0 ? "about " + duration_text(left) + " left" : "no ETA yet"));
    }

    // ---- building and restoring ----------------------------------------------

    void make_drive() {
        kin_ = CellKinematics::from_cut(geo_, cut_.wall, cut_.grains.x);
        drive_ = make_cell_drive(cfg_, cut_, *kin_, cfg_.material);
    }

    void build_engine(const Grains& grains, const EngineState* state) {
        Scene scene = cell_scene(cfg_, geo_, *kin_, grains);
        engine_ = state ? std::make_unique<Engine>(std::move(scene), es_, drive_, *state)
                        : std::make_unique<Engine>(std::move(scene), es_, drive_);
    }

    void resume(const CellCheckpoint& c) {
        check_checkpoint_timeline(cc_, c);
        if (static_cast<std::int64_t>(out_.rows()) != c.rows)
            throw InputError(fmt::format("checkpoint: {} time-series rows in the file, {} recorded at the checkpoint",
                                         out_.rows(), c.rows));
        cut_ = c.cut;
        make_drive();
        drive_->set_shear(c.shear, c.shear_start);
        drive_->set_backstop_touched(c.backstop_touched);
        ramp_ = c.load;
        weight_ = c.wall_weight;
        drive_->set_load(make_wall(c.wall_time, c.wall), BottomLoad{ramp_, weight_});
        drive_->wall()->restore_stats(c.wall_stats);
        if (cfg_.time.dt.automatic && c.steps_per_cycle > 0) {  // the step the phase chose (format 4)
            set_steps_per_cycle(c.steps_per_cycle);
            es_.dt = c.engine.dt;
        }
        build_engine(c.grains, &c.engine);
        // The restored engine's first contacts are the checkpoint step's, whose
        // overlap the window had already taken before it was saved.
        (void)engine_->take_peak_overlap();
        monitor_.restore(c.overlaps);
        last_sample_step_ = c.engine.step;
        cycle_ = c.cycle;
        if (c.rows > 0) {  // residual_per_drag goes on from the checkpoint's last row
            const h5::Group ts = out_.root().open_group("timeseries");
            row_ledger_ = {ts.read_doubles("ledger_residual").back(), ts.read_doubles("drag_dissipated").back()};
            if (cc_.error_check_every > 0)  // the last check's figures go on into the next rows
                error_check_ = {ts.read_doubles("error_cycle").back(), ts.read_doubles("error_dx").back(),
                                ts.read_doubles("error_dx_rms").back(), ts.read_doubles("error_dphi").back(),
                                ts.read_doubles("error_order").back()};
        }
        fmt::print("resume: cycle {}, step {} (t = {:.6g} s), phase {} of {}\n", cycle_, engine_->step_index(),
                   engine_->time(), c.phase + 1, cc_.phases.size());
    }

    void start_shear() {
        drive_->set_shear(ShearDrive{cc_.amplitude, cc_.omega}, engine_->time());
        drive_->reinit_wall(engine_->time());
    }

    // time.dt = "auto": the step for time.error_target from the contact network
    // now, a whole number of steps per cycle (cell_parts.hpp cell_auto_dt); the
    // phase runs on it, and a checkpoint keeps it.
    void choose_dt(const char* phase) {
        if (!cfg_.time.dt.automatic) return;
        const CellAutoDt a = cell_auto_dt(cfg_, *engine_);
        set_steps_per_cycle(a.steps_per_cycle);
        es_.dt = a.auto_dt.choice.dt;
        engine_->set_dt(es_.dt);
        fmt::print("{}: {}{}\n", phase, auto_dt_text(cfg_, a.auto_dt),
                   std::string_view(phase) == "shear" ? fmt::format("; {} steps per cycle", a.steps_per_cycle) : "");
    }

    void set_steps_per_cycle(std::int64_t n) {
        steps_per_cycle_ = n;
        sample_steps_ = std::max<std::int64_t>(1, n / 456);
        monitor_.set_steps_per_cycle(n);
    }

    void hold_walls() {
        drive_->set_shear(ShearDrive{0.0, cc_.omega}, engine_->time());
        drive_->reinit_wall(engine_->time());
    }

    [[nodiscard]] double load() const { return cc_.pressure * geo_.loaded_area(); }

    [[nodiscard]] std::unique_ptr<BottomWall> make_wall(double t, WallState state) const {
        return make_cell_wall(es_.method, cc_.wall_method, cell_wall_settings(cfg_, cut_, *kin_), t, state);
    }

    const Config& cfg_;
    const CellSceneConfig& cc_;
    RunOutput& out_;
    CellRunControl control_;
    EngineSettings es_;
    CellGeometry geo_;
    std::vector<CellColumn> columns_;  // the time series (cell_columns.hpp)
    CutCell cut_;
    std::optional<CellKinematics> kin_;
    std::shared_ptr<CellDrive> drive_;
    std::unique_ptr<Engine> engine_;
    LoadRamp ramp_;
    double weight_ = 0.0;      // N, m_b g
    std::int64_t cycle_ = 0;   // cycles run so far, over all shear phases
    std::size_t fewest_inside_ = SIZE_MAX;
    analysis::AnalysisOptions analysis_options_;
    analysis::FrameAnalysis analysis_;
    std::int64_t analysis_step_ = -1;      // the step analysis_ belongs to
    StatusLine status_;                    // the terminal's progress line (io/progress.hpp)
    bool in_cycle_ = false;                // inside a shear cycle (a signal lets it finish)
    int finishing_ = 0;                    // the signal that asked to stop at this cycle's end
    Clock::time_point cycle_clock_{};      // when this shear cycle started
    std::int64_t cycles_left_ = 0;         // shear cycles left, this one included
    double shear_seconds_ = 0.0;           // wall seconds of the shear cycles run by this process
    std::int64_t shear_cycles_run_ = 0;    // and their number (the cycle line's estimate)
    OverlapMonitor monitor_;
    std::int64_t steps_per_cycle_ = 0;     // scene.cell.steps_per_cycle, or the shear phase's (time.dt = "auto")
    std::int64_t sample_steps_ = 1;        // steps between the monitor's samples
    std::int64_t last_sample_step_ = -1;   // the step of its last sample
    OverlapMonitor::Window last_row_;      // the figures of the last row
    struct RowLedger {
        double residual = 0.0, drag = 0.0;  // J
    };
    RowLedger row_ledger_;                 // the ledger at the last row (residual_per_drag)
    double worst_residual_per_drag_ = 0.0; // the largest |residual_per_drag| of this process's shear rows
    ErrorCheck error_check_;               // the last error check (scene.cell.error_check_every)
    int error_checks_ = 0;                 // checks made by this process
    double worst_error_dx_ = 0.0, worst_error_dphi_ = 0.0;  // their largest estimates
    bool shearing_ = false;                // within a shear cycle (for a failure's cycle)
    std::int64_t cycle_start_step_ = 0;    // the step that cycle began at
};

}  // namespace

CellRunEnd run_cell(const Config& cfg, RunOutput& out, const CellRunControl& control) {
    if (control.halt_after_cycle >= 0 && cfg.scene.cell.checkpoint_every == 0)
        throw InputError(fmt::format("{}: --halt-after-cycle stops at a checkpoint, and scene.cell.checkpoint_every = 0 "
                                     "writes none",
                                     cfg.source.string()));
    return CellRun(cfg, out, control).run();
}

}  // namespace shearcell
