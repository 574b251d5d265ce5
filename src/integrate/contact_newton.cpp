#include "shearcell/integrate/contact_newton.hpp"

#include <algorithm>
#include <cstdlib>
#include <new>

namespace shearcell {

namespace {

struct Content {
    SUNNonlinSolSysFn sys = nullptr;
    SUNNonlinSolLSetupFn lsetup = nullptr;
    SUNNonlinSolLSolveFn lsolve = nullptr;
    SUNNonlinSolConvTestFn ctest = nullptr;
    void* ctest_data = nullptr;
    N_Vector delta = nullptr;
    int maxiters = 3;
    int curiter = 0;
    long niters = 0;      // in the last solve (CVODE adds them up)
    long nconvfails = 0;  // in the last solve
    long full_solves = 0, full_successes = 0;
    booleantype jcur = SUNFALSE;
};

Content& content(SUNNonlinearSolver nls) { return *static_cast<Content*>(nls->content); }

// Corrections from ycor until CVODE's test accepts one (SUN_NLS_SUCCESS) or the
// iteration fails. `full`: a setup at the current iterate before every
// correction; otherwise a setup only before the first, if `setup`.
int iterate(SUNNonlinearSolver nls, Content& c, N_Vector ycor, N_Vector w, realtype tol, bool setup, bool full, int maxiters, void* mem) {
    c.curiter = 0;
    int flag = c.sys(ycor, c.delta, mem);  // the residual at ycor
    if (flag != SUN_NLS_SUCCESS) return flag;
    for (;;) {
        if (setup || full) {
            flag = c.lsetup(full ? SUNTRUE : SUNFALSE, &c.jcur, mem);
            if (flag != SUN_NLS_SUCCESS) return flag;
            setup = false;
        }
        ++c.niters;
        N_VScale(-1.0, c.delta, c.delta);
        flag = c.lsolve(c.delta, mem);
        if (flag != SUN_NLS_SUCCESS) return flag;
        N_VLinearSum(1.0, ycor, 1.0, c.delta, ycor);
        flag = c.ctest(nls, ycor, c.delta, tol, w, c.ctest_data);
        ++c.curiter;
        if (flag == SUN_NLS_SUCCESS) {
            c.jcur = SUNFALSE;
            return SUN_NLS_SUCCESS;
        }
        if (flag != SUN_NLS_CONTINUE) return flag;
        if (c.curiter >= maxiters) return SUN_NLS_CONV_RECVR;
        flag = c.sys(ycor, c.delta, mem);
        if (flag != SUN_NLS_SUCCESS) return flag;
    }
}

int solve(SUNNonlinearSolver nls, N_Vector /*y0*/, N_Vector ycor, N_Vector w, realtype tol, booleantype call_setup,
          void* mem) {
    Content& c = content(nls);
    c.niters = 0;
    c.nconvfails = 0;
    int flag = iterate(nls, c, ycor, w, tol, call_setup != SUNFALSE, false, c.maxiters, mem);
    if (flag <= 0 || c.lsetup == nullptr) {  // converged, or an unrecoverable failure
        if (flag != SUN_NLS_SUCCESS) ++c.nconvfails;
        return flag;
    }
    // A recoverable failure of the chord iteration: full Newton from a zero correction.
    ++c.nconvfails;
    ++c.full_solves;
    N_VConst(0.0, ycor);
    flag = iterate(nls, c, ycor, w, tol, true, true, std::max(c.maxiters, 6), mem);
    if (flag == SUN_NLS_SUCCESS)
        ++c.full_successes;
    else
        ++c.nconvfails;
    return flag;
}

SUNNonlinearSolver_Type get_type(SUNNonlinearSolver) { return SUNNONLINEARSOLVER_ROOTFIND; }
int initialize(SUNNonlinearSolver nls) {
    Content& c = content(nls);
    if (c.sys == nullptr || c.lsolve == nullptr || c.ctest == nullptr) return SUN_NLS_MEM_NULL;
    c.niters = c.nconvfails = 0;
    c.jcur = SUNFALSE;
    return SUN_NLS_SUCCESS;
}
int free_solver(SUNNonlinearSolver nls) {
    if (nls == nullptr) return SUN_NLS_SUCCESS;
    if (nls->content != nullptr) {
        Content* c = static_cast<Content*>(nls->content);
        if (c->delta != nullptr) N_VDestroy(c->delta);
        delete c;
        nls->content = nullptr;
    }
    SUNNonlinSolFreeEmpty(nls);
    return SUN_NLS_SUCCESS;
}
int set_sys(SUNNonlinearSolver nls, SUNNonlinSolSysFn f) {
    content(nls).sys = f;
    return SUN_NLS_SUCCESS;
}
int set_lsetup(SUNNonlinearSolver nls, SUNNonlinSolLSetupFn f) {
    content(nls).lsetup = f;
    return SUN_NLS_SUCCESS;
}
int set_lsolve(SUNNonlinearSolver nls, SUNNonlinSolLSolveFn f) {
    content(nls).lsolve = f;
    return SUN_NLS_SUCCESS;
}
int set_ctest(SUNNonlinearSolver nls, SUNNonlinSolConvTestFn f, void* data) {
    content(nls).ctest = f;
    content(nls).ctest_data = data;
    return SUN_NLS_SUCCESS;
}
int set_maxiters(SUNNonlinearSolver nls, int n) {
    if (n < 1) return SUN_NLS_ILL_INPUT;
    content(nls).maxiters = n;
    return SUN_NLS_SUCCESS;
}
int get_num_iters(SUNNonlinearSolver nls, long* n) {
    *n = content(nls).niters;
    return SUN_NLS_SUCCESS;
}
int get_cur_iter(SUNNonlinearSolver nls, int* n) {
    *n = content(nls).curiter;
    return SUN_NLS_SUCCESS;
}
int get_num_conv_fails(SUNNonlinearSolver nls, long* n) {
    *n = content(nls).nconvfails;
    return SUN_NLS_SUCCESS;
}

}  // namespace

SUNNonlinearSolver make_contact_newton(N_Vector y, SUNContext ctx) {
    SUNNonlinearSolver nls = SUNNonlinSolNewEmpty(ctx);
    if (nls == nullptr) return nullptr;
    auto* c = new (std::nothrow) Content;
    if (c == nullptr) {
        SUNNonlinSolFreeEmpty(nls);
        return nullptr;
    }
    c->delta = N_VClone(y);
    nls->content = c;
    if (c->delta == nullptr) {
        free_solver(nls);
        return nullptr;
    }
    nls->ops->gettype = get_type;
    nls->ops->initialize = initialize;
    nls->ops->solve = solve;
    nls->ops->free = free_solver;
    nls->ops->setsysfn = set_sys;
    nls->ops->setlsetupfn = set_lsetup;
    nls->ops->setlsolvefn = set_lsolve;
    nls->ops->setctestfn = set_ctest;
    nls->ops->setmaxiters = set_maxiters;
    nls->ops->getnumiters = get_num_iters;
    nls->ops->getcuriter = get_cur_iter;
    nls->ops->getnumconvfails = get_num_conv_fails;
    return nls;
}

long contact_newton_full_solves(SUNNonlinearSolver nls) { return content(nls).full_solves; }
long contact_newton_full_successes(SUNNonlinearSolver nls) { return content(nls).full_successes; }

}  // namespace shearcell
