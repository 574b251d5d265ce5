// The config layer: defaults are the paper's Table I, every error kind names
// the file, the key and the value, overrides work, and to_toml is lossless.
#include "shearcell/io/config.hpp"
#include "shearcell/io/scene_setup.hpp"
#include "shearcell/protocol/cell_parts.hpp"

#include "shearcell/core/error.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace shearcell;
using Catch::Matchers::Contains;

namespace {

Config parse(const std::string& text, const std::vector<std::string>& overrides = {}) {
    return parse_config(text, "configs/x.toml", overrides);
}

void write_file(const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p) << text;
}

}  // namespace

TEST_CASE("defaults are the paper's Table I", "[config]") {
    // Table I of the paper: m, d, k, b; dt = period 2 s / 45600 steps; g = 9.81 m/s^2.
    for (const Config& c : {Config{}, parse("")}) {
        CHECK(c.material.mass == 2e-5);
        CHECK(c.material.diameter == 3e-3);
        CHECK(c.material.stiffness == 654.0);
        CHECK(c.material.drag == 1.28e-3);
        CHECK(c.time.dt == 2.0 / 45600.0);
        CHECK(c.forces.gravity == 9.81);
        CHECK(c.schema_version == kConfigSchemaVersion);
        CHECK(c.scene.kind == SceneKind::box);
        CHECK(c.forces.fluid.model == FluidModel::still);
    }
}

TEST_CASE("values are read from their tables, and an integer is accepted for a float key", "[config]") {
    const Config c = parse(R"(
schema_version = 1
[material]
stiffness = 700
drag = 0
[time]
dt = 1e-5
steps = 20
[scene]
kind = "import"
import.file = "grains.xyz"
import.format = "xyz"
[forces.fluid]
model = "affine"
shear_rate = 2.5
)");
    CHECK(c.material.stiffness == 700.0);
    CHECK(c.material.drag == 0.0);
    CHECK(c.time.dt == 1e-5);
    CHECK(c.time.steps == 20);
    CHECK(c.scene.kind == SceneKind::import);
    CHECK(c.scene.import.file == "grains.xyz");  // relative: kept as written
    CHECK(c.scene.import.format == FileFormat::xyz);
    CHECK(c.forces.fluid.model == FluidModel::affine);
    CHECK(c.forces.fluid.shear_rate == 2.5);
    CHECK(c.source == "configs/x.toml");
}

TEST_CASE("an unknown key names itself and suggests a near one", "[config]") {
    CHECK_THROWS_AS(parse("[material]\nstifness = 700\n"), InputError);
    CHECK_THROWS_WITH(parse("[material]\nstifness = 700\n"),
                      Contains("configs/x.toml") && Contains("material.stifness") && Contains("700") &&
                          Contains("did you mean material.stiffness?"));
    // In a nested table, and a misspelt table.
    CHECK_THROWS_WITH(parse("[scene.box]\ngrain = 10\n"),
                      Contains("scene.box.grain = 10") && Contains("did you mean scene.box.grains?"));
    CHECK_THROWS_WITH(parse("[materal]\nmass = 1e-5\n"),
                      Contains("materal.mass") && Contains("did you mean material.mass?"));
    // A key put in the wrong table is found by its last part.
    CHECK_THROWS_WITH(parse("stiffness = 700\n"), Contains("did you mean material.stiffness?"));
    CHECK_THROWS_WITH(parse("[output]\n[outputs]\n"), Contains("outputs: unknown table"));
    // Nothing close: no suggestion.
    CHECK_THROWS_WITH(parse("[material]\ncolour = \"red\"\n"),
                      Contains("material.colour") && !Contains("did you mean"));
}

TEST_CASE("a wrong type names key, file and value", "[config]") {
    CHECK_THROWS_WITH(parse("[material]\nmass = \"heavy\"\n"),
                      Contains("configs/x.toml") && Contains("material.mass = \"heavy\"") &&
                          Contains("expected a number"));
    // A float for an integer key is a type error, not a silent truncation.
    CHECK_THROWS_WITH(parse("[time]\nsteps = 10.5\n"),
                      Contains("time.steps = 10.5") && Contains("expected an integer"));
    CHECK_THROWS_WITH(parse("[output]\nfinal_frame = 1\n"), Contains("output.final_frame = 1"));
    CHECK_THROWS_WITH(parse("[scene]\nkind = \"boxx\"\n"),
                      Contains("scene.kind = \"boxx\"") && Contains("\"box\", \"import\""));
    CHECK_THROWS_WITH(parse("material = 3\n"), Contains("material = 3") && Contains("expected a table"));
}

TEST_CASE("out-of-range values name key, file and value", "[config]") {
    struct Case {
        const char* text;
        const char* shown;
        const char* rule;
    };
    const Case cases[] = {
        {"[material]\nstiffness = -3\n", "material.stiffness = -3", "must be > 0"},
        {"[material]\nstiffness = 0\n", "material.stiffness = 0", "must be > 0"},
        {"[material]\ndiameter = 0.0\n", "material.diameter = 0.0", "must be > 0"},
        {"[material]\ndiameter = -3e-3\n", "material.diameter = -0.003", "must be > 0"},
        {"[time]\ndt = 0\n", "time.dt = 0", "must be > 0"},
        {"[time]\ndt = -1e-5\n", "time.dt = -1e-05", "must be > 0"},
        {"[material]\ndrag = -1e-3\n", "material.drag = -0.001", "must be >= 0"},
        {"[neighbor]\nskin = 1.5\n", "neighbor.skin = 1.5", "must be (0, 1]"},
        {"[scene.box]\nvolume_fraction = 0.74\n", "scene.box.volume_fraction = 0.74", "(0, 0.74)"},
        {"[time]\nsteps = -1\n", "time.steps = -1", "must be >= 0"},
        {"[forces]\ngravity = nan\n", "forces.gravity = nan", "must be finite"},
        {"schema_version = 2\n", "schema_version = 2", "must be 1"},
    };
    for (const auto& c : cases) {
        INFO(c.text);
        CHECK_THROWS_AS(parse(c.text), InputError);
        CHECK_THROWS_WITH(parse(c.text), Contains("configs/x.toml: ") && Contains(c.shown) && Contains(c.rule));
    }
    // The boundary itself is allowed where the range is closed.
    CHECK(parse("[material]\ndrag = 0\n").material.drag == 0.0);
    CHECK(parse("[neighbor]\nskin = 1\n").neighbor.skin == 1.0);
}

TEST_CASE("a syntax error names file, line and column", "[config]") {
    CHECK_THROWS_AS(parse("[material]\nmass = \n"), InputError);
    // file:line:column, as compilers write it, so editors can jump there.
    CHECK_THROWS_WITH(parse("[material]\nmass = \n"),
                      Catch::Matchers::Matches(R"(configs/x\.toml:2:[0-9]+: TOML syntax error[\s\S]*)"));
}

TEST_CASE("the cell timeline is deposit, cut, compress, then shear and relax phases", "[config]") {
    const Config c = parse("[scene.cell]\nphases = [\"deposit\", \"cut\", \"compress\", \"shear:3\", \"relax\", \"shear\"]\n");
    REQUIRE(c.scene.cell.phases.size() == 6);
    CHECK(c.scene.cell.phases[3] == CellPhase{PhaseKind::shear, 3});
    CHECK(c.scene.cell.phases[4] == CellPhase{PhaseKind::relax, -1});
    CHECK(c.scene.cell.phases[5] == CellPhase{PhaseKind::shear, -1});  // scene.cell.cycles cycles
    CHECK_THROWS_WITH(parse("[scene.cell]\nphases = [\"deposit\", \"cut\", \"compress\", \"shaer\"]\n"),
                      Contains("scene.cell.phases") && Contains("phase 4: not a phase"));
    CHECK_THROWS_WITH(parse("[scene.cell]\nphases = [\"deposit\", \"cut\", \"compress\", \"shear:-2\"]\n"),
                      Contains("phase 4") && Contains("whole number"));
    CHECK_THROWS_WITH(parse("[scene.cell]\nphases = [\"deposit\", \"compress\"]\n"),
                      Contains("phase 2") && Contains("starts \"deposit\", \"cut\", \"compress\""));
    CHECK_THROWS_WITH(parse("[scene.cell]\nphases = [\"deposit\", \"cut\", \"compress\", \"cut\"]\n"),
                      Contains("phase 4") && Contains("only \"shear\" and \"relax\""));
    CHECK_THROWS_WITH(parse("[scene.cell]\nphases = [\"deposit\", \"cut\"]\n"), Contains("starts"));
    CHECK_THROWS_WITH(parse("[scene.cell]\nphases = \"shear\"\n"), Contains("expected an array of phase names"));
}

TEST_CASE("analysis.neighbors is one of the neighbour definitions", "[config]") {
    CHECK(parse("[analysis]\nneighbors = \"nearest:12\"\n").analysis.neighbors.count == 12);
    CHECK(parse("[analysis]\nneighbors = \"cutoff:1.4\"\n").analysis.neighbors.cutoff == 1.4);
    CHECK_THROWS_WITH(parse("[analysis]\nneighbors = \"nearest:0\"\n"),
                      Contains("analysis.neighbors") && Contains("nearest:0"));
    CHECK_THROWS_WITH(parse("[analysis]\nneighbors = \"delaunay\"\n"),
                      Contains("analysis.neighbors") && Contains("voronoi-weighted, voronoi, cutoff:R"));
    // Lossless through the resolved config.
    Config c;
    c.analysis.neighbors = parse("[analysis]\nneighbors = \"cutoff:1.3999999999999999\"\n").analysis.neighbors;
    CHECK(parse_config(to_toml(c), "r.toml").analysis.neighbors.cutoff == c.analysis.neighbors.cutoff);
}

TEST_CASE("an import scene needs a file", "[config]") {
    CHECK_THROWS_WITH(parse("[scene]\nkind = \"import\"\n"),
                      Contains("scene.import.file") && Contains("required"));
}

TEST_CASE("type_roles maps labels to roles and periodic is 3 booleans", "[config]") {
    const Config c = parse(R"(
[scene.import]
type_roles = { "1" = "free", "2" = "fixed", wall = "fixed", top = "driven" }
periodic = [true, false, true]
)");
    const auto& roles = c.scene.import.type_roles;
    REQUIRE(roles.size() == 4);
    CHECK(roles.at("1") == Role::free);
    CHECK(roles.at("2") == Role::fixed);
    CHECK(roles.at("wall") == Role::fixed);
    CHECK(roles.at("top") == Role::driven);
    CHECK(c.scene.import.periodic == std::array<bool, 3>{true, false, true});

    CHECK_THROWS_WITH(parse("[scene.import]\ntype_roles = { wall = \"wal\" }\n"),
                      Contains("scene.import.type_roles.wall = \"wal\"") && Contains("\"free\", \"fixed\", \"driven\""));
    CHECK_THROWS_WITH(parse("[scene.import]\ntype_roles = { \"3\" = 2 }\n"),
                      Contains("scene.import.type_roles.3 = 2"));
    CHECK_THROWS_WITH(parse("[scene.import]\nperiodic = [true, true]\n"),
                      Contains("scene.import.periodic = [ true, true ]") && Contains("3 booleans"));
    // A [section] form of the table is the same table.
    const Config t = parse("[scene.import.type_roles]\n7 = \"fixed\"\n");
    CHECK(t.scene.import.type_roles.at("7") == Role::fixed);
}

TEST_CASE("config overrides (from --set) are TOML values applied before validation", "[config]") {
    const Config c = parse("[material]\nstiffness = -1\n",
                           {"material.stiffness=700", "time.dt=1e-5", "scene.kind=\"import\"",
                            "scene.import.file = data/start.xyz", "forces.fluid.model=affine",
                            "time.steps = 7", "output.final_frame=false",
                            "scene.import.type_roles.3=fixed", "scene.import.periodic=[false,true,true]"});
    CHECK(c.material.stiffness == 700.0);
    CHECK(c.time.dt == 1e-5);
    CHECK(c.scene.kind == SceneKind::import);
    CHECK(c.scene.import.file == "data/start.xyz");  // a bare word for a string key
    CHECK(c.forces.fluid.model == FluidModel::affine);
    CHECK(c.time.steps == 7);
    CHECK_FALSE(c.output.final_frame);
    CHECK(c.scene.import.type_roles.at("3") == Role::fixed);
    CHECK(c.scene.import.periodic == std::array<bool, 3>{false, true, true});
    CHECK(parse("", {"scene.kind=import", "scene.import.file=a.xyz"}).scene.kind == SceneKind::import);

    // Tables merge: an override adds a label without dropping the file's.
    const Config m = parse("[scene.import]\ntype_roles = { \"1\" = \"free\" }\n", {"scene.import.type_roles.2=driven"});
    CHECK(m.scene.import.type_roles.size() == 2);

    CHECK_THROWS_WITH(parse("", {"material.stifness=700"}),
                      Contains("material.stifness") && Contains("--set") &&
                          Contains("did you mean material.stiffness?"));
    CHECK_THROWS_WITH(parse("", {"materal.mass=1"}), Contains("materal.mass") && Contains("--set"));
    CHECK_THROWS_WITH(parse("", {"time.dt=-1"}),
                      Contains("configs/x.toml") && Contains("time.dt = -1") && Contains("--set"));
    CHECK_THROWS_WITH(parse("", {"time.dt=fast"}), Contains("time.dt = \"fast\"") && Contains("expected a number"));
    CHECK_THROWS_WITH(parse("", {"time.dt"}), Contains("--set time.dt") && Contains("key=value"));
}

TEST_CASE("to_toml is lossless: every field survives a round trip exactly", "[config]") {
    Config a;
    a.material.mass = std::nextafter(2e-5, 1.0);  // one ulp off: needs all 17 digits
    a.material.diameter = 1.0 / 3.0;
    a.material.stiffness = 1e300;
    a.material.drag = 0.0;
    a.scene.kind = SceneKind::import;
    a.scene.box.grains = 12345;
    a.scene.box.volume_fraction = 0.1 + 0.2;
    a.scene.box.seed = 9007199254740993ULL;  // 2^53 + 1: not exact as a double
    a.scene.box.initial_speed = 5e-324;      // smallest subnormal
    a.scene.box.max_overlap = 0.7;
    a.scene.import.file = "data/start \"grains\".xyz";
    a.scene.import.format = FileFormat::lammps;
    a.scene.import.type_roles = {{"1", Role::free}, {"2", Role::fixed}, {"wall top", Role::driven}};
    a.scene.import.periodic = {true, false, false};
    a.forces.gravity = 0.0;
    a.forces.fluid.model = FluidModel::affine;
    a.forces.fluid.shear_rate = -2.0 / 7.0;
    a.forces.fluid.y_ref = -1.5e-3;
    a.time.dt = 2.0 / 45600.0 * 0.3;
    a.time.steps = 0;
    a.neighbor.skin = 1.0;
    a.guard.hard_overlap = 0.123456789012345678;
    a.guard.energy_growth = 12.0;
    a.guard.safe_dt_fraction = 0.05;
    a.output.sample_every = 3;
    a.output.final_frame = false;
    a.scene.cell.phases = {{PhaseKind::deposit, -1}, {PhaseKind::cut, -1}, {PhaseKind::compress, -1},
                           {PhaseKind::shear, 7}, {PhaseKind::relax, -1}, {PhaseKind::shear, -1}};
    a.scene.cell.checkpoint_every = 0;

    const std::string text = to_toml(a);
    INFO(text);
    const Config b = parse_config(text, "resolved.toml");
    CHECK(b.schema_version == a.schema_version);
    CHECK(b.material.mass == a.material.mass);
    CHECK(b.material.diameter == a.material.diameter);
    CHECK(b.material.stiffness == a.material.stiffness);
    CHECK(b.material.drag == a.material.drag);
    CHECK(b.scene.kind == a.scene.kind);
    CHECK(b.scene.box.grains == a.scene.box.grains);
    CHECK(b.scene.box.volume_fraction == a.scene.box.volume_fraction);
    CHECK(b.scene.box.seed == a.scene.box.seed);
    CHECK(b.scene.box.initial_speed == a.scene.box.initial_speed);
    CHECK(b.scene.box.max_overlap == a.scene.box.max_overlap);
    CHECK(b.scene.import.file == a.scene.import.file);
    CHECK(b.scene.import.format == a.scene.import.format);
    CHECK(b.scene.import.type_roles == a.scene.import.type_roles);
    CHECK(b.scene.import.periodic == a.scene.import.periodic);
    CHECK(b.forces.gravity == a.forces.gravity);
    CHECK(b.forces.fluid.model == a.forces.fluid.model);
    CHECK(b.forces.fluid.shear_rate == a.forces.fluid.shear_rate);
    CHECK(b.forces.fluid.y_ref == a.forces.fluid.y_ref);
    CHECK(b.time.dt == a.time.dt);
    CHECK(b.time.steps == a.time.steps);
    CHECK(b.neighbor.skin == a.neighbor.skin);
    CHECK(b.guard.hard_overlap == a.guard.hard_overlap);
    CHECK(b.guard.energy_growth == a.guard.energy_growth);
    CHECK(b.guard.safe_dt_fraction == a.guard.safe_dt_fraction);
    CHECK(b.output.sample_every == a.output.sample_every);
    CHECK(b.output.final_frame == a.output.final_frame);
    CHECK(b.scene.cell.phases == a.scene.cell.phases);
    CHECK(b.scene.cell.checkpoint_every == a.scene.cell.checkpoint_every);
    // Text equality covers any key added to the table after this test was written.
    CHECK(to_toml(b) == text);
    CHECK(to_toml(parse("")) == to_toml(Config{}));
}

TEST_CASE("load_config reads a file, names a missing one, keeps relative paths", "[config]") {
    const std::filesystem::path dir = test::scratch_dir("config");
    const auto file = dir / "run.toml";
    write_file(file, "[scene]\nkind = \"import\"\nimport.file = \"../start.xyz\"\n");
    const Config c = load_config(file, {"time.steps=5"});
    CHECK(c.source == file);
    CHECK(c.scene.import.file == "../start.xyz");
    CHECK(c.time.steps == 5);

    write_file(file, "[material]\nstiffness = -3\n");
    CHECK_THROWS_WITH(load_config(file), Contains(file.string() + ": material.stiffness = -3: must be > 0"));

    const auto missing = dir / "missing.toml";
    CHECK_THROWS_AS(load_config(missing), InputError);
    CHECK_THROWS_WITH(load_config(missing), Contains(missing.string()));
}

TEST_CASE("the markdown key table lists every key once", "[config]") {
    const std::string md = describe_keys_markdown();
    CHECK_THAT(md, Contains("| key | type | unit | default | allowed | meaning |"));
    CHECK_THAT(md, Contains("| `material.stiffness` | float | N/m | `654.0` | > 0 |"));
    CHECK_THAT(md, Contains("| `scene.kind` | string | - | `\"box\"` | \"box\", \"import\", \"cell\" |"));
    for (const char* key : {"material.mass", "material.diameter", "material.drag", "time.dt", "time.steps",
                            "scene.import.type_roles", "scene.import.periodic", "guard.safe_dt_fraction"}) {
        const std::string cell = "| `" + std::string(key) + "` |";
        const auto at = md.find(cell);
        CHECK(at != std::string::npos);
        CHECK(md.find(cell, at + 1) == std::string::npos);
    }
}

// notes/config-keys.md is generated from the key table; this keeps it from
// drifting when a key is added.
TEST_CASE("notes/config-keys.md holds the current key table", "[config]") {
    std::ifstream in(std::string(SHEARCELL_SOURCE_DIR) + "/notes/config-keys.md");
    REQUIRE(in.good());
    const std::string doc{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    INFO("regenerate the table in notes/config-keys.md from shearcell::describe_keys_markdown()");
    CHECK(doc.find(shearcell::describe_keys_markdown()) != std::string::npos);
}

TEST_CASE("every shipped config loads: demo, cell, examples and the paper's set", "[config]") {
    namespace fs = std::filesystem;
    std::size_t n = 0;
    for (const auto& entry : fs::recursive_directory_iterator(fs::path(SHEARCELL_SOURCE_DIR) / "configs")) {
        if (entry.path().extension() != ".toml") continue;
        if (entry.path().stem().string().rfind("ensemble_", 0) == 0) continue;  // ensemble files: test_ensemble.cpp
        INFO(entry.path().string());
        CHECK_NOTHROW((void)shearcell::load_config(entry.path()));
        ++n;
    }
    CHECK(n >= 30);  // demo, cell, examples/box and bed, 24 paper configs, the relax and g = 0 variants
}

TEST_CASE("a stiffness given for the other contact law is refused, not ignored", "[config]") {
    CHECK_THROWS_WITH(parse("[material]\ncontact = \"hertz\"\nstiffness = 1000.0\n"),
                      Contains("configs/x.toml") && Contains("material.stiffness = 1000") &&
                          Contains("material.hertz_stiffness"));
    CHECK_THROWS_WITH(parse("[material]\nhertz_stiffness = 1e5\n"),
                      Contains("material.hertz_stiffness") && Contains("material.contact = \"hertz\""));
    CHECK_THROWS_WITH(parse("[material]\nhertz_overlap = 0.02\n"), Contains("belong to the Hertz law"));
    // Each law with its own key is accepted.
    CHECK(parse("[material]\ncontact = \"hertz\"\nhertz_stiffness = 1e5\nhertz_overlap = 0.02\n").material.hertz_stiffness ==
          1e5);
    CHECK(parse("[material]\nstiffness = 1000.0\n").material.stiffness == 1000.0);
}

// time.dt = "auto" (core/auto_dt.hpp): a number or the one word, kept through
// to_toml, and refused where it has no meaning, naming why.
TEST_CASE("time.dt takes a number or \"auto\", and \"auto\" only where it can be chosen", "[config]") {
    const Config a = parse("[time]\ndt = \"auto\"\nerror_target = 1e-5\nerror_horizon = 20\n");
    CHECK(a.time.dt.automatic);
    CHECK(a.time.error_target == 1e-5);
    CHECK(a.time.error_horizon == 20.0);
    const Config back = parse(to_toml(a));
    CHECK(back.time.dt.automatic);
    CHECK(back.time.error_target == 1e-5);
    CHECK_FALSE(parse("[time]\ndt = 1e-5\n").time.dt.automatic);
    CHECK(parse("[time]\ndt = \"auto\"\n", {"time.dt=2e-5"}).time.dt == 2e-5);
    CHECK_FALSE(parse("[time]\ndt = \"auto\"\n", {"time.dt=2e-5"}).time.dt.automatic);
    CHECK_THROWS_WITH(parse("[time]\ndt = \"fast\"\n"), Contains("time.dt") && Contains("or \"auto\""));
    CHECK_THROWS_WITH(parse("[time]\nerror_target = 0\n"), Contains("time.error_target"));
    // A cell takes it (each phase chooses; tests/protocol/test_cell_auto_dt.cpp),
    // its pour at steps_per_cycle's step; with cvode-bdf grains it is refused.
    const Config cell = parse("[scene]\nkind = \"cell\"\n[time]\ndt = \"auto\"\n");
    CHECK(check_cell_config(cell).dt == 2.0 / 45600.0);
    CHECK_THROWS_WITH(check_cell_config(parse("[scene]\nkind = \"cell\"\n[integrator]\nmethod = \"cvode-bdf\"\n"
                                              "[time]\ndt = \"auto\"\n")),
                      Contains("velocity-Verlet step"));
    // Where dt is not a free Verlet step: cvode-bdf (its own steps) and
    // overdamped grains (forward Euler).
    CHECK_THROWS_WITH(engine_settings(parse("[integrator]\nmethod = \"cvode-bdf\"\n[time]\ndt = \"auto\"\n")),
                      Contains("velocity-Verlet step"));
    CHECK_THROWS_WITH(engine_settings(parse("[scene]\ndynamics = \"overdamped\"\n[time]\ndt = \"auto\"\n")),
                      Contains("velocity-Verlet step"));
}
