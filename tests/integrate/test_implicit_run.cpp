// `shearcell run` with integrator.method = "cvode-bdf" and scene.dynamics =
// "overdamped": the same time series, the ledger, the CVODE/KLU statistics as
// attributes of /integrator; refusals that name the key.
#include "shearcell/app/commands.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace shearcell;
using Catch::Matchers::Contains;

namespace {

// 60 grains compressed (phi = 0.66, FIRE-relaxed only to 2e-2 d overlaps) in a
// periodic box, relaxing overdamped: the stored spring energy goes into drag.
const char* const overdamped_box = R"([scene]
dynamics = "overdamped"
[scene.box]
grains = 60
volume_fraction = 0.66
max_overlap = 0.02
seed = 4
[forces]
gravity = 0.0
[time]
dt = 2e-7
steps = 10
[output]
sample_every = 2
[integrator]
method = "cvode-bdf"
rtol = 1e-7
atol = 1e-9
)";

fs::path write_file(const fs::path& p, const std::string& text) {
    std::ofstream(p) << text;
    return p;
}

RunOptions options(const fs::path& config, const fs::path& out, std::vector<std::string> overrides = {}) {
    RunOptions o;
    o.config = config;
    o.out = out;
    o.overrides = std::move(overrides);
    o.force = true;
    return o;
}

}  // namespace

TEST_CASE("run with cvode-bdf writes the time series, a closed ledger and the integrator statistics",
          "[integrate][implicit][app]") {
    const fs::path dir = test::scratch_dir("implicit_run");
    const fs::path cfg = write_file(dir / "od.toml", overdamped_box);
    REQUIRE(run_command(options(cfg, dir / "out")) == 0);
    const h5::File f(dir / "out" / "run.h5", h5::File::Mode::read_only);
    CHECK(f.root().attr_string("status") == "completed");
    const h5::Group g = f.root().open_group("integrator");
    CHECK(g.attr_string("method") == "cvode-bdf");
    CHECK(g.attr_string("dynamics") == "overdamped");
    CHECK(g.attr_double("rtol") == 1e-7);
    const std::int64_t steps = g.attr_int("steps");
    CHECK(steps > 0);
    CHECK(g.attr_int("nonlinear_iters") >= steps);
    CHECK(g.attr_int("pattern_rebuilds") >= 1);
    CHECK(g.attr_int("factorizations") >= g.attr_int("pattern_rebuilds"));
    CHECK(g.attr_int("jacobian_nnz") > 0);
    CHECK(g.attr_int("linear_iters") == 0);  // KLU is direct
    // The same columns as a Verlet run; the ledger closes to the tolerance and
    // the overdamped kinetic energy is zero.
    const h5::Group ts = f.root().open_group("timeseries");
    CHECK_THAT(ts.attr_string("columns"), Contains("ledger_residual") && Contains("drag_dissipated"));
    const std::vector<double> kinetic = ts.read_doubles("kinetic");
    const std::vector<double> residual = ts.read_doubles("ledger_residual");
    const std::vector<double> spring = ts.read_doubles("spring");
    const std::vector<double> drag = ts.read_doubles("drag_dissipated");
    REQUIRE(spring.size() == 6);
    for (const double k : kinetic) CHECK(k == 0.0);
    CHECK(spring.back() < spring.front());  // relaxing
    CHECK(drag.back() > 0.0);
    for (const double r : residual) CHECK(std::abs(r) < 1e-5 * spring.front());
}

TEST_CASE("run refuses what the implicit path does not cover, naming the key", "[integrate][implicit][app]") {
    const fs::path dir = test::scratch_dir("implicit_refusals");
    const fs::path cfg = write_file(dir / "od.toml", overdamped_box);
    // An unknown method names the key and the choices.
    CHECK_THROWS_WITH(run_command(options(cfg, dir / "a", {"integrator.method=rk4"})),
                      Contains("integrator.method") && Contains("cvode-bdf"));
    // Forward Euler above b/k, overdamped without drag.
    CHECK_THROWS_WITH(run_command(options(cfg, dir / "b", {"integrator.method=verlet", "time.dt=1e-5"})),
                      Contains("forward Euler") && Contains("b/k"));
    CHECK_THROWS_WITH(run_command(options(cfg, dir / "c", {"material.drag=0"})), Contains("material.drag > 0"));
    // The shear cell with overdamped grains; and with cvode-bdf and a wall method of its own.
    const std::vector<std::string> cell{"scene.kind=cell", "forces.gravity=9.81"};
    CHECK_THROWS_AS(run_command(options(cfg, dir / "d", cell)), InputError);
    CHECK_THROWS_WITH(run_command(options(cfg, dir / "d", cell)), Contains("scene.dynamics"));
    const std::vector<std::string> euler{"scene.kind=cell", "forces.gravity=9.81", "scene.dynamics=inertial",
                                         "scene.cell.wall_method=explicit-euler"};
    CHECK_THROWS_WITH(run_command(options(cfg, dir / "e", euler)), Contains("scene.cell.wall_method"));
    CHECK_FALSE(fs::exists(dir / "e" / "run.h5"));  // refused before any output
}

TEST_CASE("the overdamped bed example parses into a cvode-bdf run", "[integrate][implicit][app]") {
    const Config c = load_config(fs::path(SHEARCELL_SOURCE_DIR) / "configs/examples/bed_overdamped.toml");
    CHECK(c.integrator.method == IntegratorMethod::cvode_bdf);
    CHECK(c.scene.dynamics == Dynamics::overdamped);
}
