#pragma once
// The whole grain system as one first-order ODE y' = f(t, y) with its analytic
// sparse Jacobian, for an implicit integrator (integrate/implicit_integrator.hpp).
// No SUNDIALS types here: the right-hand side and the Jacobian work on plain
// arrays, so they can be tested against finite differences directly.
//
// State layout (n = free grains, in the grains' current order; q = the drive's
// own degrees of freedom, none to two, see "Drive" below):
//   inertial:   y = (x_0 .. x_{n-1}, v_0 .. v_{n-1}, q, D, W_fluid, W_driven)   6n + n_q + 3
//   overdamped: y = (x_0 .. x_{n-1}, q, D, W_fluid, W_driven)                   3n + n_q + 3
// x are UNWRAPPED positions (m), x + image * L, so a neighbour rebuild (which
// wraps the grains and changes their image counts) leaves y continuous; v in m/s.
// The last three components are the ledger's path integrals (J), integrated to
// the same tolerance as the motion:
//   D'        = sum_free b |v - u|^2                  (drag dissipation, >= 0)
//   W_fluid'  = sum_free -b (v - u) . u               (work of a moving fluid)
//   W_driven' = sum_driven -F_j . v_j                 (work of driven grains)
// where u = u(x) is the fluid velocity (affine: shear_rate (y - y_ref) x̂) and,
// for overdamped grains, v = dx/dt.
//
// Right-hand side:
//   inertial:   x' = v,  v' = F_c(x)/m - (b/m)(v - u(x)) - g ŷ
//   overdamped: x' = u(x) + (F_c(x) - m g ŷ) / b
// Fixed grains stay where they were at t0. Without a Drive, driven grains move
// with their velocity at t0, x_j(t) = x_j(t0) + v_j (t - t0): known functions
// of time, not states.
//
// Drive (core/drive.hpp; the shear cell's walls). The drive gives the driven
// grains' positions x_j(t, q0), their velocity u_j at fixed q and e_j = dx_j/dq0
// at any trial time and state. Its degrees of freedom q (the loaded bottom
// wall: s, and ds/dt for the inertial law) are states here, with
//   q' = R(t, q, Q_c),   Q_c = sum_{driven j} F_j . e_j
// (the wall law of wall/wall_integrator.hpp, Q_c the grains' push on the wall
// along n). So the wall and the grains are one implicit system: no splitting
// error between them. A driven grain's velocity is u_j + e_j q0'; the drive's
// flat walls (the cell's backstops) add their forces on free grains and their
// power to W_driven'. The affine fluid's rate is the drive's at t.
//
// Jacobian. For a pair at separation r = x_i - x_j, r = |r| < d, r̂ = r / r, the
// contact force on i is F_i = k d delta r̂ = k (d/r - 1) r (delta = 1 - r/d).
// Differentiating,
//   ∂F_i/∂x_i = k (d/r - 1) I - k (d/r) r̂ r̂ᵀ = -K_ij,
//   K_ij = k [ r̂ r̂ᵀ + (1 - d/r)(I - r̂ r̂ᵀ) ]          (N/m, symmetric)
// and ∂F_i/∂x_j = +K_ij, ∂F_j/∂x_j = -K_ij. Along the normal the stiffness is k;
// across it, k (1 - d/r) = -k delta / (1 - delta) < 0 (a compressed spring's
// tangential instability). Beyond contact K = 0. With c = 1/m (inertial, in the
// rows of v') or 1/b (overdamped, rows of x'), the blocks are
//   J[i, i] = -c sum_j K_ij (over every partner, fixed and driven ones included),
//   J[i, j] = +c K_ij (free partners),
// plus the drag, J[v_i, v_i] = -(b/m) I, J[x_i, v_i] = I (inertial), and the
// affine fluid, J[v_i,x, x_i,y] += b rate / m (inertial) or J[x_i,x, x_i,y] += rate.
// The rows of the three path integrals are left zero (they do not feed back into
// the motion, so the Newton iteration still converges to the same solution).
// A flat wall (core/planes.hpp) with normal n̂ pushes a free grain at height
// h < d/2 with the law's mirror-image force F(2h) n̂, so its block is
// J[i, i] -= c 2 K_n(2h) n̂ n̂ᵀ (K_n the law's normal stiffness).
// The drive's degrees of freedom couple through the driven grains j with
// e_j != 0 (the bottom wall's grains), for a touching pair with a free grain i:
//   ∂F_i/∂q0 = K_ij e_j                (rows of i, column q0)
//   ∂Q_c/∂x_i = e_jᵀ K_ij,  ∂Q_c/∂q0 = -sum e_jᵀ K_ij e_j
// and the rows of q are d_force ∂Q_c/∂(x, q0) + d_q (DofRates). The backstop
// planes are left out of the Jacobian (a modified Newton: they act only on a
// grain that went into a wall through a hole, and not at all in a sound cell).
//
// Sparsity pattern: every pair of the Verlet list (within d + skin), touching or
// not, gets its blocks; a pair not touching holds zeros; a free grain listed
// with a grain that moves with q0 gets the q0 column and a block in the rows of q. So the pattern changes
// only when the list is rebuilt, not when a contact opens or closes within the
// skin, and KLU's symbolic factorization (ordering) is redone only then.
// Every diagonal entry is in the pattern (CVODE forms I - gamma J in place).
#include "shearcell/core/body_forces.hpp"
#include "shearcell/core/contact_model.hpp"
#include "shearcell/core/box.hpp"
#include "shearcell/core/drive.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/core/material.hpp"
#include "shearcell/core/planes.hpp"
#include "shearcell/integrate/method.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace shearcell {


// CSR pattern of the Jacobian: row r holds columns col[row_ptr[r] .. row_ptr[r+1]), ascending.
struct CsrPattern {
    std::vector<std::int64_t> row_ptr;
    std::vector<std::int64_t> col;
    [[nodiscard]] std::int64_t nnz() const { return static_cast<std::int64_t>(col.size()); }
};

class GrainSystem {
public:
    // The free grains of `g` in its current order are the states; that order must
    // not change while the system is used (rebuild the list with reorder = false).
    // t0 (s): the time of g's state, from which driven grains move. `drive`
    // (may be null) places the driven grains and brings its own degrees of
    // freedom; it must outlive the system, and its law must not change while
    // the system is used (Drive::epoch).
    // `planes`: flat walls acting on the free grains (core/planes.hpp; a
    // deposit's container), in the right-hand side and the Jacobian.
    GrainSystem(Dynamics dynamics, const BodyForces& terms, const ContactModel& law, const Grains& g,
                const Box& box, double t0, Drive* drive = nullptr, std::span<const Plane> planes = {});

    [[nodiscard]] std::int64_t size() const { return size_; }
    [[nodiscard]] std::int64_t free_grains() const { return n_; }
    [[nodiscard]] Dynamics dynamics() const { return dynamics_; }
    // The drive's degrees of freedom (0 without a drive) and where they start in y.
    [[nodiscard]] int drive_dofs() const { return dofs_; }
    [[nodiscard]] std::int64_t dof_offset() const { return dof_offset_; }
    // Index of the first path-integral component (D); W_fluid, W_driven follow.
    [[nodiscard]] std::int64_t ledger_offset() const { return size_ - 3; }
    // The drive's state in y and ydot (ydot may be null: rates 0).
    [[nodiscard]] DriveDofs drive_state(const double* y, const double* ydot) const;
    // Q_c (N) at the last rhs() evaluation.
    [[nodiscard]] double drive_force() const { return drive_force_; }
    // Grain index (in the grains' order) of free state k.
    [[nodiscard]] Eigen::Index grain_of(std::int64_t k) const { return free_[static_cast<std::size_t>(k)]; }

    // y from the grains (unwrapped positions, velocities; path integrals 0).
    void gather(const Grains& g, const Box& box, double* y) const;
    // Writes the state at time t into the grains: positions in the list's frame
    // (x = unwrapped - image L, with g's current image counts) of free and driven
    // grains, and velocities: inertial from y, overdamped v = dx/dt from `ydot`,
    // driven ones from the drive with q0' from `ydot` (which may be null for
    // inertial dynamics without a drive).
    void scatter(double t, const double* y, const double* ydot, Grains& g);

    // Call after every list build: the image counts of g changed (wrapping).
    void on_rebuild(const Grains& g, const Box& box);

    // y' = f(t, y) with the list `nl` (which must be valid for these positions).
    // Returns false if any component is not finite.
    bool rhs(double t, const double* y, double* ydot, const VerletList& nl);

    // The pattern for the list's current pairs (see the header comment).
    [[nodiscard]] CsrPattern pattern(const VerletList& nl);
    // The Jacobian's values in the order of the last pattern() (which must be
    // the pattern of this list). `values` holds nnz entries.
    void jacobian(double t, const double* y, const VerletList& nl, double* values);

    // m^2: the largest |x_k - x_k(ref)|^2 over free grains and driven grains at t,
    // against the state at the last set_reference().
    [[nodiscard]] double max_displacement2(double t, const double* y);
    void set_reference(double t, const double* y);

private:
    void positions(double t, const double* y);  // fills x_ (list frame) from y and t
    // Unwrapped positions of the driven grains at (t, y) into dx_ (and u_, e_).
    void place_driven(double t, const double* y);

    Dynamics dynamics_;
    BodyForces terms_;
    ContactModel law_;
    Drive* drive_;
    std::vector<Plane> planes_;
    int dofs_ = 0;
    std::int64_t n_ = 0, size_ = 0, dof_offset_ = 0;
    double t0_;
    double drive_force_ = 0.0;               // N, Q_c at the last rhs()
    std::vector<Eigen::Index> free_;         // state k -> grain index
    std::vector<std::int64_t> state_of_;     // grain index -> state k, or -1
    std::vector<Eigen::Index> driven_;       // grain indices of driven grains
    Eigen::Matrix3Xd u0_;                    // m: unwrapped positions of every grain at t0
    Eigen::Matrix3Xd vd_;                    // m/s: velocity of driven grains (0 for others)
    Eigen::Matrix3Xd shift_;                 // m: image * L per grain (list frame = unwrapped - shift)
    Eigen::Matrix3Xd f_;                     // scratch: forces (N)
    Grains work_;                            // scratch: g's ids and roles, positions in the list frame (m)
    Eigen::Matrix3Xd dx_, du_, de_;          // the drive's driven grains: unwrapped x (m), u (m/s), e (1)
    std::vector<std::uint8_t> moves_;        // per grain: 1 if it moves with q0 (e != 0)
    std::vector<std::uint8_t> loads_;        // per grain: 1 if it moves with q0 and its force is in Q_c (Drive::loads)
    Eigen::Matrix3Xd ref_;                   // m: unwrapped positions (free, driven) at the reference
    // Pattern bookkeeping (from the last pattern()).
    std::vector<std::int64_t> block_ij_, block_ji_;  // per list entry: partner position in each row
    std::vector<std::int64_t> self_pos_;             // per free grain: its own position in its row
    std::vector<std::int64_t> row_start_, row_len_;  // per free grain: first contact row's start, row length
    std::vector<std::int64_t> drag_col_, dof_col_;   // per free grain: entry of v (inertial), of q0 (or -1) in a row
    std::vector<std::int64_t> coupled_;              // per free grain: its place among the q rows' grains, or -1
    std::int64_t n_coupled_ = 0;                     // free grains in the q rows
    std::int64_t dof_row_start_ = 0;                 // first entry of the q rows
};

}  // namespace shearcell
