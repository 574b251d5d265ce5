#include "shearcell/wall/cvode_wall.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/wall/cvode_bdf.hpp"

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

class CvodeWall final : public WallIntegrator {
public:
    CvodeWall(const WallSettings& settings, double t0, WallState initial)
        : WallIntegrator(settings, t0, initial), n_(settings.law == WallLaw::inertial ? 2 : 1), bdf_("wall", n_) {
        load_state_into_y();
        bdf_.atol_data()[0] = settings.atol_s;
        if (n_ == 2) bdf_.atol_data()[1] = settings.atol_v;
        bdf_.init(t0, &CvodeWall::rhs, this, settings.rtol, settings.max_steps);
        sundials::Matrix a(bdf_.created(SUNDenseMatrix(n_, n_, bdf_.context()), "the CVODE Jacobian matrix"));
        sundials::LinearSolver ls(
            bdf_.created(SUNLinSol_Dense(bdf_.y(), a.get(), bdf_.context()), "the dense linear solver"));
        bdf_.attach(std::move(a), std::move(ls), &CvodeWall::jacobian);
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
        bdf_.clear();
        bdf_.check(CVodeSetStopTime(bdf_.mem(), t1), "CVodeSetStopTime");
        double t = t0;
        const int flag = CVode(bdf_.mem(), t1, bdf_.y(), &t, CV_NORMAL);
        ++advances_;
        if (bdf_.parked() || flag < 0) {
            // Back to the last good state (t0): CVODE's history is past it, so restart
            // there, and a caller that catches the error may reinit or retry.
            restart_at_state();
        }
        // An exception thrown by the load model cannot cross CVODE's C frames: it
        // was parked by the callback and is rethrown here, unchanged.
        bdf_.rethrow_parked();
        if (flag < 0) {
            throw BlowUpError(fmt::format(
                "bottom wall ({} law, cvode-bdf): CVODE failed with {} at t = {:.9g} s while "
                "advancing from {:.9g} s to {:.9g} s (s = {:.9g} m at the start){}{}",
                to_string(settings_.law), sundials::flag_name(flag), t, t0, t1, state_.s,
                bdf_.last_message().empty() ? "" : ": ", bdf_.last_message()));
        }
        const double* y = bdf_.y_data();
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
        const sundials::Bdf::Counters c = bdf_.counters();
        WallStats out;
        out.steps = c.steps;
        out.rhs_evals = c.rhs_evals;
        out.error_test_failures = c.error_test_failures;
        out.nonlinear_conv_failures = c.nonlinear_conv_failures;
        out.jac_evals = jac_evals_;  // not CVODE's count: see Bdf::counters()
        out.advances = advances_;
        out.reinits = reinits_;
        return out;
    }

    void restore_stats(const WallStats& saved) override {
        sundials::Bdf::Counters c;
        c.steps = saved.steps;
        c.rhs_evals = saved.rhs_evals;
        c.error_test_failures = saved.error_test_failures;
        c.nonlinear_conv_failures = saved.nonlinear_conv_failures;
        bdf_.restore(c);
        jac_evals_ = saved.jac_evals;
        advances_ = saved.advances;
        reinits_ = saved.reinits;
    }

    [[nodiscard]] WallMethod method() const override { return WallMethod::cvode_bdf; }

private:
    // A fresh CVODE integration from (t_, state_).
    void restart_at_state() {
        load_state_into_y();
        bdf_.reinit(t_);
    }

    void load_state_into_y() {
        double* y = bdf_.y_data();
        y[0] = state_.s;
        if (n_ == 2) y[1] = state_.v;
    }

    // y' = f(t, y). A non-finite rate is a recoverable failure (return 1): CVODE
    // retries with a smaller step and, if that keeps failing, returns an error flag.
    static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
        auto& w = *static_cast<CvodeWall*>(user);
        return w.bdf_.guard([&] {
            const double* yy = N_VGetArrayPointer(y);
            double* dy = N_VGetArrayPointer(ydot);
            const WallRate r = wall_rate(w.settings_, w.load_->evaluate(yy[0], t), w.n_ == 2 ? yy[1] : 0.0);
            dy[0] = r.ds;
            if (w.n_ == 2) dy[1] = r.dv;
            return std::isfinite(r.ds) && std::isfinite(r.dv) ? 0 : 1;
        });
    }

    // J = ∂f/∂y, dense and column-major (data[col * n + row]).
    static int jacobian(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix jac, void* user,
                        N_Vector /*tmp1*/, N_Vector /*tmp2*/, N_Vector /*tmp3*/) {
        auto& w = *static_cast<CvodeWall*>(user);
        ++w.jac_evals_;
        return w.bdf_.guard([&] {
            const double dq_ds = w.load_->evaluate(N_VGetArrayPointer(y)[0], t).dq_ds;  // N/m
            const WallJacobian j = wall_jacobian(w.settings_, dq_ds, 0.0);
            double* a = SUNDenseMatrix_Data(jac);
            for (int c = 0; c < w.n_; ++c)
                for (int r = 0; r < w.n_; ++r) a[c * w.n_ + r] = j.d_state[r][c];
            return std::isfinite(dq_ds) ? 0 : 1;
        });
    }

    int n_;  // 1 (overdamped: s) or 2 (inertial: s, ds/dt)
    sundials::Bdf bdf_;
    const LoadModel* load_ = nullptr;  // set only inside advance()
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
