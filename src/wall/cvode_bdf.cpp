#include "shearcell/wall/cvode_bdf.hpp"

#include <fmt/format.h>
#include <stdexcept>
#include <utility>

namespace shearcell::sundials {

Bdf::Bdf(const char* owner, sunindextype n) : owner_(owner), n_(n) {
    SUNContext raw = nullptr;
    if (SUNContext_Create(nullptr, &raw) != 0 || raw == nullptr)
        throw std::runtime_error(fmt::format("{}: could not create a SUNDIALS context", owner_));
    ctx_.reset(raw);
    y_ = vector("the state vector");
    atol_ = vector("the tolerance vector");
}

Vector Bdf::vector(const char* what) const { return Vector(created(N_VNew_Serial(n_, ctx_.get()), what)); }

void Bdf::init(double t0, CVRhsFn rhs, void* user, double rtol, long max_steps) {
    mem_.reset(created(CVodeCreate(CV_BDF, ctx_.get()), "the CVODE memory"));
    void* m = mem_.get();
    check(CVodeSetErrHandlerFn(m, &Bdf::on_error, this), "CVodeSetErrHandlerFn");
    check(CVodeInit(m, rhs, t0, y_.get()), "CVodeInit");
    check(CVodeSetUserData(m, user), "CVodeSetUserData");
    check(CVodeSVtolerances(m, rtol, atol_.get()), "CVodeSVtolerances");  // CVODE copies atol
    check(CVodeSetMaxNumSteps(m, max_steps), "CVodeSetMaxNumSteps");
}

void Bdf::attach(Matrix a, LinearSolver ls, CVLsJacFn jac, NonlinearSolver nls) {
    a_ = std::move(a);
    ls_ = std::move(ls);
    nls_ = std::move(nls);
    if (nls_) check(CVodeSetNonlinearSolver(mem(), nls_.get()), "CVodeSetNonlinearSolver");
    check(CVodeSetLinearSolver(mem(), ls_.get(), a_.get()), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(mem(), jac), "CVodeSetJacFn");
}

void Bdf::reinit(double t) {
    banked_ += current();
    check(CVodeReInit(mem(), t, y()), "CVodeReInit");
}

Bdf::Counters& Bdf::Counters::operator+=(const Counters& o) {
    steps += o.steps;
    rhs_evals += o.rhs_evals;
    error_test_failures += o.error_test_failures;
    nonlinear_conv_failures += o.nonlinear_conv_failures;
    nonlinear_iters += o.nonlinear_iters;
    linear_iters += o.linear_iters;
    jac_evals += o.jac_evals;
    linear_setups += o.linear_setups;
    return *this;
}

Bdf::Counters Bdf::current() const {
    Counters c;
    // The getters fail only on a null memory, which init() excludes.
    void* m = mem();
    CVodeGetNumSteps(m, &c.steps);
    CVodeGetNumRhsEvals(m, &c.rhs_evals);
    CVodeGetNumErrTestFails(m, &c.error_test_failures);
    CVodeGetNumNonlinSolvConvFails(m, &c.nonlinear_conv_failures);
    CVodeGetNumNonlinSolvIters(m, &c.nonlinear_iters);
    CVodeGetNumLinIters(m, &c.linear_iters);
    CVodeGetNumJacEvals(m, &c.jac_evals);
    CVodeGetNumLinSolvSetups(m, &c.linear_setups);
    return c;
}

Bdf::Counters Bdf::counters() const {
    Counters c = banked_;
    c += current();
    return c;
}

void Bdf::on_error(int /*code*/, const char* /*module*/, const char* function, char* msg, void* self) {
    static_cast<Bdf*>(self)->last_message_ =
        fmt::format("{}: {}", function != nullptr ? function : "CVODE", msg != nullptr ? msg : "");
}

}  // namespace shearcell::sundials
