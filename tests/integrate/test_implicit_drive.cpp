// The implicit whole-system integrator with a Drive whose own degrees of freedom
// are states (core/drive.hpp; the shear cell's loaded bottom wall): its Jacobian
// against finite differences, and a loaded piston on a grain column coming to
// rest in the analytic force balance, with the energy ledger closed.
#include "shearcell/core/drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/integrate/grain_system.hpp"
#include "support/jacobian.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

using namespace shearcell;
using namespace shearcell::test;

namespace {

// A piston: the driven grains listed in `piston` translate along y with the
// piston's coordinate s (x = r0 + (s - s0) y-hat, e = y-hat), the other driven
// grains slide along x at speed w (x = r0 + w t x-hat, e = 0). Those of the
// piston's grains listed in `passengers` ride on it without loading it
// (Drive::loads false, as the shear cell's fixed-corner sidewalls: they move
// with s, their forces stay out of Q_c). The piston is pushed down by a load W
// against the grains' push Q_c:
//   overdamped (1 dof):  b_w s' = Q_c - W
//   inertial  (2 dofs):  s' = v,  m_w v' = Q_c - W - b_w v
class Piston final : public Drive {
public:
    Piston(const Grains& g, std::vector<std::uint8_t> piston, int dofs, double load, double b_w, double m_w, double w,
           std::vector<std::uint8_t> passengers = {})
        : reference_(3, g.cols()), piston_(std::move(piston)), passengers_(std::move(passengers)), dofs_(dofs),
          load_(load), b_w_(b_w), m_w_(m_w), w_(w) {
        for (Eigen::Index i = 0; i < g.cols(); ++i) reference_.col(g.id[static_cast<std::size_t>(i)]) = g.x.col(i);
    }

    void place(double t, double /*dt*/, Grains& g, const VerletList& /*nl*/) override {
        std::vector<Eigen::Index> driven;
        for (Eigen::Index i = 0; i < g.cols(); ++i)
            if (g.role[static_cast<std::size_t>(i)] == Role::driven) driven.push_back(i);
        Eigen::Matrix3Xd x = g.x, u = g.v, e = g.v;
        driven_kinematics(t, q_, g, driven, x, u, e);
        for (const Eigen::Index i : driven) {
            g.x.col(i) = x.col(i);
            g.v.col(i) = u.col(i) + q_.rate[0] * e.col(i);
        }
    }
    [[nodiscard]] int dofs() const override { return dofs_; }
    [[nodiscard]] bool loads(std::int64_t id) const override {
        return passengers_.empty() || !passengers_[static_cast<std::size_t>(id)];
    }
    [[nodiscard]] DriveDofs dof_state() const override { return q_; }
    void driven_kinematics(double t, const DriveDofs& q, const Grains& g, std::span<const Eigen::Index> driven,
                           Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& u, Eigen::Matrix3Xd& e) const override {
        for (const Eigen::Index i : driven) {
            const auto id = static_cast<std::size_t>(g.id[static_cast<std::size_t>(i)]);
            if (piston_[id]) {
                x.col(i) = reference_.col(static_cast<Eigen::Index>(id)) + q.q[0] * Eigen::Vector3d::UnitY();
                u.col(i).setZero();
                e.col(i) = Eigen::Vector3d::UnitY();
            } else {
                x.col(i) = reference_.col(static_cast<Eigen::Index>(id)) + w_ * t * Eigen::Vector3d::UnitX();
                u.col(i) = w_ * Eigen::Vector3d::UnitX();
                e.col(i).setZero();
            }
        }
    }
    [[nodiscard]] DofRates dof_rates(double /*t*/, const DriveDofs& q, double force) const override {
        DofRates r;
        if (dofs_ == 1) {
            r.rate = {(force - load_) / b_w_, 0.0};
            r.d_force = {1.0 / b_w_, 0.0};
        } else {
            r.rate = {q.q[1], (force - load_ - b_w_ * q.q[1]) / m_w_};
            r.d_force = {0.0, 1.0 / m_w_};
            r.d_q[0][1] = 1.0;
            r.d_q[1][1] = -b_w_ / m_w_;
        }
        return r;
    }
    void adopt(double /*t*/, const DriveDofs& q, double force, const Grains& /*g*/) override {
        q_ = q;
        force_ = force;
    }
    [[nodiscard]] double force() const { return force_; }  // N, Q_c at the last step end

private:
    Eigen::Matrix3Xd reference_;  // m, by id (ids are 0..N-1 in the scenes here)
    std::vector<std::uint8_t> piston_, passengers_;
    int dofs_;
    double load_, b_w_, m_w_, w_;
    DriveDofs q_;  // s - s0 starts at 0
    double force_ = 0.0;
};

}  // namespace

TEST_CASE("implicit drive: the Jacobian with a piston's degrees of freedom equals finite differences",
          "[integrate][implicit]") {
    const Dynamics dyn = GENERATE(Dynamics::inertial, Dynamics::overdamped);
    const int dofs = GENERATE(1, 2);
    const bool with_passengers = GENERATE(false, true);  // grains 3-5 ride on the piston without loading it
    INFO("passengers: " << with_passengers);
    Material mat = paper_material();
    Scene s = dense_packing(40, 0.62, 5e-2, 7, mat);
    // Grains 0-5 ride on the piston, 6-8 slide, 9-10 are fixed.
    std::vector<std::uint8_t> piston(s.grains.size(), 0);
    for (std::size_t i = 0; i < 9; ++i) s.grains.role[i] = Role::driven;
    for (std::size_t i = 0; i < 6; ++i) piston[static_cast<std::size_t>(s.grains.id[i])] = 1;  // flags by id
    std::vector<std::uint8_t> passengers;
    if (with_passengers) {
        passengers.assign(s.grains.size(), 0);
        for (std::size_t i = 3; i < 6; ++i) passengers[static_cast<std::size_t>(s.grains.id[i])] = 1;
    }
    s.grains.role[9] = s.grains.role[10] = Role::fixed;
    random_velocities(s.grains, 1e-2, 3);
    const double b_w = 6.0 * mat.drag, m_w = 6.0 * mat.mass;
    Piston drive(s.grains, piston, dofs, 0.05, b_w, m_w, 0.01, passengers);
    DriveDofs q;
    q.q = {1e-3 * mat.diameter, 2e-3};  // a state off the reference
    drive.adopt(0.0, q, 0.0, s.grains);
    drive.place(0.0, 0.0, s.grains, VerletList(mat.diameter, 0.2 * mat.diameter));
    VerletList nl(mat.diameter, 0.2 * mat.diameter);
    nl.build(s.grains, s.box, false);
    const LinearSpring law(mat.stiffness, mat.diameter);
    GrainSystem sys(dyn, BodyForces{mat.mass, mat.drag, 9.81, s.fluid}, law, s.grains, s.box, 0.0, &drive);
    REQUIRE(sys.drive_dofs() == dofs);
    std::vector<double> y(static_cast<std::size_t>(sys.size()));
    sys.gather(s.grains, s.box, y.data());
    CHECK(y[static_cast<std::size_t>(sys.dof_offset())] == q.q[0]);
    std::vector<double> h(y.size(), 1e-7 * mat.diameter);
    if (dyn == Dynamics::inertial)
        for (std::int64_t i = 3 * sys.free_grains(); i < 6 * sys.free_grains(); ++i) h[static_cast<std::size_t>(i)] = 1e-7;
    if (dofs == 2) h[static_cast<std::size_t>(sys.dof_offset() + 1)] = 1e-7;
    const Eigen::MatrixXd a = dense_jacobian(sys, nl, 0.0, y);
    const Eigen::MatrixXd b = fd_jacobian(sys, nl, 0.0, y, h);
    const std::int64_t m = sys.ledger_offset();  // the ledger rows are zero by design
    const Eigen::MatrixXd am = a.topLeftCorner(m, m), bm = b.topLeftCorner(m, m);
    const double scale = am.cwiseAbs().maxCoeff();
    std::vector<double> va(am.data(), am.data() + am.size()), vb(bm.data(), bm.data() + bm.size());
    SHEARCELL_CHECK_CLOSE(va, vb, 1e-6, scale);
    // The piston is coupled: its column and its rows hold contact terms.
    const std::int64_t qcol = sys.dof_offset();
    CHECK((am.col(qcol).head(sys.dof_offset()).array() != 0.0).count() > 0);
    CHECK((am.row(qcol + dofs - 1).head(sys.dof_offset()).array() != 0.0).count() > 0);
    CHECK(((am.array() == 0.0) && (bm.array().abs() > 1e-9 * scale)).count() == 0);
    // Q_c is the loading piston grains' push along y, passengers left out: a
    // direct sum over the list's pairs at the placed positions.
    std::vector<double> ydot(y.size());
    REQUIRE(sys.rhs(0.0, y.data(), ydot.data(), nl));
    Grains placed = s.grains;
    drive.place(0.0, 0.0, placed, nl);
    double qc = 0.0;
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::size_t j = nl.neighbors()[k];
            for (const auto& [w, o] : {std::pair{i, j}, std::pair{j, i}}) {
                const auto id = static_cast<std::size_t>(placed.id[w]);
                if (!piston[id] || (with_passengers && passengers[id])) continue;
                const Eigen::Vector3d r = s.box.min_image(Eigen::Vector3d(placed.x.col(static_cast<Eigen::Index>(w)) -
                                                                          placed.x.col(static_cast<Eigen::Index>(o))));
                if (r.norm() < mat.diameter) qc += law(r.squaredNorm()).f_over_r * r.y();
            }
        }
    SHEARCELL_CHECK_CLOSE(sys.drive_force(), qc, 1e-9, std::abs(qc) + 1e-12);
    if (with_passengers) CHECK(qc != 0.0);
}

TEST_CASE("implicit drive: a loaded piston on a grain column comes to rest in force balance",
          "[integrate][implicit]") {
    // A fixed grain, a free grain on it and a piston grain on top, on the y axis,
    // no gravity: at rest both contacts carry the load W, so each overlap is
    // W / (k d) and the piston sits at 2 d (1 - W / (k d)) above the fixed grain.
    const int dofs = GENERATE(1, 2);
    const Material mat = paper_material();
    const double d = mat.diameter;
    Scene s = empty_scene(3, cube(10 * d, {true, false, true}), mat);
    s.material.drag = mat.drag;
    s.grains.x.col(0) = Eigen::Vector3d(5 * d, 2 * d, 5 * d);
    s.grains.x.col(1) = Eigen::Vector3d(5 * d, 3.01 * d, 5 * d);
    s.grains.x.col(2) = Eigen::Vector3d(5 * d, 4.05 * d, 5 * d);
    s.grains.role[0] = Role::fixed;
    s.grains.role[2] = Role::driven;
    const double load = 1e-2 * mat.stiffness * d;  // an overlap of 1e-2 d
    Piston* piston = nullptr;
    auto drive = std::make_shared<Piston>(s.grains, std::vector<std::uint8_t>{0, 0, 1}, dofs, load, 10.0 * mat.drag,
                                          mat.mass, 0.0);
    piston = drive.get();
    EngineSettings es = settings(collision_time(mat) / 4.0, 0.2 * d);
    es.method = IntegratorMethod::cvode_bdf;
    // The ledger's residual is the integration error of its path integrals: it
    // fell from 7.6e-11 J to 2.5e-12 J and 6.4e-14 J at rtol 1e-7, 1e-9, 1e-11
    // (the 1-dof piston), against 8.3e-7 J of work.
    es.tolerances.rtol = 1e-11;
    es.tolerances.atol = 1e-13;
    Engine e(s, es, drive);
    const double relax = 40.0 * mat.mass / mat.drag;  // many drag times of the grain and the piston
    e.run(static_cast<std::int64_t>(std::ceil(relax / es.dt)));
    const double delta = load / (mat.stiffness * d);
    const double s_eq = 2.0 * d * (1.0 - delta) - 2.05 * d;  // the piston's coordinate: its move from 4.05 d
    INFO("s = " << piston->dof_state().q[0] / d << " d, expected " << s_eq / d << " d");
    CHECK(std::abs(piston->dof_state().q[0] - s_eq) < 1e-6 * d);
    CHECK(std::abs(piston->force() - load) < 1e-6 * load);
    const Eigen::Matrix3Xd u = unwrapped_by_id(e.grains(), e.box());
    CHECK(std::abs(u(1, 1) - (2.0 + 1.0 - delta) * d) < 1e-6 * d);
    CHECK(std::abs(u(1, 2) - (2.0 + 2.0 * (1.0 - delta)) * d) < 1e-6 * d);
    // The ledger of the free grain: the piston's work on it is stored or dissipated.
    const EnergyLedger& L = e.ledger();
    INFO("steps " << e.implicit_stats().steps << " work " << L.work_driven << " J, dissipated " << L.drag_dissipated << " J, residual " << L.residual() << " J");
    CHECK(L.work_driven > 0.0);
    CHECK(std::abs(L.residual()) < 1e-6 * L.work_driven);
}
