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
// How: trials of at least `trial_steps` steps and `trial_seconds` (several
// of the scheduler's time slices, so that a trial sees the waits a busy
// machine causes) with every pass on all threads, then on one, then (if it
// is neither) the mix of each pass's faster count; the one with the shortest
// mean step holds for `hold_seconds` of timed passes (doubled, up to
// `hold_seconds_max`, while the trials keep choosing the same). The trials run again at once when a
// window as long as a trial has a mean step `retrial_ratio` times the hold's
// first window's (the machine's load changed). A trial that is clearly
// slower than the best one so far stops early (on many cores a step on one
// thread costs many steps' time). Steps that rebuilt the neighbour list are
// not timed (their drive pass does more work). Only T and one are tried: on
// a many-core machine shared with other work, T / 2 might beat both.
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
    static constexpr double trial_seconds = 0.025;
    static constexpr double hold_seconds = 1.0;
    static constexpr double hold_seconds_max = 16.0;
    static constexpr double retrial_ratio = 1.3;
    // Fewer threads than T are chosen only when their mean step is below
    // one_margin times the trial's on T: where two threads gain a few per
    // cent, a noisy trial must not lose that gain.
    static constexpr double one_margin = 0.97;
    // A trial on one thread or of a mix stops after early_steps when its
    // mean step is early_ratio times the best trial's.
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
    // Whether some pass runs on fewer threads than the engine's now.
    [[nodiscard]] bool reduced() const;
    // "drift 1, drive 1, contacts 2, kick 2" (the counts now), for run's cycle lines.
    [[nodiscard]] std::string describe() const;
    // Trials finished so far (tests).
    [[nodiscard]] std::int64_t decisions() const { return decisions_; }

private:
    enum class Mode : std::uint8_t { team, one, mix, hold };
    // A trial's or window's step times. The means leave out its slowest
    // steps (one late wake-up does not decide; the waits of a busy machine,
    // every few ms, still count).
    struct Times {
        std::array<double, step_pass_count> pass{};  // s: each pass's sum
        std::int64_t steps = 0;
        std::array<std::array<double, step_pass_count>, 2> slowest{};
        void add(const std::array<double, step_pass_count>& s);
        [[nodiscard]] double mean(std::size_t p) const;  // s (steps > 2)
        [[nodiscard]] double mean_step() const;
        [[nodiscard]] bool done() const;  // long enough for a trial or a window
    };
    void start_trials();
    void hold();  // keeps count_ for the next hold

    int threads_ = 1;
    bool adapt_ = false;
    Mode mode_ = Mode::team;
    std::array<int, step_pass_count> count_{1, 1, 1, 1};
    Times now_;              // the current trial or hold window
    Times team_, one_;       // the trials on all threads and on one
    double expected_ = 0.0;  // s: the hold's first window's mean step (0: not yet)
    double hold_left_ = 0.0, hold_length_ = hold_seconds;  // s of the steps' timed passes
    std::array<int, step_pass_count> last_choice_{};
    std::int64_t decisions_ = 0;
};

}  // namespace shearcell
