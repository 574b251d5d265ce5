#include "shearcell/core/engine.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/integrate/overdamped.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <cmath>

namespace shearcell {

Engine::Engine(Scene scene, const EngineSettings& settings, std::shared_ptr<Drive> drive)
    : scene_(std::move(scene)),
      settings_(settings),
      params_{settings.dt, scene_.material.mass, scene_.material.drag, scene_.gravity, scene_.fluid, drive == nullptr},
      law_{scene_.material.stiffness, scene_.material.diameter},
      nl_(scene_.material.diameter, settings.skin),
      drive_(std::move(drive)) {
    if (drive_) drive_->place(time(), 0.0, scene_.grains, nl_);
    validate_scene(scene_, nl_.radius());
    nl_.build(scene_.grains, scene_.box);
    reject_coincident_grains();
    update_contacts();
    if (settings_.dynamics == Dynamics::overdamped && !(scene_.material.drag > 0.0))
        throw InputError(fmt::format("overdamped dynamics need a drag constant b > 0 (material.drag = {} kg/s)",
                                     scene_.material.drag));
    last_kick_ = rates();
    if (!last_kick_.finite) report_non_finite(scene_.grains, {step_, time()});
    if (settings_.method == IntegratorMethod::cvode_bdf) {
        if (drive_)
            throw InputError("engine: the cvode-bdf integrator does not support a Drive (the shear cell's walls) "
                             "yet; use integrator.method = \"verlet\"");
        implicit_.ptr = std::make_unique<ImplicitIntegrator>(
            settings_.dynamics, SystemTerms{scene_.material.mass, scene_.material.drag, scene_.gravity, scene_.fluid},
            law_, settings_.tolerances, scene_.grains, scene_.box, nl_, time());
    }

    ledger_.kinetic = last_kick_.kinetic;
    ledger_.spring = contacts_.energy;
    ledger_.gravity = gravity0_ = gravity_energy(scene_.grains, scene_.box, params_);
    ledger_.initial_mechanical = ledger_.mechanical();
    // Below this energy scale the residual is rounding: the energy of a 1e-3 d
    // overlap per free grain.
    const double d = scene_.material.diameter;
    energy_floor_ = static_cast<double>(scene_.grains.count(Role::free)) * 0.5 * law_.k * (1e-3 * d) * (1e-3 * d);
    update_energy_scale();
}

void Engine::update_contacts() {
    contacts_ = compute_contacts(law_, nl_, scene_.grains.x, scene_.grains.f);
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
    if (contacts_.max_overlap > settings_.hard_overlap) {
        const auto [i, j] = largest_overlap_pair(law_, scene_.box, nl_, scene_.grains.x);
        report_overlap(contacts_.max_overlap, scene_.grains.id[i], scene_.grains.id[j], settings_.hard_overlap,
                       {step_, time()});
    }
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
        full_stats_ = contact_statistics(law_, scene_.box, nl_, scene_.grains.x);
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
                             std::abs(ledger_.fluid_work) + ledger_.drag_dissipated;
    energy_scale_ = std::max({energy_scale_, state + exchanged, std::abs(ledger_.initial_mechanical - gravity0_),
                              energy_floor_});
}

KickResult Engine::rates() {
    return settings_.dynamics == Dynamics::overdamped ? overdamped_rates(scene_.grains, params_)
                                                      : initial_acceleration(scene_.grains, params_);
}

void Engine::set_gravity(double gravity) {
    if (implicit_.ptr)  // its right-hand side holds g: it would need a restart
        throw InputError("engine: set_gravity is not supported with the cvode-bdf integrator yet");
    const double before = ledger_.gravity;
    params_.gravity = scene_.gravity = gravity;
    ledger_.gravity = gravity_energy(scene_.grains, scene_.box, params_);
    ledger_.initial_mechanical += ledger_.gravity - before;
    gravity0_ += ledger_.gravity - before;
    last_kick_ = rates();
}

double Engine::place_driven() {
    Grains& g = scene_.grains;
    if (driven_builds_ != nl_.builds()) {  // the grains were reordered
        driven_.clear();
        for (Eigen::Index i = 0; i < g.cols(); ++i)
            if (g.role[static_cast<std::size_t>(i)] == Role::driven) driven_.push_back(i);
        driven_before_.resize(3, static_cast<Eigen::Index>(driven_.size()));
        driven_builds_ = nl_.builds();
    }
    for (std::size_t k = 0; k < driven_.size(); ++k) driven_before_.col(static_cast<Eigen::Index>(k)) = g.x.col(driven_[k]);
    drive_->place(time(), params_.dt, g, nl_);
    Eigen::Matrix3Xd& since = nl_.displacement();
    if (driven_move_.cols() != g.cols()) driven_move_.setZero(3, g.cols());
    double max2 = 0.0;
    driven_work_left_ = 0.0;
    for (std::size_t k = 0; k < driven_.size(); ++k) {
        const Eigen::Index i = driven_[k];
        const Eigen::Vector3d move = g.x.col(i) - driven_before_.col(static_cast<Eigen::Index>(k));
        since.col(i) += move;
        max2 = std::max(max2, since.col(i).squaredNorm());
        const std::int64_t id = g.id[static_cast<std::size_t>(i)];
        if (id < 0 || id >= g.cols())  // a drive's scenes are cut cells, ids 0..N-1
            throw InputError(fmt::format("engine: a driven grain has id {}, outside 0..{}", id, g.cols() - 1));
        driven_move_.col(id) = move;
        driven_work_left_ += g.f.col(i).dot(move);  // g.f still holds F_n
    }
    return max2;
}

void Engine::step_implicit() {
    Grains& g = scene_.grains;
    ++step_;
    implicit_.ptr->advance(time(), g, scene_.box, nl_);
    update_contacts();
    const KickResult kr = rates();
    if (!kr.finite) report_non_finite(g, {step_, time()});
    const LedgerIntegrals li = implicit_.ptr->integrals();
    ledger_.kinetic = kr.kinetic;
    ledger_.spring = contacts_.energy;
    ledger_.gravity = gravity_energy(g, scene_.box, params_);
    ledger_.drag_dissipated = li.drag_dissipated;
    ledger_.fluid_work = li.fluid_work;
    ledger_.work_driven = li.work_driven;
    last_kick_ = kr;
    update_energy_scale();
    check_energy(ledger_, scene_.grains, energy_scale_, settings_.energy_growth, {step_, time()});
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
    last_kick_ = kr;
    update_energy_scale();
    check_energy(ledger_, scene_.grains, energy_scale_, settings_.energy_growth, {step_, time()});
}

void Engine::step() {
    if (implicit_.ptr) return step_implicit();
    if (settings_.dynamics == Dynamics::overdamped) {
        if (drive_) throw InputError("engine: overdamped dynamics with a Drive (the shear cell) are not supported yet");
        return step_overdamped();
    }
    Grains& g = scene_.grains;
    const DriftResult dr = drift(g, nl_.displacement(), scene_.box, params_);
    ++step_;
    if (!dr.finite) report_non_finite(g, {step_, time()});
    const double max2 = drive_ ? std::max(dr.max_displacement2, place_driven()) : dr.max_displacement2;
    if (nl_.needs_rebuild(max2)) nl_.build(g, scene_.box);
    update_contacts();
    const KickResult kr = kick(g, params_);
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
        double right = 0.0;
        for (Eigen::Index i = 0; i < g.cols(); ++i)
            if (g.role[static_cast<std::size_t>(i)] == Role::driven)
                right += g.f.col(i).dot(driven_move_.col(g.id[static_cast<std::size_t>(i)]));
        ledger_.work_driven -= 0.5 * (driven_work_left_ + right);
    } else {
        ledger_.work_driven += half_dt * (last_kick_.driven_power + kr.driven_power);
    }
    last_kick_ = kr;
    update_energy_scale();
    check_energy(ledger_, scene_.grains, energy_scale_, settings_.energy_growth, {step_, time()});
}

}  // namespace shearcell
