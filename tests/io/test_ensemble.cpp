// The ensemble file (app/ensemble.hpp): the grid's expansion, the members'
// names and configs, and the errors that name their cause. Running members
// serially, with --jobs and under MPI is tests/cli/ensemble.sh.
#include "shearcell/app/ensemble.hpp"
#include "shearcell/io/config.hpp"

#include "support/messages.hpp"
#include "support/run_files.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>

namespace fs = std::filesystem;
using namespace shearcell;
using Catch::Matchers::Contains;

namespace {

fs::path ensemble_file(const std::string& name, const std::string& body) {
    const fs::path dir = test::scratch_dir(name);  // empty, made for this test
    test::write_file(dir / "base.toml", test::small_cell);
    return test::write_file(dir / "e.toml", "[ensemble]\nbase = \"base.toml\"\n" + body);
}

}  // namespace

TEST_CASE("an ensemble expands its grid in file order, the first key outermost", "[ensemble]") {
    const Ensemble e = load_ensemble(ensemble_file(
        "ensemble_expand", "[set]\nscene.cell.cycles = 3\n[grid]\nscene.cell.seed = [4, 5]\n"
                           "scene.cell.amplitude = [0.05, 0.0833, 0.1]\n"));
    REQUIRE(e.grid_keys == std::vector<std::string>{"scene.cell.seed", "scene.cell.amplitude"});
    REQUIRE(e.members.size() == 6);
    const std::vector<std::string> names{"s4_A0.05", "s4_A0.0833", "s4_A0.1", "s5_A0.05", "s5_A0.0833", "s5_A0.1"};
    for (std::size_t i = 0; i < names.size(); ++i) CHECK(e.members[i].name == names[i]);
    CHECK(e.members[4].overrides ==
          std::vector<std::string>{"scene.cell.cycles=3", "scene.cell.seed=5", "scene.cell.amplitude=0.0833"});
    // Each member's resolved config is the base with [set] and its values: the
    // same config a run with those --set flags resolves to.
    const Config c = parse_config(e.members[4].resolved_config, "member");
    CHECK(c.scene.cell.seed == 5);
    CHECK(c.scene.cell.amplitude == 0.0833);
    CHECK(c.scene.cell.cycles == 3);
    CHECK(e.members[4].resolved_config == to_toml(load_config(e.base, e.members[4].overrides)));
}

TEST_CASE("an ensemble without a grid is its base config, once", "[ensemble]") {
    const Ensemble e = load_ensemble(ensemble_file("ensemble_nogrid", ""));
    REQUIRE(e.members.size() == 1);
    CHECK(e.members[0].resolved_config == to_toml(load_config(e.base)));
}

TEST_CASE("ensemble files that cannot run are refused, naming the cause", "[ensemble]") {
    CHECK_THAT(test::input_error([] { (void)load_ensemble(ensemble_file("ensemble_typo", "[grid]\nscene.cell.amplitud = [0.1]\n")); }),
               Contains("scene.cell.amplitud") && Contains("member"));
    CHECK_THAT(test::input_error([] { (void)load_ensemble(ensemble_file("ensemble_range", "[grid]\nscene.cell.amplitude = [0.1, -1.0]\n")); }),
               Contains("scene.cell.amplitude") && Contains("A-1"));
    CHECK_THAT(test::input_error([] { (void)load_ensemble(ensemble_file("ensemble_empty", "[grid]\nscene.cell.seed = []\n")); }),
               Contains("grid.scene.cell.seed") && Contains("non-empty array"));
    CHECK_THAT(test::input_error([] { (void)load_ensemble(ensemble_file("ensemble_scalar", "[grid]\nscene.cell.seed = 3\n")); }),
               Contains("grid.scene.cell.seed"));
    CHECK_THAT(test::input_error([] { (void)load_ensemble(ensemble_file("ensemble_alike", "[grid]\nscene.cell.amplitude = [0.1, 0.10]\n")); }),
               Contains("both named A0.1"));
    CHECK_THAT(test::input_error([] { (void)load_ensemble(ensemble_file("ensemble_table", "[grids]\nx = 1\n")); }),
               Contains("grids"));
    const fs::path dir = test::scratch_dir("ensemble_nobase");
    CHECK_THAT(test::input_error([&] { (void)load_ensemble(test::write_file(dir / "e.toml", "[grid]\nscene.cell.seed = [1]\n")); }),
               Contains("base"));
}

TEST_CASE("the shipped ensemble files expand: the paper's dataset and the small one", "[ensemble]") {
    const fs::path dir = fs::path(SHEARCELL_SOURCE_DIR) / "configs" / "paper";
    const Ensemble paper = load_ensemble(dir / "ensemble_paper.toml");
    CHECK(paper.members.size() == 4 * 6 * 4);  // L x A x seeds
    CHECK(paper.members.front().name == "L13_A0.03_s1");
    CHECK(paper.members.back().name == "L20_A0.1_s4");
    const Config last = parse_config(paper.members.back().resolved_config, "member");
    CHECK(last.scene.cell.edge == 20.0);
    CHECK(last.scene.cell.cycles == 10000);
    const Ensemble small = load_ensemble(dir / "ensemble_small.toml");
    CHECK(small.members.size() == 6);
    CHECK(parse_config(small.members[3].resolved_config, "member").scene.cell.cycles == 20);
}
