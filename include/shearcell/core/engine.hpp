#pragma once
// The engine advances a scene by fixed steps. The step pipeline, in order:
//   1. drift      x_{n+1} from x_n, v_n, a_n (free); driven grains move with their
//                 velocity, or a Drive places them at t_{n+1}; fixed grains stay
//   2. neighbours rebuild (wrap, spatial reorder, cell list, Verlet list) when the
//                 largest displacement since the last build exceeds skin / 2
//   3. contacts   F_c(x_{n+1}) from the one pair loop
//   4. kick       v_{n+1}, a_{n+1} (implicit trapezoidal drag, gravity, fluid)
//   5. ledger     state energies and trapezoidal path integrals
//   6. guards     non-finite values, hard overlap bound, energy without a source
// With settings.method = cvode_bdf, steps 1 and 4 are one ImplicitIntegrator
// advance over [t_n, t_{n+1}] (CVODE takes its own steps inside; dt is only the
// interval at which the engine samples, books the ledger and runs the guards),
// the path integrals of the ledger come from the integrator, and the list is
// rebuilt by the integrator, without reordering. A Drive's walls and its own
// degrees of freedom (the loaded bottom wall) are part of the implicit system;
// after each advance the drive adopts the integrator's state (Drive::adopt). With dynamics = overdamped and
// method = verlet, steps 1 and 4 are a forward-Euler step (integrate/overdamped.hpp).
// See notes/ARCHITECTURE.md for how to add a force term or an observable.
#include "shearcell/contact/pair_loop.hpp"
#include "shearcell/core/contact_model.hpp"
#include "shearcell/core/drive.hpp"
#include "shearcell/core/guards.hpp"
#include "shearcell/core/pass_threads.hpp"
#include "shearcell/core/scene.hpp"
#include "shearcell/integrate/implicit_integrator.hpp"
#include "shearcell/integrate/ledger.hpp"
#include "shearcell/integrate/method.hpp"
#include "shearcell/integrate/verlet.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace shearcell {

// Everything besides the grains that the next step depends on, for a
// checkpoint. With the grains (x, v, a, f, image, in the engine's order) it
// restarts the run bit-for-bit at any step: the neighbour list is rebuilt
// from its last build's positions (list_reference) and continues with the
// motion since (list_displacement). Without those two (a state written
// right after rebuild_now()), the list is built from the grains' positions.
struct EngineState {
    std::int64_t step = 0;
    std::int64_t builds = 0;     // neighbour-list builds so far (a time-series column)
    double gravity = 0.0;        // m/s^2, as set_gravity left it
    EnergyLedger ledger;
    KickResult last_kick{};      // step-end powers of the last step (trapezoid's left end)
    double drive_power = 0.0;    // W, the drive's walls' power at the last step end
    double gravity0 = 0.0;       // J
    double energy_scale = 0.0;   // J
    Eigen::Matrix3Xd list_reference;     // m, the grains at the last list build (VerletList::reference())
    Eigen::Matrix3Xd list_displacement;  // m, their motion since (VerletList::displacement())
    // The clock (Engine::set_dt): time = time_origin + (step - step_origin) dt.
    // dt = 0 (a checkpoint from before set_dt existed): the settings' dt, origin 0.
    double dt = 0.0;             // s
    double time_origin = 0.0;    // s
    std::int64_t step_origin = 0;
};

struct EngineSettings {
    double dt;             // s
    double skin;           // m, Verlet list skin
    double hard_overlap;   // in d: overlap that stops the run
    double energy_growth;  // fraction of the energy scale the ledger residual may reach
    DragScheme drag_scheme = DragScheme::trapezoidal;  // the validation harness compares the plain scheme
    IntegratorMethod method = IntegratorMethod::verlet;
    Dynamics dynamics = Dynamics::inertial;
    ImplicitTolerances tolerances{};  // cvode_bdf only
    // Threads of the contact-force pass (contact/pair_loop.hpp); every count
    // gives the same result to the bit. 0: default_threads() (core/threads.hpp).
    int threads = 0;
};

// Owns the implicit integrator. CVODE's state cannot be cloned, so copying an
// Engine that has one throws std::logic_error; a Verlet engine copies freely.
class ImplicitSlot {
public:
    ImplicitSlot() = default;
    ImplicitSlot(const ImplicitSlot& o) { refuse(o); }
    ImplicitSlot& operator=(const ImplicitSlot& o) {
        refuse(o);
        ptr.reset();
        return *this;
    }
    ImplicitSlot(ImplicitSlot&&) noexcept = default;
    ImplicitSlot& operator=(ImplicitSlot&&) noexcept = default;
    ~ImplicitSlot() = default;
    std::unique_ptr<ImplicitIntegrator> ptr;

private:
    static void refuse(const ImplicitSlot& o) {
        if (o.ptr) throw std::logic_error("an Engine with the cvode-bdf integrator cannot be copied");
    }
};

// Wall time spent in each part of the explicit (velocity-Verlet) steps since
// Engine::time_phases(true), for `bench` and `run --phases`: where a step's
// time goes and which parts gain from threads (notes/performance.md).
struct StepPhases {
    double drift = 0.0;       // s: positions, and the rebuild test's displacements
    double drive = 0.0;       // s: the drive places its grains (the cell: the bottom wall's CVODE advance and the walls)
    double neighbours = 0.0;  // s: list rebuilds
    double contacts = 0.0;    // s: contact forces, flat walls and the drive's backstops
    double kick = 0.0;        // s: velocities and accelerations
    std::int64_t steps = 0;

    [[nodiscard]] double total() const { return drift + drive + neighbours + contacts + kick; }
    StepPhases& operator+=(const StepPhases& o) {
        drift += o.drift;
        drive += o.drive;
        neighbours += o.neighbours;
        contacts += o.contacts;
        kick += o.kick;
        steps += o.steps;
        return *this;
    }
};

class Engine {
public:
    // `drive`: the prescribed motion of the driven grains (null: they keep their
    // velocity). It places them at t = 0 before the first neighbour build.
    Engine(Scene scene, const EngineSettings& settings, std::shared_ptr<Drive> drive = nullptr);

    void step();
    void run(std::int64_t steps) {
        for (std::int64_t s = 0; s < steps; ++s) step();
    }

    // Restarts from a checkpoint: `scene.grains` holds the grains as saved and
    // `state` the rest (EngineState). The drive must already be in its saved
    // state. Throws InputError when the saved order does not survive the list
    // build (a state without the list's positions not written right after
    // rebuild_now()).
    Engine(Scene scene, const EngineSettings& settings, std::shared_ptr<Drive> drive, const EngineState& state);

    // Wraps, reorders and rebuilds the neighbour list now (between steps), so
    // that a run resumed from this point builds the same list in the same order.
    void rebuild_now();
    [[nodiscard]] EngineState state() const;

    // One FIRE velocity update between steps (Bitzek et al., PRL 97, 170201
    // (2006)), on the free grains, with the time step held fixed (so cycle ends
    // stay exact steps): with F = m a the total force and P = F . v, the
    // velocities are mixed towards F, v <- (1 - alpha) v + alpha |v| F/|F|, and
    // after N_min steps with P > 0 alpha shrinks by f_alpha; when P <= 0 every
    // free velocity is zeroed and alpha restarts. The kinetic energy this
    // changes is booked in the ledger (quenched), and the accelerations are
    // recomputed (the drag depends on v).
    // An imposed deformation between steps (athermal quasistatic shear: an
    // affine step of the free grains with the walls, then a minimization):
    // `move` edits the free grains' positions (m; velocities are kept), the
    // drive places its grains at time() in the state it has now (it may have
    // been changed since the last step, e.g. a new tilt), the list is rebuilt
    // and the forces recomputed. The change of the state energies is booked as
    // work by the driven motion (ledger.work_driven), so the balance closes.
    // Verlet only (std::logic_error with cvode-bdf: CVODE's history would be void).
    void impose(const std::function<void(Grains&)>& move);

    struct FireState {
        double alpha = 0.1;    // alpha0
        int positive = 0;      // steps with P > 0 since the last restart
    };
    void fire_update(FireState& state);

    // Switches gravity (m/s^2) between steps, e.g. off after a deposition. The
    // ledger's reference energy moves with the gravitational energy, so the
    // switch itself creates no residual; accelerations are recomputed.
    void set_gravity(double gravity);

    [[nodiscard]] const Grains& grains() const { return scene_.grains; }
    [[nodiscard]] const Scene& scene() const { return scene_; }
    [[nodiscard]] const Box& box() const { return scene_.box; }
    [[nodiscard]] const EnergyLedger& ledger() const { return ledger_; }
    // All statistics of the current contacts (count and mean overlap are
    // computed on first use after each step: the force loop does not count).
    [[nodiscard]] const ContactStats& contacts() const;
    [[nodiscard]] const VerletList& neighbors() const { return nl_; }
    [[nodiscard]] int threads() const { return threads_; }
    // The largest overlap (in d) at any step end since the last take_peak_overlap()
    // (grain pairs, and the scene's and the drive's flat walls): exact, from
    // every step's force loop. Returns it and starts over from 0.
    double take_peak_overlap() { return std::exchange(peak_overlap_, 0.0); }
    [[nodiscard]] double peak_overlap() const { return peak_overlap_; }
    // "a free grain at (1.020, 3.500, 0.700) d": what the grain at index i is
    // (Drive::grain_label) and where, in units of d, for messages.
    [[nodiscard]] std::string describe_grain(Eigen::Index i) const;
    [[nodiscard]] std::int64_t step_index() const { return step_; }
    // t = t_origin + (step - step_origin) dt: step x dt until set_dt moves the origin.
    [[nodiscard]] double time() const { return time_origin_ + static_cast<double>(step_ - step_origin_) * params_.dt; }
    [[nodiscard]] double dt() const { return params_.dt; }
    // A new time step from the next step on (between steps; velocity-Verlet
    // and overdamped stepping, whose steps depend on the state at their start
    // alone): the clock goes on from time() at dt. time.dt = "auto" in a cell
    // chooses a step at each phase start (protocol/cell_run.cpp). cvode-bdf
    // (dt is its sampling interval, its history tied to it): std::logic_error.
    void set_dt(double dt);
    // J: the energy the ledger residual is measured against (guards, reports).
    [[nodiscard]] double energy_scale() const { return energy_scale_; }
    // The implicit integrator (null with method = verlet).
    [[nodiscard]] const ImplicitIntegrator* implicit() const { return implicit_.ptr.get(); }
    // Its work counters over every integrator this engine made (it makes a new
    // one whenever the drive's law changes, the grains are reordered, gravity is
    // switched or FIRE changes the velocities: CVODE's history is void there).
    [[nodiscard]] ImplicitStats implicit_stats() const;
    [[nodiscard]] const EngineSettings& settings() const { return settings_; }
    // Starts (or stops) timing the explicit steps' parts, from zero; the cost
    // is a clock read per part.
    void time_phases(bool on) {
        time_phases_ = on;
        phases_ = {};
    }
    [[nodiscard]] const StepPhases& phase_times() const { return phases_; }
    // The thread count each explicit-step pass runs on now (core/pass_threads.hpp).
    [[nodiscard]] const PassThreads& pass_threads() const { return pass_threads_; }

private:
    // The members from a scene, before start() (both public constructors).
    struct Unstarted {};
    Engine(Scene scene, const EngineSettings& settings, std::shared_ptr<Drive> drive, Unstarted);

    // The first placement, list build (from `list`'s saved positions if given,
    // see EngineState), forces and ledger at step_.
    void start(const EngineState* list = nullptr);
    void follow_fluid();  // an affine fluid's shear rate from the drive, at time()
    void update_contacts();
    // The end of every step kind: the step-end powers become the next step's left
    // ends, the energy scale follows, and the energy guard runs.
    void close_step(const KickResult& kr);
    void update_energy_scale();
    void reject_coincident_grains() const;
    double place_driven();  // returns the largest |displacement since build|^2 of driven grains
    void step_implicit();
    // A fresh implicit integrator from the current state (the ledger's path
    // integrals continue from their current values), when there is none, it
    // is stale, or the drive's law changed.
    void ensure_implicit();
    void step_overdamped();
    KickResult rates();     // a (inertial) or v = dx/dt (overdamped) at the current state

    Scene scene_;
    EngineSettings settings_;
    StepParams params_;
    double time_origin_ = 0.0;       // s, time() at step_origin_ (set_dt)
    std::int64_t step_origin_ = 0;
    ContactModel law_;
    VerletList nl_;
    EnergyLedger ledger_;
    ContactStats contacts_;              // from the force loop: energy, max overlap
    int threads_ = 1;                    // of the contact-force pass (settings.threads resolved)
    PassThreads pass_threads_;           // of each explicit-step pass: threads_ or one
    ContactBuffers contact_buffers_;     // the chunked force pass's scratch (and its index, threads_ > 1)
    mutable ContactStats full_stats_;
    mutable std::int64_t full_stats_step_ = -1;
    KickResult last_kick_{};
    double drive_power_ = 0.0;           // W, DriveForces::power at the current step end
    std::shared_ptr<Drive> drive_;
    ImplicitSlot implicit_;
    ImplicitStats implicit_banked_;      // counters of the integrators before the current one
    LedgerIntegrals implicit_base_;      // J: the path integrals when the current one started
    std::uint64_t implicit_epoch_ = 0;   // the drive's epoch it was made for
    bool implicit_stale_ = false;        // the state changed under it between steps
    // The driven grains' indices in the current order (ascending), their ids checked.
    [[nodiscard]] const std::vector<std::size_t>& driven();
    std::int64_t driven_builds_ = -1;    // the list build driven_ belongs to
    std::size_t driven_count_ = 0;       // g.size() then
    std::vector<std::size_t> driven_;    // the driven grains' indices, ascending
    bool time_phases_ = false;
    StepPhases phases_;
    Eigen::Matrix3Xd driven_before_;     // by index: the driven grains' positions before place(), m
    Eigen::Matrix3Xd driven_move_;       // by id: each driven grain's move over the step, m
    double driven_work_left_ = 0.0;      // J: sum F_n . move, the first half of the step's work
    std::int64_t step_ = 0;
    double gravity0_ = 0.0;      // J, gravitational energy at the start
    double energy_scale_ = 0.0;  // J
    double energy_floor_ = 0.0;  // J
    double peak_overlap_ = 0.0;  // d, since the last take_peak_overlap()
};

}  // namespace shearcell
