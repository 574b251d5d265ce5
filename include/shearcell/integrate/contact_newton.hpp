#pragma once
// A Newton solver for CVODE's nonlinear systems (a SUNNonlinearSolver) that
// survives contacts forming inside a step.
//
// CVODE's own Newton is a modified (chord) Newton: the iteration matrix
// M = I - gamma J is set up at the predicted state and kept. In a stiff
// overdamped packing a contact that forms during the step is missing from that
// J, and with gamma k / b >> 1 the chord iteration diverges; CVODE cuts the
// step, predicts again short of the contact, and fails again, until it gives
// up with CV_TOO_MUCH_WORK (notes/performance.md, the overdamped bed at k x 100).
//
// This solver first runs the chord iteration exactly as SUNNonlinSol_Newton
// does (SUNDIALS 6: the residual, a setup when CVODE asks for one, then up to
// maxiters corrections tested by CVODE's own convergence test). When that
// fails in a recoverable way, it does not retry with the Jacobian at the
// prediction again: it restarts from a zero correction as a full Newton
// iteration, setting up J and the factorization at the current iterate before
// every correction (LSetup with jbad = true; CVODE evaluates J at its current
// y = prediction + correction), so the contact set follows the iterate. It is
// allowed max(maxiters, 6) full iterations. Each costs a Jacobian and a
// numeric KLU factorization, so it is used only where the chord iteration
// failed.
#include <sundials/sundials_context.h>
#include <sundials/sundials_nonlinearsolver.h>
#include <sundials/sundials_nvector.h>

namespace shearcell {

// The solver, with its work vector cloned from y. Free it with
// SUNNonlinSolFree after the CVODE memory it is attached to.
[[nodiscard]] SUNNonlinearSolver make_contact_newton(N_Vector y, SUNContext ctx);
// How many solves fell back to the full Newton iteration, and how many of
// those converged.
[[nodiscard]] long contact_newton_full_solves(SUNNonlinearSolver nls);
[[nodiscard]] long contact_newton_full_successes(SUNNonlinearSolver nls);

}  // namespace shearcell
