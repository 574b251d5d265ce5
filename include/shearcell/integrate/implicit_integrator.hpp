#pragma once
// The whole grain system integrated by SUNDIALS CVODE: BDF (orders 1-5, variable
// step), Newton iterations, the analytic sparse Jacobian of GrainSystem
// (integrate/grain_system.hpp, where the formulas are) in a SUNMatrix_Sparse
// (CSR), solved by SUNLinSol_KLU (SuiteSparse).
//
// Factorizations. The sparsity pattern is the Verlet list's pairs, so it changes
// only at a list rebuild: then the next Jacobian evaluation writes the new
// pattern and calls SUNLinSol_KLUReInit(FULL), and KLU redoes its symbolic
// analysis (ordering); every other linear-solver setup is a numeric
// refactorization on the same pattern. (Between a rebuild and the next
// Jacobian evaluation CVODE may reuse its saved Jacobian of the old pattern,
// which stays consistent with KLU's symbolic factorization: a stale Jacobian,
// as CVODE's modified Newton always allows.)
//
// Neighbours. CVODE takes its own steps (CV_ONE_STEP, no stop time), and the
// output state at the engine's step ends is CVODE's interpolant. After each
// internal step the largest displacement since the list build is checked:
// above skin/4 the list is rebuilt (wrapping, no reordering, so the state
// vector keeps its layout; positions are unwrapped in the state, so they stay
// continuous and CVODE's history stays valid); above skin/2 a contact may have
// been missed, so the step is undone: the list is rebuilt at the previous step
// end and CVODE restarted there (counted as a restart). The step size is capped
// at (skin/4) / (largest speed), so restarts are rare.
//
// Tolerances: rtol (1) and atol in d, applied as atol d (m) to positions and
// to the drive's coordinate q0, atol d / tau (m/s) to velocities and q1 (tau =
// the binary collision time pi sqrt(m / 2k)) and atol k d^2 (J) to the
// ledger's path integrals.
//
// Output: the state at t1 is CVODE's interpolant; its rates (the overdamped
// grains' velocities, the wall's ds/dt, Q_c) come from one right-hand-side
// evaluation there.
//
// Failures of CVODE or KLU throw BlowUpError naming CVODE's flag
// (CVodeGetReturnFlagName), KLU's last flag, the time and CVODE's message.
#include "shearcell/core/contact_model.hpp"
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/integrate/grain_system.hpp"
#include "shearcell/integrate/method.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include <memory>

namespace shearcell {

// Work counters, accumulated over restarts (CVODE resets its own at CVodeReInit).
struct ImplicitStats {
    // Adds another integrator's counters (an engine restarts its integrator when
    // the drive's law changes); nnz becomes o's, the latest pattern's.
    ImplicitStats& operator+=(const ImplicitStats& o);
    long steps = 0;                    // CVODE internal steps
    long rhs_evals = 0;                // right-hand-side evaluations (contact force loops)
    long nonlinear_iters = 0;          // Newton iterations
    long nonlinear_conv_failures = 0;  // Newton failures to converge
    long linear_iters = 0;             // linear iterations (0 for a direct solver: KLU solves exactly)
    long jac_evals = 0;                // analytic Jacobian evaluations
    long factorizations = 0;           // linear-solver setups: KLU numeric (re)factorizations
    long error_test_failures = 0;      // steps rejected by the local error test
    long pattern_rebuilds = 0;         // new sparsity patterns: KLU symbolic factorizations
    long list_rebuilds = 0;            // neighbour-list builds inside the integration
    long restarts = 0;                 // steps undone because a grain moved more than skin/2
    long full_newton_solves = 0;       // chord iterations that failed and fell back to full Newton
    long full_newton_successes = 0;    // of those, the ones that converged (integrate/contact_newton.hpp)
    long nnz = 0;                      // entries of the current Jacobian pattern
};

// The ledger's path integrals since t0, J.
struct LedgerIntegrals {
    double drag_dissipated = 0.0;
    double fluid_work = 0.0;
    double work_driven = 0.0;
};

class ImplicitIntegrator {
public:
    // Starts at time t0 (s) from the grains' state and the drive's (may be
    // null; see GrainSystem) and the flat walls `planes`. `nl` must be built for g.
    ImplicitIntegrator(Dynamics dynamics, const BodyForces& terms, const ContactModel& law,
                       const ImplicitTolerances& tol, const Grains& g, const Box& box, const VerletList& nl,
                       double t0, Drive* drive = nullptr, std::span<const Plane> planes = {});
    ~ImplicitIntegrator();
    ImplicitIntegrator(const ImplicitIntegrator&) = delete;
    ImplicitIntegrator& operator=(const ImplicitIntegrator&) = delete;

    // Integrates to t1 > time(). Afterwards g holds the state at t1 (positions in
    // the list's frame, velocities; overdamped: v = dx/dt) and `nl` is valid for
    // it (rebuilt without reordering when needed). Throws BlowUpError on a CVODE
    // or KLU failure, naming the flag and the time.
    void advance(double t1, Grains& g, const Box& box, VerletList& nl);

    [[nodiscard]] double time() const;  // s, of the last output state
    // The drive's degrees of freedom and their rates at time(), and Q_c there (N).
    [[nodiscard]] DriveDofs drive_state() const;
    [[nodiscard]] double drive_force() const;
    [[nodiscard]] LedgerIntegrals integrals() const;  // at time()
    [[nodiscard]] ImplicitStats stats() const;
    [[nodiscard]] Dynamics dynamics() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace shearcell
