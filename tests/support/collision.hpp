#pragma once
// A head-on collision of two free grains along x, measured by interpolating
// between steps to the instants where the centre distance r crosses d: for the
// contact-law tests (tests/core/test_contact.cpp, tests/contact/test_hertz.cpp).
#include "support/scenes.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <utility>

namespace shearcell::test {

struct Collision {
    double duration;        // s, time with r < d
    double v_in, v_out;     // m/s, relative normal velocity r' at contact start and end
    double restitution;     // |v_out| / |v_in|
    long steps;             // engine steps taken
    double worst_residual;  // largest |ledger residual| over the steps, over the initial kinetic energy
};

// Grains of `mat` closing at v0 (m/s), stepped with velocity-Verlet at dt (s)
// for at most max_steps. They start 2.5 steps of travel apart in the middle of
// an open box of 20 d, so drag barely acts before contact (it is interpolated
// out anyway).
inline Collision head_on_collision(const Material& mat, double v0, double dt, long max_steps) {
    const double d = mat.diameter;
    Scene s = empty_scene(2, open_box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(20 * d)), mat);
    const Eigen::Vector3d c = Eigen::Vector3d::Constant(10 * d);
    const double half = 0.5 * (d + 2.5 * v0 * dt);
    s.grains.x.col(0) = c - half * Eigen::Vector3d::UnitX();
    s.grains.x.col(1) = c + half * Eigen::Vector3d::UnitX();
    s.grains.v(0, 0) = 0.5 * v0;
    s.grains.v(0, 1) = -0.5 * v0;
    Engine e(s, settings(dt, 0.2 * d));
    const double e0 = 0.25 * mat.mass * v0 * v0;  // J

    // r and r' = (v1 - v0).x̂ of the grains with ids 1 and 0.
    auto relative = [&e]() {
        const Grains& g = e.grains();
        const Eigen::Index i0 = index_of(g, 0), i1 = index_of(g, 1);
        return std::pair{g.x(0, i1) - g.x(0, i0), g.v(0, i1) - g.v(0, i0)};
    };
    auto [r_prev, v_prev] = relative();
    double t_prev = e.time();
    double t_in = -1.0, v_in = 0.0, worst = 0.0;
    for (long n = 0; n < max_steps; ++n) {
        e.step();
        worst = std::max(worst, std::abs(e.ledger().residual()) / e0);
        const auto [r, v] = relative();
        const double t = e.time();
        // Linear interpolation to r = d: with r smooth to O(dt^2) across the step
        // the crossing time is exact to O(dt^2) and so is r' there.
        if ((r_prev >= d) != (r >= d)) {
            const double w = (r_prev - d) / (r_prev - r);
            const double tx = t_prev + w * (t - t_prev), vx = v_prev + w * (v - v_prev);
            if (t_in < 0.0) {
                t_in = tx;
                v_in = vx;
            } else {
                return {tx - t_in, v_in, vx, std::abs(vx) / std::abs(v_in), n + 1, worst};
            }
        }
        r_prev = r;
        v_prev = v;
        t_prev = t;
    }
    FAIL("the grains did not separate within " << max_steps << " steps");
    return {};
}

}  // namespace shearcell::test
