#pragma once
// One CVODE BDF integration, set up once for both of its users: the bottom
// wall's law (wall/cvode_wall.cpp, dense 1x1 or 2x2) and the whole grain system
// (integrate/implicit_integrator.cpp, sparse KLU). It owns, in the order that
// frees them safely, the context, the state vector y, the tolerance vector, the
// matrix, the linear and nonlinear solvers and CVODE's memory.
//
//   Bdf bdf("wall", n);                         // context, y and atol (to fill)
//   ... write bdf.y_data(), bdf.atol_data() ...
//   bdf.init(t0, &rhs, this, rtol, max_steps);  // CVodeInit, tolerances, limits
//   bdf.attach(matrix, linear_solver, &jacobian);
//
// CVODE prints its messages to stderr by default; the error handler keeps the
// last one (last_message()) for the owner's BlowUpError instead. An exception
// cannot cross CVODE's C frames: a callback runs its body through guard(),
// which parks the exception and returns -1 (CVODE stops at once), and the owner
// calls rethrow_parked() after CVode returns.
#include "shearcell/wall/sundials_handles.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <exception>
#include <string>
#include <utility>

namespace shearcell::sundials {

class Bdf {
public:
    // `owner` prefixes every set-up error ("wall: CVodeInit failed with ...").
    Bdf(const char* owner, sunindextype n);
    Bdf(const Bdf&) = delete;  // CVODE holds its address (the error handler's data)
    Bdf& operator=(const Bdf&) = delete;

    void init(double t0, CVRhsFn rhs, void* user, double rtol, long max_steps);
    // The matrix and the linear solver (and a nonlinear solver, if not CVODE's
    // own Newton), with the analytic Jacobian.
    void attach(Matrix a, LinearSolver ls, CVLsJacFn jac, NonlinearSolver nls = {});

    [[nodiscard]] void* mem() const { return mem_.get(); }
    [[nodiscard]] SUNContext context() const { return ctx_.get(); }
    [[nodiscard]] N_Vector y() const { return y_.get(); }
    [[nodiscard]] double* y_data() const { return N_VGetArrayPointer(y_.get()); }
    [[nodiscard]] double* atol_data() const { return N_VGetArrayPointer(atol_.get()); }
    [[nodiscard]] SUNMatrix matrix() const { return a_.get(); }
    [[nodiscard]] SUNLinearSolver linear_solver() const { return ls_.get(); }
    [[nodiscard]] SUNNonlinearSolver nonlinear_solver() const { return nls_.get(); }
    // A new vector of the state's length, for the owner (saved states, output).
    [[nodiscard]] Vector vector(const char* what) const;

    // std::runtime_error "<owner>: <call> failed with <flag>" unless CV_SUCCESS.
    void check(int flag, const char* call) const { check_setup(flag, call, owner_); }
    template <class T>
    T created(T object, const char* what) const {
        return sundials::created(object, what, owner_);
    }

    // Restarts at (t, y()): CVODE's history is cleared.
    void reinit(double t);

    // CVODE's counters over every integration since construction (or since
    // restore()): CVODE zeroes its own at each re-initialization, so reinit()
    // banks them first. The linear solver's (jac_evals, linear_iters,
    // linear_setups) are zeroed only at the first step after it, so between a
    // reinit() and that step they count the last integration twice; the wall
    // counts its Jacobians itself for that reason.
    struct Counters {
        long steps = 0, rhs_evals = 0, error_test_failures = 0, nonlinear_conv_failures = 0;
        long nonlinear_iters = 0, linear_iters = 0, jac_evals = 0, linear_setups = 0;
        Counters& operator+=(const Counters& o);
    };
    [[nodiscard]] Counters counters() const;
    // Continues the counts of a checkpointed run (call right after construction or reinit()).
    void restore(const Counters& saved) { banked_ = saved; }

    // Before each CVode call: forget the last message and parked exception.
    void clear() {
        last_message_.clear();
        parked_ = nullptr;
    }
    [[nodiscard]] const std::string& last_message() const { return last_message_; }
    void set_message(std::string m) { last_message_ = std::move(m); }
    [[nodiscard]] bool parked() const { return static_cast<bool>(parked_); }
    void rethrow_parked() {
        if (parked_) std::rethrow_exception(std::exchange(parked_, nullptr));
    }
    // Runs a callback's body (returning CVODE's 0 / 1 / -1); an exception is parked.
    template <class F>
    int guard(F&& body) noexcept {
        try {
            return body();
        } catch (...) {
            parked_ = std::current_exception();
            return -1;
        }
    }

private:
    [[nodiscard]] Counters current() const;  // this integration's
    static void on_error(int code, const char* module, const char* function, char* msg, void* self);

    const char* owner_;
    sunindextype n_;
    // Destroyed in reverse order: the CVODE memory first, the context last.
    Context ctx_;
    Vector y_, atol_;
    Matrix a_;
    LinearSolver ls_;
    NonlinearSolver nls_;
    CvodeMemory mem_;
    std::string last_message_;
    std::exception_ptr parked_;
    Counters banked_;  // from the integrations before the last reinit()
};

}  // namespace shearcell::sundials
