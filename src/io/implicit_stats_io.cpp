#include "shearcell/io/implicit_stats_io.hpp"

#include <string>

namespace shearcell {

void write_integrator_stats(const RunOutput& out, const Engine& engine) {
    const h5::Group g = out.root().create_group("integrator");
    const EngineSettings& s = engine.settings();
    g.set_attr("method", std::string(to_string(s.method)));
    g.set_attr("dynamics", std::string(to_string(s.dynamics)));
    g.set_attr("output_dt", s.dt);
    if (engine.implicit() == nullptr) return;
    g.set_attr("rtol", s.tolerances.rtol);
    g.set_attr("atol", s.tolerances.atol);
    g.set_attr("atol_unit", "d");
    const ImplicitStats st = engine.implicit_stats();
    const auto put = [&g](const char* name, long v) { g.set_attr(name, std::int64_t{v}); };
    put("steps", st.steps);
    put("rhs_evals", st.rhs_evals);
    put("nonlinear_iters", st.nonlinear_iters);
    put("nonlinear_conv_failures", st.nonlinear_conv_failures);
    put("linear_iters", st.linear_iters);
    put("jac_evals", st.jac_evals);
    put("factorizations", st.factorizations);
    put("error_test_failures", st.error_test_failures);
    put("pattern_rebuilds", st.pattern_rebuilds);
    put("list_rebuilds", st.list_rebuilds);
    put("restarts", st.restarts);
    put("full_newton_solves", st.full_newton_solves);
    put("full_newton_successes", st.full_newton_successes);
    put("jacobian_nnz", st.nnz);
}

}  // namespace shearcell
