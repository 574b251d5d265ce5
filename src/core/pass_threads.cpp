#include "shearcell/core/pass_threads.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <numeric>

namespace shearcell {

namespace {

double total(const std::array<double, step_pass_count>& t) { return std::accumulate(t.begin(), t.end(), 0.0); }

// The median of n values (n > 0), reordering them.
double median(double* v, std::size_t n) {
    std::nth_element(v, v + n / 2, v + n);
    return v[n / 2];
}

}  // namespace

PassThreads::PassThreads(int threads, bool adapt) : threads_(std::max(threads, 1)), adapt_(adapt && threads > 1) {
    count_.fill(threads_);
}

PassThreads::Times PassThreads::window_medians() {
    Times m;
    std::array<double, trial_steps> column{};
    for (std::size_t p = 0; p < step_pass_count; ++p) {
        for (std::size_t s = 0; s < trial_steps; ++s) column[s] = window_[s][p];
        m.pass[p] = median(column.data(), column.size());
    }
    for (std::size_t s = 0; s < trial_steps; ++s) column[s] = total(window_[s]);
    m.step = median(column.data(), column.size());
    return m;
}

void PassThreads::start_trials() {
    mode_ = Mode::team;
    count_.fill(threads_);
}

void PassThreads::hold() {
    hold_length_ = decisions_ > 0 && count_ == last_choice_ ? std::min(2 * hold_length_, hold_steps_max) : hold_steps;
    last_choice_ = count_;
    ++decisions_;
    mode_ = Mode::hold;
    hold_left_ = hold_length_;
    expected_ = 0.0;
}

void PassThreads::record(const std::array<double, step_pass_count>& seconds, bool rebuilt) {
    if (!adapt_ || rebuilt) return;
    window_[static_cast<std::size_t>(filled_++)] = seconds;
    if (mode_ == Mode::hold) --hold_left_;
    if ((mode_ == Mode::one || mode_ == Mode::mix) && filled_ == early_steps) {
        // Clearly slower than the best so far (one thread on many cores):
        // the rest of the trial would only cost time.
        const bool one_better = mode_ == Mode::mix && one_.step < team_.step;
        const double best = one_better ? one_.step : team_.step;
        std::array<double, early_steps> first{};
        for (std::size_t s = 0; s < early_steps; ++s) first[s] = total(window_[s]);
        if (median(first.data(), first.size()) > early_ratio * best) {
            filled_ = 0;
            count_.fill(one_better ? 1 : threads_);
            return hold();
        }
    }
    if (filled_ < trial_steps) return;
    filled_ = 0;
    const Times m = window_medians();
    switch (mode_) {
        case Mode::team:
            team_ = m;
            mode_ = Mode::one;
            count_.fill(1);
            return;
        case Mode::one: {
            one_ = m;
            std::array<int, step_pass_count> mix{};
            for (std::size_t p = 0; p < step_pass_count; ++p) mix[p] = one_.pass[p] < team_.pass[p] ? 1 : threads_;
            if (std::all_of(mix.begin(), mix.end(), [&](int c) { return c == mix[0]; })) {
                count_.fill(one_.step < team_.step ? 1 : threads_);
                return hold();
            }
            // A mix is timed on its own: a pass on one thread after a pass on
            // all of them reads what the others wrote, from their caches, and
            // may lose more than the trials showed it gaining.
            mode_ = Mode::mix;
            count_ = mix;
            return;
        }
        case Mode::mix:
            if (!(m.step < std::min(team_.step, one_.step))) count_.fill(one_.step < team_.step ? 1 : threads_);
            return hold();
        case Mode::hold: {
            if (expected_ == 0.0) expected_ = m.step;  // the hold's first window
            const bool slower = m.step > retrial_ratio * expected_;
            if (slower) hold_length_ = hold_steps;
            if (hold_left_ <= 0 || slower) start_trials();
            return;
        }
    }
}

std::string PassThreads::describe() const {
    return fmt::format("drift {}, drive {}, contacts {}, kick {}", count_[0], count_[1], count_[2], count_[3]);
}

}  // namespace shearcell
