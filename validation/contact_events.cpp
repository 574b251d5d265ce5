#include "contact_events.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace shearcell::validation {

// In units omega = 1, v = 1: the gap x (> 0 apart) starts at phase * dt from
// contact, closing at unit speed.
double vv_collision_energy_change(double steps_per_collision, double phase) {
    const double dt = std::numbers::pi / steps_per_collision;
    double x = phase * dt, v = -1.0, a = 0.0;
    const auto max_steps = static_cast<int>(10.0 * std::numbers::pi / dt) + 10;
    for (int i = 0; i < max_steps; ++i) {
        x += v * dt + 0.5 * a * dt * dt;
        const double an = x < 0.0 ? -x : 0.0;
        v += 0.5 * (a + an) * dt;
        a = an;
        if (x > 0.0 && v > 0.0) return v * v - 1.0;
    }
    return std::nan("");  // not reached for dt < 2
}

CollisionError vv_collision_error(double steps_per_collision, int phases) {
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < phases; ++i) {
        const double e = vv_collision_energy_change(steps_per_collision, (i + 0.5) / phases);
        sum += e;
        sum2 += e * e;
    }
    return {sum / phases, std::sqrt(sum2 / phases)};
}

CollisionError vv_collision_error_band(double steps_per_collision, double band, int points, int phases) {
    double mean = 0.0, ms = 0.0;
    for (int j = 0; j < points; ++j) {
        const double f = 1.0 - band + 2.0 * band * j / (points - 1);
        const CollisionError c = vv_collision_error(steps_per_collision * f, phases);
        mean += c.mean / points;
        ms += c.rms * c.rms / points;
    }
    return {mean, std::sqrt(ms)};
}

void OnsetCounter::after_step(const Engine& e) {
    const Grains& g = e.grains();
    const VerletList& nl = e.neighbors();
    current_.clear();
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t q = nl.begin(i); q < nl.end(i); ++q) {
            const std::size_t j = nl.neighbors()[q];
            Eigen::Vector3d r = g.x.col(static_cast<Eigen::Index>(i)) - g.x.col(static_cast<Eigen::Index>(j));
            if (q >= nl.shifted(i)) r -= Eigen::Map<const Eigen::Vector3d>(nl.shift_table() + 3 * nl.codes()[q]);
            const double dist = r.norm();
            if (dist >= diameter_) continue;
            const std::uint64_t a = g.id[i], b = g.id[j];
            const std::uint64_t key = std::min(a, b) << 32 | std::max(a, b);
            current_.insert(key);
            if (first_ || previous_.count(key)) continue;
            const bool both_free = g.role[i] == Role::free && g.role[j] == Role::free;
            const double vn = (g.v.col(static_cast<Eigen::Index>(i)) - g.v.col(static_cast<Eigen::Index>(j))).dot(r / dist);
            const double energy = 0.5 * (both_free ? 0.5 * mass_ : mass_) * vn * vn;
            ++count_.onsets;
            count_.energy += energy;
            count_.energy2 += energy * energy;
            if (both_free) {
                ++count_.onsets_free;
                count_.energy_free += energy;
                count_.energy2_free += energy * energy;
            }
        }
    std::swap(previous_, current_);
    first_ = false;
}

}  // namespace shearcell::validation
