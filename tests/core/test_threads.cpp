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

#include <chrono>
#include <cstring>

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
// evaluates the law on two pairs at a time (SSE2) or four (AVX, where the CPU
// has it), and must give its forces, energy and largest overlap to the bit.
template <class Law>
void check_pass_against_row_loop(const Law& law, Scene& s, const VerletList& nl) {
    Eigen::Matrix3Xd f1;
    const ContactStats serial = compute_contacts(law, nl, s.grains.x, f1);
    CHECK(serial.max_overlap > 1e-2);
    const bool avx = wide_pass_enabled();
    INFO("pair pass on this CPU: " << pair_pass_name());
    for (const bool wide : {false, true}) {
        enable_wide_pass(wide);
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
    enable_wide_pass(avx);
#ifdef _OPENMP
    // Called inside another parallel region (no nesting: a team of one), the
    // pass asked for 3 threads does the three shares on the one it gets.
    {
        const ContactStats ref = compute_contacts(law, nl, s.grains.x, f1);
        ContactBuffers buf;
        Eigen::Matrix3Xd ft;
        ContactStats st;
        omp_set_max_active_levels(1);
#pragma omp parallel num_threads(2)
        {
#pragma omp single
            st = compute_contacts(law, nl, s.grains.x, ft, buf, 3);
        }
        CHECK(buf.threads == 3);
        CHECK(same_bits(f1, ft));
        CHECK(same_bits(ref.energy, st.energy));
        CHECK(same_bits(ref.max_overlap, st.max_overlap));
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
    Eigen::Matrix3Xd x1, v1;
    double spring1 = 0.0;
    for (const int threads : {1, 2, 3}) {
        EngineSettings st = settings(2.0 / 45600.0, 0.1 * s.material.diameter);
        st.threads = threads;
        Engine e(s, st);
        CHECK(e.threads() == threads);
        // The last run also times its steps' parts (bench, run --phases): that
        // must not change a bit, and the parts lie within the run's time.
        if (threads == 3) e.time_phases(true);
        const auto t0 = std::chrono::steady_clock::now();
        e.run(400);  // several list rebuilds
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        CHECK(e.neighbors().builds() > 2);
        const StepPhases& p = e.phase_times();
        CHECK(p.steps == (threads == 3 ? 400 : 0));
        for (const double part : {p.drift, p.drive, p.neighbours, p.contacts, p.kick}) CHECK(part >= 0.0);
        CHECK(p.total() <= wall);
        if (threads == 3) CHECK(p.contacts > 0.0);
        if (threads == 1) {
            x1 = e.grains().x;
            v1 = e.grains().v;
            spring1 = e.ledger().spring;
            continue;
        }
        INFO(threads << " threads");
        CHECK(same_bits(x1, e.grains().x));
        CHECK(same_bits(v1, e.grains().v));
        CHECK(same_bits(spring1, e.ledger().spring));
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
