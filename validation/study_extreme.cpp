// Study 6: stiff and extreme cases. Each case is a real run (the CLI's
// run_command on a config written here, or an engine for the stability limit);
// it either runs correctly or stops with an error naming its cause, and the
// table says which. Every output file a case leaves is scanned for non-finite
// numbers (none may be there). Staged: extreme_runs runs the cases,
// extreme_analysis judges them (the runs file DIR/extreme.runs.json).
#include "study.hpp"

#include "shearcell/app/commands.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/core/packing.hpp"
#include "shearcell/io/hdf5_file.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <functional>
#include <random>

namespace shearcell::validation {

namespace {

struct Outcome {
    bool ran = false;
    std::string kind;     // "ran", "InputError", "BlowUpError"
    std::string message;  // the error, or a summary of the run
    std::size_t non_finite = 0;  // non-finite numbers found in the output file
    bool output = false;         // an output file was left
};

// Counts non-finite values in every dataset of the time series and frames.
std::size_t count_non_finite(const std::filesystem::path& file) {
    const h5::File f(file, h5::File::Mode::read_only);
    std::size_t bad = 0;
    const h5::Group ts = f.root().open_group("timeseries");
    for (const std::string& c : ts.members())
        for (const double v : ts.read_doubles(c)) bad += std::isfinite(v) ? 0 : 1;
    const h5::Group frames = f.root().open_group("frames");
    for (const std::string& fr : frames.members())
        for (const char* d : {"position", "velocity"})
            for (const double v : frames.read_doubles(fr + "/" + d)) bad += std::isfinite(v) ? 0 : 1;
    return bad;
}

Outcome run_case(const std::filesystem::path& dir, const std::string& toml) {
    std::filesystem::create_directories(dir);
    {
        std::ofstream(dir / "case.toml") << toml;
    }
    RunOptions o;
    o.config = dir / "case.toml";
    o.out = dir / "out";
    o.force = true;
    Outcome r;
    try {
        (void)run_command(o);
        r.ran = true;
        r.kind = "ran";
    } catch (const InputError& e) {
        r.kind = "InputError";
        r.message = e.what();
    } catch (const BlowUpError& e) {
        r.kind = "BlowUpError";
        r.message = e.what();
    }
    for (const char* name : {"run.h5", "run.h5.tmp"})
        if (std::filesystem::exists(o.out / name)) {
            r.output = true;
            r.non_finite += count_non_finite(o.out / name);
        }
    return r;
}

// The largest angular frequency of the contact network of a packing:
// omega_max^2 = lambda_max(K) / m, K the 3N x 3N stiffness matrix of the
// overlapping pairs (blocks k [r r^T + (1 - d/r)(I - r r^T)], the linear
// spring's Hessian), from a dense eigen-solve (N is small here).
double omega_max(const Grains& g, const Box& box, const Material& mat) {
    const auto n = g.cols();
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 * n, 3 * n);
    const double d = mat.diameter, k = mat.stiffness;
    for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = i + 1; j < n; ++j) {
            const Eigen::Vector3d r = box.min_image(Eigen::Vector3d(g.x.col(i) - g.x.col(j)));
            const double len = r.norm();
            if (len >= d) continue;
            const Eigen::Vector3d u = r / len;
            const Eigen::Matrix3d uu = u * u.transpose();
            const Eigen::Matrix3d b = k * (uu + (1.0 - d / len) * (Eigen::Matrix3d::Identity() - uu));
            K.block<3, 3>(3 * i, 3 * i) += b;
            K.block<3, 3>(3 * j, 3 * j) += b;
            K.block<3, 3>(3 * i, 3 * j) -= b;
            K.block<3, 3>(3 * j, 3 * i) -= b;
        }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(K, Eigen::EigenvaluesOnly);
    return std::sqrt(es.eigenvalues().maxCoeff() / mat.mass);
}

// b = g = 0 packing stepped at dt: velocity-Verlet is stable below 2/omega_max.
// The energy guard is off (near the limit the stable scheme's energy error is
// large but bounded: the modes near omega_max oscillate with amplitude factor
// 1/sqrt(1 - (omega dt/2)^2)), so what is measured is whether the energy stays
// bounded: max/initial over the run. Above the limit it grows geometrically
// until the overlap or non-finite guard stops the run.
struct StabilityRun {
    bool stopped = false;
    std::string message;
    double growth = 0.0;      // max energy / initial energy
    int steps = 0;            // steps taken (fewer than asked where a guard stopped it)
    double omega_end = 0.0;   // rad/s: omega_max of the network at the end (completed runs)
};

StabilityRun run_at(const Scene& scene, double dt, int steps) {
    StabilityRun out;
    Engine e(scene, EngineSettings{dt, 0.1 * scene.material.diameter, 0.9, 1e12});
    const double e0 = e.ledger().mechanical();
    double emax = e0;
    try {
        for (; out.steps < steps; ++out.steps) {
            e.step();
            emax = std::max(emax, e.ledger().mechanical());
        }
        out.omega_end = omega_max(e.grains(), scene.box, scene.material);
    } catch (const BlowUpError& err) {
        out.stopped = true;
        out.message = err.what();
    }
    out.growth = emax / e0;
    return out;
}

std::string short_message(const Outcome& o) {
    std::string m = o.ran ? "completed" : o.message;
    if (m.size() > 220) m = m.substr(0, 217) + "...";
    return m;  // md_table escapes its '|' (dt |dQ/ds| / b_w)
}

}  // namespace

// The runs: every case's outcome and the stability ladder (no judgement).
Json extreme_runs(const StudyContext& ctx) {
    const bool q = ctx.quick();
    // A small cell at the paper's dt (omega = 10 pi with 4560 steps per cycle is
    // the paper's 4.386e-5 s); one cycle.
    const double edge = q ? 5.0 : 8.0;
    const std::string cell = fmt::format(
        "[scene]\nkind = \"cell\"\n[scene.cell]\nedge = {}\nseed = 2\nomega = {}\nsteps_per_cycle = {}\ncycles = 1\n"
        "checkpoint_every = 0\n",
        edge, q ? 31.41592653589793 : 3.141592653589793, q ? 4560 : 45600);
    const std::string box = "[scene.box]\ngrains = 200\nvolume_fraction = 0.6\nseed = 3\ninitial_speed = 0.05\n"
                            "[forces]\ngravity = 0.0\n[time]\nsteps = 2000\n[output]\nsample_every = 100\n";
    struct Case {
        std::string name, toml, expect;  // expect: "run", "stop", or "either"
        std::string cause;               // a word the stop message must contain
    };
    const std::vector<Case> cases{
        {"k x 1e4 at the paper's dt (cell)", cell + "[material]\nstiffness = 6.54e6\n", "stop", "stability limit"},
        {"k x 1e4 at the paper's dt (box)", box + "[material]\nstiffness = 6.54e6\n", "stop", "stability limit"},
        {"b = 0 (box)", box + "[material]\ndrag = 0.0\n", "run", ""},
        {"b = 0 (cell: nothing brings the pour to rest)", cell + "[material]\ndrag = 0.0\n", "stop", "material.drag"},
        {"g = 0 from the start (cell: nothing pours)", cell + "[forces]\ngravity = 0.0\n", "stop", "gravity"},
        {"g = 0 after the deposit (cell)", cell + "gravity_after_deposit = false\n", "run", ""},
        {"P x 100 (cell)", cell + "pressure = 95400.0\n", "either", "overlap"},
        {"A = 0.2 (cell)", cell + "amplitude = 0.2\n", "either", ""},
        {"10 grains (box)", "[scene.box]\ngrains = 10\nvolume_fraction = 0.5\n[forces]\ngravity = 0.0\n", "stop", "box"},
        {"explicit-Euler wall at the paper's dt (cell)", cell + "wall_method = \"explicit-euler\"\n", "stop", "explicit-euler"},
        {"CVODE wall at the paper's dt (cell)", cell, "run", ""},
    };
    Json out = Json::object(), table = Json::array(), ladder = Json::array();
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const Case& c = cases[i];
        const Outcome o = run_case(ctx.work / fmt::format("case{}", i), c.toml);
        Json j = Json::object();
        j.set("case", c.name).set("expected", c.expect).set("cause", c.cause).set("ran", o.ran).set("outcome", o.kind);
        j.set("message", o.message).set("output", o.output).set("non_finite", static_cast<std::int64_t>(o.non_finite));
        table.push(std::move(j));
    }

    // dt around the stability limit of the contact network, 2 / omega_max.
    Scene scene;
    scene.material = Material{};
    scene.gravity = 0.0;
    scene.material.drag = 0.0;
    scene.grains.resize(q ? 60 : 150);
    scene.box = cubic_box(scene.grains.size(), scene.material.diameter, 0.70);
    (void)random_packing(scene.grains, scene.box, scene.material, 0.05, 5, 1e-6);
    random_velocities(scene.grains, 1e-3, 6);
    const double w = omega_max(scene.grains, scene.box, scene.material);
    const double limit = 2.0 / w, binary = 2.0 / std::sqrt(2.0 * scene.material.stiffness / scene.material.mass);
    // A ladder of time steps around the linear estimate: where does the run
    // stop being bounded? The contact network changes as grains move (contacts
    // open and close), so its omega_max wanders; the transition is expected
    // near, not exactly at, the initial estimate.
    for (const double f : {0.5, 0.7, 0.8, 0.9, 1.0, 1.1, 1.25}) {
        const StabilityRun run = run_at(scene, f * limit, 4000);
        Json j = Json::object();
        j.set("factor", f).set("stopped", run.stopped).set("message", run.message).set("growth", run.growth);
        j.set("steps", run.steps).set("omega_end", run.omega_end);
        ladder.push(std::move(j));
    }
    out.set("edge", edge).set("cases", std::move(table)).set("ladder_grains", static_cast<std::int64_t>(scene.grains.size()));
    out.set("omega_max", w).set("stability_limit_dt", limit).set("binary_limit_dt", binary).set("ladder", std::move(ladder));
    return out;
}

// The analysis: whether each case came out as it must, and where the ladder
// stops being bounded.
StudyResult extreme_analysis(const Json& in, const StudyContext& ctx) {
    StudyResult r;
    const bool q = ctx.quick();
    const double w = in.at("omega_max").num(), limit = in.at("stability_limit_dt").num();
    const double binary = in.at("binary_limit_dt").num();
    std::vector<std::vector<std::string>> rows;
    Json table = Json::array();
    std::size_t bad_numbers = 0, wrong = 0;
    const Json& cases = in.at("cases");
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const Json& c = cases[i];
        Outcome o;
        o.ran = c.at("ran").flag();
        o.kind = c.at("outcome").str();
        o.message = c.at("message").str();
        o.output = c.at("output").flag();
        o.non_finite = static_cast<std::size_t>(c.at("non_finite").num());
        const std::string& expect = c.at("expected").str();
        const std::string& cause = c.at("cause").str();
        bad_numbers += o.non_finite;
        const bool cause_named = cause.empty() || o.message.find(cause) != std::string::npos;
        const bool as_expected = (expect == "run" && o.ran) || (expect == "stop" && !o.ran && cause_named) ||
                                 (expect == "either" && (o.ran || (!o.message.empty() && cause_named)));
        wrong += as_expected ? 0 : 1;
        rows.push_back({c.at("case").str(), o.ran ? "ran" : "stopped (" + o.kind + ")", short_message(o),
                        o.output ? fmt::format("{}", o.non_finite) : "no file", as_expected ? "yes" : "**no**"});
        Json j = Json::object();
        j.set("case", c.at("case").str()).set("outcome", o.kind).set("message", o.message).set("non_finite", static_cast<std::int64_t>(o.non_finite));
        j.set("expected", expect).set("as_expected", as_expected);
        table.push(std::move(j));
    }
    // Bounded: the largest mechanical energy below 10 times the initial. A
    // stable step amplifies a mode's energy by at most 1/(1 - (omega dt/2)^2)
    // (5.3 at 0.9 of the limit); past the limit a mode grows geometrically.
    constexpr double bounded_growth = 10.0;
    std::vector<double> factors, growth, stopped;                     // per factor: max energy / initial; 1 if stopped
    std::vector<double> ran_f, ran_growth, stopped_f, stopped_growth;  // the plot's two series
    double first_unstable = 0.0, last_stable = 0.0;
    double wander_lo = 1e300, wander_hi = 0.0;  // omega_max at the end of the completed runs / the initial
    const Json& ladder = in.at("ladder");
    for (std::size_t i = 0; i < ladder.size(); ++i) {
        const Json& run = ladder[i];
        const double f = run.at("factor").num(), g = run.at("growth").num(), omega_end = run.at("omega_end").num();
        const bool was_stopped = run.at("stopped").flag();
        const bool bounded = !was_stopped && g < bounded_growth;
        factors.push_back(f);
        growth.push_back(g);
        stopped.push_back(was_stopped ? 1.0 : 0.0);
        (was_stopped ? stopped_f : ran_f).push_back(f);
        (was_stopped ? stopped_growth : ran_growth).push_back(g);  // a stopped run: the energy at its stop
        if (bounded && first_unstable == 0.0) last_stable = f;
        if (!bounded && first_unstable == 0.0) first_unstable = f;
        if (!was_stopped) {
            wander_lo = std::min(wander_lo, omega_end / w);
            wander_hi = std::max(wander_hi, omega_end / w);
        }
        rows.push_back({fmt::format("dt = {} x 2/omega_max (packing, b = g = 0)", f), was_stopped ? "stopped (BlowUpError)" : "ran",
                        was_stopped ? fmt::format("after {:.0f} steps, the energy up to {:.3g} times the initial: {}",
                                                  run.at("steps").num(), g, run.at("message").str().substr(0, 200))
                                    : fmt::format("energy max/initial {:.4g} over 4000 steps{}; omega_max at the end {:.3f} "
                                                  "of the initial", g, bounded ? "" : ": unbounded", omega_end / w),
                        "-", "-"});
    }

    r.plots.push_back({"extreme_stability.png", "Velocity-Verlet near the stability limit of the contact network",
                       "dt / (2 / omega_max)", "max energy / initial energy", false, true,
                       {{"ran 4000 steps", ran_f, ran_growth, "o-"},
                        {"stopped by the guard (energy at the stop)", stopped_f, stopped_growth, "x"}}});

    r.markdown = fmt::format(
        "Each case is a run of `shearcell run` on a config written by the study ({} cell, L = {} d, one cycle at "
        "the paper's dt; a 200-grain periodic box), or, for the stability limit, an engine stepping a packing of "
        "{} grains at phi = 0.70 (b = g = 0, energy guard off: boundedness is what is measured) for 4000 steps. omega_max = {:.4g} rad/s from the eigenvalues of the "
        "contact network's stiffness matrix, so 2/omega_max = {:.4g} s, below the binary-contact limit "
        "2/sqrt(2k/m) = {:.4g} s that `run` refuses: a dense network is stiffer than one pair. \"Expected\" says "
        "whether the outcome is the right one: a run that must work ran, a run that cannot work stopped with its "
        "cause named.\n\n{}\n",
        q ? "quick:" : "full:", in.at("edge").num(), in.at("ladder_grains").num(), w, limit, binary,
        md_table({"case", "outcome", "message", "non-finite numbers in the output", "expected"}, rows));
    r.markdown += fmt::format(
        "\nBounded means the largest mechanical energy stays below {} times the initial over the run (a stable step "
        "amplifies a mode's energy by at most 1/(1 - (omega dt/2)^2), 5.3 at 0.9 of the limit). The largest "
        "bounded step of the ladder is {} x 2/omega_max and the first unbounded one {} x the estimate from the "
        "initial contact network. At the end of the completed runs omega_max is {:.3f} to {:.3f} times the "
        "initial: {}. A run past the limit is stopped by a guard, with no NaN written.\n",
        bounded_growth, last_stable, first_unstable, wander_lo, wander_hi,
        wander_hi - wander_lo < 0.01 && std::abs(wander_lo - 1.0) < 0.01
            ? "the network hardly changes over the runs, so the transition is where the fixed-network estimate puts it"
            : "the network changes as contacts open and close (the packing is compressed, overlaps up to 0.05 d, and "
              "rearranges as it expands), which moves the limit");
    const auto n_cases = static_cast<double>(cases.size());
    r.check("expected_outcomes", fmt::format("cases with the expected outcome (of {})", cases.size()),
            n_cases - static_cast<double>(wrong), n_cases, n_cases,
            "all", "each case either runs or stops naming its cause");
    r.check("nonfinite_outputs", "non-finite numbers in any output file", static_cast<double>(bad_numbers), 0.0, 0.0, "0",
            "no NaN ever reaches an output file");
    r.json.set("cases", std::move(table)).set("omega_max", w).set("stability_limit_dt", limit).set("binary_limit_dt", binary);
    r.check("largest_stable_dt", "largest stable dt of the ladder, in units of 2/omega_max", last_stable, 0.7, 1.1, "[0.7, 1.1]",
            "velocity-Verlet is stable below 2/omega_max for a fixed network; the network can change as contacts "
            "open and close, which would move the limit (the ladder's steps are 0.1 to 0.2 apart; omega_max at "
            "the end of the completed runs is in the text)");
    r.check("first_unbounded_dt", "first unbounded dt of the ladder, in units of 2/omega_max", first_unstable, 0.8, 1.25, "[0.8, 1.25]",
            "as above: past the limit a mode's energy grows geometrically until a guard stops the run (the table "
            "gives the energy it reached and the step)");
    r.json.set("omega_end_over_initial", std::vector<double>{wander_lo, wander_hi});
    r.json.set("ladder_factors", factors).set("ladder_growth", growth).set("ladder_stopped", stopped);
    return r;
}

}  // namespace shearcell::validation
