#include "shearcell/integrate/verlet.hpp"

#include "shearcell/core/threads.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace shearcell {

namespace {

struct DriftSums {
    double max2 = 0.0, sum_y = 0.0, check = 0.0;
    DriftSums& operator+=(const DriftSums& o) {
        max2 = o.max2 > max2 ? o.max2 : max2;
        sum_y += o.sum_y;
        check += o.check;
        return *this;
    }
};

struct KickSums {
    double v2 = 0.0, drag_p = 0.0, fluid_p = 0.0, driven_p = 0.0, check = 0.0;
    KickSums& operator+=(const KickSums& o) {
        v2 += o.v2;
        drag_p += o.drag_p;
        fluid_p += o.fluid_p;
        driven_p += o.driven_p;
        check += o.check;
        return *this;
    }
};

double sum_heights(const Grains& g, const Box& box, std::size_t lo, std::size_t hi) {
    const double ly = box.length().y();
    double sum_y = 0.0;
    for (std::size_t i = lo; i < hi; ++i)
        if (g.role[i] == Role::free) sum_y += g.x(1, static_cast<Eigen::Index>(i)) + g.image(1, static_cast<Eigen::Index>(i)) * ly;
    return sum_y;
}

}  // namespace

namespace {

// One block of drift()'s grains. Its inputs are a parameter, so they are the
// loop's own: a lambda's captures sit in its closure, which the stores
// through x and s might alias, and were read again at every grain.
struct DriftInputs {
    double dt, half_dt2, ly;
    double* x;
    const double* v;
    const double* a;
    const int* img;
    double* s;
    const Role* role;
    bool has_gravity, move_driven;
};

DriftSums drift_block(const DriftInputs in, std::size_t lo, std::size_t hi) {
    const double dt = in.dt, half_dt2 = in.half_dt2, ly = in.ly;
    double* const x = in.x;
    double* const s = in.s;
    const double *const v = in.v, *const a = in.a;
    double max2 = 0.0, sum_y = 0.0, check = 0.0;
    for (std::size_t i = lo; i < hi; ++i) {
        const Role r = in.role[i];
        if (r == Role::fixed || (r == Role::driven && !in.move_driven)) continue;
        // Free grains: x += v dt + a dt^2 / 2. Driven grains: prescribed velocity.
        const double h = r == Role::free ? half_dt2 : 0.0;
        const std::size_t c = 3 * i;
        const double dx = v[c] * dt + a[c] * h, dy = v[c + 1] * dt + a[c + 1] * h, dz = v[c + 2] * dt + a[c + 2] * h;
        x[c] += dx;
        x[c + 1] += dy;
        x[c + 2] += dz;
        s[c] += dx;
        s[c + 1] += dy;
        s[c + 2] += dz;
        const double d2 = s[c] * s[c] + s[c + 1] * s[c + 1] + s[c + 2] * s[c + 2];
        max2 = d2 > max2 ? d2 : max2;
        check += x[c] + x[c + 1] + x[c + 2];
        if (in.has_gravity && r == Role::free) sum_y += x[c + 1] + in.img[c + 1] * ly;
    }
    return DriftSums{max2, sum_y, check};
}

}  // namespace

DriftResult drift(Grains& g, Eigen::Matrix3Xd& since_build, const Box& box, const StepParams& p) {
    const DriftInputs in{p.dt,          0.5 * p.dt * p.dt, box.length().y(),
                         g.x.data(),    g.v.data(),        g.a.data(),
                         g.image.data(), since_build.data(), g.role.data(),
                         p.body.gravity != 0.0 /* no gravity term (nor its energy) at g = 0 */, p.move_driven};
    const DriftSums t = blocked<DriftSums>(static_cast<std::size_t>(g.cols()), p.threads,
                                           [in](std::size_t lo, std::size_t hi) { return drift_block(in, lo, hi); });
    return {t.max2, p.body.potential(t.sum_y), std::isfinite(t.check)};
}

double gravity_energy(const Grains& g, const Box& box, const StepParams& p) {
    // In drift()'s blocks, so the two agree to the bit on the same state.
    return p.body.potential(
        blocked<double>(g.size(), 1, [&](std::size_t lo, std::size_t hi) { return sum_heights(g, box, lo, hi); }));
}

namespace {

// kick()'s inputs: a parameter of the block, for the reason given at DriftInputs.
struct KickInputs {
    BodyForces body;
    double half_dt, denom, b_over_m;
    const double* x;
    const double* f;
    double* v;
    double* a;
    const Role* role;
};

// One block of the kick, one template per combination of terms, so a scene
// without drag, gravity or an affine fluid pays nothing for them inside the
// loop. The terms themselves are BodyForces' (core/body_forces.hpp); what is
// written here is the scheme.
template <bool Drag, bool Affine, bool Gravity, bool Update, bool Explicit>
KickSums kick_block(const KickInputs in, std::size_t lo, std::size_t hi) {
    const BodyForces body = in.body;
    const double half_dt = in.half_dt, denom = in.denom, b_over_m = in.b_over_m, inv_m = body.inverse_mass();
    const double *const x = in.x, *const f = in.f;
    double *const v = in.v, *const a = in.a;
    double v2 = 0.0, drag_p = 0.0, fluid_p = 0.0, driven_p = 0.0, check = 0.0;
    for (std::size_t i = lo; i < hi; ++i) {
        const std::size_t c = 3 * i;
        const Role r = in.role[i];
        if (r != Role::free) {
            if (r == Role::driven) driven_p -= f[c] * v[c] + f[c + 1] * v[c + 1] + f[c + 2] * v[c + 2];
            continue;
        }
        // Contact + gravity acceleration at x_{n+1}; the fluid moves along x only.
        // The new v and a are formed in registers and stored once.
        const Vec3d fa = body.free_acceleration<Gravity>(f + c, inv_m);
        const double ux = Affine ? body.fluid_vx(x[c + 1]) : 0.0;
        double nv[3] = {v[c], v[c + 1], v[c + 2]};
        if constexpr (Update && Explicit) {
            // Plain velocity-Verlet, the drag at the half-step velocity.
            const double h[3] = {nv[0] + half_dt * a[c], nv[1] + half_dt * a[c + 1], nv[2] + half_dt * a[c + 2]};
            const Vec3d ha = BodyForces::with_drag(fa, h, ux, b_over_m);
            nv[0] = h[0] + half_dt * ha.x;
            nv[1] = h[1] + half_dt * ha.y;
            nv[2] = h[2] + half_dt * ha.z;
        } else if constexpr (Update) {
            if constexpr (Drag) {
                // The trapezoidal rule solved for v_{n+1}: the drag is linear in v.
                nv[0] = (nv[0] + half_dt * (a[c] + fa.x + b_over_m * ux)) * denom;
                nv[1] = (nv[1] + half_dt * (a[c + 1] + fa.y)) * denom;
                nv[2] = (nv[2] + half_dt * (a[c + 2] + fa.z)) * denom;
            } else {
                nv[0] += half_dt * (a[c] + fa.x);
                nv[1] += half_dt * (a[c + 1] + fa.y);
                nv[2] += half_dt * (a[c + 2] + fa.z);
            }
        }
        Vec3d na = fa;
        if constexpr (Drag) {
            na = BodyForces::with_drag(fa, nv, ux, b_over_m);
            const Vec3d rel{nv[0] - ux, nv[1], nv[2]};
            drag_p += body.dissipation(rel);
            if constexpr (Affine) fluid_p += body.fluid_power(rel, ux);
        }
        v[c] = nv[0];
        v[c + 1] = nv[1];
        v[c + 2] = nv[2];
        a[c] = na.x;
        a[c + 1] = na.y;
        a[c + 2] = na.z;
        v2 += nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2];
        check += nv[0] + nv[1] + nv[2] + na.x + na.y + na.z;
    }
    return KickSums{v2, drag_p, fluid_p, driven_p, check};
}

template <bool Drag, bool Affine, bool Gravity, bool Update, bool Explicit = false>
KickResult kick_impl(Grains& g, const StepParams& p) {
    const BodyForces& body = p.body;
    const double half_dt = 0.5 * p.dt;
    const KickInputs in{body,       half_dt,    1.0 / (1.0 + body.drag * p.dt / (2.0 * body.mass)),
                        body.drag_rate(), g.x.data(), g.f.data(), g.v.data(), g.a.data(), g.role.data()};
    const KickSums t = blocked<KickSums>(static_cast<std::size_t>(g.cols()), p.threads, [in](std::size_t lo, std::size_t hi) {
        return kick_block<Drag, Affine, Gravity, Update, Explicit>(in, lo, hi);
    });
    return {0.5 * body.mass * t.v2, t.drag_p, t.fluid_p, t.driven_p, std::isfinite(t.check)};
}

template <bool Update>
KickResult dispatch(Grains& g, const StepParams& p) {
    const bool drag = p.body.drag != 0.0;
    const bool affine = p.body.affine() && p.body.fluid.shear_rate != 0.0;
    const bool gravity = p.body.gravity != 0.0;
    if (drag && p.drag_scheme == DragScheme::explicit_half_step) {
        if (affine) return gravity ? kick_impl<true, true, true, Update, true>(g, p) : kick_impl<true, true, false, Update, true>(g, p);
        return gravity ? kick_impl<true, false, true, Update, true>(g, p) : kick_impl<true, false, false, Update, true>(g, p);
    }
    // Without drag the fluid does nothing, so there are six variants, not eight.
    if (drag && affine) return gravity ? kick_impl<true, true, true, Update>(g, p) : kick_impl<true, true, false, Update>(g, p);
    if (drag) return gravity ? kick_impl<true, false, true, Update>(g, p) : kick_impl<true, false, false, Update>(g, p);
    return gravity ? kick_impl<false, false, true, Update>(g, p) : kick_impl<false, false, false, Update>(g, p);
}

}  // namespace

KickResult kick(Grains& g, const StepParams& p) { return dispatch<true>(g, p); }
KickResult initial_acceleration(Grains& g, const StepParams& p) { return dispatch<false>(g, p); }

}  // namespace shearcell
