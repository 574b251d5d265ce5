// The one-body terms (core/body_forces.hpp) against their definitions, spec
// section 1: F_body = -b (v - u(y)) - m g ŷ with u = rate (y - y_ref) x̂. The
// paper's grain (Table I): m = 2e-5 kg, b = 1.28e-3 kg/s, g = 9.81 m/s^2.
#include "shearcell/core/body_forces.hpp"

#include <catch2/catch.hpp>

using namespace shearcell;

namespace {

BodyForces paper_terms(FluidModel model) { return {2e-5, 1.28e-3, 9.81, Fluid{model, 0.8, 0.02}}; }

// m/s^2: the acceleration F_c/m + F_body/m of a grain at height y with velocity v.
Vec3d acceleration(const BodyForces& b, const double* f, double y, const double* v) {
    return BodyForces::with_drag(b.free_acceleration(f, b.inverse_mass()), v, b.fluid_vx(y), b.drag_rate());
}

}  // namespace

TEST_CASE("body forces: the acceleration is F_c/m - g - (b/m)(v - u) and its derivatives are -b/m and b rate/m",
          "[body]") {
    const BodyForces b = paper_terms(FluidModel::affine);
    const double f[3] = {1e-4, -3e-4, 2e-4}, v[3] = {0.02, -0.01, 0.005}, y = 0.035;
    const double u = 0.8 * (y - 0.02);
    const Vec3d a = acceleration(b, f, y, v);
    CHECK(a.x == Approx(f[0] / 2e-5 - (1.28e-3 / 2e-5) * (v[0] - u)).epsilon(1e-14));
    CHECK(a.y == Approx(f[1] / 2e-5 - 9.81 - (1.28e-3 / 2e-5) * v[1]).epsilon(1e-14));
    CHECK(a.z == Approx(f[2] / 2e-5 - (1.28e-3 / 2e-5) * v[2]).epsilon(1e-14));
    // Central differences: the Jacobian blocks GrainSystem writes.
    const double h = 1e-6;
    for (int c = 0; c < 3; ++c) {
        double vp[3] = {v[0], v[1], v[2]}, vm[3] = {v[0], v[1], v[2]};
        vp[c] += h;
        vm[c] -= h;
        const Vec3d ap = acceleration(b, f, y, vp), am = acceleration(b, f, y, vm);
        const double d[3] = {(ap.x - am.x) / (2 * h), (ap.y - am.y) / (2 * h), (ap.z - am.z) / (2 * h)};
        for (int r = 0; r < 3; ++r) CHECK(d[r] == Approx(r == c ? -b.drag_rate() : 0.0).margin(1e-6));
    }
    const Vec3d yp = acceleration(b, f, y + h, v), ym = acceleration(b, f, y - h, v);
    CHECK((yp.x - ym.x) / (2 * h) == Approx(b.drag_rate() * b.fluid_gradient()).epsilon(1e-7));
    CHECK(b.fluid_gradient() == 0.8);
    CHECK(paper_terms(FluidModel::still).fluid_gradient() == 0.0);
    CHECK(paper_terms(FluidModel::still).fluid_vx(y) == 0.0);
}

TEST_CASE("body forces: the overdamped velocity is where drag balances the contact force and gravity", "[body]") {
    const BodyForces b = paper_terms(FluidModel::affine);
    const double f[3] = {1e-4, 5e-4, -2e-4}, y = 0.01;
    const Vec3d rel = b.balance_velocity(f);
    const double v[3] = {rel.x + b.fluid_vx(y), rel.y, rel.z};
    // F_c + F_body = 0 at that velocity: the inertial acceleration vanishes.
    const Vec3d a = acceleration(b, f, y, v);
    CHECK(a.x == Approx(0.0).margin(1e-10));
    CHECK(a.y == Approx(0.0).margin(1e-10));
    CHECK(a.z == Approx(0.0).margin(1e-10));
}

TEST_CASE("body forces: the drag dissipates b|v - u|^2, the fluid works -b (v - u).u, gravity stores m g y", "[body]") {
    const BodyForces b = paper_terms(FluidModel::affine);
    const Vec3d rel{0.03, -0.02, 0.01};
    const double u = 0.012;
    CHECK(b.dissipation(rel) == Approx(1.28e-3 * (0.03 * 0.03 + 0.02 * 0.02 + 0.01 * 0.01)).epsilon(1e-15));
    CHECK(b.fluid_power(rel, u) == Approx(-1.28e-3 * 0.03 * u).epsilon(1e-15));
    // The power balance of one grain: F_body . v = -dissipation + fluid power - m g v_y.
    const double v[3] = {rel.x + u, rel.y, rel.z};
    const double f0[3] = {0.0, 0.0, 0.0};
    const Vec3d a = acceleration(b, f0, 0.02 + u / 0.8, v);
    const double power = b.mass * (a.x * v[0] + a.y * v[1] + a.z * v[2]);
    CHECK(power == Approx(-b.dissipation(rel) + b.fluid_power(rel, u) - b.weight() * v[1]).epsilon(1e-12));
    CHECK(b.potential(0.5) == Approx(2e-5 * 9.81 * 0.5).epsilon(1e-15));
}
