// The Hertz contact law (contact/hertz.hpp), the force-model layer's second law:
// the law against its own derivatives, a head-on collision against the analytic
// Hertz result, energy conservation without drag, the implicit Jacobian against
// finite differences, and runs with every integrator and in the shear cell.
#include "shearcell/app/commands.hpp"
#include "shearcell/contact/hertz.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/packing.hpp"
#include "shearcell/integrate/grain_system.hpp"
#include "support/collision.hpp"
#include "support/jacobian.hpp"
#include "support/run_files.hpp"
#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

using namespace shearcell;
using namespace shearcell::test;

namespace {

Material hertz_material() {
    Material m = paper_material();
    m.contact = "hertz";
    return m;
}

}  // namespace

// F = k_h (d - r)^{3/2}, U = (2/5) k_h (d - r)^{5/2}: -dU/dr = F, and the
// stiffness block's normal part is -dF/dr = (3/2) k_h (d - r)^{1/2}, its
// transverse part -F/r. A plane is the mirror image: F(2h), U(2h)/2.
TEST_CASE("hertz law: force, energy and stiffness are consistent derivatives", "[contact][hertz]") {
    const Material mat = hertz_material();
    const HertzContact law{mat.hertz_stiffness, mat.diameter, mat.hertz_overlap};
    const double d = mat.diameter, kh = mat.hertz_stiffness;
    // At the reference overlap the tangent stiffness is what stands for k.
    SHEARCELL_CHECK_CLOSE(law.scale_stiffness(), 1.5 * kh * std::sqrt(mat.hertz_overlap * d), 1e-15, 0.0);
    CHECK(std::abs(law.scale_stiffness() - 654.0) < 0.5);  // the default k_h matches the paper's k at 0.01 d
    for (const double delta : {1e-3, 1e-2, 0.1}) {
        const double r = d * (1.0 - delta), len = d - r;
        const PairForce pf = law(r * r);
        SHEARCELL_CHECK_CLOSE(pf.overlap, delta, 1e-11, 0.0);
        SHEARCELL_CHECK_CLOSE(pf.f_over_r * r, kh * std::pow(len, 1.5), 1e-12, 0.0);
        SHEARCELL_CHECK_CLOSE(pf.energy, 0.4 * kh * std::pow(len, 2.5), 1e-12, 0.0);
        // Central differences with h = 1e-6 of the overlap length: truncation
        // ~ (h/len)^2 ~ 1e-12, rounding ~ eps U / (h F) ~ 1e-10 relative.
        const double h = 1e-6 * len;
        auto energy = [&](double x) { return law(x * x).energy; };
        auto force = [&](double x) { return law(x * x).f_over_r * x; };
        SHEARCELL_CHECK_CLOSE(-(energy(r + h) - energy(r - h)) / (2.0 * h), pf.f_over_r * r, 1e-8, 0.0);
        const PairStiffness ks = law.stiffness(r);
        SHEARCELL_CHECK_CLOSE(-(force(r + h) - force(r - h)) / (2.0 * h), ks.normal, 1e-8, 0.0);
        SHEARCELL_CHECK_CLOSE(ks.normal * ks.ratio, -pf.f_over_r, 1e-12, 0.0);
        const PlaneForce pl = law.plane(0.5 * r);
        SHEARCELL_CHECK_CLOSE(pl.force, pf.f_over_r * r, 1e-12, 0.0);
        SHEARCELL_CHECK_CLOSE(pl.energy, 0.5 * pf.energy, 1e-12, 0.0);
        SHEARCELL_CHECK_CLOSE(pl.overlap, delta, 1e-11, 0.0);
    }
    for (const double r : {d, 1.01 * d, 2.0 * d}) {
        const PairForce pf = law(r * r);
        CHECK(pf.f_over_r == 0.0);
        CHECK(pf.energy == 0.0);
        CHECK(pf.overlap == 0.0);
    }
}

// Two equal grains (reduced mass mu = m/2) meet head on at relative speed v with
// b = 0. Energy: (1/2) mu v^2 = (2/5) k_h x_max^{5/2}, so
//     x_max = (5 mu v^2 / (4 k_h))^{2/5},
// and the contact lasts t_c = 2 (x_max / v) I, I = int_0^1 (1 - u^{5/2})^{-1/2} du
// = (2/5) B(2/5, 1/2) = 1.4716 (Johnson, Contact Mechanics (1985), ch. 11:
// t_c = 2.94 x_max / v). The grains leave at the speed they came (e = 1), and the
// energy ledger (kinetic + the law's energy) stays constant through the contact.
TEST_CASE("hertz law: a head-on collision lasts the analytic Hertz contact time and keeps its energy",
          "[contact][hertz][engine]") {
    Material mat = hertz_material();
    mat.drag = 0.0;
    const double m = mat.mass, kh = mat.hertz_stiffness, mu = 0.5 * m;
    const double v = 0.1;  // m/s closing speed: x_max = 1.9e-5 m = 6e-3 d
    const double x_max = std::pow(5.0 * mu * v * v / (4.0 * kh), 0.4);
    const double integral = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
    const double tc = 2.0 * x_max / v * integral;
    SHEARCELL_CHECK_CLOSE(2.0 * integral, 2.9432, 1e-4, 0.0);  // Johnson's 2.94

    auto collide = [&](double steps_per_contact) {
        const Collision c = head_on_collision(mat, v, tc / steps_per_contact, 10 * static_cast<long>(steps_per_contact));
        return std::tuple{c.duration, c.v_out / -c.v_in, c.worst_residual};
    };
    const auto [dur, e_out, residual] = collide(400.0);
    const auto [dur_fine, e_fine, residual_fine] = collide(800.0);
    INFO("t_c measured " << std::setprecision(10) << dur << " s (fine " << dur_fine << "), analytic " << tc
                         << " s; exit speed / entry speed " << e_out << " (fine " << e_fine
                         << "); largest ledger residual / E0 " << residual << " (fine " << residual_fine << ")");
    // Budget: the scheme's O(dt^2) plus the interpolation to r = d at both
    // ends; the force's kink at contact (F ~ x^{3/2}) makes the onset error
    // O(dt^{5/2}) per step, still below 1e-4 at 400 steps per contact.
    SHEARCELL_CHECK_CLOSE(dur, tc, 2e-4, 0.0);
    SHEARCELL_CHECK_CLOSE(dur_fine, tc, 5e-5, 0.0);
    SHEARCELL_CHECK_CLOSE(e_out, 1.0, 1e-4, 0.0);  // b = 0: no energy lost
    CHECK(residual < 1e-4);
    CHECK(residual_fine < 0.5 * residual);  // the residual is the scheme's, and falls with dt
}

TEST_CASE("hertz law: the implicit Jacobian equals finite differences of the right-hand side",
          "[contact][hertz][integrate][implicit]") {
    // As for the linear law (tests/integrate/test_implicit.cpp). The Hertz
    // force has a singular second derivative at contact, so a pair within ~h =
    // 1e-7 d of touching would spoil the differences; this packing has none.
    const Dynamics dyn = GENERATE(Dynamics::inertial, Dynamics::overdamped);
    CHECK(check_jacobian_against_fd(hertz_material(), dyn) > 20);
}

// A compressed Hertz packing with drag, released: every integrator runs it
// with the law's energy in a ledger that closes, and cvode-bdf at tight
// tolerances follows velocity-Verlet at a small dt.
TEST_CASE("hertz law: velocity-Verlet, overdamped Euler and cvode-bdf run a packing and close the ledger",
          "[contact][hertz][integrate]") {
    Material mat = hertz_material();
    Scene s = dense_packing(60, 0.64, 2e-2, 5, mat);
    s.material.drag = mat.drag;
    const double d = mat.diameter, k = scale_stiffness(mat);
    const double tc = std::numbers::pi / std::sqrt(2.0 * k / mat.mass);
    const double horizon = 5.0 * tc;
    auto run = [&](IntegratorMethod method, Dynamics dyn, double dt) {
        EngineSettings es = settings(dt, 0.2 * d);
        es.method = method;
        es.dynamics = dyn;
        es.tolerances.rtol = 1e-9;
        es.tolerances.atol = 1e-9;
        Engine e(s, es);
        const double e0 = e.contacts().energy;
        REQUIRE(e0 > 0.0);
        while (e.time() < horizon * (1.0 - 1e-9)) e.step();
        INFO(to_string(method) << " " << to_string(dyn) << ": ledger residual " << e.ledger().residual()
                               << " J against the initial contact energy " << e0 << " J");
        CHECK(std::abs(e.ledger().residual()) < 1e-3 * e0);
        CHECK(e.ledger().drag_dissipated > 0.0);
        return unwrapped_by_id(e.grains(), e.box());
    };
    // Compared as displacements in d (the tolerance's floor of 1): the grains
    // move by 1e-3 d and more, so the comparisons are not empty.
    const Eigen::Matrix3Xd x0 = unwrapped_by_id(s.grains, s.box);
    auto moved = [&](const Eigen::Matrix3Xd& x) { return Eigen::Matrix3Xd((x - x0) / d); };
    const Eigen::Matrix3Xd verlet = moved(run(IntegratorMethod::verlet, Dynamics::inertial, tc / 200.0));
    const Eigen::Matrix3Xd bdf = moved(run(IntegratorMethod::cvode_bdf, Dynamics::inertial, tc / 10.0));
    CHECK(verlet.cwiseAbs().maxCoeff() > 1e-3);
    // Verlet's own error at t_c / 200 is ~ 1e-5 of the motion; measured 4e-8 d.
    SHEARCELL_CHECK_CLOSE(flat(bdf), flat(verlet), 1e-6);
    const double b_over_k = mat.drag / k;
    const Eigen::Matrix3Xd euler = moved(run(IntegratorMethod::verlet, Dynamics::overdamped, 0.02 * b_over_k));
    const Eigen::Matrix3Xd bdf_od = moved(run(IntegratorMethod::cvode_bdf, Dynamics::overdamped, tc / 10.0));
    CHECK(euler.cwiseAbs().maxCoeff() > 1e-3);
    // Forward Euler is first order: at dt = b/(50 k) its error is a few 1e-5 d (measured 1.4e-5 d).
    SHEARCELL_CHECK_CLOSE(flat(bdf_od), flat(euler), 1e-4);
}

// The shear cell with the Hertz law: pour, cut, compress and shear one cycle
// of a small cell. The overlaps stay at the law's pressure scale: a contact
// force ~ P d^2 is an overlap (P d^2 / k_h)^{2/3} / d = 7.6e-3 d (measured peak
// over the cycle: 0.019 d, 2.5 times that).
TEST_CASE("hertz law: a small shear cell runs a cycle with overlaps at the pressure scale",
          "[contact][hertz][protocol][cell]") {
    const std::filesystem::path dir = scratch_dir("hertz_cell");
    const std::string text = "[material]\ncontact = \"hertz\"\n[scene]\nkind = \"cell\"\n[scene.cell]\nedge = 6.0\n"
                             "seed = 1\nomega = 31.41592653589793\nsteps_per_cycle = 4560\namplitude = 0.1\n"
                             "cycles = 1\n[analysis]\nenabled = false\n";
    RunOptions o;
    o.config = write_file(dir / "cell.toml", text);
    o.out = dir / "out";
    REQUIRE(run_command(o) == 0);
    const Series s = read_series(dir / "out" / "run.h5");
    REQUIRE(s.rows() == 2);
    const Material mat = hertz_material();
    const double scale = std::pow(954.0 * mat.diameter * mat.diameter / mat.hertz_stiffness, 2.0 / 3.0) / mat.diameter;
    INFO("largest overlap " << s["peak_overlap"][1] << " d; pressure scale " << scale << " d");
    CHECK(s["peak_overlap"][1] > 0.5 * scale);
    CHECK(s["peak_overlap"][1] < 10.0 * scale);
    CHECK(s["free_inside"][1] == s["free_inside"][0]);
}
