// The quasistatic study's --resume (validation/quasistatic_runs.cpp run_seeds):
// a seed whose file holds this setup is read back, not run again, with every
// number as written; a seed file of another setup is refused, naming it,
// before anything runs.
#include "shearcell/core/error.hpp"
#include "support/tolerance.hpp"
#include "validation/quasistatic_parts.hpp"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using namespace shearcell;
using namespace shearcell::validation;
using Catch::Matchers::Contains;

namespace {

// A seed's finished runs, every number distinct, as its file holds them.
SeedRuns finished(std::uint64_t seed, std::size_t variants) {
    SeedRuns s;
    s.seed = seed;
    s.complete = true;
    s.free = 100 + seed;
    s.deposit_seconds = 0.5 * static_cast<double>(seed);
    for (std::size_t v = 0; v < variants; ++v) {
        RunResult r;
        r.compaction = 1e-5 * static_cast<double>(seed * 10 + v);
        r.phi_final = 0.63 + 1e-4 * static_cast<double>(seed * 10 + v);
        r.phi_by_cycle = {0.62, r.phi_final};
        r.seconds = 1.0;
        s.per.push_back(r);
    }
    return s;
}

void write_seed(const fs::path& work, const SeedRuns& s, const Json& setup) {
    fs::create_directories(work / ("seed" + std::to_string(s.seed)));
    Json j = Json::object();
    j.set("setup", setup).set("version", "test").set("runs", seed_runs_json(s));
    std::ofstream(work / ("seed" + std::to_string(s.seed)) / "runs.json") << j.dump() << '\n';
}

}  // namespace

TEST_CASE("quasistatic --resume reads the finished seeds back and refuses another setup's", "[validation]") {
    const fs::path work = test::scratch_dir("quasistatic_resume");
    QuasistaticSizes sz;
    sz.seeds = {3, 7};
    const std::vector<Variant> variants{{"continuous, omega", 0, false}, {"quasistatic, 32 steps", 0, false, 32, true}};
    const Json setup = quasistatic_setup_json(sz, variants);
    for (const std::uint64_t seed : sz.seeds) write_seed(work, finished(seed, variants.size()), setup);

    // Both seeds finished: nothing runs (a run would take minutes and give other numbers).
    const std::vector<SeedRuns> got = run_seeds(sz, variants, work, 2, true);
    REQUIRE(got.size() == 2);
    for (std::size_t i = 0; i < got.size(); ++i) {
        const SeedRuns want = finished(sz.seeds[i], variants.size());
        CHECK(got[i].seed == want.seed);
        CHECK(got[i].free == want.free);
        REQUIRE(got[i].per.size() == variants.size());
        for (std::size_t v = 0; v < variants.size(); ++v) {
            CHECK(got[i].per[v].compaction == want.per[v].compaction);
            CHECK(got[i].per[v].phi_final == want.per[v].phi_final);
            CHECK(got[i].per[v].phi_by_cycle == want.per[v].phi_by_cycle);
        }
    }

    // Seed 7's file from a run of other sizes: refused by name; seed 3's file is untouched.
    QuasistaticSizes other = sz;
    other.cycles = sz.cycles + 1;
    write_seed(work, finished(7, variants.size()), quasistatic_setup_json(other, variants));
    CHECK_THROWS_AS(run_seeds(sz, variants, work, 1, true), InputError);
    CHECK_THROWS_WITH(run_seeds(sz, variants, work, 1, true),
                      Contains((work / "seed7" / "runs.json").string()) && Contains("another setup"));
    CHECK(fs::exists(work / "seed3" / "runs.json"));
}
