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

std::array<int, step_pass_count> counts(const PassThreads& pt) {
    std::array<int, step_pass_count> c{};
    for (std::size_t p = 0; p < step_pass_count; ++p) c[p] = pt.threads(static_cast<StepPass>(p));
    return c;
}

// Steps of m until the next decision (at most `limit`); `saw_one`: whether
// some step ran every pass on one thread.
struct Until {
    std::int64_t steps = 0;
    bool saw_one = false;
};
Until until_decision(PassThreads& pt, const Machine& m, std::int64_t limit) {
    const std::int64_t before = pt.decisions();
    Until u;
    while (pt.decisions() == before && u.steps < limit) {
        u.saw_one = u.saw_one || counts(pt) == std::array{1, 1, 1, 1};
        pt.record(m.step(pt), false);
        ++u.steps;
    }
    return u;
}

}  // namespace

TEST_CASE("pass threads: every pass on all threads when they are faster, on one when it is", "[threads]") {
    const Machine quiet{{10e-6, 20e-6, 40e-6, 10e-6}, {13e-6, 20e-6, 75e-6, 18e-6}};
    PassThreads pt(2, true);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});  // the first trial
    const Until u = until_decision(pt, quiet, 100000);
    CHECK(u.saw_one);  // the second trial
    // The trial on all threads lasts its 25 ms: 313 steps of 80 us.
    CHECK(u.steps >= 313);
    CHECK(pt.decisions() == 1);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});
    CHECK_FALSE(pt.reduced());

    // One thread 1.5 % faster (within PassThreads::one_margin): kept on two,
    // since a trial's noise is of that size.
    const Machine close{{25e-6, 25e-6, 25e-6, 25e-6}, {24.6e-6, 24.6e-6, 24.6e-6, 24.6e-6}};
    PassThreads near(2, true);
    (void)until_decision(near, close, 100000);
    CHECK(near.decisions() == 1);
    CHECK(counts(near) == std::array{2, 2, 2, 2});

    // Beside a busy process every hand-off waits: all on one thread.
    const Machine busy{{60e-6, 90e-6, 120e-6, 70e-6}, quiet.one};
    PassThreads alone(2, true);
    (void)until_decision(alone, busy, 100000);
    CHECK(counts(alone) == std::array{1, 1, 1, 1});
    CHECK(alone.reduced());
}

TEST_CASE("pass threads: a mix is kept only when its own trial is the fastest", "[threads]") {
    // The drift and the drive are faster on one thread, the contacts and the kick on two.
    const Machine m{{20e-6, 30e-6, 40e-6, 10e-6}, {12e-6, 20e-6, 75e-6, 18e-6}};
    PassThreads pt(2, true);
    (void)until_decision(pt, m, 100000);
    CHECK(pt.decisions() == 1);
    CHECK(counts(pt) == std::array{1, 1, 2, 2});

    // The same, but the mix loses more to moving data than it gains.
    Machine costly = m;
    costly.mixed_penalty = 30e-6;
    PassThreads pc(2, true);
    (void)until_decision(pc, costly, 100000);
    CHECK(pc.decisions() == 1);
    CHECK(counts(pc) == std::array{2, 2, 2, 2});
}

TEST_CASE("pass threads: one slow step does not decide, a lasting slowdown starts the trials again", "[threads]") {
    const Machine quiet{{10e-6, 20e-6, 40e-6, 10e-6}, {13e-6, 20e-6, 75e-6, 18e-6}};
    PassThreads pt(2, true);
    run(pt, quiet, 10);
    pt.record({5e-3, 0.0, 0.0, 0.0}, false);  // a late wake-up in the trial on all threads
    (void)until_decision(pt, quiet, 100000);
    REQUIRE(pt.decisions() == 1);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});

    // Steps that rebuilt the list are left out, however long.
    for (int k = 0; k < 1000; ++k) pt.record({1.0, 1.0, 1.0, 1.0}, true);
    CHECK(pt.decisions() == 1);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});

    // The hold's first windows (25 ms each), quiet, set its pace. Then another
    // process starts: the trials run again long before the hold's 1 s is
    // over (about 2900 steps of 340 us), and choose one thread.
    run(pt, quiet, 700);
    CHECK(pt.decisions() == 1);
    const Machine busy{{60e-6, 90e-6, 120e-6, 70e-6}, quiet.one};
    const Until slow = until_decision(pt, busy, 100000);
    CHECK(pt.decisions() == 2);
    CHECK(slow.steps < 1000);
    CHECK(counts(pt) == std::array{1, 1, 1, 1});

    // It ends: the next trials (at the hold's end) go back to two threads.
    (void)until_decision(pt, quiet, 100000);
    CHECK(pt.decisions() == 3);
    CHECK(counts(pt) == std::array{2, 2, 2, 2});
}

TEST_CASE("pass threads: a trial on one thread that is clearly slower stops early", "[threads]") {
    // Sixteen threads, each pass about 15 times as fast as on one: the trial
    // on all of them takes 25 ms (2778 steps of 9 us), the one on one thread
    // 8 steps.
    const Machine many{{1e-6, 2e-6, 5e-6, 1e-6}, {15e-6, 30e-6, 75e-6, 15e-6}};
    PassThreads pt(16, true);
    const Until u = until_decision(pt, many, 100000);
    CHECK(u.steps == 2778 + PassThreads::early_steps);
    CHECK(counts(pt) == std::array{16, 16, 16, 16});
}

TEST_CASE("pass threads: one thread, or adapting off, keeps every pass on the engine's count", "[threads]") {
    const Machine busy{{60e-6, 90e-6, 120e-6, 70e-6}, {13e-6, 20e-6, 75e-6, 18e-6}};
    PassThreads fixed(3, false), one(1, true);
    CHECK_FALSE(fixed.adapting());
    CHECK_FALSE(one.adapting());
    run(fixed, busy, 5000);
    run(one, busy, 5000);
    CHECK(counts(fixed) == std::array{3, 3, 3, 3});
    CHECK(counts(one) == std::array{1, 1, 1, 1});
    CHECK(fixed.decisions() == 0);
}
