#pragma once
// Grain material and the global force parameters (spec section 1, Table I).
#include <numbers>
#include <string>

namespace shearcell {

struct Material {
    double mass = 2e-5;          // kg
    double diameter = 3e-3;      // m
    double stiffness = 654.0;    // N/m, k of eq. 1 (the linear law)
    double drag = 1.28e-3;       // kg/s, Stokes drag constant b
    // The contact law by name (core/contact_model.hpp lists them) and the
    // parameters of the laws other than eq. 1's.
    std::string contact = "linear";
    double hertz_stiffness = 7.96e4;  // N/m^{3/2}, k_h: about k = 654 N/m at 0.01 d (contact/hertz.hpp)
    double hertz_overlap = 0.01;      // d: the overlap whose tangent stiffness sets the Hertz law's time scales

    bool operator==(const Material&) const = default;
};

enum class FluidModel { still, affine };

// Background fluid for the drag term. `still`: v_fluid = 0. `affine`: the fluid
// follows simple shear, v_fluid = shear_rate * (y - y_ref) x̂ (1/s, m). The shear
// cell (issue 3) sets the rate from its wall kinematics each step.
struct Fluid {
    FluidModel model = FluidModel::still;
    double shear_rate = 0.0;  // 1/s
    double y_ref = 0.0;       // m, height where the fluid is at rest
};

}  // namespace shearcell
