#include "shearcell/integrate/grain_system.hpp"

#include "shearcell/contact/pair_loop.hpp"
#include "shearcell/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <stdexcept>

namespace shearcell {

namespace {

Eigen::Matrix3Xd image_shift(const Grains& g, const Box& box) {
    Eigen::Matrix3Xd s(3, g.cols());
    const Eigen::Vector3d len = box.length();
    for (Eigen::Index i = 0; i < g.cols(); ++i) s.col(i) = g.image.col(i).cast<double>().cwiseProduct(len);
    return s;
}

// Calls fn(entry, i, j, dx, dy, dz) for every list entry with the separation
// x_i - x_j in the list frame (periodic shift applied), like the pair loop.
template <class Fn>
void for_each_listed(const VerletList& nl, const Eigen::Matrix3Xd& x, Fn&& fn) {
    const double* xp = x.data();
    const std::uint32_t* nb = nl.neighbors();
    const std::uint8_t* codes = nl.codes();
    const double* shift = nl.shift_table();
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i) {
        const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::size_t j = nb[k];
            double sx = 0.0, sy = 0.0, sz = 0.0;
            if (k >= nl.shifted(i)) {
                const double* s = shift + 3 * codes[k];
                sx = s[0];
                sy = s[1];
                sz = s[2];
            }
            fn(k, i, j, xi - xp[3 * j] - sx, yi - xp[3 * j + 1] - sy, zi - xp[3 * j + 2] - sz);
        }
    }
}

}  // namespace

GrainSystem::GrainSystem(Dynamics dynamics, const BodyForces& terms, const ContactModel& law, const Grains& g,
                         const Box& box, double t0, Drive* drive, std::span<const Plane> planes)
    : dynamics_(dynamics), terms_(terms), law_(law), drive_(drive), planes_(planes.begin(), planes.end()), t0_(t0) {
    if (dynamics_ == Dynamics::overdamped && !(terms_.drag > 0.0))
        throw InputError(fmt::format("overdamped dynamics need a drag constant b > 0 (material.drag = {})", terms_.drag));
    if (dynamics_ == Dynamics::inertial && !(terms_.mass > 0.0))
        throw InputError(fmt::format("inertial dynamics need a grain mass m > 0 (material.mass = {})", terms_.mass));
    state_of_.assign(g.size(), -1);
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        const Role r = g.role[static_cast<std::size_t>(i)];
        if (r == Role::free) {
            state_of_[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(free_.size());
            free_.push_back(i);
        } else if (r == Role::driven) {
            driven_.push_back(i);
        }
    }
    n_ = static_cast<std::int64_t>(free_.size());
    dofs_ = drive_ ? drive_->dofs() : 0;
    if (dofs_ < 0 || dofs_ > 2) throw std::logic_error(fmt::format("grain system: a drive with {} dofs", dofs_));
    dof_offset_ = dynamics_ == Dynamics::inertial ? 6 * n_ : 3 * n_;
    size_ = dof_offset_ + dofs_ + 3;
    shift_ = image_shift(g, box);
    u0_ = g.x + shift_;
    vd_.setZero(3, g.cols());
    for (const Eigen::Index i : driven_) vd_.col(i) = g.v.col(i);
    work_ = g;
    f_.setZero(3, g.cols());
    dx_.setZero(3, g.cols());
    du_.setZero(3, g.cols());
    de_.setZero(3, g.cols());
    moves_.assign(g.size(), 0);
    loads_.assign(g.size(), 0);
    if (drive_) {
        std::vector<double> y(static_cast<std::size_t>(size_), 0.0);
        const DriveDofs q = drive_->dof_state();
        for (int m = 0; m < dofs_; ++m) y[static_cast<std::size_t>(dof_offset_ + m)] = q.q[static_cast<std::size_t>(m)];
        place_driven(t0, y.data());
        for (const Eigen::Index i : driven_) {
            const auto k = static_cast<std::size_t>(i);
            moves_[k] = de_.col(i).squaredNorm() > 0.0 ? 1 : 0;
            loads_[k] = moves_[k] && drive_->loads(g.id[k]) ? 1 : 0;
        }
        for (const Eigen::Index i : driven_) u0_.col(i) = dx_.col(i);
    }
    ref_ = u0_;
}

DriveDofs GrainSystem::drive_state(const double* y, const double* ydot) const {
    DriveDofs q;
    for (int m = 0; m < dofs_; ++m) {
        q.q[static_cast<std::size_t>(m)] = y[dof_offset_ + m];
        q.rate[static_cast<std::size_t>(m)] = ydot != nullptr ? ydot[dof_offset_ + m] : 0.0;
    }
    return q;
}

void GrainSystem::on_rebuild(const Grains& g, const Box& box) {
    shift_ = image_shift(g, box);
    // Fixed grains never move, but a build may wrap them into the box.
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        if (g.role[static_cast<std::size_t>(i)] == Role::fixed) work_.x.col(i) = g.x.col(i);
}

void GrainSystem::gather(const Grains& g, const Box& box, double* y) const {
    const Eigen::Vector3d len = box.length();
    for (std::int64_t k = 0; k < n_; ++k) {
        const Eigen::Index i = grain_of(k);
        const Eigen::Vector3d u = g.x.col(i) + g.image.col(i).cast<double>().cwiseProduct(len);
        for (int a = 0; a < 3; ++a) {
            y[3 * k + a] = u[a];
            if (dynamics_ == Dynamics::inertial) y[3 * n_ + 3 * k + a] = g.v(a, i);
        }
    }
    const DriveDofs q = drive_ ? drive_->dof_state() : DriveDofs{};
    for (int m = 0; m < dofs_; ++m) y[dof_offset_ + m] = q.q[static_cast<std::size_t>(m)];
    for (std::int64_t r = ledger_offset(); r < size_; ++r) y[r] = 0.0;
}

void GrainSystem::place_driven(double t, const double* y) {
    if (drive_) {
        drive_->driven_kinematics(t, drive_state(y, nullptr), work_, driven_, dx_, du_, de_);
        return;
    }
    const double tau = t - t0_;
    for (const Eigen::Index i : driven_) dx_.col(i) = u0_.col(i) + tau * vd_.col(i);
}

void GrainSystem::positions(double t, const double* y) {
    for (std::int64_t k = 0; k < n_; ++k) {
        const Eigen::Index i = grain_of(k);
        for (int a = 0; a < 3; ++a) work_.x(a, i) = y[3 * k + a] - shift_(a, i);
    }
    place_driven(t, y);
    for (const Eigen::Index i : driven_) work_.x.col(i) = dx_.col(i) - shift_.col(i);
}

void GrainSystem::scatter(double t, const double* y, const double* ydot, Grains& g) {
    for (std::int64_t k = 0; k < n_; ++k) {
        const Eigen::Index i = grain_of(k);
        for (int a = 0; a < 3; ++a) {
            g.x(a, i) = y[3 * k + a] - shift_(a, i);
            g.v(a, i) = dynamics_ == Dynamics::inertial ? y[3 * n_ + 3 * k + a] : ydot[3 * k + a];
        }
    }
    place_driven(t, y);
    const double rate = dofs_ > 0 && ydot != nullptr ? ydot[dof_offset_] : 0.0;
    for (const Eigen::Index i : driven_) {
        g.x.col(i) = dx_.col(i) - shift_.col(i);
        if (drive_) g.v.col(i) = du_.col(i) + rate * de_.col(i);
    }
}

bool GrainSystem::rhs(double t, const double* y, double* ydot, const VerletList& nl) {
    positions(t, y);
    with_law(law_, [&](const auto& law) { (void)compute_contacts(law, nl, work_.x, f_); });
    if (!planes_.empty()) (void)add_plane_forces(planes_, law_, work_, f_);
    // The drive's rates first: the backstops' power needs the wall's speed.
    double driven = 0.0, check = 0.0;
    double q0_rate = 0.0;
    if (drive_) {
        double qc = 0.0;
        for (const Eigen::Index i : driven_)
            if (loads_[static_cast<std::size_t>(i)]) qc += f_.col(i).dot(de_.col(i));
        drive_force_ = qc;
        DriveDofs q = drive_state(y, nullptr);
        if (dofs_ > 0) {
            const DofRates r = drive_->dof_rates(t, q, qc);
            for (int m = 0; m < dofs_; ++m) {
                ydot[dof_offset_ + m] = r.rate[static_cast<std::size_t>(m)];
                check += r.rate[static_cast<std::size_t>(m)];
            }
            q.rate = r.rate;
            q0_rate = r.rate[0];
        }
        // Backstops act on free grains only; their reaction does not load the wall.
        const DriveForces df = drive_->add_forces_at(t, q, work_, f_);
        driven += df.power;
    }
    BodyForces body = terms_;
    if (body.affine() && drive_) body.fluid.shear_rate = drive_->fluid_shear_rate(t);
    const double inv_m = body.inverse_mass(), bm = body.drag_rate();
    double dissipation = 0.0, fluid = 0.0;
    for (std::int64_t k = 0; k < n_; ++k) {
        const Eigen::Index i = grain_of(k);
        const double ux = body.fluid_vx(work_.x(1, i));
        Vec3d vel{}, rel{};
        if (dynamics_ == Dynamics::inertial) {
            const double* v = y + 3 * n_ + 3 * k;
            double* dv = ydot + 3 * n_ + 3 * k;
            const Vec3d a = BodyForces::with_drag(body.free_acceleration(f_.col(i).data(), inv_m), v, ux, bm);
            dv[0] = a.x;
            dv[1] = a.y;
            dv[2] = a.z;
            vel = {v[0], v[1], v[2]};
            rel = {v[0] - ux, v[1], v[2]};
            check += dv[0] + dv[1] + dv[2];
        } else {
            rel = body.balance_velocity(f_.col(i).data());
            vel = {rel.x + ux, rel.y, rel.z};
        }
        ydot[3 * k] = vel.x;
        ydot[3 * k + 1] = vel.y;
        ydot[3 * k + 2] = vel.z;
        dissipation += body.dissipation(rel);
        fluid += body.fluid_power(rel, ux);
        check += vel.x + vel.y + vel.z;
    }
    if (drive_) {
        for (const Eigen::Index i : driven_) driven -= f_.col(i).dot(du_.col(i) + q0_rate * de_.col(i));
    } else {
        for (const Eigen::Index i : driven_) driven -= f_.col(i).dot(vd_.col(i));
    }
    const std::int64_t q = ledger_offset();
    ydot[q] = dissipation;
    ydot[q + 1] = fluid;
    ydot[q + 2] = driven;
    return std::isfinite(check + dissipation + fluid + driven);
}

CsrPattern GrainSystem::pattern(const VerletList& nl) {
    // Free partners of each free grain, itself included, ascending; and which
    // free grains are listed with a grain that moves with q0.
    std::vector<std::vector<std::int64_t>> partners(static_cast<std::size_t>(n_));
    for (std::int64_t k = 0; k < n_; ++k) partners[static_cast<std::size_t>(k)].push_back(k);
    std::vector<std::uint8_t> coupled(static_cast<std::size_t>(n_), 0);
    const std::uint32_t* nb = nl.neighbors();
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t e = nl.begin(i); e < nl.end(i); ++e) {
            const std::size_t j = nb[e];
            const std::int64_t si = state_of_[i], sj = state_of_[j];
            if (si >= 0 && sj >= 0) {
                partners[static_cast<std::size_t>(si)].push_back(sj);
                partners[static_cast<std::size_t>(sj)].push_back(si);
            } else if (dofs_ > 0 && si >= 0 && moves_[j]) {
                coupled[static_cast<std::size_t>(si)] = 1;
            } else if (dofs_ > 0 && sj >= 0 && moves_[i]) {
                coupled[static_cast<std::size_t>(sj)] = 1;
            }
        }
    for (auto& p : partners) std::sort(p.begin(), p.end());
    auto position = [&](std::int64_t k, std::int64_t l) {
        const auto& p = partners[static_cast<std::size_t>(k)];
        return static_cast<std::int64_t>(std::lower_bound(p.begin(), p.end(), l) - p.begin());
    };
    block_ij_.assign(nl.pairs(), -1);
    block_ji_.assign(nl.pairs(), -1);
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t e = nl.begin(i); e < nl.end(i); ++e) {
            const std::int64_t si = state_of_[i], sj = state_of_[nb[e]];
            if (si >= 0 && sj >= 0) {
                block_ij_[static_cast<std::size_t>(e)] = position(si, sj);
                block_ji_[static_cast<std::size_t>(e)] = position(sj, si);
            }
        }
    const auto nn = static_cast<std::size_t>(n_);
    self_pos_.resize(nn);
    row_start_.resize(nn);
    row_len_.resize(nn);
    drag_col_.assign(nn, -1);
    dof_col_.assign(nn, -1);
    coupled_.assign(nn, -1);
    n_coupled_ = 0;
    for (std::int64_t k = 0; k < n_; ++k) {
        self_pos_[static_cast<std::size_t>(k)] = position(k, k);
        if (coupled[static_cast<std::size_t>(k)]) coupled_[static_cast<std::size_t>(k)] = n_coupled_++;
    }

    CsrPattern p;
    p.row_ptr.reserve(static_cast<std::size_t>(size_ + 1));
    p.row_ptr.push_back(0);
    const bool inertial = dynamics_ == Dynamics::inertial;
    auto end_row = [&p] { p.row_ptr.push_back(p.nnz()); };
    if (inertial)  // x' = v: the diagonal (zero) and the v column
        for (std::int64_t r = 0; r < 3 * n_; ++r) {
            p.col.push_back(r);
            p.col.push_back(3 * n_ + r);
            end_row();
        }
    for (std::int64_t k = 0; k < n_; ++k) {
        const auto kk = static_cast<std::size_t>(k);
        const auto& part = partners[kk];
        row_start_[kk] = p.nnz();
        for (int a = 0; a < 3; ++a) {
            for (const std::int64_t l : part)
                for (int c = 0; c < 3; ++c) p.col.push_back(3 * l + c);
            if (inertial) p.col.push_back(3 * n_ + 3 * k + a);  // the drag, and the diagonal of v'
            if (coupled_[kk] >= 0) p.col.push_back(dof_offset_);  // the force's dependence on q0
            end_row();
        }
        row_len_[kk] = (p.nnz() - row_start_[kk]) / 3;
        const std::int64_t blocks = 3 * static_cast<std::int64_t>(part.size());
        drag_col_[kk] = inertial ? blocks : -1;
        dof_col_[kk] = coupled_[kk] >= 0 ? blocks + (inertial ? 1 : 0) : -1;
    }
    dof_row_start_ = p.nnz();
    for (int m = 0; m < dofs_; ++m) {  // the rows of q: the coupled grains' x, then every q
        for (std::int64_t k = 0; k < n_; ++k)
            if (coupled_[static_cast<std::size_t>(k)] >= 0)
                for (int c = 0; c < 3; ++c) p.col.push_back(3 * k + c);
        for (int l = 0; l < dofs_; ++l) p.col.push_back(dof_offset_ + l);
        end_row();
    }
    for (std::int64_t r = ledger_offset(); r < size_; ++r) {  // the path integrals: diagonal only
        p.col.push_back(r);
        end_row();
    }
    return p;
}

void GrainSystem::jacobian(double t, const double* y, const VerletList& nl, double* values) {
    positions(t, y);
    const bool inertial = dynamics_ == Dynamics::inertial;
    const double c = inertial ? 1.0 / terms_.mass : 1.0 / terms_.drag;
    // Zero the contact rows, the rows of q and the path integrals; fill the x' = v rows.
    std::int64_t first = 0;
    if (inertial) {
        for (std::int64_t r = 0; r < 3 * n_; ++r) {
            values[2 * r] = 0.0;
            values[2 * r + 1] = 1.0;
        }
        first = 6 * n_;
    }
    const std::int64_t dof_row_len = 3 * n_coupled_ + dofs_;
    const std::int64_t total = dof_row_start_ + dofs_ * dof_row_len + 3;
    std::fill(values + first, values + total, 0.0);
    auto entry = [&](std::int64_t k, int a, std::int64_t col) -> double& {
        const auto kk = static_cast<std::size_t>(k);
        return values[row_start_[kk] + a * row_len_[kk] + col];
    };
    auto add_block = [&](std::int64_t k, std::int64_t pos, double sign, const double (&kb)[3][3]) {
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) entry(k, a, 3 * pos + b) += sign * kb[a][b];
    };
    // The drive's law: the q rows are d_force dQ_c/d(x, q0) + d_q.
    DofRates r;
    if (dofs_ > 0) r = drive_->dof_rates(t, drive_state(y, nullptr), 0.0);
    double dqc_dq0 = 0.0;
    with_law(law_, [&](const auto& law) {
        const double d2 = law.cutoff2();
        for_each_listed(nl, work_.x, [&](std::int64_t e, std::size_t i, std::size_t j, double dx, double dy, double dz) {
            const double r2 = dx * dx + dy * dy + dz * dz;
            if (!(r2 < d2)) return;  // not touching: the block stays zero
            const double rr = std::sqrt(r2);
            const double nh[3] = {dx / rr, dy / rr, dz / rr};
            const PairStiffness ks = law.stiffness(rr);
            const double normal = ks.normal, transverse = ks.normal * ks.ratio;
            double kraw[3][3], kb[3][3];  // K (N/m) and c K
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) {
                    kraw[a][b] = (normal - transverse) * nh[a] * nh[b] + (a == b ? transverse : 0.0);
                    kb[a][b] = c * kraw[a][b];
                }
            const std::int64_t si = state_of_[i], sj = state_of_[j];
            if (si >= 0) add_block(si, self_pos_[static_cast<std::size_t>(si)], -1.0, kb);
            if (sj >= 0) add_block(sj, self_pos_[static_cast<std::size_t>(sj)], -1.0, kb);
            if (si >= 0 && sj >= 0) {
                add_block(si, block_ij_[static_cast<std::size_t>(e)], 1.0, kb);
                add_block(sj, block_ji_[static_cast<std::size_t>(e)], 1.0, kb);
                return;
            }
            if (dofs_ == 0) return;
            // A free grain k against a grain w that moves with q0 along e_w.
            const std::int64_t k = si >= 0 ? si : sj;
            const std::size_t w = si >= 0 ? j : i;
            if (k < 0 || !moves_[w]) return;
            const double ew[3] = {de_(0, static_cast<Eigen::Index>(w)), de_(1, static_cast<Eigen::Index>(w)),
                                  de_(2, static_cast<Eigen::Index>(w))};
            double ke[3];  // K e_w (N/m)
            for (int a = 0; a < 3; ++a) ke[a] = kraw[a][0] * ew[0] + kraw[a][1] * ew[1] + kraw[a][2] * ew[2];
            for (int a = 0; a < 3; ++a) entry(k, a, dof_col_[static_cast<std::size_t>(k)]) += c * ke[a];
            if (!loads_[w]) return;  // it moves with q0, but its force is not in Q_c
            dqc_dq0 -= ew[0] * ke[0] + ew[1] * ke[1] + ew[2] * ke[2];
            const std::int64_t place = coupled_[static_cast<std::size_t>(k)];
            for (int m = 0; m < dofs_; ++m) {
                const double df = r.d_force[static_cast<std::size_t>(m)];
                for (int b = 0; b < 3; ++b) values[dof_row_start_ + m * dof_row_len + 3 * place + b] += df * ke[b];
            }
        });
        // Flat walls: the mirror image at 2h, so dF/dh = -2 K_n(2h), along n̂ n̂ᵀ.
        for (const Plane& pl : planes_) {
            for (std::int64_t k = 0; k < n_; ++k) {
                const double h = pl.normal.dot(work_.x.col(grain_of(k))) - pl.offset;
                if (!(h < 0.5 * law.diameter())) continue;
                const double kn = 2.0 * law.stiffness(2.0 * h).normal;
                double kb[3][3];
                for (int a = 0; a < 3; ++a)
                    for (int b = 0; b < 3; ++b) kb[a][b] = c * kn * pl.normal[a] * pl.normal[b];
                add_block(k, self_pos_[static_cast<std::size_t>(k)], -1.0, kb);
            }
        }
    });
    for (int m = 0; m < dofs_; ++m)
        for (int l = 0; l < dofs_; ++l)
            values[dof_row_start_ + m * dof_row_len + 3 * n_coupled_ + l] =
                r.d_q[static_cast<std::size_t>(m)][static_cast<std::size_t>(l)] +
                (l == 0 ? r.d_force[static_cast<std::size_t>(m)] * dqc_dq0 : 0.0);
    BodyForces body = terms_;
    if (body.affine() && drive_) body.fluid.shear_rate = drive_->fluid_shear_rate(t);
    const double bm = body.drag_rate(), du_dy = body.fluid_gradient();
    for (std::int64_t k = 0; k < n_; ++k) {
        if (inertial)  // ∂a/∂v = -(b/m) I
            for (int a = 0; a < 3; ++a) entry(k, a, drag_col_[static_cast<std::size_t>(k)]) = -bm;
        if (du_dy != 0.0)  // ∂u_x/∂y, in the x row, y column of the grain's own block: b rate/m or rate
            entry(k, 0, 3 * self_pos_[static_cast<std::size_t>(k)] + 1) += inertial ? bm * du_dy : du_dy;
    }
}

double GrainSystem::max_displacement2(double t, const double* y) {
    double max2 = 0.0;
    for (std::int64_t k = 0; k < n_; ++k) {
        const Eigen::Index i = grain_of(k);
        double d2 = 0.0;
        for (int a = 0; a < 3; ++a) {
            const double dd = y[3 * k + a] - ref_(a, i);
            d2 += dd * dd;
        }
        max2 = std::max(max2, d2);
    }
    place_driven(t, y);
    for (const Eigen::Index i : driven_) max2 = std::max(max2, (dx_.col(i) - ref_.col(i)).squaredNorm());
    return std::isfinite(max2) ? max2 : std::numeric_limits<double>::infinity();
}

void GrainSystem::set_reference(double t, const double* y) {
    for (std::int64_t k = 0; k < n_; ++k)
        for (int a = 0; a < 3; ++a) ref_(a, grain_of(k)) = y[3 * k + a];
    place_driven(t, y);
    for (const Eigen::Index i : driven_) ref_.col(i) = dx_.col(i);
}

}  // namespace shearcell
