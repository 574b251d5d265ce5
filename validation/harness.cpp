// The harness driver: runs studies, writes their JSON and report.md, and counts
// failed criteria (study.hpp).
#include "study.hpp"

#include "shearcell/core/error.hpp"

#include <chrono>
#include <cmath>
#include <algorithm>
#include <ctime>
#include <fmt/format.h>
#include <fstream>
#include <stdexcept>
#include <iterator>

namespace shearcell::validation {

bool StudyResult::passed() const {
    for (const Criterion& c : criteria)
        if (!c.pass) return false;
    return true;
}

bool StudyResult::check(const std::string& id, const std::string& what, double value, double lo, double hi,
                        const std::string& bound, const std::string& reason) {
    for (const Criterion& c : criteria)
        if (c.id == id) throw std::logic_error(fmt::format("validation: criterion id {}.{} used twice", name, id));
    const bool ok = std::isfinite(value) && value >= lo && value <= hi;
    criteria.push_back({id, what, value, bound, ok, reason});
    return ok;
}

const std::vector<Study>& studies() {
    static const std::vector<Study> list{
        {"timestep", "Time-step convergence and work-precision", &timestep_runs, &timestep_analysis},
        {"stiffness", "Stiffness and the hard-sphere limit", &stiffness_runs, &stiffness_analysis},
        {"hardsphere", "The hard-sphere limit of phi, compaction and crystallinity", &hardsphere_runs, &hardsphere_analysis},
        {"energy", "Energy ledger", &energy_runs, &energy_analysis},
        {"overlap", "Overlap bounds", &overlap_runs, &overlap_analysis},
        {"quasistatic", "Quasistatic convergence", &quasistatic_runs, &quasistatic_analysis, true},
        {"containment", "Containment", &containment_runs, &containment_analysis},
        {"extreme", "Stiff and extreme cases", &extreme_runs, &extreme_analysis},
    };
    return list;
}

std::string pairwise_ratios(const std::vector<double>& y) {
    std::string out;
    for (std::size_t i = 0; i + 1 < y.size(); ++i) out += fmt::format("{}{:.2f}", i ? ", " : "", y[i] / y[i + 1]);
    return out;
}

std::string g3(double v) { return std::isfinite(v) ? fmt::format("{:.3g}", v) : "-"; }

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

std::string md_cell(std::string_view text) {
    std::string out;
    for (const char c : text) {
        if (c == '|') out += '\\';  // |x| in a cell would end it
        out += c == '\n' ? ' ' : c;
    }
    return out;
}

std::string md_table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
    std::string out = "|";
    for (const auto& h : header) out += " " + md_cell(h) + " |";
    out += "\n|";
    for (std::size_t i = 0; i < header.size(); ++i) out += "---|";
    out += "\n";
    for (const auto& r : rows) {
        out += "|";
        for (const auto& c : r) out += " " + md_cell(c) + " |";
        out += "\n";
    }
    return out;
}

double loglog_slope(const std::vector<double>& x, const std::vector<double>& y) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
        if (!(x[i] > 0.0) || !(y[i] > 0.0)) continue;
        const double lx = std::log2(x[i]), ly = std::log2(y[i]);
        sx += lx;
        sy += ly;
        sxx += lx * lx;
        sxy += lx * ly;
        ++n;
    }
    if (n < 2) return std::nan("");
    const double nn = static_cast<double>(n);
    return (nn * sxy - sx * sy) / (nn * sxx - sx * sx);
}

namespace {

Json plot_json(const Plot& p) {
    Json j = Json::object();
    j.set("file", p.file).set("title", p.title).set("xlabel", p.xlabel).set("ylabel", p.ylabel);
    j.set("xlog", p.xlog).set("ylog", p.ylog);
    Json series = Json::array();
    for (const Series& s : p.series) {
        Json o = Json::object();
        o.set("label", s.label).set("x", s.x).set("y", s.y).set("style", s.style);
        series.push(std::move(o));
    }
    j.set("series", std::move(series));
    return j;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
    std::filesystem::path tmp = path;
    tmp += ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << text;
        if (!out) throw InputError(fmt::format("{}: cannot write", tmp.string()));
    }
    std::filesystem::rename(tmp, path);
}

std::string utc_now() {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &utc);
    return buf;
}

}  // namespace

namespace {

struct KnownFailure {
    std::string id;  // study.criterion
    std::string reason;
    mutable bool matched = false;
};

std::string trimmed(const std::string& t) {
    const auto b = t.find_first_not_of(" \t"), e = t.find_last_not_of(" \t\r");
    return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
}

std::vector<KnownFailure> read_known_failures(const std::filesystem::path& file) {
    std::vector<KnownFailure> out;
    if (file.empty()) return out;
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot read the known-failures file", file.string()));
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
        if (trimmed(line).empty() || trimmed(line)[0] == '#') continue;
        const auto a = line.find(" | ");
        const std::string id = trimmed(line.substr(0, a));
        if (a == std::string::npos || id.find('.') == std::string::npos || id.find(' ') != std::string::npos)
            throw InputError(fmt::format("{}:{}: expected \"study.criterion_id | reason\"", file.string(), n));
        out.push_back({id, trimmed(line.substr(a + 3))});
    }
    return out;
}

const KnownFailure* known(const std::vector<KnownFailure>& list, const std::string& study, const std::string& id) {
    for (const KnownFailure& k : list)
        if (k.id == study + "." + id) {
            k.matched = true;
            return &k;
        }
    return nullptr;
}

}  // namespace

int run_harness(const HarnessOptions& opt) {
    const std::vector<KnownFailure> known_failures = read_known_failures(opt.known_failures);
    std::vector<const Study*> chosen;
    for (const Study& s : studies())
        if (opt.names.empty() || std::find(opt.names.begin(), opt.names.end(), s.name) != opt.names.end())
            chosen.push_back(&s);
    for (const std::string& n : opt.names) {
        bool known = false;
        for (const Study& s : studies()) known = known || n == s.name;
        if (!known) {
            std::string all;
            for (const Study& s : studies()) all += std::string(all.empty() ? "" : ", ") + s.name;
            throw InputError(fmt::format("validate: no study '{}' (studies: {})", n, all));
        }
    }
    if (opt.reanalyze)
        for (const Study* s : chosen) {
            if (!std::filesystem::is_regular_file(opt.out / (std::string(s->name) + ".runs.json")))
                throw InputError(fmt::format("validate --reanalyze: no {} (run the study into that directory first)",
                                             (opt.out / (std::string(s->name) + ".runs.json")).string()));
        }
    std::filesystem::create_directories(opt.out);
    int failed = 0;
    for (const Study* s : chosen) {
        StudyContext ctx{opt.mode, opt.out, opt.out / "work" / s->name, opt.jobs, opt.resume && s->resumable};
        const std::filesystem::path runs_file = opt.out / (std::string(s->name) + ".runs.json");
        fmt::print("validate: {} ({}){}\n", s->name, s->title, opt.reanalyze ? ", analysing its runs file again" : "");
        std::fflush(stdout);
        const auto t0 = std::chrono::steady_clock::now();
        StudyResult r;
        double secs = 0.0;
        std::string stamp = utc_now();  // the section's date: when it was run (and, reanalysed, when analysed)
        if (opt.reanalyze) {
            // A runs file that cannot be read, is another study's, or lacks what
            // the analysis needs (an older format) is bad input, named as such.
            try {
                std::ifstream in(runs_file);
                const Json runs = Json::parse(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()));
                if (runs.at("study").str() != s->name)
                    throw std::runtime_error(fmt::format("it holds the runs of study '{}'", runs.at("study").str()));
                ctx.mode = runs.at("mode").str() == "full" ? Mode::full : Mode::quick;
                r = s->analyze(runs, ctx);
                secs = runs.at("seconds").num();  // the runs' time, not the analysis's
                if (runs.contains("date")) stamp = fmt::format("runs of {}, analysed again {}", runs.at("date").str(), stamp);
                else stamp = fmt::format("runs of an earlier run, analysed again {}", stamp);
            } catch (const InputError&) {
                throw;
            } catch (const BlowUpError&) {
                throw;
            } catch (const std::runtime_error& e) {
                throw InputError(fmt::format("validate --reanalyze: {}: {}", runs_file.string(), e.what()));
            }
        } else {
            if (!ctx.resume) std::filesystem::remove_all(ctx.work);
            std::filesystem::create_directories(ctx.work);
            Json runs = s->runs(ctx);
            runs.set("study", s->name).set("mode", ctx.quick() ? "quick" : "full").set("date", stamp);
            runs.set("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            write_text(runs_file, runs.dump() + "\n");
            r = s->analyze(Json::parse(runs.dump()), ctx);  // from the text, as --reanalyze reads it
            secs = runs.at("seconds").num();                // the runs' time, as --reanalyze reports it
        }
        const char* mode = ctx.quick() ? "quick" : "full";
        r.name = s->name;
        r.title = s->title;
        Json plots = Json::array();
        for (const Plot& p : r.plots) plots.push(plot_json(p));
        r.json.set("study", r.name).set("mode", mode).set("seconds", secs).set("plots", std::move(plots));
        Json crit = Json::array();
        std::vector<std::vector<std::string>> crit_rows;
        int unknown = 0, known_count = 0;
        for (const Criterion& c : r.criteria) {
            Json o = Json::object();
            o.set("id", c.id).set("what", c.what).set("value", c.value).set("bound", c.bound).set("pass", c.pass).set("reason", c.reason);
            crit.push(std::move(o));
            const KnownFailure* k = known(known_failures, r.name, c.id);
            const std::string result = c.pass ? (k ? "pass (listed as a known failure)" : "pass")
                                              : (k ? "**FAIL** (known: " + k->reason + ")" : "**FAIL**");
            crit_rows.push_back({fmt::format("{} (`{}`)", c.what, c.id), fmt::format("{:.4g}", c.value), c.bound, result,
                                 c.reason});
            fmt::print("validate: {}.{}: {}: {:.4g} (bound {}) {}\n", s->name, c.id, c.what, c.value, c.bound,
                       c.pass ? (k ? "pass, listed as a known failure: remove it from the list" : "pass")
                              : (k ? "FAIL (known failure)" : "FAIL"));
            failed += c.pass || k ? 0 : 1;
            unknown += c.pass || k ? 0 : 1;
            known_count += !c.pass && k ? 1 : 0;
        }
        r.json.set("criteria", std::move(crit));
        write_text(opt.out / (r.name + ".json"), r.json.dump() + "\n");
        // The study's section, and its line of the summary: report.md is put
        // together from every study's files in DIR, so studies can be rerun one
        // at a time.
        std::string section = fmt::format("## {}\n\n_{} mode, {}, {:.0f} s._\n\n{}\n", r.title, mode, stamp, secs,
                                          r.markdown);
        if (!crit_rows.empty())
            section += "Criteria:\n\n" + md_table({"criterion", "measured", "bound", "result", "why this bound"}, crit_rows) + "\n";
        for (const Plot& p : r.plots) section += fmt::format("![{}]({})\n\n", p.title, p.file);
        write_text(opt.out / (r.name + ".md"), section);
        write_text(opt.out / (r.name + ".summary"),
                   fmt::format("{}|{}|{}|{}|{:.0f} s\n", r.name,
                               unknown ? "**FAIL**" : known_count ? fmt::format("**FAIL** ({} known)", known_count) : "pass",
                               r.criteria.size(), mode, secs));
        fmt::print("validate: {} done in {:.1f} s: {}\n", s->name, secs, r.passed() ? "pass" : "FAIL");
        for (const KnownFailure& k : known_failures)
            if (!k.matched && k.id.rfind(r.name + ".", 0) == 0)
                fmt::print("validate: {}: {} is listed as a known failure but names no criterion of this run\n",
                           s->name, k.id);
        std::fflush(stdout);
    }
    std::string report = fmt::format(
        "# shearcell validation report\n\nMade by `shearcell validate` (shearcell {}); this file was assembled on {} "
        "from the studies' sections in this directory, each stamped with its mode and date. Every number and figure "
        "comes from those runs; the figures are drawn by `validation/plot.py` from the studies' JSON files.\n\n"
        "## Summary\n\n",
        SHEARCELL_VERSION, utc_now());
    std::vector<std::vector<std::string>> rows;
    std::string sections;
    for (const Study& s : studies()) {
        const std::filesystem::path md = opt.out / (std::string(s.name) + ".md"),
                                    line = opt.out / (std::string(s.name) + ".summary");
        if (!std::filesystem::exists(md) || !std::filesystem::exists(line)) continue;
        std::ifstream a(md), b(line);
        sections += std::string(std::istreambuf_iterator<char>(a), std::istreambuf_iterator<char>());
        std::string l;
        std::getline(b, l);
        std::vector<std::string> cells;
        for (std::size_t at = 0;;) {
            const std::size_t bar = l.find('|', at);
            cells.push_back(l.substr(at, bar - at));
            if (bar == std::string::npos) break;
            at = bar + 1;
        }
        rows.push_back(cells);
    }
    write_text(opt.out / "report.md",
               report + md_table({"study", "result", "criteria", "mode", "run time"}, rows) + "\n" + sections);
    fmt::print("validate: report {}; {} failed criteria not listed as known failures\n", (opt.out / "report.md").string(), failed);
    return failed;
}

}  // namespace shearcell::validation
