#pragma once
// Reading run files back in tests: the time series by column name, and
// writing small config files.
#include "shearcell/app/commands.hpp"
#include "shearcell/io/hdf5_file.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace shearcell::test {

// A small shear cell for run tests (L = 5 d, 342 grains, a cycle of 4560 steps
// at omega = 10 pi: about 0.2 s a cycle); the [scene.cell] table is open, so
// tests append their own keys.
inline const std::string small_cell = "[scene]\nkind = \"cell\"\n[scene.cell]\nedge = 5.0\nseed = 2\n"
                                      "omega = 31.41592653589793\nsteps_per_cycle = 4560\n";

// `shearcell run CONFIG --out OUT [--halt-after-cycle N]`, or with `resume`
// set, `--resume RESUME`.
inline RunOptions run_options(const std::filesystem::path& config, const std::filesystem::path& out,
                              std::int64_t halt_after_cycle = -1, const std::filesystem::path& resume = {}) {
    RunOptions o;
    o.config = config;
    o.out = out;
    o.halt_after_cycle = halt_after_cycle;
    o.resume = resume;
    return o;
}

inline std::filesystem::path write_file(const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p) << text;
    return p;
}

inline std::vector<std::string> split_commas(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream in(s);
    for (std::string item; std::getline(in, item, ',');) out.push_back(item);
    return out;
}

struct Series {
    std::vector<std::string> names;
    std::vector<std::vector<double>> columns;
    [[nodiscard]] std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
    [[nodiscard]] const std::vector<double>& operator[](const std::string& name) const {
        for (std::size_t k = 0; k < names.size(); ++k)
            if (names[k] == name) return columns[k];
        FAIL("no column " << name);
        return columns.front();
    }
};

inline Series read_series(const std::filesystem::path& file) {
    const h5::File f(file, h5::File::Mode::read_only);
    const h5::Group ts = f.root().open_group("timeseries");
    Series s;
    s.names = split_commas(ts.attr_string("columns"));
    for (const std::string& n : s.names) s.columns.push_back(ts.read_doubles(n));
    return s;
}

// Index of the first non-finite value of any column, as "name[row]", or "".
inline std::string first_non_finite(const Series& s) {
    for (std::size_t k = 0; k < s.names.size(); ++k)
        for (std::size_t r = 0; r < s.columns[k].size(); ++r)
            if (!std::isfinite(s.columns[k][r])) return s.names[k] + "[" + std::to_string(r) + "]";
    return "";
}

// Every time-series column (but the throughput, which is wall-clock) and
// every frame dataset equal to the last bit; "" or the first difference.
inline std::string first_difference(const std::filesystem::path& a, const std::filesystem::path& b) {
    const Series sa = read_series(a), sb = read_series(b);
    if (sa.names != sb.names) return "column names";
    for (const std::string& n : sa.names) {
        if (n == "grain_steps_per_s") continue;
        const auto &x = sa[n], &y = sb[n];
        if (x.size() != y.size()) return n + ": rows " + std::to_string(x.size()) + " vs " + std::to_string(y.size());
        if (std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) != 0) return n;
    }
    const h5::File fa(a, h5::File::Mode::read_only), fb(b, h5::File::Mode::read_only);
    const h5::Group ga = fa.root().open_group("frames"), gb = fb.root().open_group("frames");
    if (ga.members() != gb.members()) return "frame names";
    for (const std::string& f : ga.members())
        for (const char* d : {"position", "velocity", "image", "id", "role"}) {
            const std::string p = f + "/" + d;
            const std::vector<double> x = ga.read_doubles(p), y = gb.read_doubles(p);
            if (x.size() != y.size() || std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) != 0)
                return "frames/" + p;
        }
    return "";
}

}  // namespace shearcell::test
