// The chunked contact-force pass (contact/pair_loop.hpp) gives the row-by-row
// loop's result to the bit, for any thread count and either vector width: each
// grain's forces are added in the serial loop's order (a thread after the
// grain's first keeps its part for later), the energy is summed over chunks of
// rows in order.
// A box run then repeats to the bit with 1, 2 and 3 threads (the cell run's
// test is in tests/protocol/test_checkpoint.cpp).
#include "shearcell/contact/hertz.hpp"
#include "shearcell/contact/pair_loop.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/packing.hpp"
#include "shearcell/core/threads.hpp"
#include "support/scenes.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>
#include <sys/wait.h>
#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace shearcell;
using namespace shearcell::test;

namespace {

bool same_bits(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
    return a.cols() == b.cols() && std::memcmp(a.data(), b.data(), sizeof(double) * 3 * static_cast<std::size_t>(a.cols())) == 0;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

// The row-by-row loop is the reference: the chunked pass (one thread or more)
// evaluates the law on two pairs at a time (SSE2), four (AVX) or eight
// (AVX-512F), as far as the CPU has them, and must give its forces, energy and
// largest overlap to the bit.
template <class Law>
void check_pass_against_row_loop(const Law& law, Scene& s, const VerletList& nl) {
    Eigen::Matrix3Xd f1;
    const ContactStats serial = compute_contacts(law, nl, s.grains.x, f1);
    CHECK(serial.max_overlap > 1e-2);
    const int widest = pair_pass_lanes();
    INFO("pair pass on this CPU: " << pair_pass_name());
    for (const int lanes : {2, 4, 8}) {
        set_pair_pass_lanes(lanes);
        ContactBuffers buf;
        for (const int threads : {1, 2, 3, 4}) {
            Eigen::Matrix3Xd ft;
            const ContactStats st = compute_contacts(law, nl, s.grains.x, ft, buf, threads);
            INFO(threads << " threads, " << pair_pass_name());
            CHECK(same_bits(f1, ft));
            CHECK(same_bits(serial.energy, st.energy));
            CHECK(same_bits(serial.max_overlap, st.max_overlap));
        }
        // Moved grains (no rebuild): the index is reused and the result still matches.
        const Eigen::Matrix3Xd x0 = s.grains.x;
        s.grains.x.array() += 1e-3 * s.material.diameter;
        const ContactStats moved = compute_contacts(law, nl, s.grains.x, f1);
        for (const int threads : {1, 2}) {
            Eigen::Matrix3Xd ft;
            const ContactStats st = compute_contacts(law, nl, s.grains.x, ft, buf, threads);
            CHECK(same_bits(f1, ft));
            CHECK(same_bits(moved.energy, st.energy));
        }
        s.grains.x = x0;
        (void)compute_contacts(law, nl, s.grains.x, f1);
    }
    set_pair_pass_lanes(widest);
    // Called inside a pass of the team (a team of one), the pass asked for 3
    // threads does the three shares on the thread it runs on.
    {
        const ContactStats ref = compute_contacts(law, nl, s.grains.x, f1);
        ContactBuffers buf;
        Eigen::Matrix3Xd ft;
        ContactStats st;
        run_team(2, [&](TeamPlace me) {
            if (me.thread == 0) st = compute_contacts(law, nl, s.grains.x, ft, buf, 3);
        });
        CHECK(buf.threads == 3);
        CHECK(same_bits(f1, ft));
        CHECK(same_bits(ref.energy, st.energy));
        CHECK(same_bits(ref.max_overlap, st.max_overlap));
    }
    // Every split of the rows into whole chunks gives the same bits (the pass
    // moves its seams by the times it measures).
    {
        const ContactStats ref = compute_contacts(law, nl, s.grains.x, f1);
        const auto n = static_cast<std::size_t>(s.grains.size());
        constexpr std::size_t c = detail::PairScratch::rows;
        const std::vector<std::vector<std::size_t>> splits{
            {0, c, n}, {0, 5 * c, n}, {0, c, 2 * c, n}, {0, 2 * c, 3 * c, 6 * c, n}};
        for (const auto& rows : splits) {
            ContactBuffers buf;
            const int threads = static_cast<int>(rows.size()) - 1;
            buf.index(nl, n, threads, rows);
            Eigen::Matrix3Xd ft;
            const ContactStats st = compute_contacts(law, nl, s.grains.x, ft, buf, threads);
            INFO(threads << " threads, second seam at row " << rows[1]);
            CHECK(buf.row_begin == rows);  // the pass kept the given split
            CHECK(same_bits(f1, ft));
            CHECK(same_bits(ref.energy, st.energy));
            CHECK(same_bits(ref.max_overlap, st.max_overlap));
        }
    }
#ifdef _OPENMP
    // Two threads of another pool calling the pass at once: one gets the team,
    // the other runs its shares alone; both give the serial bits.
    {
        const ContactStats ref = compute_contacts(law, nl, s.grains.x, f1);
        ContactBuffers buf[2];
        Eigen::Matrix3Xd ft[2];
        ContactStats st[2];
#pragma omp parallel num_threads(2)
        {
            const int t = omp_get_thread_num();
            for (int k = 0; k < 20; ++k) st[t] = compute_contacts(law, nl, s.grains.x, ft[t], buf[t], 2);
        }
        for (int t = 0; t < 2; ++t) {
            CHECK(same_bits(f1, ft[t]));
            CHECK(same_bits(ref.energy, st[t].energy));
        }
    }
#endif
}

TEST_CASE("threads: the chunked force pass equals the row-by-row loop to the bit", "[threads][contact]") {
    // A compressed random packing (overlaps up to 5e-2 d, every grain in
    // contact), some pairs across periodic faces, and some grains fixed.
    Scene s = dense_packing(400, 0.64, 5e-2, 3);
    for (std::size_t i = 0; i < 20; ++i) s.grains.role[i] = Role::fixed;
    VerletList nl(s.material.diameter, 0.1 * s.material.diameter);
    nl.build(s.grains, s.box);
    SECTION("linear spring") {
        check_pass_against_row_loop(LinearSpring{s.material.stiffness, s.material.diameter}, s, nl);
    }
    SECTION("Hertz") {
        check_pass_against_row_loop(HertzContact{1e6, s.material.diameter, 1e-2}, s, nl);
    }
}

TEST_CASE("threads: a box run with drag repeats to the bit with 1, 2 and 3 threads", "[threads][engine]") {
    Scene s = dense_packing(300, 0.62, 1e-2, 5);
    s.material.drag = 1.28e-3;
    s.fluid = Fluid{FluidModel::affine, 2.0, 0.01};
    random_velocities(s.grains, 2e-2, 9);
    const auto engine = [&](int threads) {
        EngineSettings st = settings(2.0 / 45600.0, 0.1 * s.material.diameter);
        st.threads = threads;
        return Engine(s, st);
    };
    for (const int threads : {2, 3}) {
        Engine e = engine(threads);
        CHECK(e.threads() == threads);
        // The last run also times its steps' parts (bench, run --phases): that
        // must not change a bit, and the parts lie within the run's time.
        if (threads == 3) e.time_phases(true);
        // Until the engine has timed its passes on all threads and on one and
        // chosen (core/pass_threads.hpp: at least 25 ms a trial): its counts
        // changed between steps.
        std::int64_t steps = 0;
        const auto t0 = std::chrono::steady_clock::now();
        while (e.pass_threads().decisions() < 1 && steps < 400000) {
            e.run(400);  // several list rebuilds
            steps += 400;
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        CHECK(e.pass_threads().adapting());
        CHECK(e.pass_threads().decisions() >= 1);
        CHECK(e.neighbors().builds() > 2);
        const StepPhases& p = e.phase_times();
        CHECK(p.steps == (threads == 3 ? steps : 0));
        for (const double part : {p.drift, p.drive, p.neighbours, p.contacts, p.kick}) CHECK(part >= 0.0);
        CHECK(p.total() <= wall);
        if (threads == 3) CHECK(p.contacts > 0.0);
        Engine one = engine(1);
        one.run(steps);
        INFO(threads << " threads, " << steps << " steps");
        CHECK(same_bits(one.grains().x, e.grains().x));
        CHECK(same_bits(one.grains().v, e.grains().v));
        CHECK(same_bits(one.ledger().spring, e.ledger().spring));
    }
}

TEST_CASE("threads: a random packing (FIRE) is the same to the bit on 1, 2 and 3 threads", "[threads][packing]") {
    Eigen::Matrix3Xd x1;
    for (const int threads : {1, 2, 3}) {
        set_default_threads(threads);  // random_packing's FIRE runs on the default count
        const Scene s = dense_packing(600, 0.64, 1e-3, 11);
        INFO(threads << " threads");
        if (threads == 1)
            x1 = s.grains.x;
        else
            CHECK(same_bits(x1, s.grains.x));
    }
    set_default_threads(1);
}

TEST_CASE("threads: the team runs every place once, and its barrier orders the writes", "[threads]") {
    for (const int threads : {2, 3, 4}) {
        INFO(threads << " threads");
        for (int pass = 0; pass < 200; ++pass) {
            std::vector<int> ran(static_cast<std::size_t>(threads), 0), seen(static_cast<std::size_t>(threads), -1);
            std::vector<std::size_t> team(static_cast<std::size_t>(threads), 0);
            run_team(threads, [&](TeamPlace me) {
                for (std::size_t w = me.thread; w < ran.size(); w += me.team) {
                    ++ran[w];
                    team[w] = me.team;
                }
                team_barrier();
                // Each place reads what the next one wrote before the barrier.
                for (std::size_t w = me.thread; w < ran.size(); w += me.team) seen[w] = ran[(w + 1) % ran.size()];
            });
            CHECK(std::all_of(ran.begin(), ran.end(), [](int r) { return r == 1; }));
            CHECK(std::all_of(seen.begin(), seen.end(), [](int r) { return r == 1; }));
            CHECK(std::all_of(team.begin(), team.end(), [&](std::size_t t) { return t == team[0]; }));
        }
        CHECK(team_place().team == 1);  // outside a pass
    }
    // A pass inside a pass runs on its caller alone.
    std::size_t inner = 0;
    run_team(2, [&](TeamPlace me) {
        if (me.thread == 0) run_team(2, [&](TeamPlace in) { inner = in.team; });
    });
    CHECK(inner == 1);
}

TEST_CASE("threads: a join and a barrier that wait long sleep and are woken", "[threads]") {
    // Waits beyond the spins and yields sleep on a futex (core/threads.cpp); a
    // lost wake-up would hang here. Each pass, one place or the other is late
    // by 2 ms, before the barrier or before the end.
    for (int pass = 0; pass < 20; ++pass) {
        std::vector<int> ran(2, 0), seen(2, -1);
        const std::size_t late = static_cast<std::size_t>(pass) % 2;
        const bool before_barrier = pass % 4 < 2;
        run_team(2, [&](TeamPlace me) {
            for (std::size_t w = me.thread; w < 2; w += me.team) {
                if (w == late && before_barrier) std::this_thread::sleep_for(std::chrono::milliseconds(2));
                ran[w] = 1;
            }
            team_barrier();
            for (std::size_t w = me.thread; w < 2; w += me.team) {
                seen[w] = ran[1 - w];
                if (w == late && !before_barrier) std::this_thread::sleep_for(std::chrono::milliseconds(2));
            }
        });
        CHECK(ran == std::vector<int>{1, 1});
        CHECK(seen == std::vector<int>{1, 1});
    }
}

TEST_CASE("threads: a forked child runs passes on a team of its own", "[threads]") {
    // The quasistatic study forks its runs; the parent's team threads do not
    // exist in the child, which must start its own rather than wait for them.
    int sum = 0;
    run_team(2, [&](TeamPlace me) {
        if (me.thread == 0) sum += 1;
    });
    const pid_t child = fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        alarm(20);  // a child waiting for its parent's threads dies of SIGALRM
        std::vector<int> ran(2, 0);
        run_team(2, [&](TeamPlace me) {
            for (std::size_t w = me.thread; w < 2; w += me.team) ran[w] = static_cast<int>(me.team);
            team_barrier();
        });
        _exit(ran[0] == 2 && ran[1] == 2 ? 0 : 3);
    }
    int status = 0;
    REQUIRE(waitpid(child, &status, 0) == child);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    CHECK(sum == 1);
}

TEST_CASE("threads: the contact pass moves its seam away from the slower share", "[threads][contact]") {
    Scene s = dense_packing(1200, 0.64, 1e-3, 5);
    VerletList nl(s.material.diameter, 0.1 * s.material.diameter);
    nl.build(s.grains, s.box);
    const auto n = static_cast<std::size_t>(s.grains.size());
    ContactBuffers buf;
    buf.index(nl, n, 2);
    const std::size_t first = buf.row_begin[1];
    CHECK(first % detail::PairScratch::rows == 0);
    // The first share took three times the second's time: its seam moves down,
    // half-way to where the times would be equal, in whole chunks.
    buf.clock[0].seconds = 3.0;
    buf.clock[1].seconds = 1.0;
    buf.index(nl, n, 2);
    const std::size_t moved = buf.row_begin[1];
    CHECK(moved < first);
    CHECK(moved % detail::PairScratch::rows == 0);
    const double equal = (2.0 / 3.0) * static_cast<double>(first);  // half the time is 2/3 of the first share's rows
    CHECK(std::abs(static_cast<double>(moved) - 0.5 * (static_cast<double>(first) + equal)) <=
          detail::PairScratch::rows);
    // Equal times leave it where it is.
    buf.clock[0].seconds = buf.clock[1].seconds = 1.0;
    buf.index(nl, n, 2);
    CHECK(buf.row_begin[1] == moved);
}

TEST_CASE("threads: an empty threaded pass costs a positive, finite time", "[threads]") {
    for (const int threads : {1, 2}) {
        const double t = region_overhead_seconds(threads, 50);
        INFO(threads << " threads: " << t << " s");
        CHECK(t > 0.0);
        CHECK(t < 1e-2);  // milliseconds would be a pool that sleeps between passes
    }
}

TEST_CASE("threads: the default comes from --threads, else OMP_NUM_THREADS, else 1", "[threads]") {
    CHECK(default_threads() >= 1);
    set_default_threads(3);
    CHECK(default_threads() == 3);
    CHECK_THROWS(set_default_threads(0));
    set_default_threads(1);
    CHECK(default_threads() == 1);
}
