#include "shearcell/core/cell_drive.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/wall/load_model.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <stdexcept>

namespace shearcell {

CellDrive::CellDrive(const CutCell& cut, const CellKinematics& kin, const ShearDrive& shear, const ContactModel& law)
    : kin_(kin), shear_(shear), law_(law), wall_(cut.grains.size(), WallId::none), reference_(3, cut.grains.cols()) {
    for (std::size_t i = 0; i < cut.grains.size(); ++i) {
        const std::int64_t id = cut.grains.id[i];
        if (id < 0 || static_cast<std::size_t>(id) >= cut.grains.size())
            throw InputError(fmt::format("cell drive: grain id {} outside 0..{}", id, cut.grains.size() - 1));
        wall_[static_cast<std::size_t>(id)] = cut.wall[i];
        reference_.col(id) = cut.grains.x.col(static_cast<Eigen::Index>(i));
    }
    set_bottom({});
}

std::string CellDrive::grain_label(std::int64_t id, Role role) const {
    if (id < 0 || static_cast<std::size_t>(id) >= wall_.size()) return role_name(role);
    switch (wall_[static_cast<std::size_t>(id)]) {
        case WallId::left: return "left sidewall";
        case WallId::right: return "right sidewall";
        case WallId::bottom: return "bottom wall";
        case WallId::top: return "top wall";
        case WallId::none: break;
    }
    return role_name(role);
}

bool CellDrive::loads(std::int64_t id) const {
    return id >= 0 && static_cast<std::size_t>(id) < wall_.size() && wall_[static_cast<std::size_t>(id)] == WallId::bottom;
}

void CellDrive::corner_offset(CellState& q) const {
    if (!fixed_corners_) return;
    q.stretch = q.s - kin_.s0();
    q.stretch_dot = q.s_dot;
}

std::vector<std::int64_t> CellDrive::backstop_touched() const {
    std::vector<std::int64_t> ids;
    for (std::size_t id = 0; id < touched_.size(); ++id)
        if (touched_[id]) ids.push_back(static_cast<std::int64_t>(id));
    return ids;
}

void CellDrive::set_backstop_touched(const std::vector<std::int64_t>& ids) {
    touched_.assign(wall_.size(), 0);
    for (const std::int64_t id : ids) {
        if (id < 0 || static_cast<std::size_t>(id) >= wall_.size())
            throw InputError(fmt::format("cell drive: backstop grain id {} outside 0..{}", id, wall_.size() - 1));
        touched_[static_cast<std::size_t>(id)] = 1;
    }
}

double CellDrive::fluid_shear_rate(double t) const {
    return kin_.affine_shear_rate(CellState{theta(t), theta_dot(t), 0.0, 0.0});
}

DriveForces CellDrive::add_forces(double t, const Grains& g, Eigen::Matrix3Xd& f, const VerletList* nl) {
    return backstop_forces(state(t), g, f, true, nl);
}

DriveForces CellDrive::add_forces_at(double t, const DriveDofs& q, const Grains& g, Eigen::Matrix3Xd& f) {
    return backstop_forces(state_at(t, q), g, f, false);
}

DriveForces CellDrive::backstop_forces(const CellState& q, const Grains& g, Eigen::Matrix3Xd& f, bool record,
                                       const VerletList* nl) {
    if (!backstops_) return {};
    if (record && touched_.size() != wall_.size()) touched_.assign(wall_.size(), 0);
    const CellGeometry& geo = kin_.geometry();
    const CellPose pose(q);
    const double c = pose.cos_theta, sn = pose.sin_theta;
    const Eigen::Vector3d m(c, -sn, 0.0);  // the sidewalls' normal, pointing to +x at theta = 0
    const Eigen::Vector3d hl = kin_.hinge(WallId::left), hr = kin_.hinge(WallId::right);
    const Eigen::Vector3d u_bottom = kin_.velocity(WallId::bottom, Eigen::Vector3d::Zero(), pose);
    const double y_bottom = q.s * c - kin_.s0(), y_top = geo.ly(), y_hinge = geo.hinge_height();
    const double d = diameter(law_), half_d = 0.5 * d;
    // A sidewall rotates rigidly about its hinge: at x its velocity is
    // theta_dot ((x - h).y, -(x - h).x, 0) (the derivative of CellKinematics::position).
    auto rotating = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& h) {
        return Eigen::Vector3d(q.theta_dot * (x.y() - h.y()), -q.theta_dot * (x.x() - h.x()), 0.0);
    };
    const double hlx = hl.x(), hly = hl.y(), hrx = hr.x(), hry = hr.y(), t = geo.t, lx = geo.lx();
    const Role* role = g.role.data();
    const double* xp = g.x.data();
    // Free grain k's distance from the nearest face, in scalars.
    auto nearest = [&](std::size_t k) {
        const double px = xp[3 * k], py = xp[3 * k + 1];
        return std::min(std::min(std::min(py - y_bottom, y_top - py), std::min(px, lx - px)),
                        std::min(c * (px - hlx) - sn * (py - hly) + t, t - (c * (px - hrx) - sn * (py - hry))));
    };
    // Almost every grain is farther than d/2 from every face. The cull tests
    // that with a margin far above rounding, so a culled grain is one the
    // pushes below would all have skipped.
    const double reach = half_d + 1e-9 * d;
    if (nl != nullptr) {
        // How far a face may have come since near_ was collected: the bottom
        // along y, a sidewall by |d theta| times the distance from its hinge.
        const double lever = std::hypot(lx, y_top) + 2.0 * d;
        const double face_budget = 0.1 * d;
        const bool stale = near_.build != nl->builds() || near_.count != g.size() || near_.epoch != epoch_ ||
                           std::abs(y_bottom - near_.y_bottom) + std::abs(q.theta - near_.theta) * lever >= face_budget;
        if (stale) {
            near_.grains.clear();
            const double keep = reach + nl->skin() + face_budget;
            for (std::size_t k = 0; k < g.size(); ++k)
                if (role[k] == Role::free && !(nearest(k) > keep)) near_.grains.push_back(k);
            near_ = {std::move(near_.grains), nl->builds(), g.size(), epoch_, y_bottom, q.theta};
        }
    }
    return with_law(law_, [&](const auto& law) {
      // The pushes on free grain i (within reach of a face).
      auto push_grain = [&](Eigen::Index i, DriveForces& out) {
            const Eigen::Vector3d x = g.x.col(i);
            bool touching = false;
            // Distance h in front of a face with inward normal n, the face's
            // velocity u; w in [0, 1] scales the plane's potential (see below).
            auto push = [&](double h, const Eigen::Vector3d& n, const Eigen::Vector3d& u, double w = 1.0,
                            double dw_dy = 0.0) {
                if (h >= half_d || w <= 0.0) return;
                const PlaneForce pf = law.plane(h);  // core/planes.hpp
                const double delta = pf.overlap, energy = pf.energy;
                const Eigen::Vector3d normal = w * pf.force * n;
                // F = -grad(w U): the plane's push, and the taper's pull along y.
                f.col(i) += normal - dw_dy * energy * Eigen::Vector3d::UnitY();
                out.energy += w * energy;
                out.power += normal.dot(u);  // only the plane moves; the taper is fixed in space
                if (w * delta > out.max_overlap) {
                    out.max_overlap = w * delta;
                    out.grain = g.id[static_cast<std::size_t>(i)];
                }
                touching = true;
            };
            push(x.y() - y_bottom, Eigen::Vector3d::UnitY(), u_bottom);
            push(y_top - x.y(), -Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero());
            // The sidewalls rotate below their hinges; the top wall above them is
            // fixed, so the outer surface has a step at the hinge height. The
            // sidewall planes' potential fades out over the last d below the hinges
            // (w = 1 - S((y - y_h + d)/d), S the smoothstep), so the force stays
            // conservative and continuous there, and fixed planes at the top wall's
            // outer faces x = 0 and x = Lx (behind the corner blocks' heads, which
            // are the top's) fade in as 1 - w; the top plane covers the rest.
            const double xi = (x.y() - (y_hinge - d)) / d;
            const double z = std::clamp(xi, 0.0, 1.0);
            const double w = 1.0 - z * z * (3.0 - 2.0 * z), dw_dy = xi > 0.0 && xi < 1.0 ? -6.0 * z * (1.0 - z) / d : 0.0;
            if (w > 0.0) {
                push(m.dot(x - hl) + geo.t, m, rotating(x, hl), w, dw_dy);
                push(geo.t - m.dot(x - hr), -m, rotating(x, hr), w, dw_dy);
            }
            if (w < 1.0) {
                push(x.x(), Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), 1.0 - w, -dw_dy);
                push(geo.lx() - x.x(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), 1.0 - w, -dw_dy);
            }
            if (touching && record) touched_[static_cast<std::size_t>(g.id[static_cast<std::size_t>(i)])] = 1;
      };
      // Each grain's pushes touch only its own force and flag: in blocks (core/
      // threads.hpp), the sums in block order, so near_'s few grains on one
      // thread give the bits of every grain on the drive's threads.
      if (nl != nullptr)
          return blocked_members<DriveForces>(near_.grains, g.size(), 1, [&](std::size_t k, DriveForces& out) {
              if (!(nearest(k) > reach)) push_grain(static_cast<Eigen::Index>(k), out);
          });
      return blocked<DriveForces>(g.size(), threads(), [&](std::size_t lo, std::size_t hi) {
        DriveForces out;
        for (std::size_t k = lo; k < hi; ++k)
            if (role[k] == Role::free && !(nearest(k) > reach)) push_grain(static_cast<Eigen::Index>(k), out);
        return out;
      });
    });
}

void CellDrive::set_bottom(std::function<std::pair<double, double>(double)> s_of_t) {
    const double s0 = kin_.s0();
    s_of_t_ = s_of_t ? std::move(s_of_t) : [s0](double) { return std::pair<double, double>{s0, 0.0}; };
    wall_law_.reset();
    advancing_ = nullptr;
    coupled_ = nullptr;
    ++epoch_;
}

void CellDrive::set_load(std::unique_ptr<BottomWall> wall, BottomLoad load) {
    if (!wall) throw InputError("cell drive: set_load needs a wall integrator");
    if (!load.force) throw InputError("cell drive: set_load needs the load P L^2(t)");
    wall_law_ = std::move(wall);
    advancing_ = dynamic_cast<WallIntegrator*>(wall_law_.get());
    coupled_ = dynamic_cast<CoupledWall*>(wall_law_.get());
    load_ = std::move(load);
    ++epoch_;
}

void CellDrive::set_shear(const ShearDrive& shear, double t0) {
    shear_ = shear;
    shear_start_ = t0;
    ++epoch_;
}

void CellDrive::reinit_wall(double t) {
    if (wall_law_) wall_law_->reinit(t, wall_law_->state());
    ++epoch_;
}

double CellDrive::theta(double t) const { return t < shear_start_ ? 0.0 : shear_.theta(t - shear_start_); }
double CellDrive::theta_dot(double t) const { return t < shear_start_ ? 0.0 : shear_.theta_dot(t - shear_start_); }

CellState CellDrive::state(double t) const {
    CellState q;
    if (wall_law_) {
        const WallState& w = wall_law_->state();
        q = {theta(t), theta_dot(t), w.s, w.v};
    } else {
        const auto [s, s_dot] = s_of_t_(t);
        q = {theta(t), theta_dot(t), s, s_dot};
    }
    corner_offset(q);
    return q;
}

// ---- the whole-system implicit integrator ----

int CellDrive::dofs() const {
    if (!coupled_) return 0;
    return wall_law_->settings().law == WallLaw::inertial ? 2 : 1;
}

DriveDofs CellDrive::dof_state() const {
    DriveDofs q;
    if (!wall_law_) return q;
    const WallState& w = wall_law_->state();
    q.q = {w.s, w.v};
    q.rate = {w.v, 0.0};
    return q;
}

CellState CellDrive::state_at(double t, const DriveDofs& q) const {
    if (!wall_law_) return state(t);
    CellState at{theta(t), theta_dot(t), q.q[0], q.rate[0]};
    corner_offset(at);
    return at;
}

void CellDrive::driven_kinematics(double t, const DriveDofs& q, const Grains& g, std::span<const Eigen::Index> driven,
                                  Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& u, Eigen::Matrix3Xd& e) const {
    if (advancing_)
        throw std::logic_error("cell drive: the bottom wall advances itself (its own CVODE or Euler); an implicit "
                               "run needs a wall coupled to the grains (make_coupled_wall)");
    // u: the velocity with s held fixed (a prescribed bottom moves with its own s_dot).
    CellState at = state_at(t, q);
    if (wall_law_) {
        at.s_dot = 0.0;
        at.stretch_dot = 0.0;  // the fixed corners' e = s - s0 moves with s: through e below
    }
    // e = dx/ds: n for the bottom's grains also when the bottom is prescribed
    // (no dofs: Q_c along it is then the force the bottom carries, which
    // bottom_contact_force() reports; the compress ramp starts from it); xi n
    // for the fixed corners' sidewall grains, which are not in Q_c (loads()).
    const Eigen::Vector3d n = kin_.d_position_ds(WallId::bottom, at);
    const CellPose pose(at);
    for (const Eigen::Index i : driven) {
        const auto id = g.id[static_cast<std::size_t>(i)];
        const WallId w = wall_[static_cast<std::size_t>(id)];
        x.col(i) = kin_.position(w, reference_.col(id), pose);
        u.col(i) = kin_.velocity(w, reference_.col(id), pose);
        const bool side = w == WallId::left || w == WallId::right;
        e.col(i) = w == WallId::bottom         ? n
                   : side && fixed_corners_ ? Eigen::Vector3d(kin_.depth_share(reference_.col(id)) * n)
                                            : Eigen::Vector3d::Zero();
    }
}

DofRates CellDrive::dof_rates(double t, const DriveDofs& q, double force) const {
    DofRates r;
    if (!wall_law_) return r;
    const WallSettings& ws = wall_law_->settings();
    const double th = theta(t), s = q.q[0];
    const Eigen::Vector3d n = sidewall_direction(th);
    // The fluid along n at r_b (the Load's u_n): gamma_dot s n_y n_x.
    const double du_ds = affine_fluid_ ? fluid_shear_rate(t) * n.y() * n.x() : 0.0;
    const LoadSample sample{force + (load_.force(t) - load_.weight) * n.y(), 0.0, du_ds * s};
    const WallRate w = wall_rate(ws, sample, q.q[1]);
    r.rate = {w.ds, w.dv};
    // The grains' part of Q is the Q_c argument (d_force), the rest does not depend on s.
    const WallJacobian j = wall_jacobian(ws, 0.0, du_ds);
    r.d_force = {j.d_force[0], j.d_force[1]};
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) r.d_q[a][b] = j.d_state[a][b];
    return r;
}

void CellDrive::adopt(double t, const DriveDofs& q, double force, const Grains& g) {
    if (coupled_) {
        const bool inertial = wall_law_->settings().law == WallLaw::inertial;
        coupled_->adopt(t, WallState{q.q[0], inertial ? q.q[1] : q.rate[0]});
    }
    bottom_force_ = force;
    check_containment(g, state(t), t);
}

void CellDrive::collect_bottom_pairs(const Grains& g, const VerletList& nl) {
    pairs_.clear();
    const double* table = nl.shift_table();
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::size_t j = nl.neighbors()[k];
            const bool i_bottom = wall_[static_cast<std::size_t>(g.id[i])] == WallId::bottom;
            const bool j_bottom = wall_[static_cast<std::size_t>(g.id[j])] == WallId::bottom;
            if (i_bottom == j_bottom) continue;  // wall-wall pairs are not listed; free-free are not ours
            if ((i_bottom ? g.role[j] : g.role[i]) != Role::free) continue;
            // The list's separation is x_i - x_j - shift(code).
            const Eigen::Vector3d sh(table + 3 * nl.codes()[k]);
            const std::size_t b = i_bottom ? i : j;
            const Eigen::Vector3d r0 = reference_.col(g.id[b]);
            if (i_bottom)
                pairs_.push_back({static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j), sh, r0});
            else
                pairs_.push_back({static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i), -sh, r0});
        }
    pairs_build_ = nl.builds();
}

// Q(s, tau) and dQ/ds over one grain step [t0, t0 + dt]. The force on bottom grain j
// from free grain i is F = (F/r) (r_j - x_i) (for eq. 1, F/r = k (d/r - 1)); its
// derivative with respect to r_j is -K, the law's pair stiffness block
// (contact/contact_law.hpp; for eq. 1, K = k [r r^T + (1 - d/r)(I - r r^T)], r
// the unit separation), and dr_j/ds = n, so dQ/ds = -sum n^T K n.
class CellDrive::Load final : public LoadModel {
public:
    Load(const CellDrive& drive, const Grains& g, double t0, double dt) : c_(drive), t0_(t0), dt_(dt) {
        // Each pair's free grain at the step's end and its move over the step,
        // the same for every call (the drive moves no free grain), side by side.
        free_.reserve(c_.pairs_.size());
        for (const BottomPair& p : c_.pairs_)
            free_.push_back({g.x.col(p.free), g.v.col(p.free) * dt_ + 0.5 * dt_ * dt_ * g.a.col(p.free)});
    }

    [[nodiscard]] LoadSample evaluate(double s, double tau) const override { return sample(s, tau, true); }
    // The grains' push along n alone, at tau (for output).
    [[nodiscard]] double contact_force(double s, double tau) const { return sample(s, tau, false).q; }

private:
    [[nodiscard]] LoadSample sample(double s, double tau, bool with_load) const {
        const double theta = c_.theta(tau);
        const Eigen::Vector3d n = sidewall_direction(theta);
        // CVODE asks again for a state it has just had about a third of the time.
        if (!(last_.valid && last_.s == s && last_.tau == tau)) last_ = {true, s, tau, grains_push(s, tau, theta, n)};
        const double external = with_load ? (c_.load_.force(tau) - c_.load_.weight) * n.y() : 0.0;
        // The fluid at the bottom's reference point r_b = H_mid + s n, along n:
        // gamma_dot (y_b - y_h) n_x = gamma_dot s cos(theta) sin(theta).
        const double u_n = c_.affine_fluid_ ? c_.fluid_shear_rate(tau) * s * n.y() * n.x() : 0.0;
        return {last_.push.force + external, -last_.push.stiffness, u_n};
    }

    struct Push {
        double force = 0.0, stiffness = 0.0;  // N, N/m: the grains' push along n and its derivative
    };
    [[nodiscard]] Push grains_push(double s, double tau, double theta, const Eigen::Vector3d& n) const {
        const double lambda = dt_ > 0.0 ? (tau - t0_) / dt_ : 1.0;
        const CellPose q(CellState{theta, c_.theta_dot(tau), s, 0.0});
        Push out;
        with_law(c_.law_, [&](const auto& law) {
            const double d2 = law.cutoff2();
            for (std::size_t k = 0; k < c_.pairs_.size(); ++k) {
                const BottomPair& p = c_.pairs_[k];
                const Eigen::Vector3d rb = c_.kin_.bottom_position(p.r0, q);
                // x_i(tau) between x_n = x_{n+1} - (v_n dt + a_n dt^2/2) and x_{n+1}.
                const Eigen::Vector3d sep = rb - (free_[k].x - (1.0 - lambda) * free_[k].move) - p.shift;
                const double r2 = sep.squaredNorm();
                if (r2 >= d2) continue;
                const double r = std::sqrt(r2);
                const Eigen::Vector3d rhat = sep / r;
                const double rn = rhat.dot(n);
                const PairStiffness ks = law.stiffness(r);  // F/r = -normal ratio
                out.force += -(ks.normal * ks.ratio) * sep.dot(n);
                out.stiffness += ks.normal * (rn * rn + ks.ratio * (1.0 - rn * rn));
            }
        });
        return out;
    }

    const CellDrive& c_;
    double t0_, dt_;
    struct Free {
        Eigen::Vector3d x, move;  // m: x_{n+1}, and v_n dt + a_n dt^2 / 2
    };
    std::vector<Free> free_;  // by pair
    struct Last {
        bool valid = false;
        double s = 0.0, tau = 0.0;
        Push push;
    };
    mutable Last last_;
};

void CellDrive::check_containment(const Grains& g, const CellState& q, double t) const {
    const CellPose pose(q);
    std::vector<ContainmentError::Escape> out;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::free || kin_.contains(g.x.col(i), pose)) continue;
        out.push_back({g.id[static_cast<std::size_t>(i)], {g.x(0, i), g.x(1, i), g.x(2, i)}});
    }
    if (out.empty()) return;
    constexpr std::size_t listed = 8;
    std::string grains;
    for (std::size_t k = 0; k < std::min(out.size(), listed); ++k)
        grains += fmt::format("{}{} at ({:.6g}, {:.6g}, {:.6g}) m", k == 0 ? "" : ", ", out[k].id, out[k].x[0],
                              out[k].x[1], out[k].x[2]);
    if (out.size() > listed) grains += fmt::format(" and {} more", out.size() - listed);
    const std::string what = fmt::format(
        "t = {:.6g} s: {} left the shear cell (beyond the walls' outer faces at theta = {:.4g} rad, s = {:.6g} "
        "m): free grain{} {}; the random walls have a hole, make them thicker (cell wall thickness) or the load "
        "smaller, or turn the backstops on",
        t, out.size() == 1 ? "one free grain has" : fmt::format("{} free grains have", out.size()), q.theta, q.s,
        out.size() == 1 ? "" : "s", grains);
    throw ContainmentError(what, t, std::move(out));
}

namespace {

// The wall grains' placement pass: its inputs are a parameter, so they stay in
// registers (a lambda's captures are read through its closure, which the
// stores to x and v might alias).
struct WallGrains {
    const CellKinematics* kin;
    const std::size_t* index;  // the driven grains, ascending
    const WallPoint* point;    // theirs
    std::size_t count;
    double *x, *v, *before;    // before: null, or where x goes first
};

// Places the wall grains among grains [lo, hi).
void place_wall_grains(const WallGrains in, const CellPose& q, std::size_t lo, std::size_t hi) {
    const CellKinematics& kin = *in.kin;
    double *const x = in.x, *const v = in.v, *const before = in.before;
    const std::size_t* end = in.index + in.count;
    for (const std::size_t* it = std::lower_bound(in.index, end, lo); it != end && *it < hi; ++it) {
        const std::size_t c = 3 * *it;
        const WallPoint& a = in.point[it - in.index];
        if (before != nullptr)
            for (int k = 0; k < 3; ++k) before[c + k] = x[c + k];
        const Eigen::Vector3d r = kin.position(a, q), u = CellKinematics::velocity(a, q);
        for (int k = 0; k < 3; ++k) {
            x[c + k] = r[k];
            v[c + k] = u[k];
        }
    }
}

}  // namespace

void CellDrive::place(double t, double dt, Grains& g, const VerletList& nl) { place_into(t, dt, g, nl, nullptr); }

void CellDrive::place_recording(double t, double dt, Grains& g, const VerletList& nl,
                                const std::vector<std::size_t>& driven, Eigen::Matrix3Xd& before) {
    (void)driven;  // the same grains as driven_, found at the same list build
    place_into(t, dt, g, nl, &before);
}

void CellDrive::place_into(double t, double dt, Grains& g, const VerletList& nl, Eigen::Matrix3Xd* before) {
    // dt = 0 is an engine's first placement (the drive may have served another
    // engine before): start over.
    if (pairs_build_ != nl.builds() || dt == 0.0 || driven_count_ != g.size()) {
        collect_bottom_pairs(g, nl);
        driven_.clear();
        placed_.clear();
        for (std::size_t i = 0; i < g.size(); ++i)
            if (g.role[i] == Role::driven) {
                driven_.push_back(i);
                const auto id = static_cast<std::size_t>(g.id[i]);
                placed_.push_back(kin_.wall_point(wall_[id], reference_.col(static_cast<Eigen::Index>(id))));
            }
        driven_count_ = g.size();
        near_.build = -1;  // a new engine's list may count its builds from where an old one's did
        check_containment(g, state(t - dt), t - dt);  // walls as at the step start
    }
    // The wall's own clock is the step start (t - dt rounds differently).
    const double t0 = advancing_ && dt > 0.0 ? advancing_->time() : t - dt;
    const Load load(*this, g, t0, t - t0);
    if (advancing_ && dt > 0.0) advancing_->advance(t0, t, load);
    const CellPose q(state(t));
    bottom_force_ = load.contact_force(q.q.s, t);
    const WallGrains walls{&kin_, driven_.data(), placed_.data(), driven_.size(), g.x.data(), g.v.data(),
                           before != nullptr ? before->data() : nullptr};
    (void)blocked<int>(g.size(), threads(), [walls, &q](std::size_t lo, std::size_t hi) {
        place_wall_grains(walls, q, lo, hi);
        return 0;
    });
}

}  // namespace shearcell
