#pragma once
// FIRE energy minimization (Bitzek et al., PRL 97, 170201 (2006)) of the contact
// energy over the free grains, with the standard parameters (alpha0 = 0.1,
// f_inc = 1.1, f_dec = 0.5, f_alpha = 0.99, N_min = 5). Used to relax random
// packings and (issue 3) to bring grains to rest between shear cycles.
#include "shearcell/core/contact_model.hpp"
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/neighbor/verlet_list.hpp"

namespace shearcell {

struct FireSettings {
    double mass;                 // kg, inertia of the fictitious dynamics
    double dt_start;             // s
    double dt_max;               // s
    double max_step;             // m, largest move of one grain in one iteration
    double overlap_tolerance;    // stop when the largest overlap (in d) is below this
    double force_tolerance;      // N, or when the largest force is below this
    long max_iterations = 200000;
    int threads = 1;             // of the contact pass (the same bits for every count)
};

struct FireResult {
    long iterations;
    double max_overlap;  // in d
    double max_force;    // N
    bool converged;
};

// Velocities of the free grains are used as the FIRE velocities and zeroed at the end.
FireResult fire_minimize(Grains& g, const Box& box, const ContactModel& law, VerletList& nl,
                         const FireSettings& s);

}  // namespace shearcell
