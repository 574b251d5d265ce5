#pragma once
// The energy ledger, updated every step. State functions (kinetic, spring,
// gravitational) are evaluated exactly at each step end; the path integrals
// (work by driven grains and loads, drag dissipation, fluid work) are integrated
// with the trapezoidal rule over each step, which is second order like the
// integrator, so the balance
//     dE_kin + dE_spring + dE_grav = W_driven + W_load + W_fluid - D_drag
// closes up to a residual O(dt^2).
//
// Drag power on grain i is -b (v - u)·v with u the fluid velocity. It splits into
// dissipation b |v - u|^2 >= 0 and the work the moving fluid does, -b (v - u)·u
// (zero for a still fluid).
namespace shearcell {

struct EnergyLedger {
    double kinetic = 0.0;          // J, sum (1/2) m v^2 over free grains
    double spring = 0.0;           // J, sum over contacts of (1/2) k d^2 delta^2
    double gravity = 0.0;          // J, sum m g y over free grains (unwrapped y)
    double work_driven = 0.0;      // J, cumulative work done on the system by driven grains
    double work_load = 0.0;        // J, cumulative work done by external loads (walls with a load law)
    double drag_dissipated = 0.0;  // J, cumulative energy removed by drag (>= 0)
    double fluid_work = 0.0;       // J, cumulative work done by the moving fluid through drag
    double quenched = 0.0;         // J, cumulative kinetic energy removed by a minimizer editing velocities (FIRE)
    double initial_mechanical = 0.0;  // J, kinetic + spring + gravity at the start

    [[nodiscard]] double mechanical() const { return kinetic + spring + gravity; }
    // (E - E0) - (sources - sinks): zero for an exact integration.
    [[nodiscard]] double residual() const {
        return (mechanical() - initial_mechanical) -
               (work_driven + work_load + fluid_work - drag_dissipated - quenched);
    }
};

}  // namespace shearcell
