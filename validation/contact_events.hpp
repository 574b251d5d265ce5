#pragma once
// Contact onsets and the velocity-Verlet error of one linear-spring collision,
// for the energy study (issue 6): with b = 0 the ledger's residual is the
// integrator's energy error, which the linear spring's kink at delta = 0 puts
// into every contact onset and release.
//
// `vv_collision_error` integrates one binary collision with the scheme the
// engine uses (drift, force, trapezoidal kick), in the normal coordinate of the
// pair: approach at speed v, contact at a uniformly random phase within a step,
// harmonic repulsion during contact. It returns the phase-averaged relative
// change of the pair's normal kinetic energy. The spread over phases (rms) goes
// as (omega dt)^2; the mean is positive and much smaller.
//
// `OnsetCounter` counts, step by step, the pairs that come into contact and the
// normal kinetic energy (1/2) mu v_n^2 each brings in (mu = m/2 for two free
// grains, m against a wall grain, which does not recoil), so that the measured
// residual can be set against the model's mean error times that energy.
#include "json.hpp"
#include "shearcell/core/engine.hpp"

#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

namespace shearcell::validation {

struct CollisionError {
    double mean = 0.0;  // phase average of (E_out - E_in) / E_in
    double rms = 0.0;   // its RMS over phases
};

// (E_out - E_in) / E_in of one collision of `steps_per_collision` = t_c / dt
// steps, contact beginning `phase` (0..1) of a step after the first step starts.
[[nodiscard]] double vv_collision_energy_change(double steps_per_collision, double phase);

// One collision of `steps_per_collision` = t_c / dt (t_c = pi / omega the
// contact time), averaged over `phases` equally spaced contact phases.
[[nodiscard]] CollisionError vv_collision_error(double steps_per_collision, int phases = 4000);

// The same, averaged over contact times spread uniformly over t_c (1 +- band):
// in a packing a contact's frequency is shifted by the grain's other contacts,
// and the mean error of one exact t_c/dt oscillates with the fraction of a
// step the collision lasts.
[[nodiscard]] CollisionError vv_collision_error_band(double steps_per_collision, double band, int points = 41,
                                                     int phases = 1000);

struct OnsetCount {
    std::int64_t onsets = 0, onsets_free = 0;  // all, and between two free grains
    double energy = 0.0, energy_free = 0.0;    // J, sum of (1/2) mu v_n^2 at onset
    double energy2 = 0.0, energy2_free = 0.0;  // J^2, sum of its squares
};

class OnsetCounter {
public:
    OnsetCounter(double mass, double diameter) : mass_(mass), diameter_(diameter) {}
    // After each engine step: pairs within d now and not after the last call.
    void after_step(const Engine& e);
    [[nodiscard]] const OnsetCount& count() const { return count_; }

private:
    double mass_, diameter_;
    bool first_ = true;
    std::unordered_set<std::uint64_t> previous_, current_;  // pairs in contact, by grain ids
    OnsetCount count_;
};

// The model's exact case: a periodic gas of free grains at volume fraction
// `phi` (b = g = 0, Gaussian velocities of rms 0.05 m/s), where almost every
// contact is a binary free-free collision at n = t_c / dt steps. Over `time`
// seconds the energy change should be the model's coherent part, within its
// random part.
struct GasCheck {
    double steps_per_collision = 0.0, phi = 0.0, time = 0.0;  // s
    OnsetCount onsets;
    double energy_change = 0.0;        // J, mechanical energy at the end minus the start
    CollisionError model;              // at n
    double coherent = 0.0, random = 0.0;  // J
    [[nodiscard]] double z() const { return (energy_change - coherent) / random; }
};
[[nodiscard]] GasCheck gas_check(double steps_per_collision, double phi, double time, std::size_t grains,
                                 std::uint64_t seed);

// One seed's b = 0 sweep as the analysis below needs it.
struct EventSeed {
    std::uint64_t seed = 0;
    std::vector<double> end_residual;  // J, signed, at the cycle's end, at dt0 2^-k, k = 0, 1, ...
    OnsetCount at_dt0, at_dt0_half;    // counted in the runs k = 0 and 1
};

struct EventAnalysis {
    std::string markdown;     // the energy report's paragraphs on it
    double ratio_mean = 0.0;  // residual / the model's coherent part at dt0, mean over the seeds
    Json json;
};

// The b = 0 residual at the cycle's end against the contact-event model: the
// model's mean and rms at each dt (dt0 first), its coherent and random parts
// from each seed's counted onsets, and the negative dt^2 part the model does
// not contain, fixed at dt0/2.
[[nodiscard]] EventAnalysis contact_event_analysis(const std::vector<EventSeed>& seeds, const std::vector<double>& dt,
                                                   const Material& mat);

}  // namespace shearcell::validation
