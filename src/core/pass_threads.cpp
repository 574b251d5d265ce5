#include "shearcell/core/pass_threads.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <numeric>

namespace shearcell {

namespace {

double total(const std::array<double, step_pass_count>& t) { return std::accumulate(t.begin(), t.end(), 0.0); }

}  // namespace

PassThreads::PassThreads(int threads, bool adapt) : threads_(std::max(threads, 1)), adapt_(adapt && threads > 1) {
    count_.fill(threads_);
}

void PassThreads::Times::add(const std::array<double, step_pass_count>& s) {
    for (std::size_t p = 0; p < step_pass_count; ++p) pass[p] += s[p];
    ++steps;
    // The slowest steps so far, slowest first.
    const double t = total(s);
    for (std::size_t k = 0; k < slowest.size(); ++k)
        if (t > total(slowest[k])) {
            for (std::size_t m = slowest.size() - 1; m > k; --m) slowest[m] = slowest[m - 1];
            slowest[k] = s;
            break;
        }
}

double PassThreads::Times::mean(std::size_t p) const {
    double sum = pass[p];
    for (const auto& s : slowest) sum -= s[p];
    return sum / static_cast<double>(steps - static_cast<std::int64_t>(slowest.size()));
}

double PassThreads::Times::mean_step() const {
    double sum = 0.0;
    for (std::size_t p = 0; p < step_pass_count; ++p) sum += mean(p);
    return sum;
}

bool PassThreads::Times::done() const { return steps >= trial_steps && total(pass) >= trial_seconds; }

void PassThreads::start_trials() {
    mode_ = Mode::team;
    count_.fill(threads_);
}

void PassThreads::hold() {
    hold_length_ = decisions_ > 0 && count_ == last_choice_ ? std::min(2 * hold_length_, hold_seconds_max) : hold_seconds;
    last_choice_ = count_;
    ++decisions_;
    mode_ = Mode::hold;
    hold_left_ = hold_length_;
    expected_ = 0.0;
}

void PassThreads::record(const std::array<double, step_pass_count>& seconds, bool rebuilt) {
    if (!adapt_ || rebuilt) return;
    now_.add(seconds);
    if (mode_ == Mode::hold) hold_left_ -= total(seconds);
    if ((mode_ == Mode::one || mode_ == Mode::mix) && now_.steps == early_steps) {
        // Clearly slower than the best so far (one thread on many cores):
        // the rest of the trial would only cost time.
        const bool one_better = mode_ == Mode::mix && one_.mean_step() < team_.mean_step();
        if (now_.mean_step() > early_ratio * (one_better ? one_ : team_).mean_step()) {
            now_ = {};
            count_.fill(one_better ? 1 : threads_);
            return hold();
        }
    }
    if (!now_.done() && !(mode_ == Mode::hold && hold_left_ <= 0.0)) return;
    const Times t = now_;
    now_ = {};
    switch (mode_) {
        case Mode::team:
            team_ = t;
            mode_ = Mode::one;
            count_.fill(1);
            return;
        case Mode::one: {
            one_ = t;
            std::array<int, step_pass_count> mix{};
            for (std::size_t p = 0; p < step_pass_count; ++p) mix[p] = one_.mean(p) < team_.mean(p) ? 1 : threads_;
            if (std::all_of(mix.begin(), mix.end(), [&](int c) { return c == mix[0]; })) {
                count_.fill(one_.mean_step() < one_margin * team_.mean_step() ? 1 : threads_);
                return hold();
            }
            // A mix is timed on its own: a pass on one thread after a pass on
            // all of them reads what the others wrote, from their caches, and
            // may lose more than the trials showed it gaining.
            mode_ = Mode::mix;
            count_ = mix;
            return;
        }
        case Mode::mix: {
            const double team = team_.mean_step(), one = one_.mean_step();
            if (!(t.mean_step() < one_margin * std::min(team, one))) count_.fill(one < one_margin * team ? 1 : threads_);
            return hold();
        }
        case Mode::hold: {
            bool slower = false;
            if (t.done()) {
                if (expected_ == 0.0) expected_ = t.mean_step();  // the hold's first window
                slower = t.mean_step() > retrial_ratio * expected_;
            }
            if (slower) hold_length_ = hold_seconds;
            if (hold_left_ <= 0.0 || slower) start_trials();
            return;
        }
    }
}

bool PassThreads::reduced() const {
    return std::any_of(count_.begin(), count_.end(), [&](int c) { return c < threads_; });
}

std::string PassThreads::describe() const {
    return fmt::format("drift {}, drive {}, contacts {}, kick {}", count_[0], count_[1], count_[2], count_[3]);
}

}  // namespace shearcell
