// The choice of each step pass's thread count from its timings
// (core/pass_threads.hpp), fed made-up step times.
#include "shearcell/core/pass_threads.hpp"

#include <catch2/catch.hpp>

#include <array>

using namespace shearcell;

namespace {

using Times = std::array<double, step_pass_count>;

// What each configuration's steps take: per pass, on all threads and on one.
struct Machine {
    Times team, one;
    double mixed_penalty = 0.0;  // s a step: what a mix of counts loses to moving data between the threads' caches

    [[nodiscard]] Times step(const PassThreads& pt) const {
        Times t{};
        bool some_one = false, some_team = false;
        for (std::size_t p = 0; p < step_pass_count; ++p) {
            const bool alone = pt.threads(static_cast<StepPass>(p)) == 1;
            t[p] = alone ? one[p] : team[p];
            (alone ? some_one : some_team) = true;
        }
        if (some_one && some_team) t[0] += mixed_penalty;
        return t;
    }
};

void run(PassThreads& pt, const Machine& m, std::int64_t steps) {
    for (std::int64_t s = 0; s < steps; ++s) pt.record(m.step(pt), false);
}

// Steps until the next decision (at most `limit`).
std::int64_t until_decision(PassThreads& pt, const Machine& m, std::int64_t limit) {
    const std::int64_t before = pt.decisions();
    std::int64_t s = 0;
    while (pt.decisions() == before && s < limit) {
        pt.record(m.step(pt), false);
        ++s;
    }
    return s;
}

std::array<int, step_pass_count> counts(const PassThreads& pt) {
    std::array<int, step_pass_count> c{};
    for (std::size_t p = 0; p < step_pass_count; ++p) c[p] = pt.threads(static_cast<StepPass>(p));
    return c;
}

constexpr std::int64_t trial = PassThreads::trial_steps;

}  // namespace

TEST_CASE("pass threads: every pass on all threads when they are faster, on one when it is", "[threads]") {
    const Machine quiet{{10e-6, 20e-6, 40e-6, 10e-6}, {13e-6, 20e-6, 75e-6, 18e-6}};
    PassThreads pt(2, true);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});  // the first trial
    run(pt, quiet, trial);
    CHECK(counts(pt) == std::array{1, 1, 1, 1});  // the second
    run(pt, quiet, trial);
    CHECK(pt.decisions() == 1);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});

    // Beside a busy process every hand-off waits: all on one thread.
    const Machine busy{{60e-6, 90e-6, 120e-6, 70e-6}, quiet.one};
    PassThreads alone(2, true);
    run(alone, busy, 2 * trial);
    CHECK(counts(alone) == std::array{1, 1, 1, 1});
}

TEST_CASE("pass threads: a mix is kept only when its own trial is the fastest", "[threads]") {
    // The drift and the drive are faster on one thread, the contacts and the kick on two.
    const Machine m{{20e-6, 30e-6, 40e-6, 10e-6}, {12e-6, 20e-6, 75e-6, 18e-6}};
    PassThreads pt(2, true);
    run(pt, m, 2 * trial);
    CHECK(pt.decisions() == 0);
    CHECK(counts(pt) == std::array{1, 1, 2, 2});  // the mix's trial
    run(pt, m, trial);
    CHECK(pt.decisions() == 1);
    CHECK(counts(pt) == std::array{1, 1, 2, 2});

    // The same, but the mix loses more to moving data than it gains.
    Machine costly = m;
    costly.mixed_penalty = 30e-6;
    PassThreads pc(2, true);
    run(pc, costly, 3 * trial);
    CHECK(pc.decisions() == 1);
    CHECK(counts(pc) == std::array{2, 2, 2, 2});
}

TEST_CASE("pass threads: one slow step does not decide, a lasting slowdown starts the trials again", "[threads]") {
    const Machine quiet{{10e-6, 20e-6, 40e-6, 10e-6}, {13e-6, 20e-6, 75e-6, 18e-6}};
    PassThreads pt(2, true);
    run(pt, quiet, 10);
    pt.record({5e-3, 0.0, 0.0, 0.0}, false);  // a late wake-up in the trial on all threads
    (void)until_decision(pt, quiet, 4 * trial);
    REQUIRE(pt.decisions() == 1);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});

    // Steps that rebuilt the list are left out, however long.
    for (int k = 0; k < 3 * trial; ++k) pt.record({1.0, 1.0, 1.0, 1.0}, true);
    CHECK(pt.decisions() == 1);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});

    // The hold's first windows, quiet, set its pace. Then another process
    // starts: the trials run again long before the hold's end, and choose
    // one thread.
    run(pt, quiet, 2 * trial);
    CHECK(pt.decisions() == 1);
    const Machine busy{{60e-6, 90e-6, 120e-6, 70e-6}, quiet.one};
    const std::int64_t took = until_decision(pt, busy, PassThreads::hold_steps);
    CHECK(pt.decisions() == 2);
    CHECK(took <= 4 * trial);
    CHECK(counts(pt) == std::array{1, 1, 1, 1});

    // It ends: the next trials (at the hold's end) go back to two threads.
    (void)until_decision(pt, quiet, 2 * PassThreads::hold_steps);
    CHECK(pt.decisions() == 3);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});
}

TEST_CASE("pass threads: a trial on one thread that is clearly slower stops early", "[threads]") {
    // Sixteen threads, each pass about 15 times as fast as on one.
    const Machine many{{1e-6, 2e-6, 5e-6, 1e-6}, {15e-6, 30e-6, 75e-6, 15e-6}};
    PassThreads pt(16, true);
    const std::int64_t took = until_decision(pt, many, 4 * trial);
    CHECK(took == trial + PassThreads::early_steps);
    CHECK(counts(pt) == std::array{16, 16, 16, 16});
}

TEST_CASE("pass threads: one thread, or adapting off, keeps every pass on the engine's count", "[threads]") {
    const Machine busy{{60e-6, 90e-6, 120e-6, 70e-6}, {13e-6, 20e-6, 75e-6, 18e-6}};
    PassThreads fixed(3, false), one(1, true);
    CHECK_FALSE(fixed.adapting());
    CHECK_FALSE(one.adapting());
    run(fixed, busy, 10 * trial);
    run(one, busy, 10 * trial);
    CHECK(counts(fixed) == std::array{3, 3, 3, 3});
    CHECK(counts(one) == std::array{1, 1, 1, 1});
    CHECK(fixed.decisions() == 0);
}
