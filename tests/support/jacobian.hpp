#pragma once
// A GrainSystem's Jacobian as a dense matrix, from its CSR pattern and values
// (checking that columns ascend within each row), and by central differences
// of its right-hand side, column by column: for the implicit tests.
#include "shearcell/integrate/grain_system.hpp"
#include "shearcell/neighbor/verlet_list.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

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

// The analytic Jacobian of a GrainSystem with the law of `mat` against central
// differences, on a random packing (overlaps up to 5e-2 d, so many contacts and
// a non-trivial transverse term) with a few grains fixed (their columns drop
// out, their contacts stay on the diagonal), drag and an affine fluid on, and
// two flat walls (a floor and a tilted plane) that several grains touch.
// Returns the number of touching pairs.
inline std::int64_t check_jacobian_against_fd(const Material& mat, Dynamics dyn) {
    Scene s = dense_packing(40, 0.62, 5e-2, 7, mat);
    for (std::size_t i = 0; i < 5; ++i) s.grains.role[i] = Role::fixed;
    random_velocities(s.grains, 1e-2, 3);
    s.material.drag = mat.drag;
    s.fluid = Fluid{FluidModel::affine, 3.0, 0.01};
    VerletList nl(mat.diameter, 0.2 * mat.diameter);
    nl.build(s.grains, s.box, false);
    const ContactModel law = make_contact_model(mat);
    const double len = s.box.length().y();
    const std::vector<Plane> planes{{Eigen::Vector3d(0.0, 1.0, 0.0), 0.1 * len},
                                    {Eigen::Vector3d(0.6, 0.8, 0.0), 0.9 * len}};
    const std::int64_t touching = add_plane_forces(planes, law, s.grains, s.grains.f).touching;
    CHECK(touching >= 3);
    GrainSystem sys(dyn, BodyForces{mat.mass, mat.drag, 9.81, s.fluid}, law, s.grains, s.box, 0.0, nullptr, planes);
    std::vector<double> y(static_cast<std::size_t>(sys.size()));
    sys.gather(s.grains, s.box, y.data());
    // Step 1e-7 d in position, 1e-7 of the speed scale in velocity: central
    // differences then err by h^2 f''' ~ 1e-14 relative, far below rounding
    // (1e-16 f / h ~ 1e-9 relative), which sets the tolerance below.
    std::vector<double> h(y.size(), 1e-7 * mat.diameter);
    if (dyn == Dynamics::inertial)
        for (std::int64_t i = 3 * sys.free_grains(); i < 6 * sys.free_grains(); ++i) h[static_cast<std::size_t>(i)] = 1e-7;
    const Eigen::MatrixXd a = dense_jacobian(sys, nl, 0.0, y);
    const Eigen::MatrixXd b = fd_jacobian(sys, nl, 0.0, y, h);
    // The ledger rows are zero by design (grain_system.hpp); compare the motion.
    const std::int64_t m = sys.ledger_offset();
    const Eigen::MatrixXd am = a.topLeftCorner(m, m), bm = b.topLeftCorner(m, m);
    const double scale = am.cwiseAbs().maxCoeff();  // the largest entry, k / m or k / b
    CHECK(scale > 0.0);
    std::vector<double> va(am.data(), am.data() + am.size()), vb(bm.data(), bm.data() + bm.size());
    SHEARCELL_CHECK_CLOSE(va, vb, 1e-6, scale);
    // Contacts are present, and every pair block is in the pattern.
    CHECK((am.array() != 0.0).count() > 9 * sys.free_grains());
    CHECK(((am.array() == 0.0) && (bm.array().abs() > 1e-9 * scale)).count() == 0);
    return with_law(law, [&](const auto& l) { return contact_statistics(l, s.box, nl, s.grains.x).contacts; });
}

}  // namespace shearcell::test
