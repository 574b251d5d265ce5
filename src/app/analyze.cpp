// `shearcell analyze`: one frame through analysis::analyze_frame, printed as
// text or one JSON object, optionally written to HDF5 (io/analysis_io.hpp).
// The option strings (--neighbors, --phi-bins) are parsed here and nowhere else.
#include "shearcell/app/commands.hpp"
#include "shearcell/core/threads.hpp"

#include "shearcell/analysis/frame_analysis.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/analysis_io.hpp"
#include "shearcell/io/frame_io.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/safe_file.hpp"
#include "shearcell/io/import.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <string>
#include <vector>

#ifndef SHEARCELL_BUILD_FLAGS
#define SHEARCELL_BUILD_FLAGS "unknown"
#endif

namespace shearcell {

namespace {

double parse_number(const std::string& text, const std::string& what) {
    double v = 0.0;
    const auto* end = text.data() + text.size();
    const auto r = std::from_chars(text.data(), end, v);
    if (text.empty() || r.ec != std::errc{} || r.ptr != end)
        throw InputError(fmt::format("{}: '{}' is not a number", what, text));
    return v;
}

std::size_t parse_count(const std::string& text, const std::string& what) {
    const double v = parse_number(text, what);
    if (!(v >= 1.0 && v == std::floor(v) && v < 1e9))
        throw InputError(fmt::format("{}: '{}' must be a positive integer", what, text));
    return static_cast<std::size_t>(v);
}

analysis::Bins parse_bins(const std::string& text, const std::string& option) {
    const std::string what = option + " " + text;
    const auto a = text.find(':');
    const auto b = a == std::string::npos ? a : text.find(':', a + 1);
    if (b == std::string::npos) throw InputError(fmt::format("{}: expected LO:HI:N", what));
    analysis::Bins bins;
    bins.lo = parse_number(text.substr(0, a), what);
    bins.hi = parse_number(text.substr(a + 1, b - a - 1), what);
    bins.count = parse_count(text.substr(b + 1), what);
    bins.validate();
    return bins;
}

std::string json_number(double v) { return std::isfinite(v) ? fmt::format("{:.10g}", v) : "null"; }

std::string json_string(const std::string& s) {
    std::string out = "\"";
    for (const char c : s) {
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            out += fmt::format("\\u{:04x}", static_cast<unsigned>(static_cast<unsigned char>(c)));
        } else {
            out += c;
        }
    }
    return out + "\"";
}

// "xyz", "z", "xz", "none" -> per-axis flags.
std::array<bool, 3> parse_periodic(const std::string& text) {
    std::array<bool, 3> p{false, false, false};
    if (text == "none") return p;
    if (text.empty()) throw InputError("--periodic: give the periodic axes (xyz, z, ...) or none");
    for (const char c : text) {
        if (c < 'x' || c > 'z' || p[static_cast<std::size_t>(c - 'x')])
            throw InputError(fmt::format("--periodic {}: expected distinct axes from x, y, z, or none", text));
        p[static_cast<std::size_t>(c - 'x')] = true;
    }
    return p;
}

struct Loaded {
    Snapshot snap;
    double diameter = 0.0;  // m
    std::string frame;      // for run files
};

Loaded load(const AnalyzeOptions& opt) {
    Loaded l;
    if (opt.in.extension() == ".h5") {
        if (!opt.walls.empty()) throw InputError("--wall applies to imported files; a run file stores its roles");
        if (!opt.periodic.empty()) throw InputError("--periodic applies to LAMMPS data files; a run file stores its box");
        l.frame = opt.frame.empty() ? "final" : opt.frame;
        if (!l.frame.empty() && std::all_of(l.frame.begin(), l.frame.end(), [](char c) { return c >= '0' && c <= '9'; }))
            l.frame = "cycle_" + l.frame;
        l.snap = read_run_frame(opt.in, l.frame);
        l.diameter = opt.diameter > 0.0 ? opt.diameter : read_run_material(opt.in).diameter;
    } else {
        if (!opt.frame.empty()) throw InputError(fmt::format("--frame applies to run files (.h5), not {}", opt.in.string()));
        ImportSceneConfig imp;
        imp.file = opt.in;
        for (const auto& w : opt.walls) imp.type_roles[w] = Role::fixed;
        if (!opt.periodic.empty()) {
            const auto ext = opt.in.extension();
            if (ext == ".xyz" || ext == ".extxyz")
                throw InputError("--periodic applies to LAMMPS data files; an extended XYZ file carries pbc");
            imp.periodic = parse_periodic(opt.periodic);
        }
        l.snap = import_configuration(imp, std::filesystem::current_path());
        // --diameter wins; else the file's own (a LAMMPS sphere-style file, an XYZ radius column).
        l.diameter = opt.diameter > 0.0 ? opt.diameter : l.snap.diameter;
        if (!(l.diameter > 0.0))
            throw InputError(fmt::format("{} carries no grain diameter (no sphere-style diameter, no radius "
                                         "column): give --diameter D (m)", opt.in.string()));
    }
    return l;
}

void write_out(const AnalyzeOptions& opt, const Loaded& l, const analysis::FrameAnalysis& a) {
    std::filesystem::path tmp = opt.out;
    tmp += ".tmp";
    try {
        h5::File f(tmp, h5::File::Mode::create_truncate);
        {  // every group closed before the file
            const h5::Group root = f.root();
            root.set_attr("format", "shearcell-analysis");
            root.set_attr("format_version", 1);
            root.set_attr("program_version", SHEARCELL_VERSION);
            root.set_attr("source", opt.in.string());
            root.set_attr("frame", l.frame);
            root.set_attr("time", l.snap.time);
            write_analysis(root.create_group("analysis"), a);
        }
        f.close();  // checked: a full disk is an error here, before anything is renamed
    } catch (...) {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);  // a half-written file is of no use
        throw;
    }
    std::error_code ec;
    // Checked again: the analysis took time, and another process may have made it.
    if (std::filesystem::exists(opt.out) && !opt.force) {
        std::filesystem::remove(tmp, ec);
        throw InputError(fmt::format("{} exists; use --force to overwrite", opt.out.string()));
    }
    publish(tmp, opt.out);
}

}  // namespace

int analyze_command(const AnalyzeOptions& opt) {
    // Refuse before any work, as `run` does.
    if (!opt.out.empty() && std::filesystem::exists(opt.out) && !opt.force)
        throw InputError(fmt::format("{} exists; use --force to overwrite", opt.out.string()));
    if (opt.bench < 0) throw InputError(fmt::format("--bench {} must be >= 0", opt.bench));
    analysis::AnalysisOptions ao;
    ao.neighbors = analysis::parse_neighbor_definition(opt.neighbors, "--neighbors " + opt.neighbors);
    ao.crystal.bond_threshold = opt.bond_threshold;
    if (opt.min_bonds < 1) throw InputError(fmt::format("--min-bonds {} must be >= 1", opt.min_bonds));
    ao.crystal.min_bonds = static_cast<std::size_t>(opt.min_bonds);
    if (opt.min_neighbors < 1) throw InputError(fmt::format("--min-neighbors {} must be >= 1", opt.min_neighbors));
    ao.min_neighbors = static_cast<std::size_t>(opt.min_neighbors);
    ao.phi_bins = parse_bins(opt.phi_bins, "--phi-bins");
    ao.q6_bins = parse_bins(opt.q6_bins, "--q6-bins");

    const Loaded l = load(opt);
    ao.diameter = l.diameter;
    analysis::FrameAnalysis a = analysis::analyze_frame(l.snap.grains, l.snap.box, ao);
    if (opt.bench > 0) {
        // Threaded: a-CNA and Steinhardt (per grain); the tessellation runs on one.
        fmt::print("bench: build {}; threads {} (a-CNA, Steinhardt)\n", SHEARCELL_BUILD_FLAGS, default_threads());
        std::vector<double> secs;
        for (int r = 0; r < opt.bench; ++r) {
            const auto t0 = std::chrono::steady_clock::now();
            a = analysis::analyze_frame(l.snap.grains, l.snap.box, ao);
            secs.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            fmt::print("bench: repeat {}: {:.4f} s\n", r + 1, secs.back());
        }
        std::sort(secs.begin(), secs.end());
        const std::size_t m = secs.size();
        const double median = m % 2 ? secs[m / 2] : 0.5 * (secs[m / 2 - 1] + secs[m / 2]);
        fmt::print("bench: {} grains ({} free), {} thread(s): median {:.4f} s per frame\n", a.n_grains, a.n_free,
                   default_threads(), median);
    }
    if (!opt.out.empty()) write_out(opt, l, a);

    const auto values = analysis::summary(a);
    if (opt.json) {
        std::string s = "{" + fmt::format("\"file\": {}", json_string(opt.in.string()));
        if (!l.frame.empty()) s += fmt::format(", \"frame\": {}", json_string(l.frame));
        s += fmt::format(", \"neighbors\": {}", json_string(analysis::to_string(ao.neighbors)));
        for (const auto& v : values) s += fmt::format(", \"{}\": {}", v.name, json_number(v.value));
        s += fmt::format(", \"n_fcc\": {}, \"n_hcp\": {}, \"n_bcc\": {}", a.n_fcc, a.n_hcp, a.n_bcc);
        s += fmt::format(", \"crystallite_sizes\": [{}]", fmt::join(a.crystallite_sizes, ", "));
        if (!opt.out.empty()) s += fmt::format(", \"out\": {}", json_string(opt.out.string()));
        s += "}";
        fmt::print("{}\n", s);
        return 0;
    }
    fmt::print("analyze: {}{}: {} grains, {} free, d = {} m, neighbours {}\n", opt.in.string(),
               l.frame.empty() ? "" : " frame " + l.frame, a.n_grains, a.n_free, ao.diameter,
               analysis::to_string(ao.neighbors));
    fmt::print("  phi (mean of phi_local) {:.5f}, volume-weighted {:.5f}, sigma {:.5f}\n", a.phi_mean, a.phi_weighted,
               a.phi_pdf.sigma);
    fmt::print("  q4 {:.5f}, q6 {:.5f}, w6 {:.5f} (means; {} grains with q undefined)\n", a.q4_mean, a.q6_mean,
               a.w6_mean, a.n_undefined);
    fmt::print("  crystalline {:.2f} % ({} grains; d6 > {}, >= {} bonds), {} crystallites, largest {}\n",
               100.0 * a.crystalline_fraction, a.n_crystalline, ao.crystal.bond_threshold, ao.crystal.min_bonds,
               a.crystallite_sizes.size(), a.largest_crystallite());
    fmt::print("  crystalline and fcc {:.2f} %, hcp {:.2f} %, bcc {:.2f} % of free grains (a-CNA)\n",
               100.0 * a.fcc_fraction, 100.0 * a.hcp_fraction, 100.0 * a.bcc_fraction);
    if (!opt.out.empty()) fmt::print("  wrote {}\n", opt.out.string());
    return 0;
}

}  // namespace shearcell
