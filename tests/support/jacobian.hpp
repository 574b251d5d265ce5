#pragma once
// A GrainSystem's Jacobian as a dense matrix, from its CSR pattern and values
// (checking that columns ascend within each row), and by central differences
// of its right-hand side, column by column: for the implicit tests.
#include "shearcell/integrate/grain_system.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <vector>

namespace shearcell::test {

inline Eigen::MatrixXd dense_jacobian(GrainSystem& sys, const VerletList& nl, double t, const std::vector<double>& y) {
    const CsrPattern p = sys.pattern(nl);
    std::vector<double> values(static_cast<std::size_t>(p.nnz()));
    sys.jacobian(t, y.data(), nl, values.data());
    Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(sys.size(), sys.size());
    for (std::int64_t r = 0; r < sys.size(); ++r) {
        for (auto e = p.row_ptr[static_cast<std::size_t>(r)]; e < p.row_ptr[static_cast<std::size_t>(r) + 1]; ++e) {
            if (e > p.row_ptr[static_cast<std::size_t>(r)])  // CSR columns ascend within a row
                CHECK(p.col[static_cast<std::size_t>(e)] > p.col[static_cast<std::size_t>(e) - 1]);
            jac(r, p.col[static_cast<std::size_t>(e)]) += values[static_cast<std::size_t>(e)];
        }
    }
    return jac;
}

// h: the step of each component.
inline Eigen::MatrixXd fd_jacobian(GrainSystem& sys, const VerletList& nl, double t, std::vector<double> y,
                                   const std::vector<double>& h) {
    const auto n = sys.size();
    Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(n, n);
    std::vector<double> fp(static_cast<std::size_t>(n)), fm(static_cast<std::size_t>(n));
    for (std::int64_t c = 0; c < n; ++c) {
        const auto cc = static_cast<std::size_t>(c);
        const double y0 = y[cc];
        y[cc] = y0 + h[cc];
        (void)sys.rhs(t, y.data(), fp.data(), nl);
        y[cc] = y0 - h[cc];
        (void)sys.rhs(t, y.data(), fm.data(), nl);
        y[cc] = y0;
        for (std::int64_t r = 0; r < n; ++r)
            jac(r, c) = (fp[static_cast<std::size_t>(r)] - fm[static_cast<std::size_t>(r)]) / (2.0 * h[cc]);
    }
    return jac;
}

}  // namespace shearcell::test
