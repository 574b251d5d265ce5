#include "shearcell/wall/cvode_wall.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/wall/sundials_handles.hpp"

#include <cmath>
#include <cstdlib>
#include <cvode/cvode_ls.h>
#include <exception>
#include <fmt/format.h>
#include <stdexcept>
#include <string>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <utility>

namespace shearcell {

namespace {

using sundials::flag_name;
void check_setup(int flag, const char* call) { sundials::check_setup(flag, call, "wall"); }
template <class T>
T created(T object, const char* what) {
    return sundials::created(object, what, "wall");
}

class CvodeWall final : public WallIntegrator {
public:
    CvodeWall(const WallSettings& settings, double t0, WallState initial)
        : WallIntegrator(settings, t0, initial), n_(settings.law == WallLaw::inertial ? 2 : 1) {
        SUNContext raw_ctx = nullptr;
        if (SUNContext_Create(nullptr, &raw_ctx) != 0 || raw_ctx == nullptr)
            throw std::runtime_error("wall: could not create a SUNDIALS context");
        ctx_.reset(raw_ctx);
        y_.reset(created(N_VNew_Serial(n_, ctx_.get()), "the CVODE state vector"));
        load_state_into_y();
        const sundials::Vector atol(created(N_VNew_Serial(n_, ctx_.get()), "the tolerance vector"));
        N_VGetArrayPointer(atol.get())[0] = settings.atol_s;
        if (n_ == 2) N_VGetArrayPointer(atol.get())[1] = settings.atol_v;
        a_.reset(created(SUNDenseMatrix(n_, n_, ctx_.get()), "the CVODE Jacobian matrix"));
        ls_.reset(created(SUNLinSol_Dense(y_.get(), a_.get(), ctx_.get()), "the dense linear solver"));
        mem_.reset(created(CVodeCreate(CV_BDF, ctx_.get()), "the CVODE memory"));
        void* mem = mem_.get();
        // CVODE prints its messages to stderr by default; keep the last one for the
        // BlowUpError instead, so the user sees it once, next to the flag.
        check_setup(CVodeSetErrHandlerFn(mem, &CvodeWall::on_error, this), "CVodeSetErrHandlerFn");
        check_setup(CVodeInit(mem, &CvodeWall::rhs, t0, y_.get()), "CVodeInit");
        check_setup(CVodeSetUserData(mem, this), "CVodeSetUserData");
        // CVODE copies the tolerance vector, so `atol` may die at the end of scope.
        check_setup(CVodeSVtolerances(mem, settings.rtol, atol.get()), "CVodeSVtolerances");
        check_setup(CVodeSetLinearSolver(mem, ls_.get(), a_.get()), "CVodeSetLinearSolver");
        check_setup(CVodeSetJacFn(mem, &CvodeWall::jacobian), "CVodeSetJacFn");
        check_setup(CVodeSetMaxNumSteps(mem, settings.max_steps), "CVodeSetMaxNumSteps");
    }

    void advance(double t0, double t1, const LoadModel& load) override {
        check_interval(t0, t1);
        if (t1 == t0) return;  // CVODE refuses tout == t
        // The load is valid on [t0, t1] only: hold it for the duration of this call.
        struct Hold {
            CvodeWall& w;
            ~Hold() { w.load_ = nullptr; }
        } hold{*this};
        load_ = &load;
        callback_error_ = nullptr;
        last_message_.clear();
        check_setup(CVodeSetStopTime(mem_.get(), t1), "CVodeSetStopTime");
        double t = t0;
        const int flag = CVode(mem_.get(), t1, y_.get(), &t, CV_NORMAL);
        ++advances_;
        if (callback_error_ || flag < 0) {
            // Back to the last good state (t0): CVODE's history is past it, so restart
            // there, and a caller that catches the error may reinit or retry.
            restart_at_state();
        }
        // An exception thrown by the load model cannot cross CVODE's C frames: it
        // was parked by the callback and is rethrown here, unchanged.
        if (callback_error_) std::rethrow_exception(std::exchange(callback_error_, nullptr));
        if (flag < 0) {
            throw BlowUpError(fmt::format(
                "bottom wall ({} law, cvode-bdf): CVODE failed with {} at t = {:.9g} s while "
                "advancing from {:.9g} s to {:.9g} s (s = {:.9g} m at the start){}{}",
                to_string(settings_.law), flag_name(flag), t, t0, t1, state_.s,
                last_message_.empty() ? "" : ": ", last_message_));
        }
        const double* y = N_VGetArrayPointer(y_.get());
        const double s = y[0];
        double v = 0.0;
        if (n_ == 2) {
            v = y[1];
        } else if (std::isfinite(s)) {
            // Overdamped: ds/dt is not a state; report the law's rate at the step end.
            v = wall_rate(settings_, load.evaluate(s, t1), 0.0).ds;
        }
        check_admissible(s, t1, advances_);
        state_ = {s, v};
        t_ = t1;
    }

    void reinit(double t, WallState state) override {
        state_ = state;
        t_ = t;
        restart_at_state();
        ++reinits_;
    }

    [[nodiscard]] WallStats stats() const override {
        WallStats out = banked_;
        const WallStats now = current_counters();
        out.steps += now.steps;
        out.rhs_evals += now.rhs_evals;
        out.jac_evals += now.jac_evals;
        out.error_test_failures += now.error_test_failures;
        out.nonlinear_conv_failures += now.nonlinear_conv_failures;
        out.jac_evals = jac_evals_;
        out.advances = advances_;
        out.reinits = reinits_;
        return out;
    }

    // Right after construction or reinit() CVODE's own counters are zero, so
    // the saved totals become the bank.
    void restore_stats(const WallStats& saved) override {
        banked_ = saved;
        jac_evals_ = saved.jac_evals;
        advances_ = saved.advances;
        reinits_ = saved.reinits;
    }

    [[nodiscard]] WallMethod method() const override { return WallMethod::cvode_bdf; }

private:
    // A fresh CVODE integration from (t_, state_). CVodeReInit zeroes CVODE's
    // counters: bank them first.
    void restart_at_state() {
        bank(current_counters());
        load_state_into_y();
        check_setup(CVodeReInit(mem_.get(), t_, y_.get()), "CVodeReInit");
    }

    void load_state_into_y() {
        double* y = N_VGetArrayPointer(y_.get());
        y[0] = state_.s;
        if (n_ == 2) y[1] = state_.v;
    }

    [[nodiscard]] WallStats current_counters() const {
        WallStats c;
        void* mem = mem_.get();
        // The getters only fail on a null memory, which the constructor excludes.
        CVodeGetNumSteps(mem, &c.steps);
        CVodeGetNumRhsEvals(mem, &c.rhs_evals);
        // Not CVodeGetNumJacEvals: the linear solver's counters are reset only at
        // the first step after CVodeReInit, so right after a re-initialization it
        // still holds the previous integration's count (counted twice, once
        // banked). The Jacobian callback counts its own calls instead.
        CVodeGetNumErrTestFails(mem, &c.error_test_failures);
        CVodeGetNumNonlinSolvConvFails(mem, &c.nonlinear_conv_failures);
        return c;
    }

    void bank(const WallStats& c) {
        banked_.steps += c.steps;
        banked_.rhs_evals += c.rhs_evals;
        banked_.jac_evals += c.jac_evals;
        banked_.error_test_failures += c.error_test_failures;
        banked_.nonlinear_conv_failures += c.nonlinear_conv_failures;
    }

    // y' = f(t, y). A non-finite rate is a recoverable failure (return 1): CVODE
    // retries with a smaller step and, if that keeps failing, returns an error flag.
    static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
        auto& w = *static_cast<CvodeWall*>(user);
        try {
            const double* yy = N_VGetArrayPointer(y);
            double* dy = N_VGetArrayPointer(ydot);
            const WallRate r =
                wall_rate(w.settings_, w.load_->evaluate(yy[0], t), w.n_ == 2 ? yy[1] : 0.0);
            dy[0] = r.ds;
            if (w.n_ == 2) dy[1] = r.dv;
            return std::isfinite(r.ds) && std::isfinite(r.dv) ? 0 : 1;
        } catch (...) {
            w.callback_error_ = std::current_exception();
            return -1;  // unrecoverable: CVODE stops at once
        }
    }

    // J = ∂f/∂y, dense and column-major (data[col * n + row]).
    static int jacobian(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix jac, void* user,
                        N_Vector /*tmp1*/, N_Vector /*tmp2*/, N_Vector /*tmp3*/) {
        auto& w = *static_cast<CvodeWall*>(user);
        ++w.jac_evals_;
        try {
            const double dq_ds = w.load_->evaluate(N_VGetArrayPointer(y)[0], t).dq_ds;  // N/m
            double* a = SUNDenseMatrix_Data(jac);
            if (w.n_ == 1) {
                a[0] = dq_ds / w.settings_.b_w;  // 1/s
            } else {
                a[0] = 0.0;                                // ∂(ds/dt)/∂s
                a[1] = dq_ds / w.settings_.m_b;            // ∂(dv/dt)/∂s, 1/s^2
                a[2] = 1.0;                                // ∂(ds/dt)/∂v
                a[3] = -w.settings_.b_w / w.settings_.m_b; // ∂(dv/dt)/∂v, 1/s
            }
            return std::isfinite(dq_ds) ? 0 : 1;
        } catch (...) {
            w.callback_error_ = std::current_exception();
            return -1;
        }
    }

    static void on_error(int /*code*/, const char* /*module*/, const char* function, char* msg,
                         void* user) {
        auto& w = *static_cast<CvodeWall*>(user);
        w.last_message_ = fmt::format("{}: {}", function != nullptr ? function : "CVODE",
                                      msg != nullptr ? msg : "");
    }

    int n_;  // 1 (overdamped: s) or 2 (inertial: s, ds/dt)
    // Destroyed in reverse order: the CVODE memory first, the context last.
    sundials::Context ctx_;
    sundials::Vector y_;
    sundials::Matrix a_;
    sundials::LinearSolver ls_;
    sundials::CvodeMemory mem_;
    const LoadModel* load_ = nullptr;  // set only inside advance()
    std::exception_ptr callback_error_;
    std::string last_message_;
    WallStats banked_;  // counters from before the last CVodeReInit
    long advances_ = 0;
    long reinits_ = 0;
    long jac_evals_ = 0;  // Jacobian callbacks, over all integrations
};

}  // namespace

std::unique_ptr<WallIntegrator> make_cvode_wall(const WallSettings& settings, double t0,
                                                WallState initial) {
    return std::make_unique<CvodeWall>(settings, t0, initial);
}

}  // namespace shearcell
