#pragma once
// Where a shear cell's overlaps are: the largest overlap by contact kind between
// time-series rows, and a warning long before the hard guard stops the run.
//
// The cell run steps in chunks (every `sample_steps`, about 1/450 of a cycle at
// the paper's dt: 4.4 ms, some 11 collision times, short against the quarter
// cycle over which the walls close a pocket). After each chunk, sample():
//   - takes the engine's exact largest overlap over every step of the chunk
//     (Engine::take_peak_overlap, from each step's force loop);
//   - makes one pass over the Verlet list for the largest overlap of each kind
//     now: free-free, free-top (the fixed top wall), free-side (the driven
//     sidewalls), free-bottom (the loaded bottom wall), with its two grains and
//     its contact point;
//   - warns (one line on stderr, and a count) when the largest overlap (the
//     exact peak since the last sample, or the largest sampled one) passes
//     `warn_at` (guard.warn_fraction of guard.hard_overlap): the first time
//     between two rows, then each time it grows by a further 20 %, naming the
//     largest pair at the sample, what its grains are and where.
// take_row() hands a row its figures and starts the next window. The window's
// state is part of a checkpoint, so a resumed run writes the same rows.
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

namespace shearcell {

enum class ContactKind : std::uint8_t { free_free = 0, free_top = 1, free_side = 2, free_bottom = 3 };
inline constexpr std::size_t contact_kinds = 4;
// "free-free", "free-top", "free-side", "free-bottom".
[[nodiscard]] const char* contact_kind_name(ContactKind k);

// One contact: its overlap (d), its grains (ids; i is free) and where it is.
struct OverlapEvent {
    double overlap = 0.0;                              // d
    std::int64_t id_i = -1, id_j = -1;
    // Contact midpoint in d, in the cell's frame with the shear undone
    // (x - (y - y_h) tan theta, y, z): x near 0 or Lx is next to a sidewall.
    Eigen::Vector3d place = Eigen::Vector3d::Zero();
    Eigen::Vector3d x_i = Eigen::Vector3d::Zero(), x_j = Eigen::Vector3d::Zero();  // the centres, in d (as they are)
    std::int64_t step = -1;
};

// The largest overlap of each kind in the engine's current state (one pass over
// its Verlet list; kinds with no contact have overlap 0 and ids -1).
[[nodiscard]] std::array<OverlapEvent, contact_kinds> largest_overlaps(const Engine& e, const CellDrive& drive);

class OverlapMonitor {
public:
    // The figures of one window (between two rows).
    struct Window {
        double peak = 0.0;                                   // d, exact over every step
        std::array<OverlapEvent, contact_kinds> by_kind{};   // sampled
        std::int64_t warnings = 0;                           // over the run so far
        double warned = 0.0;                                 // d, largest overlap warned of in this window
        // The sampled contact with the largest overlap of any kind.
        [[nodiscard]] const OverlapEvent& largest() const;
        [[nodiscard]] ContactKind largest_kind() const;
    };

    // warn_at: overlap in d past which to warn; steps_per_cycle: to print the cycle.
    OverlapMonitor(double warn_at, std::int64_t steps_per_cycle) : warn_at_(warn_at), steps_per_cycle_(steps_per_cycle) {}
    void set_steps_per_cycle(std::int64_t n) { steps_per_cycle_ = n; }  // time.dt = "auto": each shear phase's

    // Where the run is, for the warning line: a shear cycle (`cycle` started at
    // step `cycle_start_step`: "cycle 12 + 0.345"), or another phase by name.
    struct Where {
        const char* phase = "shear";
        std::int64_t cycle = 0;
        std::int64_t cycle_start_step = 0;
    };
    // `warn` false: no warning (the state a guard stopped in, which the guard reports).
    void sample(Engine& e, const CellDrive& drive, const Where& where, bool warn = true);
    [[nodiscard]] const Window& window() const { return w_; }
    // The window so far, then a new one (the warning count carries on).
    Window take_row();
    // For checkpoints.
    void restore(const Window& w) { w_ = w; }

private:
    double warn_at_;
    std::int64_t steps_per_cycle_;
    Window w_;
};

// "free grain 216 at (13.980, 1.130, 6.200) d and right sidewall grain 336 at (14.500, 1.860, 6.000) d".
[[nodiscard]] std::string describe_contact(const CellDrive& drive, const OverlapEvent& ev);

}  // namespace shearcell
