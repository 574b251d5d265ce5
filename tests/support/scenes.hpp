#pragma once
// Small scenes for the physics tests, and lookups that survive the engine's
// spatial reordering (grains are found by Grains::id, never by index).
#include "shearcell/core/engine.hpp"
#include "shearcell/core/packing.hpp"
#include "shearcell/core/scene.hpp"

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace shearcell::test {

// The paper's Table I: m = 2e-5 kg, d = 3e-3 m, k = 654 N/m, b = 1.28e-3 kg/s.
inline Material paper_material() { return Material{}; }

// Pair frequency of a binary contact, omega0 = sqrt(2k/m), rad/s.
inline double pair_omega(const Material& mat) { return std::sqrt(2.0 * mat.stiffness / mat.mass); }
// Undamped binary collision time t_c = pi / omega0, s.
inline double collision_time(const Material& mat) { return std::numbers::pi / pair_omega(mat); }

// A closed (non-periodic) box [lo, hi) in m.
inline Box open_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    Box b;
    b.lo = lo;
    b.hi = hi;
    b.periodic = {false, false, false};
    return b;
}

// A box [0, side)^3 with the given periodicity.
inline Box cube(double side, std::array<bool, 3> periodic) {
    Box b;
    b.lo.setZero();
    b.hi = Eigen::Vector3d::Constant(side);
    b.periodic = periodic;
    return b;
}

// A scene of n free grains at rest at the origin, no gravity, still fluid: the
// caller places the grains and switches on the terms it needs.
inline Scene empty_scene(std::size_t n, const Box& box, const Material& mat, double gravity = 0.0) {
    Scene s;
    s.grains.resize(n);
    s.box = box;
    s.material = mat;
    s.gravity = gravity;
    return s;
}

// Two free grains on the x axis, centres `gap` apart (m), approaching at
// relative speed 2 v0 (m/s), in a periodic cube 10 d wide.
inline Scene pair_scene(const Material& mat, double gap, double v0) {
    const double d = mat.diameter;
    Scene s = empty_scene(2, cube(10 * d, {true, true, true}), mat);
    s.grains.x.col(0) = Eigen::Vector3d(5 * d - 0.5 * gap, 5 * d, 5 * d);
    s.grains.x.col(1) = Eigen::Vector3d(5 * d + 0.5 * gap, 5 * d, 5 * d);
    s.grains.v.col(0) = Eigen::Vector3d(v0, 0.0, 0.0);
    s.grains.v.col(1) = Eigen::Vector3d(-v0, 0.0, 0.0);
    return s;
}

// n free grains relaxed (FIRE) into a random packing at volume fraction phi in a
// periodic cube, max overlap below max_overlap (in d); b = g = 0.
inline Scene dense_packing(std::size_t n, double phi, double max_overlap, std::uint64_t seed,
                           Material mat = paper_material()) {
    mat.drag = 0.0;
    Scene s = empty_scene(n, cubic_box(n, mat.diameter, phi), mat, 0.0);
    (void)random_packing(s.grains, s.box, mat, max_overlap, seed);
    return s;
}

inline EngineSettings settings(double dt, double skin, double hard_overlap = 0.5, double energy_growth = 0.5) {
    return EngineSettings{dt, skin, hard_overlap, energy_growth};
}

// Index of the grain with this id in the current order.
inline Eigen::Index index_of(const Grains& g, std::int64_t id) {
    for (std::size_t i = 0; i < g.size(); ++i)
        if (g.id[i] == id) return static_cast<Eigen::Index>(i);
    throw std::out_of_range("no grain with id " + std::to_string(id));
}

// Unwrapped position x + image * L of grain index i, m.
inline Eigen::Vector3d unwrapped(const Grains& g, const Box& box, Eigen::Index i) {
    return g.x.col(i) + g.image.col(i).cast<double>().cwiseProduct(box.length());
}

// Unwrapped positions in id order (column k is grain id k), m.
inline Eigen::Matrix3Xd unwrapped_by_id(const Grains& g, const Box& box) {
    Eigen::Matrix3Xd out(3, g.cols());
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        out.col(static_cast<Eigen::Index>(g.id[static_cast<std::size_t>(i)])) = unwrapped(g, box, i);
    return out;
}

// Flatten a 3xN matrix into a vector for compare().
inline std::vector<double> flat(const Eigen::Matrix3Xd& m) { return {m.data(), m.data() + m.size()}; }

}  // namespace shearcell::test
