#pragma once
// The generalized force on the bottom wall along its one degree of freedom s (m,
// the distance from the hinge along the sidewall direction n̂), as the wall
// integrators see it (spec.md §1, "Bottom-wall load law"):
//   Q(s, t) = Σ_{j∈bottom} F_j·∂r_j/∂s + (P L² − m_b g) ŷ·∂r_b/∂s      (N)
// The grain engine provides Q for one grain step (positions interpolated between
// the step ends); the wall module only needs Q, dQ/ds and the fluid velocity along
// n̂, so it never sees grains, and a linear bed of springs stands in for them in
// the tests. One virtual call per right-hand-side evaluation of the 1-DOF ODE:
// CVODE reaches the right-hand side through a C function pointer anyway.

namespace shearcell {

// What a load model reports at (s, t).
struct LoadSample {
    double q;      // N: generalized force along s (positive pushes s up)
    double dq_ds;  // N/m: its derivative, the Newton Jacobian of the load law
    double u_n;    // m/s: fluid velocity along n̂ at the wall (0 for a still fluid)
};

class LoadModel {
public:
    virtual ~LoadModel() = default;
    // Must be callable at any s and any t inside the interval being advanced:
    // CVODE probes trial states. A non-finite q makes CVODE retry smaller steps and
    // eventually fail, which the integrator reports as a BlowUpError.
    [[nodiscard]] virtual LoadSample evaluate(double s, double t) const = 0;
};

// A bed of linear springs: Q(s) = −K (s − s_eq), dQ/ds = −K, with a constant fluid
// velocity u_n. K = k N_contacts (N/m) is the stiffness of the bed seen by the
// wall, s_eq (m) its rest position. Overdamped against it, the wall relaxes as
//   s(t) = s_eq + b_w u_n / K + (s0 − s_eq − b_w u_n / K) exp(−K t / b_w).
class LinearBed final : public LoadModel {
public:
    LinearBed(double stiffness, double rest, double fluid_velocity = 0.0)
        : k_(stiffness), s_eq_(rest), u_n_(fluid_velocity) {}
    [[nodiscard]] LoadSample evaluate(double s, double /*t*/) const override {
        return {-k_ * (s - s_eq_), -k_, u_n_};
    }
    [[nodiscard]] double stiffness() const { return k_; }  // N/m
    [[nodiscard]] double rest() const { return s_eq_; }    // m

private:
    double k_;     // N/m
    double s_eq_;  // m
    double u_n_;   // m/s
};

}  // namespace shearcell
