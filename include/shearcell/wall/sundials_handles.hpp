#pragma once
// RAII owners for SUNDIALS objects (unique_ptr with the matching destroy function),
// so that every error path, including an exception thrown between two creations,
// frees what was made. SUNDIALS' own examples leak on their early returns.
// Declaration order in an owning class matters: members are destroyed in reverse,
// so declare the context first and the CVODE memory last.
#include <cvode/cvode.h>
#include <cstdlib>
#include <fmt/format.h>
#include <memory>
#include <stdexcept>
#include <string>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nonlinearsolver.h>
#include <type_traits>

namespace shearcell::sundials {

struct ContextFree {
    void operator()(SUNContext c) const { SUNContext_Free(&c); }
};
struct VectorDestroy {
    void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDestroy {
    void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct LinearSolverFree {
    void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct NonlinearSolverFree {
    void operator()(SUNNonlinearSolver s) const { SUNNonlinSolFree(s); }
};
struct CvodeFree {
    void operator()(void* mem) const { CVodeFree(&mem); }
};

using Context = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextFree>;
using Vector = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDestroy>;
using Matrix = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDestroy>;
using LinearSolver = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverFree>;
using NonlinearSolver = std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinearSolverFree>;
using CvodeMemory = std::unique_ptr<void, CvodeFree>;

// CVODE's name for a return flag ("CV_CONV_FAILURE"). CVodeGetReturnFlagName
// returns a malloc'ed string that the caller frees.
inline std::string flag_name(int flag) {
    const std::unique_ptr<char, decltype(&std::free)> name(CVodeGetReturnFlagName(flag), &std::free);
    return name ? std::string(name.get()) : fmt::format("flag {}", flag);
}

// Setup calls fail only on a programming error (a bad argument) or exhausted
// memory: std::runtime_error "<owner>: <call> failed with <flag>".
inline void check_setup(int flag, const char* call, const char* owner) {
    if (flag != CV_SUCCESS) throw std::runtime_error(fmt::format("{}: {} failed with {}", owner, call, flag_name(flag)));
}

// A created SUNDIALS object, or std::runtime_error "<owner>: could not create <what>".
template <class T>
T created(T object, const char* what, const char* owner) {
    if (object == nullptr) throw std::runtime_error(fmt::format("{}: could not create {}", owner, what));
    return object;
}

}  // namespace shearcell::sundials
