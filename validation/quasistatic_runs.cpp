// The quasistatic study's runs (study_quasistatic.cpp has the statistics and
// the report): one seed's variants from its compressed state, and the seeds
// in this process or in child processes.
#include "quasistatic_parts.hpp"

#include "cell_fixture.hpp"

#include "shearcell/core/threads.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/text_file.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace shearcell::validation {

namespace {

// One run's time series (the columns used here).
struct TimeSeries {
    std::vector<double> cycle, phi, phi_occupied, kinetic;
};
TimeSeries read_series(const std::filesystem::path& file) {
    const h5::File f(file, h5::File::Mode::read_only);
    const h5::Group ts = f.root().open_group("timeseries");
    return {ts.read_doubles("cycle"), ts.read_doubles("phi"), ts.read_doubles("phi_occupied"), ts.read_doubles("kinetic")};
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A protocol variant: run_cell resumed from the compress checkpoint with the
// variant's omega, steps per cycle and relax_each_cycle, then a relax phase.
RunResult protocol_run(const CompressedCell& c, const QuasistaticSizes& sz, const Variant& v, const TimeSeries& start,
                       std::size_t free, const std::filesystem::path& dir) {
    Config cfg = c.cfg;
    CellSceneConfig& cc = cfg.scene.cell;
    cc.omega = omega_of(sz, v);
    cc.steps_per_cycle = steps_of(sz, v);
    cc.relax_each_cycle = v.relax;
    cc.checkpoint_every = 0;
    cc.sample_every = 1;
    cc.phases = {{PhaseKind::deposit, -1}, {PhaseKind::cut, -1}, {PhaseKind::compress, -1},
                 {PhaseKind::shear, sz.cycles}, {PhaseKind::relax, -1}};
    const TimeSeries run = read_series(continue_protocol(c, cfg, dir));
    // Rows: cycles 1..C at the cycle ends, then the final relax (at rest).
    RunResult o;
    o.phi_by_cycle.push_back(start.phi.front());
    for (int i = 0; i < sz.cycles; ++i) {
        o.phi_by_cycle.push_back(run.phi[static_cast<std::size_t>(i)]);
        o.kinetic_end += run.kinetic[static_cast<std::size_t>(i)] / static_cast<double>(sz.cycles * static_cast<int>(free));
    }
    o.phi_final = run.phi.back();
    o.compaction = (run.phi.back() - start.phi.front()) / sz.cycles;
    o.compaction_occupied = (run.phi_occupied.back() - start.phi_occupied.front()) / sz.cycles;
    o.dilation_end = run.phi.back() - run.phi[static_cast<std::size_t>(sz.cycles - 1)];
    o.steady = (run.phi[static_cast<std::size_t>(sz.cycles - 1)] - run.phi.front()) / (sz.cycles - 1);
    o.start = run.phi.front() - start.phi.front();
    o.steps = static_cast<double>(sz.cycles * cc.steps_per_cycle);
    return o;
}

// A quasistatic variant: from the compressed state, C cycles of tilt steps
// theta_k = A sin(2 pi k / N), each relaxed to rest (quasistatic_step). Every
// cycle end is at rest at theta = 0, so the end needs no relax phase
// (dilation_end = 0) and the steady measure reads packings at rest.
RunResult quasistatic_run(const CompressedCell& c, const QuasistaticSizes& sz, const Variant& v, const TimeSeries& start) {
    CellSim sim = shear_from(c, CellSimOptions{});
    // The study's reference is the compress run's last row; the engine built from
    // its checkpoint must read the same.
    const double phi0 = voronoi_phi(sim, c).phi;
    if (std::abs(phi0 - start.phi.front()) > 1e-9)
        throw std::logic_error(fmt::format("quasistatic: Voronoi phi {:.9f} from the checkpoint, {:.9f} in the compress run's row",
                                           phi0, start.phi.front()));
    RunResult o;
    o.phi_by_cycle.push_back(start.phi.front());
    const int n = v.quasistatic_steps;
    for (int cycle = 1; cycle <= sz.cycles; ++cycle) {
        for (int k = 1; k <= n; ++k) {
            const double theta = k == n ? 0.0 : sz.amplitude * std::sin(2.0 * std::numbers::pi * k / n);
            o.steps += static_cast<double>(quasistatic_step(sim, c, theta, v.fire, 20.0));  // 20 s: 3 orders above a typical relaxation
        }
        o.phi_by_cycle.push_back(voronoi_phi(sim, c).phi);
        o.kinetic_end += sample(sim, c).kinetic / sz.cycles;
    }
    const double occupied = sample(sim, c).phi_occupied;
    o.phi_final = o.phi_by_cycle.back();
    o.compaction = (o.phi_final - start.phi.front()) / sz.cycles;
    o.compaction_occupied = (occupied - start.phi_occupied.front()) / sz.cycles;
    o.dilation_end = 0.0;
    o.steady = (o.phi_final - o.phi_by_cycle[1]) / (sz.cycles - 1);
    o.start = o.phi_by_cycle[1] - start.phi.front();
    return o;
}

// ---- a seed's file (work/seedN/runs.json) -------------------------------------
// Written by the process that ran the seed, read back by the study; with
// --resume, a seed whose file holds the same setup is not run again. The file
// holds the setup (sizes and variants), the build and the seed's runs.

void write_runs(const SeedRuns& s, const Json& setup, const std::filesystem::path& file) {
    Json j = Json::object();
    j.set("setup", setup).set("version", SHEARCELL_VERSION).set("runs", seed_runs_json(s));
    const std::string text = j.dump() + "\n";
    textio::write_atomically(file, [&](std::FILE* f) {
        if (std::fwrite(text.data(), 1, text.size(), f) != text.size())
            throw InputError(fmt::format("quasistatic: cannot write {}", file.string()));
    });
}

// The seed's runs; InputError when the file cannot be read or holds another setup's runs.
SeedRuns read_runs(const std::filesystem::path& file, const Json& setup, std::size_t variants) {
    std::ifstream f(file);
    std::stringstream text;
    text << f.rdbuf();
    if (!f) throw InputError(fmt::format("quasistatic: cannot read {}", file.string()));
    try {
        const Json j = Json::parse(text.str());
        if (!j.contains("setup") || j.at("setup").dump() != setup.dump())
            throw InputError(fmt::format("quasistatic: {} holds the runs of another setup (sizes, seeds or variants) than "
                                         "this run's: remove it, or run without --resume",
                                         file.string()));
        return seed_runs_from_json(j.at("runs"), variants);
    } catch (const InputError&) {
        throw;
    } catch (const std::runtime_error& e) {
        throw InputError(fmt::format("quasistatic: {}: {}", file.string(), e.what()));
    }
}

}  // namespace

SeedRuns run_seed(const QuasistaticSizes& sz, const std::vector<Variant>& variants, std::uint64_t seed,
                  const std::filesystem::path& work) {
    SeedRuns out;
    out.seed = seed;
    const auto t0 = std::chrono::steady_clock::now();
    Config base = cell_config(sz.edge, sz.amplitude, sz.omega, sz.steps, seed);
    base.analysis.enabled = true;  // the Voronoi phi after compress (row 0)
    const std::filesystem::path seed_dir = work / fmt::format("seed{}", seed);
    const CompressedCell c = compressed_cell(base, seed_dir / "compress");
    out.deposit_seconds = seconds_since(t0);
    const TimeSeries start = read_series(seed_dir / "compress" / "run.h5");
    for (const Role role : c.state.grains.role) out.free += role == Role::free ? 1 : 0;
    out.per.resize(variants.size());
    out.complete = true;
    for (std::size_t v = 0; v < variants.size(); ++v) {
        const auto t1 = std::chrono::steady_clock::now();
        RunResult& o = out.per[v];
        try {
            o = variants[v].quasistatic_steps > 0
                    ? quasistatic_run(c, sz, variants[v], start)
                    : protocol_run(c, sz, variants[v], start, out.free, seed_dir / fmt::format("variant{}", v));
        } catch (const std::runtime_error& err) {
            // A guard stopped it (containment, overlap, not at rest: BlowUpError), or the
            // analysis refused a cycle end (InputError): reported; the seed is left out.
            out.stopped.push_back({fmt::format("{}", seed), variants[v].name, err.what()});
            out.complete = false;
            break;
        }
        o.seconds = seconds_since(t1);
        fmt::print("quasistatic: seed {} {}: compaction {:.3e} (occupied {:.3e}) per cycle, {:.1f} s\n", seed,
                   variants[v].name, o.compaction, o.compaction_occupied, o.seconds);
        std::fflush(stdout);
    }
    return out;
}

std::vector<SeedRuns> run_seeds(const QuasistaticSizes& sz, const std::vector<Variant>& variants, const std::filesystem::path& work,
                                int jobs, bool resume) {
    const Json setup = quasistatic_setup_json(sz, variants);
    std::filesystem::create_directories(work);
    const auto dir_of = [&](std::uint64_t seed) { return work / fmt::format("seed{}", seed); };
    const auto file_of = [&](std::uint64_t seed) { return dir_of(seed) / "runs.json"; };
    // The seeds to run: all, or with --resume those without a finished file
    // (a seed whose file holds another setup is refused, before anything runs).
    std::vector<std::uint64_t> todo;
    for (const std::uint64_t seed : sz.seeds) {
        if (resume && std::filesystem::is_regular_file(file_of(seed))) {
            (void)read_runs(file_of(seed), setup, variants.size());
            fmt::print("quasistatic: seed {}: its runs are in {} (--resume), not run again\n", seed, file_of(seed).string());
            continue;
        }
        todo.push_back(seed);
    }
    std::fflush(stdout);
    // A seed starts from a clean directory (an interrupted run's files of it are gone).
    const auto clean = [&](std::uint64_t seed) {
        std::filesystem::remove_all(dir_of(seed));
        std::filesystem::create_directories(dir_of(seed));
    };
    if (jobs <= 1) {
        for (const std::uint64_t seed : todo) {
            clean(seed);
            write_runs(run_seed(sz, variants, seed, work), setup, file_of(seed));
        }
    } else {
        std::map<pid_t, std::uint64_t> running;
        std::vector<std::string> failed;
        const auto wait_one = [&] {
            int status = 0;
            const pid_t pid = ::wait(&status);
            if (pid < 0) throw std::runtime_error("quasistatic: wait() failed with children running");
            const std::uint64_t seed = running.at(pid);
            running.erase(pid);
            if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
                failed.push_back(fmt::format("seed {}: {}", seed,
                                             WIFEXITED(status) ? fmt::format("exit status {}", WEXITSTATUS(status))
                                                               : fmt::format("signal {}", WTERMSIG(status))));
        };
        for (const std::uint64_t seed : todo) {
            if (static_cast<int>(running.size()) >= jobs) wait_one();
            clean(seed);
            std::fflush(stdout);
            std::fflush(stderr);
            const pid_t pid = ::fork();
            if (pid < 0) throw std::runtime_error("quasistatic: fork() failed");
            if (pid == 0) {
                // OpenMP's thread pool does not survive fork(): a child that starts a
                // parallel region after the parent ran one hangs (libgomp). Each seed's
                // process runs on one thread; --jobs is their parallelism.
                set_default_threads(1);
                int code = 0;
                try {
                    write_runs(run_seed(sz, variants, seed, work), setup, file_of(seed));
                } catch (const std::exception& e) {
                    std::fprintf(stderr, "quasistatic: seed %llu: %s\n", static_cast<unsigned long long>(seed), e.what());
                    code = 1;
                }
                std::fflush(stdout);
                std::fflush(stderr);
                ::_exit(code);  // not exit(): the parent's atexit handlers (HDF5's) are the parent's
            }
            running[pid] = seed;
        }
        while (!running.empty()) wait_one();
        if (!failed.empty())
            throw BlowUpError(fmt::format("quasistatic: a seed's process failed ({}); its message is on stderr above",
                                          fmt::join(failed, "; ")));
    }
    std::vector<SeedRuns> out;
    for (const std::uint64_t seed : sz.seeds) out.push_back(read_runs(file_of(seed), setup, variants.size()));
    return out;
}

// ---- the runs file (DIR/quasistatic.runs.json and the child processes') ----------

namespace {

const std::initializer_list<std::pair<const char*, double RunResult::*>> result_fields{
    {"compaction", &RunResult::compaction},
    {"compaction_occupied", &RunResult::compaction_occupied},
    {"steady", &RunResult::steady},
    {"start", &RunResult::start},
    {"kinetic_end", &RunResult::kinetic_end},
    {"steps", &RunResult::steps},
    {"dilation_end", &RunResult::dilation_end},
    {"phi_final", &RunResult::phi_final},
    {"seconds", &RunResult::seconds},
};

}  // namespace

Json seed_runs_json(const SeedRuns& s) {
    Json j = Json::object(), per = Json::array(), stopped = Json::array();
    j.set("seed", static_cast<std::int64_t>(s.seed)).set("complete", s.complete);
    j.set("free", static_cast<std::int64_t>(s.free)).set("deposit_seconds", s.deposit_seconds);
    for (const RunResult& o : s.per) {
        Json r = Json::object();
        for (const auto& [name, m] : result_fields) r.set(name, o.*m);
        r.set("phi_by_cycle", o.phi_by_cycle);
        per.push(std::move(r));
    }
    for (const auto& row : s.stopped) {
        Json r = Json::object();
        r.set("variant", row[1]).set("message", row[2]);
        stopped.push(std::move(r));
    }
    j.set("per", std::move(per)).set("stopped", std::move(stopped));
    return j;
}

SeedRuns seed_runs_from_json(const Json& j, std::size_t variants) {
    SeedRuns s;
    s.seed = static_cast<std::uint64_t>(j.at("seed").num());
    s.complete = j.at("complete").flag();
    s.free = static_cast<std::size_t>(j.at("free").num());
    s.deposit_seconds = j.at("deposit_seconds").num();
    const Json& per = j.at("per");
    if (per.size() != variants)
        throw InputError(fmt::format("quasistatic: seed {} has {} variants' results, the study {}", s.seed, per.size(), variants));
    for (std::size_t v = 0; v < per.size(); ++v) {
        RunResult o;
        for (const auto& [name, m] : result_fields) o.*m = per[v].at(name).num();
        o.phi_by_cycle = per[v].at("phi_by_cycle").nums();
        s.per.push_back(std::move(o));
    }
    for (std::size_t i = 0; i < j.at("stopped").size(); ++i) {
        const Json& r = j.at("stopped")[i];
        s.stopped.push_back({fmt::format("{}", s.seed), r.at("variant").str(), r.at("message").str()});
    }
    return s;
}

Json quasistatic_setup_json(const QuasistaticSizes& sz, const std::vector<Variant>& variants) {
    std::vector<double> seeds;
    for (const std::uint64_t s : sz.seeds) seeds.push_back(static_cast<double>(s));
    Json j = Json::object(), vs = Json::array();
    j.set("edge", sz.edge).set("amplitude", sz.amplitude).set("omega", sz.omega).set("steps", sz.steps);
    j.set("cycles", sz.cycles).set("seeds", seeds);
    for (const Variant& v : variants) {
        Json o = Json::object();
        o.set("name", v.name).set("shift", v.shift).set("relax", v.relax).set("quasistatic_steps", v.quasistatic_steps);
        o.set("fire", v.fire);
        vs.push(std::move(o));
    }
    j.set("variants", std::move(vs));
    return j;
}

void quasistatic_setup_from_json(const Json& j, QuasistaticSizes& sz, std::vector<Variant>& variants) {
    sz.edge = j.at("edge").num();
    sz.amplitude = j.at("amplitude").num();
    sz.omega = j.at("omega").num();
    sz.steps = static_cast<std::int64_t>(j.at("steps").num());
    sz.cycles = static_cast<int>(j.at("cycles").num());
    sz.seeds.clear();
    for (const double s : j.at("seeds").nums()) sz.seeds.push_back(static_cast<std::uint64_t>(s));
    variants.clear();
    const Json& vs = j.at("variants");
    for (std::size_t i = 0; i < vs.size(); ++i)
        variants.push_back({vs[i].at("name").str(), static_cast<int>(vs[i].at("shift").num()), vs[i].at("relax").flag(),
                            static_cast<int>(vs[i].at("quasistatic_steps").num()), vs[i].at("fire").flag()});
}

}  // namespace shearcell::validation
