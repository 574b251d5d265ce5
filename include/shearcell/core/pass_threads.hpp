#pragma once
// How many of the engine's threads each pass of an explicit step runs on:
// all of them or one, chosen from the passes' own timings. Every pass gives
// the same bits on any thread count (core/threads.hpp), so the choice changes
// only the speed, and it may change at any step.
//
// Why: two threads beat one only while the cores are the run's. On a shared
// machine (another process beside the run, a VM whose cores are busy) every
// hand-off between the team's threads waits for the scheduler, and a
// two-thread step measured 3.5 times as long as a one-thread step
// (notes/performance.md, fifteenth session). And on the 2-core VM this was
// written on, some passes (the drift, the walls' placement) were slower on two
// threads than on one in its slow state while the contact pass still gained.
//
// How: trials of `trial_steps` steps with every pass on all threads, then on
// one, then (if it is neither) the mix of each pass's faster count; the one
// with the shortest median step holds for `hold_steps` (doubled, up to
// `hold_steps_max`, while the trials keep choosing the same). The trials run
// again at once when the median step of a window of `trial_steps` gets
// `retrial_ratio` times longer than in the hold's first window (the
// machine's load changed). A trial that is clearly slower than the one on
// all threads stops early (on many cores a step on one thread costs many
// steps' time). Steps that rebuilt the neighbour list are not timed (their
// drive pass does more work). Only T and one are tried: on a many-core
// machine shared with other work, T / 2 might beat both.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace shearcell {

enum class StepPass : std::uint8_t { drift, drive, contacts, kick };
inline constexpr std::size_t step_pass_count = 4;

class PassThreads {
public:
    static constexpr std::int64_t trial_steps = 64;
    static constexpr std::int64_t hold_steps = 4096;  // a multiple of trial_steps
    static constexpr std::int64_t hold_steps_max = 65536;
    static constexpr double retrial_ratio = 1.3;
    // A trial on one thread or of a mix stops after early_steps when its
    // median step is early_ratio times the trial's on all threads.
    static constexpr std::int64_t early_steps = 8;
    static constexpr double early_ratio = 1.5;

    PassThreads() = default;
    // threads: the engine's count. adapt false (or one thread): every pass on
    // all of them, always.
    PassThreads(int threads, bool adapt);

    [[nodiscard]] int threads(StepPass p) const { return count_[static_cast<std::size_t>(p)]; }
    // True when record() wants the step's pass times.
    [[nodiscard]] bool adapting() const { return adapt_; }
    // One step's wall time per pass, s. rebuilt: the step rebuilt the list.
    void record(const std::array<double, step_pass_count>& seconds, bool rebuilt);
    // "drift 1, drive 1, contacts 2, kick 2" (the counts now), for bench and run --phases.
    [[nodiscard]] std::string describe() const;
    // Trials finished so far (tests).
    [[nodiscard]] std::int64_t decisions() const { return decisions_; }

private:
    enum class Mode : std::uint8_t { team, one, mix, hold };
    struct Times {
        std::array<double, step_pass_count> pass{};  // s: each pass's median
        double step = 0.0;                          // s: the median step (all passes)
    };
    Times window_medians();
    void start_trials();
    void hold();  // keeps count_ for the next hold

    int threads_ = 1;
    bool adapt_ = false;
    Mode mode_ = Mode::team;
    std::array<int, step_pass_count> count_{1, 1, 1, 1};
    // The current trial's or hold window's step times (medians: one late
    // wake-up in 64 steps does not decide).
    std::array<std::array<double, step_pass_count>, trial_steps> window_{};
    std::int64_t filled_ = 0;
    Times team_, one_;       // the trials on all threads and on one
    double expected_ = 0.0;  // s: the hold's first window's median step (0: not yet)
    std::int64_t hold_left_ = 0, hold_length_ = hold_steps;
    std::array<int, step_pass_count> last_choice_{};
    std::int64_t decisions_ = 0;
};

}  // namespace shearcell
