#pragma once
// time.dt = "auto" (issue 21): the time step from an error target, for the
// modified velocity-Verlet scheme.
//
// Stability. Velocity-Verlet on a linear mode of frequency omega is stable for
// omega dt < 2. The fastest mode of a packing is the contact network's
// omega_max = sqrt(lambda_max(M^-1 K)), K the network's stiffness matrix (each
// touching pair's block, ContactLaw's PairStiffness) over the mobile grains
// (fixed and driven grains are prescribed: infinite mass). It is found by
// power iteration, and is never taken below a binary contact's omega_0 =
// sqrt(2k/m) (contacts form as a dilute scene settles). The chosen dt keeps
// omega dt at most `stability_margin` x 2.
//
// Error. Verlet advances a mode of frequency omega with a phase error of
// (omega dt)^2 / 24 per radian, so over a horizon T a contact oscillation of
// amplitude a is off by a (omega dt)^2 omega T / 24. The model of the rms
// position error of the free grains at T, in d, is
//     e(dt) = C (delta_mean) (omega_max dt)^2 (omega_max T),
// delta_mean the mean overlap of the network's contacts (in d: the scale of
// the contacts' deformation) and C measured by the timestep study
// (validation/study_timestep.cpp) on its compressed cell; the value and its
// source are in auto_dt.cpp. dt is the largest step with e(dt) <= target, or
// the stability limit when that is smaller. The rms, not the largest error:
// the largest of N grains grows with N (4 times from 194 to 888 free grains
// in the study's cells, where the rms grew 1.8 times).
#include "shearcell/core/engine.hpp"

#include <cstddef>

namespace shearcell {

// The contact network of an engine's current state.
struct NetworkFrequency {
    double omega_max = 0.0;     // 1/s: sqrt of M^-1 K's largest eigenvalue (0 without a contact)
    double omega_0 = 0.0;       // 1/s: a binary contact's sqrt(2k/m), k the law's scale stiffness
    double mean_overlap = 0.0;  // d: mean delta over the contacts with a mobile grain
    std::size_t contacts = 0;   // touching pairs with at least one mobile grain
    int iterations = 0;         // of the power iteration
};
[[nodiscard]] NetworkFrequency network_frequency(const Engine& engine);

struct AutoDt {
    double dt = 0.0;               // s: the chosen step
    double predicted_error = 0.0;  // d: e(dt) at the horizon (rms over the free grains)
    double stability_dt = 0.0;     // s: stability_margin x 2 / max(omega_max, omega_0)
    bool stability_limited = false;  // the target allowed a larger dt than stability does
    double omega_dt = 0.0;         // max(omega_max, omega_0) dt: below 2 x stability_margin
};

// The error constant C above (auto_dt.cpp says where it was measured).
[[nodiscard]] double auto_dt_error_constant();
inline constexpr double stability_margin = 0.5;

// The step for `target` (d, > 0) over `horizon` (s, > 0) on `net`.
[[nodiscard]] AutoDt choose_dt(const NetworkFrequency& net, double target, double horizon);

// The model's error at `dt` (d).
[[nodiscard]] double predicted_error(const NetworkFrequency& net, double dt, double horizon);

}  // namespace shearcell
