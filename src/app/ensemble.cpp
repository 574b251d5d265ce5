// `shearcell ensemble FILE` (app/ensemble.hpp): the ensemble file, the
// members' directories, the manifest, and the serial and --jobs ways of
// running; the MPI way is src/app/ensemble_mpi.cpp.
#include "shearcell/app/ensemble.hpp"

#include "shearcell/app/commands.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/core/interrupt.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/text_file.hpp"
#include "shearcell/io/toml_text.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <map>
#include <spawn.h>
#include <sstream>
#include <csignal>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace shearcell {

namespace fs = std::filesystem;

const char* to_string(MemberStatus s) {
    switch (s) {
        case MemberStatus::pending: return "pending";
        case MemberStatus::running: return "running";
        case MemberStatus::done: return "done";
        case MemberStatus::failed: return "failed";
    }
    return "?";
}

namespace {

// ---- the ensemble file --------------------------------------------------------

struct Leaf {
    std::string key;
    const toml::node* node;
    toml::source_position where;
};

// Every non-table value below `t`, with its dotted key.
void leaves(const toml::table& t, const std::string& prefix, std::vector<Leaf>& out) {
    for (auto&& [k, n] : t) {
        const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (const auto* sub = n.as_table())
            leaves(*sub, key, out);
        else
            out.push_back({key, &n, n.source().begin});
    }
}

// The short names of the keys a member's name is made of; other keys use
// their last component ("steps_per_cycle4560").
std::string name_part(const std::string& key, const toml::node& value) {
    static const std::map<std::string, std::string> abbrev{
        {"scene.cell.edge", "L"},       {"scene.cell.amplitude", "A"}, {"scene.cell.seed", "s"},
        {"scene.cell.omega", "w"},      {"scene.cell.pressure", "P"},  {"material.stiffness", "k"},
        {"material.hertz_stiffness", "kh"}, {"time.dt", "dt"}};
    const auto it = abbrev.find(key);
    std::string text = it != abbrev.end() ? it->second : key.substr(key.rfind('.') + 1);
    if (const auto* f = value.as_floating_point())
        text += fmt::format("{}", f->get());  // 13, 0.05, 0.0833
    else if (const auto* s = value.as_string())
        text += s->get();
    else
        text += toml_text(value);
    for (char& c : text)
        if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '.' && c != '-' && c != '+') c = '_';
    return text;
}

}  // namespace

Ensemble load_ensemble(const fs::path& file) {
    const std::string where = file.string();
    toml::table root;
    try {
        root = toml::parse_file(where);
    } catch (const toml::parse_error& e) {
        throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", where, e.source().begin.line,
                                     e.source().begin.column, e.description()));
    }
    for (auto&& [k, n] : root)
        if (k.str() != "ensemble" && k.str() != "set" && k.str() != "grid")
            throw InputError(fmt::format("{}: unknown table or key '{}' (an ensemble file has [ensemble], [set] "
                                         "and [grid])", where, k.str()));
    const toml::table* head = root["ensemble"].as_table();
    if (head == nullptr || !(*head)["base"].is_string())
        throw InputError(where + ": [ensemble] base = \"CONFIG.toml\" is required (the config every member starts from)");
    for (auto&& [k, n] : *head)
        if (k.str() != "base") throw InputError(fmt::format("{}: unknown key ensemble.{}", where, k.str()));
    Ensemble ens;
    ens.file = file;
    ens.base = file.parent_path() / fs::path(*(*head)["base"].value<std::string>());

    std::vector<std::string> fixed;
    std::vector<Leaf> set, grid;
    if (const auto* t = root["set"].as_table()) leaves(*t, "", set);
    if (const auto* t = root["grid"].as_table()) leaves(*t, "", grid);
    const auto in_file_order = [](const Leaf& a, const Leaf& b) {
        return a.where.line != b.where.line ? a.where.line < b.where.line : a.where.column < b.where.column;
    };
    std::stable_sort(set.begin(), set.end(), in_file_order);
    std::stable_sort(grid.begin(), grid.end(), in_file_order);
    for (const Leaf& l : set) fixed.push_back(l.key + "=" + toml_text(*l.node));
    std::vector<const toml::array*> axes;
    for (const Leaf& l : grid) {
        const auto* a = l.node->as_array();
        if (a == nullptr || a->empty())
            throw InputError(fmt::format("{}: grid.{}: expected a non-empty array of values", where, l.key));
        for (const toml::node& v : *a)
            if (v.is_table() || v.is_array())
                throw InputError(fmt::format("{}: grid.{}: each value must be a number, string or boolean", where, l.key));
        ens.grid_keys.push_back(l.key);
        axes.push_back(a);
    }
    // The product, the first key outermost.
    std::vector<std::size_t> at(axes.size(), 0);
    for (bool more = true; more;) {
        EnsembleMember m;
        m.overrides = fixed;
        for (std::size_t k = 0; k < axes.size(); ++k) {
            const toml::node& v = *axes[k]->get(at[k]);
            m.values.emplace_back(ens.grid_keys[k], toml_text(v));
            m.overrides.push_back(ens.grid_keys[k] + "=" + toml_text(v));
            m.name += (k ? "_" : "") + name_part(ens.grid_keys[k], v);
        }
        if (m.name.empty()) m.name = "member";
        try {
            m.resolved_config = to_toml(load_config(ens.base, m.overrides));
        } catch (const InputError& e) {
            throw InputError(fmt::format("{}: member {}: {}", where, m.name, e.what()));
        }
        for (const EnsembleMember& other : ens.members)
            if (other.name == m.name)
                throw InputError(fmt::format("{}: two members are both named {} (grid values that print alike)", where, m.name));
        ens.members.push_back(std::move(m));
        more = false;
        for (std::size_t k = axes.size(); k-- > 0;) {
            if (++at[k] < axes[k]->size()) {
                more = true;
                break;
            }
            at[k] = 0;
        }
    }
    return ens;
}

// ---- one member -----------------------------------------------------------------

MemberState read_member_state(const fs::path& dir) {
    MemberState st;
    const auto last_cycle = [](const h5::File& f) -> std::int64_t {
        if (!f.root().exists("timeseries/cycle")) return 0;
        const std::vector<double> c = f.root().open_group("timeseries").read_doubles("cycle");
        return c.empty() ? 0 : static_cast<std::int64_t>(c.back());
    };
    const fs::path run = dir / "run.h5";
    if (fs::exists(run)) {
        try {
            const h5::File f(run, h5::File::Mode::read_only);
            const std::string status = f.root().attr_string("status");
            if (status.rfind("interrupted", 0) == 0) return st;  // a box run stopped by a signal: run it again
            st.status = status == "completed" ? MemberStatus::done : MemberStatus::failed;
            if (st.status == MemberStatus::failed) st.message = status.rfind("failed: ", 0) == 0 ? status.substr(8) : status;
            st.cycles = last_cycle(f);
        } catch (const std::exception& e) {
            st.status = MemberStatus::failed;
            st.message = fmt::format("{}: unreadable: {}", run.string(), e.what());
        }
        return st;
    }
    if (has_checkpoint(dir)) {
        try {
            const h5::File f(find_checkpoint(dir).path, h5::File::Mode::read_only);
            st.cycles = last_cycle(f);
            st.started = true;
        } catch (const std::exception&) {
            // No complete checkpoint (killed while writing the first): the member starts again.
        }
    }
    return st;
}

namespace {

// stdout and stderr into FILE (appended) for as long as it lives.
class RedirectOutput {
public:
    explicit RedirectOutput(const fs::path& file) {
        std::fflush(stdout);
        std::fflush(stderr);
        const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | O_NOFOLLOW, 0644);
        if (fd < 0) throw InputError(fmt::format("{}: cannot open the member's log", file.string()));
        out_ = ::dup(1);
        err_ = ::dup(2);
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        ::close(fd);
    }
    ~RedirectOutput() {
        std::fflush(stdout);
        std::fflush(stderr);
        ::dup2(out_, 1);
        ::dup2(err_, 2);
        ::close(out_);
        ::close(err_);
    }
    RedirectOutput(const RedirectOutput&) = delete;
    RedirectOutput& operator=(const RedirectOutput&) = delete;

private:
    int out_ = -1, err_ = -1;
};

}  // namespace

MemberState run_member(const fs::path& dir) {
    const MemberState before = read_member_state(dir);
    if (before.status == MemberStatus::done || before.status == MemberStatus::failed) return before;
    std::string message;
    {
        const RedirectOutput log(dir / "run.log");
        RunOptions o;
        o.config = dir / "config.toml";
        o.out = dir;
        o.log = false;  // stdout and stderr already go to run.log
        if (before.started)
            o.resume = dir;
        else
            o.force = true;  // no checkpoint, and no run.h5 but an interrupted box run's: nothing to keep
        try {
            (void)run_command(o);
        } catch (const std::exception& e) {
            message = e.what();
            fmt::print(stderr, "shearcell ensemble: member stopped: {}\n", message);
        }
    }
    MemberState after = read_member_state(dir);
    if (!message.empty() && after.status != MemberStatus::failed) {
        after.status = MemberStatus::failed;  // stopped before run.h5 could be written
        after.message = message;
    }
    return after;
}

// ---- the bookkeeping ------------------------------------------------------------------

EnsembleRun::EnsembleRun(Ensemble ensemble, fs::path dir, bool resume)
    : ens_(std::move(ensemble)), dir_(std::move(dir)) {
    const fs::path manifest = dir_ / "manifest.toml";
    if (!resume && fs::exists(manifest))
        throw InputError(fmt::format("{} holds an ensemble already: continue it with --resume, or choose another --out",
                                     dir_.string()));
    if (resume && !fs::exists(manifest))
        throw InputError(fmt::format("{}: no manifest.toml, nothing to resume", dir_.string()));
    std::map<std::string, double> seconds_before;
    if (resume) {
        try {
            const toml::table m = toml::parse_file(manifest.string());
            if (const auto* members = m["member"].as_array())
                for (const toml::node& n : *members)
                    if (const auto* t = n.as_table())
                        seconds_before[(*t)["name"].value_or(std::string())] = (*t)["seconds"].value_or(0.0);
        } catch (const toml::parse_error& e) {
            throw InputError(fmt::format("{}: unreadable manifest: {}", manifest.string(), e.description()));
        }
    }
    for (const EnsembleMember& m : ens_.members) {
        const fs::path cfg = dir_ / m.name / "config.toml";
        if (!fs::exists(cfg)) continue;
        std::ifstream in(cfg, std::ios::binary);
        std::ostringstream text;
        text << in.rdbuf();
        if (text.str() != m.resolved_config)
            throw InputError(fmt::format("{}: member {}'s config differs from what {} gives now (the ensemble or "
                                         "base file changed since it started); nothing was run",
                                         cfg.string(), m.name, ens_.file.string()));
        if (!resume)
            throw InputError(fmt::format("{} exists: continue the ensemble with --resume, or choose another --out",
                                         (dir_ / m.name).string()));
    }
    for (std::size_t i = 0; i < ens_.members.size(); ++i) {
        const fs::path d = member_dir(i);
        fs::create_directories(d);
        if (!fs::exists(d / "config.toml"))
            textio::write_atomically(d / "config.toml", [&](std::FILE* f) {
                std::fputs(ens_.members[i].resolved_config.c_str(), f);
            });
        state_.push_back(read_member_state(d));
        seconds_.push_back(seconds_before.count(ens_.members[i].name) ? seconds_before[ens_.members[i].name] : 0.0);
        if (state_.back().status == MemberStatus::pending) queue_.push_back(i);
    }
    const std::size_t ended = ens_.members.size() - queue_.size();
    fmt::print("ensemble: {} members in {}; {} to run{}\n", ens_.members.size(), dir_.string(), queue_.size(),
               ended ? fmt::format(", {} ended before (not run again)", ended) : "");
    write_manifest();
}

fs::path EnsembleRun::member_dir(std::size_t i) const { return dir_ / ens_.members.at(i).name; }

long EnsembleRun::next() {
    if (queued_at_ == queue_.size()) return -1;
    const std::size_t i = queue_[queued_at_++];
    fmt::print("ensemble: {} {}\n", state_[i].started ? "resuming" : "starting", ens_.members[i].name);
    state_[i].status = MemberStatus::running;
    write_manifest();
    return static_cast<long>(i);
}

void EnsembleRun::finished(std::size_t i, double seconds, const std::string& fallback_message) {
    MemberState st = read_member_state(member_dir(i));
    if (st.status == MemberStatus::pending && interrupt_signal() != 0) {
        state_[i] = st;  // stopped by the signal: pending, to resume from its checkpoint
        seconds_[i] += seconds;
        fmt::print("ensemble: {} interrupted after {} cycles\n", ens_.members[i].name, st.cycles);
        write_manifest();
        return;
    }
    if (st.status == MemberStatus::pending) {
        st.status = MemberStatus::failed;  // the worker ended without writing run.h5
        st.message = fallback_message.empty() ? "the worker ended without a result; see run.log" : fallback_message;
    }
    state_[i] = st;
    seconds_[i] += seconds;
    fmt::print("ensemble: {} {} after {} cycles, {:.1f} s{}\n", ens_.members[i].name, to_string(st.status), st.cycles,
               seconds, st.message.empty() ? "" : ": " + st.message);
    write_manifest();
}

int EnsembleRun::summary() const {
    std::size_t done = 0;
    std::vector<std::size_t> failed;
    for (std::size_t i = 0; i < state_.size(); ++i) {
        if (state_[i].status == MemberStatus::done) ++done;
        if (state_[i].status == MemberStatus::failed) failed.push_back(i);
    }
    fmt::print("ensemble: {} of {} members done, {} failed; manifest {}\n", done, state_.size(), failed.size(),
               (dir_ / "manifest.toml").string());
    for (const std::size_t i : failed)
        fmt::print("ensemble: failed: {}: {}\n", ens_.members[i].name, state_[i].message);
    return failed.empty() ? 0 : 3;
}

void EnsembleRun::write_manifest() const {
    const auto str = [](const std::string& t) { return toml_text(toml::value<std::string>{t}); };
    std::string text = fmt::format(
        "# shearcell ensemble manifest (notes/ensembles.md): rewritten at each member's start and end.\n"
        "ensemble = {}\nbase = {}\ngrid_keys = [{}]\n",
        str(ens_.file.string()), str(ens_.base.string()), [&] {
            std::string keys;
            for (const std::string& k : ens_.grid_keys) keys += (keys.empty() ? "" : ", ") + str(k);
            return keys;
        }());
    for (std::size_t i = 0; i < state_.size(); ++i) {
        std::string values;
        for (const auto& [k, v] : ens_.members[i].values) values += fmt::format("{}{} = {}", values.empty() ? "" : ", ", str(k), v);
        text += fmt::format("\n[[member]]\nname = {}\nvalues = {{ {} }}\nstatus = {}\ncycles = {}\nseconds = {:.1f}\n"
                            "message = {}\n",
                            str(ens_.members[i].name), values, str(to_string(state_[i].status)), state_[i].cycles,
                            seconds_[i], str(state_[i].message));
    }
    textio::write_atomically(dir_ / "manifest.toml", [&](std::FILE* f) { std::fputs(text.c_str(), f); });
}

// ---- the command -------------------------------------------------------------------

namespace {

bool launched_by_mpi() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
        if (std::getenv(v) != nullptr) return true;
    return false;
}

double since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// After SIGINT or SIGTERM: what to do next, and 128 + the signal.
int interrupted_end(const EnsembleOptions& opt, const fs::path& dir, int code) {
    const int sig = interrupt_signal();
    if (sig == 0) return code;
    fmt::print("ensemble: interrupted by {}; started members resume from their checkpoints with: shearcell ensemble "
               "{} --out {} --resume\n", signal_name(sig), opt.file.string(), dir.string());
    return 128 + sig;
}

int run_serially(EnsembleRun& run) {
    for (long i; interrupt_signal() == 0 && (i = run.next()) >= 0;) {
        const auto t0 = std::chrono::steady_clock::now();
        const MemberState st = run_member(run.member_dir(static_cast<std::size_t>(i)));
        run.finished(static_cast<std::size_t>(i), since(t0), st.message);
    }
    return run.summary();
}

// --jobs N: this executable again, as `ensemble FILE --out DIR --member NAME`.
int run_with_jobs(EnsembleRun& run, const EnsembleOptions& opt, const fs::path& dir) {
    const std::string exe = fs::read_symlink("/proc/self/exe").string();
    struct Job {
        std::size_t member;
        std::chrono::steady_clock::time_point t0;
    };
    std::map<pid_t, Job> jobs;
    for (;;) {
        for (long i; interrupt_signal() == 0 && static_cast<int>(jobs.size()) < opt.jobs && (i = run.next()) >= 0;) {
            const std::string name = run.ensemble().members[static_cast<std::size_t>(i)].name;
            std::vector<std::string> args{exe, "ensemble", opt.file.string(), "--out", dir.string(),
                                          "--member", name, "--threads", std::to_string(default_threads())};
            if (!adaptive_threads()) args.emplace_back("--fixed-threads");
            std::vector<char*> argv;
            for (std::string& a : args) argv.push_back(a.data());
            argv.push_back(nullptr);
            pid_t pid = 0;
            std::fflush(stdout);
            if (const int rc = posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ); rc != 0)
                throw InputError(fmt::format("ensemble: cannot start a worker for {}: {}", name, std::strerror(rc)));
            jobs[pid] = {static_cast<std::size_t>(i), std::chrono::steady_clock::now()};
        }
        if (jobs.empty()) break;
        int status = 0;
        const pid_t pid = ::waitpid(-1, &status, 0);
        if (pid < 0 && errno == EINTR) {  // SIGINT or SIGTERM: the workers stop too, each at a step boundary
            for (const auto& [child, job] : jobs) ::kill(child, interrupt_signal());
            continue;
        }
        if (pid < 0) throw InputError(fmt::format("ensemble: waiting for the workers: {}", std::strerror(errno)));
        const auto it = jobs.find(pid);
        if (it == jobs.end()) continue;
        const std::string why = WIFSIGNALED(status) ? fmt::format("the worker was killed by signal {}", WTERMSIG(status))
                                                    : std::string();
        run.finished(it->second.member, since(it->second.t0), why);
        jobs.erase(it);
    }
    return run.summary();
}

}  // namespace

int ensemble_command(const EnsembleOptions& opt) {
    const Ensemble ens = load_ensemble(opt.file);
    const fs::path dir = opt.out.empty() ? fs::path("out") / opt.file.stem() : opt.out;
    if (opt.list) {
        fmt::print("{} members of {} (base {}), into {}/NAME:\n", ens.members.size(), opt.file.string(),
                   ens.base.string(), dir.string());
        for (const EnsembleMember& m : ens.members)
            fmt::print("  {}: --set {}\n", m.name, fmt::join(m.overrides, " --set "));
        return 0;
    }
    if (!opt.member.empty()) {  // a --jobs worker
        // Ends with its coordinator (killed, or stopped by the batch system):
        // no orphan goes on writing into DIR; the member resumes from its checkpoint.
        ::prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (::getppid() == 1) return 3;
        for (const EnsembleMember& m : ens.members)
            if (m.name == opt.member) {
                const MemberStatus st = run_member(dir / m.name).status;
                return interrupt_signal() != 0 ? 128 + interrupt_signal() : st == MemberStatus::done ? 0 : 3;
            }
        throw InputError(fmt::format("{}: no member {}", opt.file.string(), opt.member));
    }
    if (launched_by_mpi()) {
        if (opt.jobs > 0) throw InputError("ensemble: --jobs is for runs without mpirun (under MPI each rank is a worker)");
#ifdef SHEARCELL_MPI
        return run_ensemble_mpi(ens, dir, opt.resume);
#else
        throw InputError("ensemble: started by mpirun or srun, but this build has no MPI (install libopenmpi-dev "
                         "and rebuild: CMake finds it), or run it with --jobs N");
#endif
    }
    EnsembleRun run(ens, dir, opt.resume);
    const int code = opt.jobs > 0 ? run_with_jobs(run, opt, dir) : run_serially(run);
    return interrupted_end(opt, dir, code);
}

}  // namespace shearcell
