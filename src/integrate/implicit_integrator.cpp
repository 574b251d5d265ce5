#include "shearcell/integrate/implicit_integrator.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/integrate/contact_newton.hpp"
#include "shearcell/wall/cvode_bdf.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cvode/cvode_ls.h>
#include <exception>
#include <fmt/format.h>
#include <numbers>
#include <stdexcept>
#include <string>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <utility>

namespace shearcell {

struct ImplicitIntegrator::Impl {
    GrainSystem sys;
    ImplicitTolerances tol;
    double skin;
    double t_out;   // s: the time of the last output state
    double t_cur;   // s: CVODE's internal time (>= t_out)
    LedgerIntegrals out_integrals;
    DriveDofs out_drive;        // the drive's state at t_out
    double out_drive_force = 0.0;  // N, Q_c at t_out
    sundials::Bdf bdf;
    sundials::Vector y_prev, y_out, dy_out;
    const VerletList* nl = nullptr;     // set only inside advance()
    CsrPattern pattern;                 // of the Jacobian, for the list build below
    std::int64_t pattern_build = -1;    // the list build the matrix pattern belongs to
    long pattern_rebuilds = 0, list_rebuilds = 0, restarts = 0, nnz = 0;
    bool fresh = true;                  // no step since the last (re)initialization

    Impl(Dynamics dynamics, const BodyForces& terms, const ContactModel& law, const ImplicitTolerances& t,
         const Grains& g, const Box& box, const VerletList& list, double t0, Drive* drive,
         std::span<const Plane> planes)
        : sys(dynamics, terms, law, g, box, t0, drive, planes), tol(checked(t)), skin(list.skin()), t_out(t0), t_cur(t0),
          bdf("cvode-bdf", static_cast<sunindextype>(sys.size())) {
        y_prev = bdf.vector("the saved state vector");
        y_out = bdf.vector("the output vector");
        dy_out = bdf.vector("the output rate vector");
        sys.gather(g, box, bdf.y_data());
        out_drive = sys.drive_state(bdf.y_data(), nullptr);
        sys.set_reference(t0, bdf.y_data());
        fill_atol(law, terms);
        bdf.init(t0, &Impl::rhs, this, tol.rtol, tol.max_steps);
        // A first pattern so the matrix and KLU can be created; the first
        // Jacobian evaluation replaces it (pattern_build = -1).
        const auto n = static_cast<sunindextype>(sys.size());
        sundials::Matrix a(bdf.created(SUNSparseMatrix(n, n, std::max<sunindextype>(n, 1), CSR_MAT, bdf.context()),
                                       "the sparse Jacobian"));
        write_identity_pattern(a.get());
        sundials::LinearSolver ls(bdf.created(SUNLinSol_KLU(bdf.y(), a.get(), bdf.context()), "the KLU linear solver"));
        // The pattern is structurally symmetric (every contact block has its
        // transpose, x' = v pairs with the self block), so AMD suits it; it
        // refactorized a 100-grain overdamped packing 30% faster than KLU's
        // default COLAMD (notes/performance.md).
        bdf.check(SUNLinSol_KLUSetOrdering(ls.get(), 0), "SUNLinSol_KLUSetOrdering(AMD)");
        // Newton that falls back to a full Newton iteration when a contact forms
        // inside a step (integrate/contact_newton.hpp).
        sundials::NonlinearSolver nls(bdf.created(make_contact_newton(bdf.y(), bdf.context()), "the Newton solver"));
        bdf.attach(std::move(a), std::move(ls), &Impl::jacobian, std::move(nls));
        out_integrals = {};
    }

    static const ImplicitTolerances& checked(const ImplicitTolerances& tol) {
        if (!(tol.rtol > 0.0) || !(tol.atol > 0.0))
            throw InputError(fmt::format("cvode-bdf: tolerances must be > 0 (rtol = {}, atol = {} d)", tol.rtol, tol.atol));
        return tol;
    }

    void fill_atol(const ContactModel& law, const BodyForces& terms) {
        const double d = diameter(law), k = scale_stiffness(law);
        double* w = bdf.atol_data();
        const std::int64_t nf = sys.free_grains();
        const double ax = tol.atol * d;
        for (std::int64_t i = 0; i < 3 * nf; ++i) w[i] = ax;
        const double tau = std::numbers::pi * std::sqrt(terms.mass / (2.0 * k));
        if (sys.dynamics() == Dynamics::inertial)
            for (std::int64_t i = 3 * nf; i < 6 * nf; ++i) w[i] = ax / tau;
        for (int m = 0; m < sys.drive_dofs(); ++m) w[sys.dof_offset() + m] = m == 0 ? ax : ax / tau;
        for (std::int64_t i = sys.ledger_offset(); i < sys.size(); ++i) w[i] = tol.atol * k * d * d;
    }

    static void write_identity_pattern(SUNMatrix a) {
        const sunindextype n = SUNSparseMatrix_Rows(a);
        sunindextype* ptr = SUNSparseMatrix_IndexPointers(a);
        sunindextype* col = SUNSparseMatrix_IndexValues(a);
        for (sunindextype r = 0; r < n; ++r) {
            ptr[r] = r;
            col[r] = r;
        }
        ptr[n] = n;
    }

    // A new pattern for the list's pairs, and KLU told to analyse it afresh.
    void new_pattern(SUNMatrix jac) {
        pattern = sys.pattern(*nl);
        const int flag = SUNLinSol_KLUReInit(bdf.linear_solver(), jac, static_cast<sunindextype>(pattern.nnz()), SUNKLU_REINIT_FULL);
        if (flag != SUNLS_SUCCESS)
            throw std::runtime_error(
                fmt::format("cvode-bdf: SUNLinSol_KLUReInit failed with {} for {} nonzeros", flag, pattern.nnz()));
        pattern_build = nl->builds();
        nnz = static_cast<long>(pattern.nnz());
        ++pattern_rebuilds;
    }

    // CVODE zeroes the matrix before each Jacobian evaluation, and
    // SUNMatZero_Sparse clears the pattern with the values: write it every time
    // (KLU's symbolic factorization still holds, the pattern is the same).
    void write_pattern(SUNMatrix jac) const {
        sunindextype* ptr = SUNSparseMatrix_IndexPointers(jac);
        sunindextype* col = SUNSparseMatrix_IndexValues(jac);
        std::copy(pattern.row_ptr.begin(), pattern.row_ptr.end(), ptr);
        std::copy(pattern.col.begin(), pattern.col.end(), col);
    }

    static int rhs(sunrealtype t, N_Vector yv, N_Vector ydot, void* user) {
        auto& self = *static_cast<Impl*>(user);
        // A non-finite rate is recoverable (1): CVODE retries with a smaller step.
        return self.bdf.guard(
            [&] { return self.sys.rhs(t, N_VGetArrayPointer(yv), N_VGetArrayPointer(ydot), *self.nl) ? 0 : 1; });
    }

    static int jacobian(sunrealtype t, N_Vector yv, N_Vector /*fy*/, SUNMatrix jac, void* user, N_Vector /*tmp1*/,
                        N_Vector /*tmp2*/, N_Vector /*tmp3*/) {
        auto& self = *static_cast<Impl*>(user);
        return self.bdf.guard([&] {
            if (self.pattern_build != self.nl->builds()) self.new_pattern(jac);
            self.write_pattern(jac);
            self.sys.jacobian(t, N_VGetArrayPointer(yv), *self.nl, SUNSparseMatrix_Data(jac));
            return 0;
        });
    }

    // Builds the list at CVODE's state (t, yy): positions scattered into g,
    // wrapped, no reordering; the displacement reference moves there.
    void rebuild(double t, const double* yy, Grains& g, const Box& box, VerletList& list) {
        sys.scatter(t, yy, yy, g);  // velocities do not matter to the build
        list.build(g, box, false);
        sys.on_rebuild(g, box);
        sys.set_reference(t, yy);
        ++list_rebuilds;
    }

    [[noreturn]] void fail(int flag, double t) {
        std::string klu;
        if (flag == CV_LSETUP_FAIL || flag == CV_LSOLVE_FAIL)
            klu = fmt::format(" (KLU last flag {})", static_cast<long>(SUNLinSolLastFlag(bdf.linear_solver())));
        throw BlowUpError(fmt::format("cvode-bdf ({} dynamics): CVODE failed with {}{} at t = {:.9g} s{}{}",
                                      to_string(sys.dynamics()), sundials::flag_name(flag), klu, t,
                                      bdf.last_message().empty() ? "" : ": ", bdf.last_message()));
    }

    // The largest speed (m/s) of a free grain, from CVODE's derivative at t_cur.
    double max_speed() {
        if (CVodeGetDky(bdf.mem(), t_cur, 1, dy_out.get()) != CV_SUCCESS) return 0.0;
        const double* dy = N_VGetArrayPointer(dy_out.get());
        double v2 = 0.0;
        for (std::int64_t k = 0; k < sys.free_grains(); ++k)
            v2 = std::max(v2, dy[3 * k] * dy[3 * k] + dy[3 * k + 1] * dy[3 * k + 1] + dy[3 * k + 2] * dy[3 * k + 2]);
        return std::sqrt(v2);
    }

    void advance(double t1, Grains& g, const Box& box, VerletList& list) {
        if (!(t1 > t_out)) throw std::logic_error(fmt::format("cvode-bdf: advance to {} s, not after {} s", t1, t_out));
        struct Hold {
            Impl& s;
            ~Hold() { s.nl = nullptr; }
        } hold{*this};
        nl = &list;
        const double half2 = 0.25 * skin * skin, quarter2 = 0.0625 * skin * skin;
        void* m = bdf.mem();
        long steps = 0;
        while (t_cur < t1) {
            // One step per CVode call (CV_ONE_STEP), so CVODE's own step limit
            // never triggers: count here, and report it under CVODE's flag.
            if (++steps > tol.max_steps) {
                bdf.set_message(fmt::format("{} internal steps on the way from {:.9g} s to {:.9g} s "
                                           "(integrator.max_steps): raise integrator.max_steps or lower "
                                           "time.dt if the system is just stiff and busy (a landing "
                                           "packing), loosen integrator.rtol if it is too tight",
                                           tol.max_steps, t_out, t1));
                fail(CV_TOO_MUCH_WORK, t_cur);
            }
            bdf.clear();
            N_VScale(1.0, bdf.y(), y_prev.get());
            const double t_prev = t_cur;
            // CVODE's derivative exists only after a step (not right after a (re)init,
            // where the cap set at the restart stays).
            if (!fresh) {
                const double speed = max_speed();
                bdf.check(CVodeSetMaxStep(m, speed > 0.0 ? 0.25 * skin / speed : 0.0), "CVodeSetMaxStep");
            }
            double t_ret = t_cur;
            const int flag = CVode(m, t1, bdf.y(), &t_ret, CV_ONE_STEP);
            bdf.rethrow_parked();
            if (flag < 0) fail(flag, t_ret);
            fresh = false;
            t_cur = t_ret;
            const double* yy = bdf.y_data();
            const double d2 = sys.max_displacement2(t_cur, yy);
            if (!std::isfinite(d2)) fail(CV_RHSFUNC_FAIL, t_cur);
            if (d2 > half2) {
                // The step may have missed a contact: redo it from t_prev with a
                // fresh list and a smaller step.
                double h_last = 0.0;
                CVodeGetLastStep(m, &h_last);
                N_VScale(1.0, y_prev.get(), bdf.y());
                t_cur = t_prev;
                rebuild(t_cur, bdf.y_data(), g, box, list);
                bdf.reinit(t_cur);
                bdf.check(CVodeSetMaxStep(m, 0.25 * h_last), "CVodeSetMaxStep");
                fresh = true;
                ++restarts;
                if (restarts > 100 * (list_rebuilds + 1))
                    throw BlowUpError(fmt::format("cvode-bdf: grains move more than skin/2 within every step at t = "
                                                  "{:.9g} s; the neighbour list cannot follow", t_cur));
                continue;
            }
            if (d2 > quarter2) rebuild(t_cur, yy, g, box, list);
        }
        int flag = CVodeGetDky(m, t1, 0, y_out.get());
        if (flag != CV_SUCCESS) fail(flag, t1);
        const double* yo = N_VGetArrayPointer(y_out.get());
        double* dyo = N_VGetArrayPointer(dy_out.get());
        if (!sys.rhs(t1, yo, dyo, list)) fail(CV_RHSFUNC_FAIL, t1);
        sys.scatter(t1, yo, dyo, g);
        const std::int64_t q = sys.ledger_offset();
        out_integrals = {yo[q], yo[q + 1], yo[q + 2]};
        out_drive = sys.drive_state(yo, dyo);
        out_drive_force = sys.drive_force();
        t_out = t1;
    }

};

ImplicitIntegrator::ImplicitIntegrator(Dynamics dynamics, const BodyForces& terms, const ContactModel& law,
                                       const ImplicitTolerances& tol, const Grains& g, const Box& box,
                                       const VerletList& nl, double t0, Drive* drive, std::span<const Plane> planes)
    : impl_(std::make_unique<Impl>(dynamics, terms, law, tol, g, box, nl, t0, drive, planes)) {}

ImplicitIntegrator::~ImplicitIntegrator() = default;

void ImplicitIntegrator::advance(double t1, Grains& g, const Box& box, VerletList& nl) { impl_->advance(t1, g, box, nl); }

double ImplicitIntegrator::time() const { return impl_->t_out; }
DriveDofs ImplicitIntegrator::drive_state() const { return impl_->out_drive; }
double ImplicitIntegrator::drive_force() const { return impl_->out_drive_force; }

ImplicitStats& ImplicitStats::operator+=(const ImplicitStats& o) {
    steps += o.steps;
    rhs_evals += o.rhs_evals;
    nonlinear_iters += o.nonlinear_iters;
    nonlinear_conv_failures += o.nonlinear_conv_failures;
    linear_iters += o.linear_iters;
    jac_evals += o.jac_evals;
    factorizations += o.factorizations;
    error_test_failures += o.error_test_failures;
    pattern_rebuilds += o.pattern_rebuilds;
    list_rebuilds += o.list_rebuilds;
    restarts += o.restarts;
    full_newton_solves += o.full_newton_solves;
    full_newton_successes += o.full_newton_successes;
    nnz = o.nnz;
    return *this;
}
LedgerIntegrals ImplicitIntegrator::integrals() const { return impl_->out_integrals; }
Dynamics ImplicitIntegrator::dynamics() const { return impl_->sys.dynamics(); }

ImplicitStats ImplicitIntegrator::stats() const {
    const sundials::Bdf::Counters c = impl_->bdf.counters();
    ImplicitStats s;
    s.steps = c.steps;
    s.rhs_evals = c.rhs_evals;
    s.nonlinear_iters = c.nonlinear_iters;
    s.nonlinear_conv_failures = c.nonlinear_conv_failures;
    s.linear_iters = c.linear_iters;
    s.jac_evals = c.jac_evals;
    s.factorizations = c.linear_setups;
    s.error_test_failures = c.error_test_failures;
    s.pattern_rebuilds = impl_->pattern_rebuilds;
    s.list_rebuilds = impl_->list_rebuilds;
    s.restarts = impl_->restarts;
    s.nnz = impl_->nnz;
    s.full_newton_solves = contact_newton_full_solves(impl_->bdf.nonlinear_solver());
    s.full_newton_successes = contact_newton_full_successes(impl_->bdf.nonlinear_solver());
    return s;
}

}  // namespace shearcell
