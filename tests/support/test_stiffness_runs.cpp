// The stiffness study's staged parts (validation/stiffness_parts.hpp): its runs
// file must carry every field of a run to the bit, so `validate --reanalyze`
// rebuilds the section the run wrote; and the omega scan's slopes per seed.
#include "validation/stiffness_parts.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <regex>
#include <type_traits>

using namespace shearcell::validation;

namespace {

// The numbers in a JSON text (the keys' digits taken out first).
std::size_t numbers_in(const std::string& text) {
    const std::string bare = std::regex_replace(text, std::regex("\"[^\"]*\""), "\"\"");
    const std::regex number("-?[0-9][0-9.eE+-]*|null");
    return static_cast<std::size_t>(std::distance(std::sregex_iterator(bare.begin(), bare.end(), number), std::sregex_iterator()));
}

}  // namespace

TEST_CASE("a stiffness run goes through its runs file and back with every field", "[validation]") {
    static_assert(std::is_trivially_copyable_v<KRun>);
    static_assert(sizeof(KRun) % sizeof(double) == 0);
    // Every 8-byte slot of the run a distinct small double (1, 2, 3, ...): a
    // double field reads as that number, an integer field as its bit pattern
    // (a multiple of 2^44, exact as a double), the role byte of a sample as 0.
    constexpr std::size_t slots = sizeof(KRun) / sizeof(double);
    double fill[slots];
    for (std::size_t i = 0; i < slots; ++i) fill[i] = static_cast<double>(i + 1);
    KRun k;
    std::memcpy(static_cast<void*>(&k), fill, sizeof(KRun));
    for (CellSample* c : {&k.rest0, &k.end_cycles, &k.rest_cycles, &k.shear_max, &k.arrive[0], &k.arrive[1],
                          &k.quenched[0], &k.quenched[1]})
        c->max_partner = shearcell::Role::driven;

    const std::string text = krun_json(k).dump();
    // One number per slot: a field missing from the tables falls short (a
    // sample's role and its padding share one slot).
    CHECK(numbers_in(text) == slots);
    const KRun back = krun_from_json(Json::parse(text));
    CHECK(krun_json(back).dump() == text);
    CHECK(back.seed == k.seed);
    CHECK(back.settle1 == k.settle1);
    CHECK(back.quench_steps[1] == k.quench_steps[1]);
    CHECK(back.quenched[1].stress[2] == k.quenched[1].stress[2]);
    CHECK(back.quenched[1].max_partner == shearcell::Role::driven);
    CHECK(back.phi_rest.crystalline == k.phi_rest.crystalline);
    CHECK(back.seconds == k.seconds);

    StiffnessSizes sz;
    sz.seeds = {4, 7};
    sz.omega_seeds = 2;
    sz.base_steps = 12345;
    const StiffnessSizes sb = sizes_from_json(Json::parse(sizes_json(sz).dump()));
    CHECK(sb.seeds == sz.seeds);
    CHECK(sb.omega_seeds == 2);
    CHECK(sb.base_steps == 12345);
    CHECK(sb.factors == sz.factors);
    CHECK(sb.omega_factors == sz.omega_factors);
}

TEST_CASE("the omega scan's excess slope is taken seed by seed, with its spread", "[validation]") {
    // Two seeds at one k: the excess of the mean overlap at theta = 0 over the
    // relaxed packing grows as omega^1 in seed 1 and omega^0.5 in seed 2, so
    // the slopes' mean is 0.75 and their standard deviation 0.25 sqrt(2).
    StiffnessSizes sz;
    sz.seeds = {1, 2};
    sz.omega_k = {1.0};
    sz.omega_factors = {0.5, 2.0};
    sz.omega_seeds = 2;
    const auto run = [&](std::uint64_t seed, double w, double p) {
        KRun k;
        k.seed = seed;
        k.factor = 1.0;
        k.omega = sz.omega * w;
        k.rest_cycles.mean_overlap = 1e-3;
        k.zero_mean_overlap = 1e-3 + 1e-5 * std::pow(w, p);
        k.zero_kinetic = 1e-9;
        return k;
    };
    const std::vector<std::vector<KRun>> runs{{run(1, 1.0, 1.0)}, {run(2, 1.0, 0.5)}};
    const std::vector<KRun> scan{run(1, 0.5, 1.0), run(1, 2.0, 1.0), run(2, 0.5, 0.5), run(2, 2.0, 0.5)};
    const OmegaPart o = omega_part(runs, scan, sz, 654.0);
    CHECK(o.runs == 6);
    REQUIRE(o.excess_omega_slope.size() == 1);
    CHECK(o.excess_omega_slope[0] == Approx(0.75).epsilon(1e-12));
    CHECK(o.excess_omega_slope_sd[0] == Approx(0.25 * std::sqrt(2.0)).epsilon(1e-12));
    CHECK_THAT(o.markdown, Catch::Matchers::Contains("seeds 1, 2") && Catch::Matchers::Contains("omega^0.75 +- 0.35") &&
                               Catch::Matchers::Contains("seed 1: 1.00, seed 2: 0.50"));

    // One seed: no spread.
    StiffnessSizes one = sz;
    one.omega_seeds = 1;
    const OmegaPart o1 = omega_part(runs, {scan[0], scan[1]}, one, 654.0);
    CHECK(o1.runs == 3);
    CHECK(o1.excess_omega_slope[0] == Approx(1.0).epsilon(1e-12));
    CHECK(std::isnan(o1.excess_omega_slope_sd[0]));
}
