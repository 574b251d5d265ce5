#include "shearcell/core/engine.hpp"

#include "shearcell/core/contact_pass.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/integrate/overdamped.hpp"

#include <algorithm>
#include <chrono>
#include <fmt/format.h>
#include <cmath>
#include <string_view>

namespace shearcell {

namespace {

Scene with_gravity(Scene s, double gravity) {
    s.gravity = gravity;
    return s;
}

}  // namespace

Engine::Engine(Scene scene, const EngineSettings& settings, std::shared_ptr<Drive> drive, Unstarted)
    : scene_(std::move(scene)),
      settings_(settings),
      params_{settings.dt, {scene_.material.mass, scene_.material.drag, scene_.gravity, scene_.fluid}, drive == nullptr,
              settings.drag_scheme},
      law_(make_contact_model(scene_.material)),
      nl_(scene_.material.diameter, settings.skin),
      drive_(std::move(drive)) {
    threads_ = settings.threads > 0 ? settings.threads : default_threads();
    pass_threads_ = PassThreads(threads_, adaptive_threads());
    params_.threads = threads_;
    nl_.set_threads(threads_);
    if (drive_) drive_->set_threads(threads_);
}

Engine::Engine(Scene scene, const EngineSettings& settings, std::shared_ptr<Drive> drive)
    : Engine(std::move(scene), settings, std::move(drive), Unstarted{}) {
    start();
}

Engine::Engine(Scene scene, const EngineSettings& settings, std::shared_ptr<Drive> drive, const EngineState& state)
    : Engine(with_gravity(std::move(scene), state.gravity), settings, std::move(drive), Unstarted{}) {
    if (state.dt > 0.0 && state.dt != settings.dt)
        throw InputError(fmt::format("checkpoint at step {}: saved with dt = {:.17g} s, resumed with dt = {:.17g} s",
                                     state.step, state.dt, settings.dt));
    step_ = state.step;
    time_origin_ = state.time_origin;
    step_origin_ = state.step_origin;
    const Grains saved = scene_.grains;
    start(state.list_reference.size() > 0 ? &state : nullptr);
    Grains& g = scene_.grains;
    if (g.id != saved.id)
        throw InputError(fmt::format("checkpoint at step {}: the neighbour-list build reordered the saved grains "
                                     "(a checkpoint must be written right after Engine::rebuild_now())",
                                     state.step));
    // start() recomputed a and f; the saved ones are what the next step uses
    // (drift, and the driven grains' work), bit for bit.
    g.a = saved.a;
    g.f = saved.f;
    nl_.set_builds(state.builds);
    ledger_ = state.ledger;
    last_kick_ = state.last_kick;
    drive_power_ = state.drive_power;
    gravity0_ = state.gravity0;
    energy_scale_ = state.energy_scale;
    implicit_stale_ = true;  // its path integrals must continue from the saved ledger
}

void Engine::start(const EngineState* list) {
    if (drive_) drive_->place(time(), 0.0, scene_.grains, nl_);
    follow_fluid();
    validate_scene(scene_, nl_.radius(), drive_ != nullptr);
    if (list)
        nl_.rebuild_from(scene_.grains, scene_.box, list->list_reference, list->list_displacement);
    else
        nl_.build(scene_.grains, scene_.box);
    reject_coincident_grains();
    update_contacts();
    if (settings_.dynamics == Dynamics::overdamped && !(scene_.material.drag > 0.0))
        throw InputError(fmt::format("overdamped dynamics need a drag constant b > 0 (material.drag = {} kg/s)",
                                     scene_.material.drag));
    last_kick_ = rates();
    if (!last_kick_.finite) report_non_finite(scene_.grains, {step_, time()});
    if (settings_.method == IntegratorMethod::cvode_bdf) ensure_implicit();

    ledger_.kinetic = last_kick_.kinetic;
    ledger_.spring = contacts_.energy;
    ledger_.gravity = gravity0_ = gravity_energy(scene_.grains, scene_.box, params_);
    ledger_.initial_mechanical = ledger_.mechanical();
    // Below this energy scale the residual is rounding: the energy of a 1e-3 d
    // overlap per free grain.
    const double d = scene_.material.diameter;
    energy_floor_ = static_cast<double>(scene_.grains.count(Role::free)) * 0.5 * scale_stiffness(law_) * (1e-3 * d) * (1e-3 * d);
    update_energy_scale();
}

void Engine::fire_update(FireState& st) {
    constexpr double alpha0 = 0.1, f_alpha = 0.99;
    constexpr int n_min = 5;
    Grains& g = scene_.grains;
    double power = 0.0, v2 = 0.0, a2 = 0.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
        power += g.a.col(i).dot(g.v.col(i));
        v2 += g.v.col(i).squaredNorm();
        a2 += g.a.col(i).squaredNorm();
    }
    const double before = ledger_.kinetic;
    if (power > 0.0) {
        const double mix = a2 > 0.0 ? st.alpha * std::sqrt(v2 / a2) : 0.0;
        for (Eigen::Index i = 0; i < g.cols(); ++i)
            if (g.role[static_cast<std::size_t>(i)] == Role::free)
                g.v.col(i) = (1.0 - st.alpha) * g.v.col(i) + mix * g.a.col(i);
        if (++st.positive > n_min) st.alpha *= f_alpha;
    } else {
        for (Eigen::Index i = 0; i < g.cols(); ++i)
            if (g.role[static_cast<std::size_t>(i)] == Role::free) g.v.col(i).setZero();
        st.alpha = alpha0;
        st.positive = 0;
    }
    last_kick_ = initial_acceleration(g, params_);
    ledger_.kinetic = last_kick_.kinetic;
    ledger_.quenched += before - ledger_.kinetic;
    implicit_stale_ = true;  // the velocities jumped
}

void Engine::impose(const std::function<void(Grains&)>& move) {
    if (settings_.method == IntegratorMethod::cvode_bdf)
        throw std::logic_error("Engine::impose: not with the cvode-bdf integrator");
    Grains& g = scene_.grains;
    const double before = ledger_.spring + ledger_.gravity;
    move(g);
    if (drive_) drive_->place(time(), 0.0, g, nl_);
    nl_.build(g, scene_.box);
    if (drive_) drive_->place(time(), 0.0, g, nl_);  // again, so a load law finds its contacts in the new list
    update_contacts();
    follow_fluid();
    last_kick_ = rates();
    if (!last_kick_.finite) report_non_finite(g, {step_, time()});
    ledger_.kinetic = last_kick_.kinetic;
    ledger_.spring = contacts_.energy;
    ledger_.gravity = gravity_energy(g, scene_.box, params_);
    ledger_.work_driven += ledger_.spring + ledger_.gravity - before;
    update_energy_scale();
}

void Engine::follow_fluid() {
    if (drive_ && params_.body.affine())
        params_.body.fluid.shear_rate = scene_.fluid.shear_rate = drive_->fluid_shear_rate(time());
}

void Engine::rebuild_now() {
    nl_.build(scene_.grains, scene_.box);
    implicit_stale_ = true;  // the grains were reordered
}

void Engine::ensure_implicit() {
    const std::uint64_t epoch = drive_ ? drive_->epoch() : 0;
    if (implicit_.ptr && !implicit_stale_ && epoch == implicit_epoch_) return;
    if (implicit_.ptr) implicit_banked_ += implicit_.ptr->stats();
    implicit_.ptr.reset();
    implicit_.ptr = std::make_unique<ImplicitIntegrator>(
        settings_.dynamics, params_.body,
        law_, settings_.tolerances, scene_.grains, scene_.box, nl_, time(), drive_.get(), scene_.planes);
    implicit_base_ = {ledger_.drag_dissipated, ledger_.fluid_work, ledger_.work_driven};
    implicit_epoch_ = epoch;
    implicit_stale_ = false;
}

ImplicitStats Engine::implicit_stats() const {
    ImplicitStats s = implicit_banked_;
    if (implicit_.ptr) s += implicit_.ptr->stats();
    return s;
}

EngineState Engine::state() const {
    return {step_,           nl_.builds(),      params_.body.gravity, ledger_,   last_kick_,  drive_power_, gravity0_,
            energy_scale_,   nl_.reference(),   nl_.displacement(),   params_.dt, time_origin_, step_origin_};
}

void Engine::set_dt(double dt) {
    if (settings_.method == IntegratorMethod::cvode_bdf)
        throw std::logic_error("Engine::set_dt: cvode-bdf's sampling interval is fixed at its start");
    if (!(dt > 0.0) || !std::isfinite(dt)) throw std::logic_error(fmt::format("Engine::set_dt: dt = {}", dt));
    if (dt == params_.dt) return;
    time_origin_ = time();
    step_origin_ = step_;
    params_.dt = dt;
    settings_.dt = dt;
}

void Engine::update_contacts() {
    contacts_ = contact_pass(law_, nl_, scene_.grains.x, scene_.grains.f, contact_buffers_,
                             pass_threads_.threads(StepPass::contacts));
    if (!scene_.planes.empty()) {
        const PlaneStats ps = add_plane_forces(scene_.planes, law_, scene_.grains, scene_.grains.f);
        contacts_.energy += ps.energy;
        if (ps.max_overlap > settings_.hard_overlap)
            throw BlowUpError(fmt::format(
                "step {} (t = {:.6g} s): grain {} overlaps a flat wall by {:.4g} d, past the hard bound {:.4g} d "
                "(guard.hard_overlap); the time step is too large, or the grain was driven through the wall",
                step_, time(), scene_.grains.id[static_cast<std::size_t>(ps.max_index)], ps.max_overlap,
                settings_.hard_overlap));
        contacts_.max_overlap = std::max(contacts_.max_overlap, ps.max_overlap);
    }
    if (drive_) {
        // The implicit integrator keeps its list by its own test, so it passes none.
        const DriveForces df = drive_->add_forces(time(), scene_.grains, scene_.grains.f,
                                                  settings_.method == IntegratorMethod::cvode_bdf ? nullptr : &nl_);
        contacts_.energy += df.energy;
        drive_power_ = df.power;
        peak_overlap_ = std::max(peak_overlap_, df.max_overlap);
        if (df.max_overlap > settings_.hard_overlap)
            throw BlowUpError(fmt::format(
                "step {} (t = {:.6g} s): grain {} overlaps a backstop plane by {:.4g} d, past the hard bound {:.4g} d "
                "(guard.hard_overlap): it went through the random wall grains",
                step_, time(), df.grain, df.max_overlap, settings_.hard_overlap));
    }
    peak_overlap_ = std::max(peak_overlap_, contacts_.max_overlap);
    if (contacts_.max_overlap > settings_.hard_overlap) {
        const auto [i, j] = with_law(law_, [&](const auto& law) { return largest_overlap_pair(law, scene_.box, nl_, scene_.grains.x); });
        report_overlap(contacts_.max_overlap, scene_.grains.id[i], scene_.grains.id[j], settings_.hard_overlap,
                       {step_, time()},
                       fmt::format("grain {} is {}, grain {} is {}", scene_.grains.id[i], describe_grain(i),
                                   scene_.grains.id[j], describe_grain(j)));
    }
}

std::string Engine::describe_grain(Eigen::Index i) const {
    const Grains& g = scene_.grains;
    const auto k = static_cast<std::size_t>(i);
    const std::string what = drive_ ? drive_->grain_label(g.id[k], g.role[k]) : std::string(role_name(g.role[k]));
    const Eigen::Vector3d x = g.x.col(i) / scene_.material.diameter;
    const char* article = std::string_view("aeiou").find(what.front()) != std::string_view::npos ? "an" : "a";
    return fmt::format("{} {} grain at ({:.3f}, {:.3f}, {:.3f}) d", article, what, x.x(), x.y(), x.z());
}

void Engine::reject_coincident_grains() const {
    // Two centres closer than 1e-9 d have no defined contact normal (r = 0 gives
    // a NaN force): that is bad input, not a blow-up.
    const double tol2 = 1e-18 * scene_.material.diameter * scene_.material.diameter;
    const Grains& g = scene_.grains;
    for (std::size_t i = 0; i + 1 < nl_.offsets_size(); ++i)
        for (std::int64_t k = nl_.begin(i); k < nl_.end(i); ++k) {
            const std::uint32_t j = nl_.neighbors()[k];
            const Eigen::Vector3d dr = scene_.box.min_image(Eigen::Vector3d(g.x.col(static_cast<Eigen::Index>(i)) - g.x.col(j)));
            if (dr.squaredNorm() < tol2)
                throw InputError(fmt::format("scene: grains {} and {} are at the same position ({:.6g}, {:.6g}, {:.6g}) m",
                                             g.id[i], g.id[j], g.x(0, static_cast<Eigen::Index>(i)),
                                             g.x(1, static_cast<Eigen::Index>(i)), g.x(2, static_cast<Eigen::Index>(i))));
        }
}

const ContactStats& Engine::contacts() const {
    if (full_stats_step_ != step_) {
        full_stats_ = with_law(law_, [&](const auto& law) { return contact_statistics(law, scene_.box, nl_, scene_.grains.x); });
        full_stats_step_ = step_;
    }
    return full_stats_;
}

void Engine::update_energy_scale() {
    // The energy the run legitimately has or exchanged. A blow-up makes the
    // residual approach the whole kinetic energy, so a residual above a fixed
    // fraction of this scale means energy appeared from nothing.
    const double state = ledger_.kinetic + ledger_.spring + std::abs(ledger_.gravity - gravity0_);
    const double exchanged = std::abs(ledger_.work_driven) + std::abs(ledger_.work_load) +
                             std::abs(ledger_.fluid_work) + ledger_.drag_dissipated + std::abs(ledger_.quenched);
    energy_scale_ = std::max({energy_scale_, state + exchanged, std::abs(ledger_.initial_mechanical - gravity0_),
                              energy_floor_});
}

KickResult Engine::rates() {
    return settings_.dynamics == Dynamics::overdamped ? overdamped_rates(scene_.grains, params_)
                                                      : initial_acceleration(scene_.grains, params_);
}

void Engine::set_gravity(double gravity) {
    implicit_stale_ = true;  // its right-hand side holds g
    const double before = ledger_.gravity;
    params_.body.gravity = scene_.gravity = gravity;
    ledger_.gravity = gravity_energy(scene_.grains, scene_.box, params_);
    ledger_.initial_mechanical += ledger_.gravity - before;
    gravity0_ += ledger_.gravity - before;
    last_kick_ = rates();
}

const std::vector<std::size_t>& Engine::driven() {
    const Grains& g = scene_.grains;
    if (driven_builds_ == nl_.builds() && driven_count_ == g.size()) return driven_;
    driven_.clear();  // the grains were reordered
    for (std::size_t i = 0; i < g.size(); ++i) {
        if (g.role[i] != Role::driven) continue;
        if (g.id[i] < 0 || g.id[i] >= g.cols())  // a drive's scenes are cut cells
            throw InputError(fmt::format("engine: a driven grain has id {}, outside 0..{}", g.id[i], g.cols() - 1));
        driven_.push_back(i);
    }
    driven_builds_ = nl_.builds();
    driven_count_ = g.size();
    return driven_;
}

double Engine::place_driven() {
    Grains& g = scene_.grains;
    const std::vector<std::size_t>& driven = this->driven();
    if (driven_before_.cols() != g.cols()) driven_before_.resize(3, g.cols());
    if (driven_move_.cols() != g.cols()) driven_move_.setZero(3, g.cols());
    // In the blocks of the step's other per-grain passes, on their threads (core/threads.hpp).
    drive_->place_recording(time(), params_.dt, g, nl_, driven, driven_before_);
    Eigen::Matrix3Xd& since = nl_.displacement();
    struct Sums {
        double max2 = 0.0, work = 0.0;
        Sums& operator+=(const Sums& o) {
            max2 = std::max(max2, o.max2);
            work += o.work;
            return *this;
        }
    };
    const Sums sums = blocked_members<Sums>(driven, g.size(), drive_->threads(), [&](std::size_t k, Sums& out) {
        const auto i = static_cast<Eigen::Index>(k);
        const Eigen::Vector3d move = g.x.col(i) - driven_before_.col(i);
        since.col(i) += move;
        out.max2 = std::max(out.max2, since.col(i).squaredNorm());
        driven_move_.col(g.id[k]) = move;
        out.work += g.f.col(i).dot(move);  // g.f still holds F_n
    });
    driven_work_left_ = sums.work;
    return sums.max2;
}

void Engine::step_implicit() {
    Grains& g = scene_.grains;
    ensure_implicit();
    ++step_;
    implicit_.ptr->advance(time(), g, scene_.box, nl_);
    if (drive_) drive_->adopt(time(), implicit_.ptr->drive_state(), implicit_.ptr->drive_force(), g);
    update_contacts();
    follow_fluid();
    const KickResult kr = rates();
    if (!kr.finite) report_non_finite(g, {step_, time()});
    const LedgerIntegrals li = implicit_.ptr->integrals();
    ledger_.kinetic = kr.kinetic;
    ledger_.spring = contacts_.energy;
    ledger_.gravity = gravity_energy(g, scene_.box, params_);
    ledger_.drag_dissipated = implicit_base_.drag_dissipated + li.drag_dissipated;
    ledger_.fluid_work = implicit_base_.fluid_work + li.fluid_work;
    ledger_.work_driven = implicit_base_.work_driven + li.work_driven;
    close_step(kr);
}

void Engine::step_overdamped() {
    // Forward Euler: v = dx/dt(x_n) and a = 0 are in place from the last rates(),
    // so drift() moves x_n to x_n + dt dx/dt. The path integrals use the left end
    // point, like the method (first order).
    Grains& g = scene_.grains;
    const DriftResult dr = drift(g, nl_.displacement(), scene_.box, params_);
    ++step_;
    if (!dr.finite) report_non_finite(g, {step_, time()});
    if (nl_.needs_rebuild(dr.max_displacement2)) nl_.build(g, scene_.box);
    const double dt = params_.dt;
    ledger_.drag_dissipated += dt * last_kick_.drag_power;
    ledger_.fluid_work += dt * last_kick_.fluid_power;
    ledger_.work_driven += dt * last_kick_.driven_power;
    update_contacts();
    const KickResult kr = rates();
    if (!kr.finite) report_non_finite(g, {step_, time()});
    ledger_.kinetic = 0.0;
    ledger_.spring = contacts_.energy;
    ledger_.gravity = dr.gravity_energy;
    close_step(kr);
}

void Engine::close_step(const KickResult& kr) {
    last_kick_ = kr;
    update_energy_scale();
    check_energy(ledger_, scene_.grains, energy_scale_, settings_.energy_growth, {step_, time()});
}

namespace {

// Sets the wall time since the previous lap into a pass's slot; off, it
// reads no clock.
class PhaseClock {
public:
    explicit PhaseClock(bool on) : on_(on) {
        if (on_) last_ = std::chrono::steady_clock::now();
    }
    void lap(double& seconds) {
        if (!on_) return;
        const auto now = std::chrono::steady_clock::now();
        seconds = std::chrono::duration<double>(now - last_).count();
        last_ = now;
    }

private:
    bool on_;
    std::chrono::steady_clock::time_point last_;
};

}  // namespace

void Engine::step() {
    if (settings_.method == IntegratorMethod::cvode_bdf) return step_implicit();
    if (settings_.dynamics == Dynamics::overdamped) {
        if (drive_) throw InputError("engine: overdamped dynamics with a Drive (the shear cell) are not supported yet");
        return step_overdamped();
    }
    Grains& g = scene_.grains;
    const double drive_power_before = drive_power_;  // W, at t_n
    // Each pass on the thread count pass_threads_ chose for it (the same bits on any).
    const PassThreads& use = pass_threads_;
    StepPhases lap;
    PhaseClock clock(time_phases_ || use.adapting());
    params_.threads = use.threads(StepPass::drift);
    const DriftResult dr = drift(g, nl_.displacement(), scene_.box, params_);
    clock.lap(lap.drift);
    ++step_;
    if (!dr.finite) report_non_finite(g, {step_, time()});
    if (drive_) drive_->set_threads(use.threads(StepPass::drive));
    const double max2 = drive_ ? std::max(dr.max_displacement2, place_driven()) : dr.max_displacement2;
    clock.lap(lap.drive);
    const bool rebuild = nl_.needs_rebuild(max2);
    nl_.set_threads(use.threads(StepPass::contacts));
    if (rebuild) nl_.build(g, scene_.box);
    clock.lap(lap.neighbours);
    if (drive_) drive_->set_threads(use.threads(StepPass::contacts));  // its backstops' pass
    update_contacts();
    clock.lap(lap.contacts);
    follow_fluid();  // u_{n+1} for the kick
    params_.threads = use.threads(StepPass::kick);
    const KickResult kr = kick(g, params_);
    clock.lap(lap.kick);
    if (time_phases_) {
        lap.steps = 1;
        phases_ += lap;
    }
    pass_threads_.record({lap.drift, lap.drive, lap.contacts, lap.kick}, rebuild);
    if (!kr.finite) report_non_finite(g, {step_, time()});

    const double half_dt = 0.5 * params_.dt;
    ledger_.kinetic = kr.kinetic;
    ledger_.spring = contacts_.energy;
    ledger_.gravity = dr.gravity_energy;
    ledger_.drag_dissipated += half_dt * (last_kick_.drag_power + kr.drag_power);
    ledger_.fluid_work += half_dt * (last_kick_.fluid_power + kr.fluid_power);
    if (drive_) {
        // A drive moves its grains along paths the engine does not see (the loaded
        // wall relaxes within a step), so their work is the trapezoid in space,
        // -(F_n + F_{n+1})/2 . move, not in time of -F . v.
        // (after a list build, in the grains' new order)
        const double right = blocked_members<double>(driven(), g.size(), use.threads(StepPass::drive),
                                                      [&](std::size_t i, double& sum) {
            sum += g.f.col(static_cast<Eigen::Index>(i)).dot(driven_move_.col(g.id[i]));
        });
        ledger_.work_driven -= 0.5 * (driven_work_left_ + right);
        // The drive's planes (backstops) move along known paths: trapezoid in time.
        ledger_.work_driven += half_dt * (drive_power_before + drive_power_);
    } else {
        ledger_.work_driven += half_dt * (last_kick_.driven_power + kr.driven_power);
    }
    close_step(kr);
}

}  // namespace shearcell
