// The contact law (eq. 1) and the binary collision it produces under drag.
#include "shearcell/contact/linear_spring.hpp"
#include "shearcell/contact/pair_loop.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/packing.hpp"
#include "support/collision.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <utility>

using namespace shearcell;
using namespace shearcell::test;

namespace {

// The paper's grains with drag b, closing at 0.1 m/s (peak overlap
// v0 / (omega0 d) ~ 4e-3), at steps_per_contact steps of the damped contact time.
Collision head_on(double drag, double steps_per_contact) {
    Material mat = paper_material();
    mat.drag = drag;
    const double m = mat.mass, k = mat.stiffness;
    const double gamma = drag / (2.0 * m);
    const double tc = std::numbers::pi / std::sqrt(2.0 * k / m - gamma * gamma);
    return head_on_collision(mat, 0.1, tc / steps_per_contact, 10 * static_cast<long>(steps_per_contact));
}

}  // namespace

// Relative coordinate r = x_1 - x_0 of two equal grains in contact:
//   m r'' = -2 k (r - d) - b r'
// (the spring k d delta = k (d - r) acts on both, the drag -b v_i on each). With
// omega0^2 = 2k/m and gamma = b / (2m), entering at r = d with r' = -v:
//   r - d = -(v / omega_d) exp(-gamma t) sin(omega_d t),   omega_d = sqrt(omega0^2 - gamma^2),
// so the contact lasts t_c = pi / omega_d and leaves with r' = v exp(-gamma t_c):
//   e = exp(-(b / 2m) t_c).
// Outside contact the drag slows both grains too, which is why the velocities are
// taken exactly at r = d (interpolated between steps), not at the end of the run.
TEST_CASE("binary collision under drag: contact time and restitution", "[engine][contact]") {
    const Material mat = paper_material();
    const double m = mat.mass, k = mat.stiffness;
    for (const double b : {0.1, mat.drag}) {
        const double gamma = b / (2.0 * m);
        const double wd = std::sqrt(2.0 * k / m - gamma * gamma);
        const double tc = std::numbers::pi / wd;
        const double e_exact = std::exp(-gamma * tc);
        const Collision c = head_on(b, 200.0);
        INFO("b = " << b << " kg/s: t_c measured " << std::setprecision(10) << c.duration << " s, analytic " << tc
                    << " s; e measured " << c.restitution << ", analytic " << e_exact);
        CHECK(c.v_in < 0.0);
        CHECK(c.v_out > 0.0);
        // Budget from the O(dt^2) scheme, with w = omega0 dt = (pi/200) omega0/omega_d:
        // velocity-Verlet's frequency shift (2/dt) asin(w/2) - omega0 = omega0 w^2/24,
        // plus the linear interpolation of r' to r = d at each end, |r'''| dt^2 / 8
        // = (w^2 / 8) |r'|: w^2 (1/24 + 2/8) = 8e-5 at b = 0.1 kg/s. Tolerance 1e-4.
        SHEARCELL_CHECK_CLOSE(c.duration, tc, 1e-4);
        SHEARCELL_CHECK_CLOSE(c.restitution, e_exact, 1e-4);
        // ln e = -gamma t_c tests the damping itself (for the paper's b, 1 - e is
        // only 1.2e-2, so e alone barely sees it). An undamped contact is time-
        // symmetric, so the entry and exit errors cancel and what is left is
        // ~ w^2 relative to ln e: 1e-3 = 4 w^2.
        SHEARCELL_CHECK_CLOSE(std::log(c.restitution), -gamma * tc, 1e-3, 0.0);
        // Observed order: halving dt must cut the restitution error 4x (the error
        // is ~1e-6..1e-7 against ~1e-13 rounding, so the ratio is clean; 3..5
        // leaves room for the next order, w^4, relative to w^2).
        const Collision fine = head_on(b, 400.0);
        const double err = std::abs(c.restitution - e_exact), err_fine = std::abs(fine.restitution - e_exact);
        INFO("restitution error at t_c/200: " << err << ", at t_c/400: " << err_fine << ", ratio "
                                              << err / err_fine);
        CHECK(err / err_fine > 3.0);
        CHECK(err / err_fine < 5.0);
    }
}

// LinearSpring at distance r: delta = 1 - r/d, |F| = k d delta, U = (1/2) k d^2 delta^2,
// all zero for r >= d. dU/dr = -k d delta = -|F| (repulsive), so the force is
// minus the derivative of the energy.
TEST_CASE("linear spring law: force, energy, overlap and zero beyond contact", "[contact]") {
    const double k = 654.0, d = 3e-3;
    const LinearSpring law(k, d);
    CHECK(law.cutoff2() == d * d);
    for (const double delta : {1e-4, 1e-2, 0.1, 0.5}) {
        const double r = d * (1.0 - delta);
        const PairForce pf = law(r * r);
        // 1 - r/d loses log10(1/delta) digits to cancellation: relative error
        // ~ eps / delta <= 2.2e-12 at delta = 1e-4.
        const double tol = 1e-11;
        SHEARCELL_CHECK_CLOSE(pf.overlap, delta, tol, 0.0);
        SHEARCELL_CHECK_CLOSE(pf.f_over_r * r, k * d * delta, tol, 0.0);
        SHEARCELL_CHECK_CLOSE(pf.energy, 0.5 * k * d * d * delta * delta, 2 * tol, 0.0);

        // Central difference of U with h = 1e-7 d: U is quadratic, so the
        // truncation error is zero and what remains is rounding,
        // ~ eps U / (h |F|) ~ eps (delta / 2) / (h / d) + eps / delta <= 1e-9 relative.
        const double h = 1e-7 * d;
        const double dudr = (law((r + h) * (r + h)).energy - law((r - h) * (r - h)).energy) / (2.0 * h);
        SHEARCELL_CHECK_CLOSE(-dudr, pf.f_over_r * r, 1e-7, 0.0);
    }
    for (const double r : {d, d * (1.0 + 1e-12), 1.01 * d, 2.0 * d}) {
        const PairForce pf = law(r * r);
        CHECK(pf.f_over_r == 0.0);
        CHECK(pf.energy == 0.0);
        CHECK(pf.overlap == 0.0);
    }
}

// The pair loop adds +F to i and -F to j for every pair, so sum_i f_i = 0 up to
// rounding. Tested on a random dense packing with wall grains mixed in (their
// pairs with free grains carry force too; wall-wall pairs carry none).
TEST_CASE("total internal force is zero on a dense random packing (Newton's third law)", "[engine][contact]") {
    const Material mat = paper_material();
    // FIRE stops at overlaps below 5e-2 d: ~ a thousand contacts with large forces.
    Scene s = dense_packing(400, 0.62, 5e-2, 7);
    for (std::size_t i = 0; i < s.grains.size(); i += 7) s.grains.role[i] = Role::fixed;
    for (std::size_t i = 3; i < s.grains.size(); i += 11) s.grains.role[i] = Role::driven;
    Engine e(s, settings(1e-6, 0.2 * mat.diameter, 0.9));
    const Grains& g = e.grains();
    REQUIRE(e.contacts().contacts > 200);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double sum_abs = 0.0;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        sum += g.f.col(i);
        sum_abs += g.f.col(i).norm();
    }
    INFO("|sum f| = " << sum.norm() << " N, sum |f| = " << sum_abs << " N, contacts " << e.contacts().contacts);
    // Each f_i is a sum of ~ 12 pair terms and the total a sum of N = 400
    // columns: naive summation error <= (12 + N) eps sum|f| ~ 1e-13 sum|f|.
    const double eps = std::numeric_limits<double>::epsilon();
    CHECK(sum.norm() <= (12.0 + static_cast<double>(g.cols())) * eps * sum_abs);
    CHECK(sum_abs > 0.0);
}

// A flat wall (core/planes.hpp) acts on a grain as its mirror image would, with
// force k d delta, delta = 1 - 2h/d; its energy must be the potential of that
// force, (1/4) k d^2 delta^2 (half the pair's: the mirror moves with the grain).
// A wrong factor here leaves the energy ledger off by the plane's energy.
TEST_CASE("a flat plane's force is minus the gradient of its energy", "[contact][planes]") {
    const Material mat;
    const LinearSpring law{mat.stiffness, mat.diameter};
    const std::vector<Plane> planes{{Eigen::Vector3d(0.0, 1.0, 0.0), 0.0}};
    auto at = [&](double h) {
        Grains g;
        g.resize(1);
        g.x.col(0) = Eigen::Vector3d(0.0, h, 0.0);
        g.f.setZero();
        const PlaneStats st = add_plane_forces(planes, law, g, g.f);
        return std::pair<double, double>{g.f(1, 0), st.energy};
    };
    const double d = mat.diameter;
    for (const double h : {0.3 * d, 0.45 * d, 0.499 * d}) {
        const double delta = 1.0 - 2.0 * h / d, eps = 1e-7 * d;
        const auto [force, energy] = at(h);
        CHECK(force == Approx(mat.stiffness * d * delta).epsilon(1e-12));
        CHECK(energy == Approx(0.25 * mat.stiffness * d * d * delta * delta).epsilon(1e-12));
        const double gradient = (at(h + eps).second - at(h - eps).second) / (2.0 * eps);
        CHECK(-gradient == Approx(force).epsilon(1e-6));
    }
    CHECK(at(0.5 * d).first == 0.0);  // out of reach at h = d/2
}
