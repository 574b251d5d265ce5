// The one place TOML becomes a Config. Every key is declared once, in describe();
// the reader, the writer (to_toml) and the markdown key table are visitors over
// that table, so a key cannot be parsed without also being dumped and documented.
#include "shearcell/io/config.hpp"

#include "shearcell/core/error.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <concepts>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <variant>

namespace shearcell {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::string_view kOverrideSource = "--set";

// Shortest text that reads back to the same double.
std::string number_text(double x) {
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, x);
    return {buf, res.ptr};
}

// The allowed interval of a numeric key; an open end is a strict inequality.
struct Range {
    double lo = -kInf, hi = kInf;
    bool lo_open = false, hi_open = false;

    [[nodiscard]] constexpr Range le(double h) const { return {lo, h, lo_open, false}; }
    [[nodiscard]] constexpr Range lt(double h) const { return {lo, h, lo_open, true}; }
    [[nodiscard]] bool contains(double x) const {
        return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
    }
    [[nodiscard]] std::string text() const {
        if (lo == hi) return "= " + number_text(lo);
        if (lo == -kInf && hi == kInf) return "any";
        if (hi == kInf) return (lo_open ? "> " : ">= ") + number_text(lo);
        if (lo == -kInf) return (hi_open ? "< " : "<= ") + number_text(hi);
        return (lo_open ? "(" : "[") + number_text(lo) + ", " + number_text(hi) + (hi_open ? ")" : "]");
    }
};
constexpr Range any{};
constexpr Range gt(double lo) { return {lo, kInf, true, false}; }
constexpr Range ge(double lo) { return {lo, kInf, false, false}; }
constexpr Range exactly(double v) { return {v, v, false, false}; }

// String spellings of the enum keys.
template <class E>
struct Names;
template <>
struct Names<SceneKind> {
    static constexpr std::array<std::pair<std::string_view, SceneKind>, 3> list{
        {{"box", SceneKind::box}, {"import", SceneKind::import}, {"cell", SceneKind::cell}}};
};
template <>
struct Names<WallLaw> {
    static constexpr std::array<std::pair<std::string_view, WallLaw>, 2> list{
        {{"overdamped", WallLaw::overdamped}, {"inertial", WallLaw::inertial}}};
};
template <>
struct Names<WallMethod> {
    static constexpr std::array<std::pair<std::string_view, WallMethod>, 2> list{
        {{"cvode-bdf", WallMethod::cvode_bdf}, {"explicit-euler", WallMethod::explicit_euler}}};
};
template <>
struct Names<RelaxMethod> {
    static constexpr std::array<std::pair<std::string_view, RelaxMethod>, 2> list{
        {{"damped", RelaxMethod::damped}, {"fire", RelaxMethod::fire}}};
};
template <>
struct Names<FileFormat> {
    static constexpr std::array<std::pair<std::string_view, FileFormat>, 3> list{
        {{"auto", FileFormat::automatic}, {"xyz", FileFormat::xyz}, {"lammps", FileFormat::lammps}}};
};
template <>
struct Names<FluidModel> {
    static constexpr std::array<std::pair<std::string_view, FluidModel>, 2> list{
        {{"still", FluidModel::still}, {"affine", FluidModel::affine}}};
};
template <>
struct Names<Dynamics> {
    static constexpr std::array<std::pair<std::string_view, Dynamics>, 2> list{
        {{"inertial", Dynamics::inertial}, {"overdamped", Dynamics::overdamped}}};
};
template <>
struct Names<IntegratorMethod> {
    static constexpr std::array<std::pair<std::string_view, IntegratorMethod>, 2> list{
        {{"verlet", IntegratorMethod::verlet}, {"cvode-bdf", IntegratorMethod::cvode_bdf}}};
};
template <>
struct Names<Role> {
    static constexpr std::array<std::pair<std::string_view, Role>, 3> list{
        {{"free", Role::free}, {"fixed", Role::fixed}, {"driven", Role::driven}}};
};

template <class T>
concept Named = std::is_enum_v<T> && requires { Names<T>::list; };
template <class T>
concept Integer = std::integral<T> && !std::same_as<T, bool>;

template <Named E>
std::string_view name_of(E e) {
    for (const auto& [name, value] : Names<E>::list)
        if (value == e) return name;
    return "?";
}
template <Named E>
std::optional<E> parse_name(std::string_view s) {
    for (const auto& [name, value] : Names<E>::list)
        if (name == s) return value;
    return std::nullopt;
}
template <Named E>
std::string choices() {
    std::string out;
    for (const auto& [name, value] : Names<E>::list) out += (out.empty() ? "\"" : ", \"") + std::string(name) + "\"";
    return out;
}

using Path = std::filesystem::path;
using RoleMap = std::map<std::string, Role>;
using Periodic = std::array<bool, 3>;
using Neighbors = analysis::NeighborDefinition;

// A phase as written in the config: "deposit", "cut", "compress", "relax",
// "shear" (scene.cell.cycles cycles) or "shear:N".
std::string phase_text(const CellPhase& p) {
    switch (p.kind) {
        case PhaseKind::deposit: return "deposit";
        case PhaseKind::cut: return "cut";
        case PhaseKind::compress: return "compress";
        case PhaseKind::relax: return "relax";
        case PhaseKind::shear: return p.cycles < 0 ? "shear" : "shear:" + std::to_string(p.cycles);
    }
    return "?";
}

// The phase, or why the text is not one.
std::variant<CellPhase, std::string> parse_phase(std::string_view text) {
    static constexpr std::array<std::pair<std::string_view, PhaseKind>, 5> plain{
        {{"deposit", PhaseKind::deposit}, {"cut", PhaseKind::cut}, {"compress", PhaseKind::compress},
         {"relax", PhaseKind::relax}, {"shear", PhaseKind::shear}}};
    for (const auto& [name, kind] : plain)
        if (text == name) return CellPhase{kind, -1};
    if (text.starts_with("shear:")) {
        const std::string_view n = text.substr(6);
        std::int64_t cycles = -1;
        const auto [end, ec] = std::from_chars(n.data(), n.data() + n.size(), cycles);
        if (ec == std::errc{} && end == n.data() + n.size() && cycles >= 0) return CellPhase{PhaseKind::shear, cycles};
        return std::string("\"shear:N\" needs a whole number N >= 0 of cycles");
    }
    return std::string("not a phase: one of \"deposit\", \"cut\", \"compress\", \"shear\", \"shear:N\", \"relax\"");
}

// THE key table. Units are SI; "d" means multiples of material.diameter.
// A visitor is called as v(field, key, unit, range, meaning); the range only
// applies to numbers.
template <class V>
void describe(Config& c, V& v) {
    v(c.schema_version, "schema_version", "", exactly(kConfigSchemaVersion),
      "config schema; optional, rejected when it differs from this build's");

    Material& m = c.material;
    v(m.mass, "material.mass", "kg", gt(0), "grain mass m");
    v(m.diameter, "material.diameter", "m", gt(0), "grain diameter d (the unit of every key given in d)");
    v(m.stiffness, "material.stiffness", "N/m", gt(0), "contact spring constant k of eq. 1");
    v(m.drag, "material.drag", "kg/s", ge(0), "Stokes drag constant b; 0 removes the drag term");

    SceneConfig& s = c.scene;
    v(s.kind, "scene.kind", "", any,
      "box: random grains in a periodic cube; import: read scene.import.file; cell: the shear cell protocol");
    v(s.dynamics, "scene.dynamics", "", any,
      "inertial (m dv/dt = F - b v - m g) or overdamped (b dx/dt = F - m g, the m -> 0 limit); box and import scenes");
    v(s.box.grains, "scene.box.grains", "", ge(1), "number of free grains");
    v(s.box.volume_fraction, "scene.box.volume_fraction", "", gt(0).lt(0.74),
      "grain volume over box volume, sets the cube side (0.74: close packing)");
    v(s.box.seed, "scene.box.seed", "", ge(0), "seed of the random positions and velocities");
    v(s.box.initial_speed, "scene.box.initial_speed", "m/s", ge(0), "rms speed of the random initial velocities");
    v(s.box.max_overlap, "scene.box.max_overlap", "d", gt(0).lt(1),
      "the random packing is relaxed (FIRE) until no overlap exceeds this");
    v(s.import.file, "scene.import.file", "", any,
      "extended XYZ or LAMMPS data file; relative to the config file's directory; "
      "required when scene.kind = \"import\"");
    v(s.import.format, "scene.import.format", "", any, "file format; auto: from the file extension");
    v(s.import.type_roles, "scene.import.type_roles", "", any,
      "type label (LAMMPS type number, XYZ species or type) to role; unlisted labels are free");
    v(s.import.periodic, "scene.import.periodic", "", any,
      "periodic x, y, z for LAMMPS data (extended XYZ carries its own pbc)");
    CellSceneConfig& cl = s.cell;
    v(cl.edge, "scene.cell.edge", "d", ge(3), "cell edge L; the box is (L + 2d) x 1.675 L x L, periodic in z");
    v(cl.wall_thickness, "scene.cell.wall_thickness", "d", gt(0).le(3), "grains within this of a face are wall grains");
    v(cl.backstops, "scene.cell.backstops", "", any,
      "a flat repulsive plane at each wall's outer face, moving with it, acting on free grains that came within "
      "d/2 of it (through a hole in the random wall); the run counts the grains that ever touched one");
    v(cl.seed, "scene.cell.seed", "", ge(0), "seed of the deposition (each seed, a different packing)");
    v(cl.pressure, "scene.cell.pressure", "Pa", gt(0), "load P on the bottom wall (total P L^2)");
    v(cl.ramp, "scene.cell.ramp", "m/b", gt(0), "compress: the load ramps from what the wall carries to P L^2 over this");
    v(cl.settle, "scene.cell.settle", "m g d", gt(0),
      "at rest when the kinetic energy per grain is below this (deposit and compress)");
    v(cl.wall_law, "scene.cell.wall_law", "", any, "bottom wall: overdamped (b_w ds/dt = Q) or inertial (eq. 4)");
    v(cl.wall_method, "scene.cell.wall_method", "", any, "cvode-bdf, or explicit-euler (unstable at the paper's dt)");
    v(cl.wall_rtol, "scene.cell.wall_rtol", "", gt(0).lt(1), "CVODE relative tolerance of the wall law");
    v(cl.wall_atol_s, "scene.cell.wall_atol_s", "m", gt(0),
      "CVODE absolute tolerance on s (far below an overlap, d delta ~ 1e-5 m at the paper's P)");
    v(cl.wall_atol_v, "scene.cell.wall_atol_v", "m/s", gt(0), "CVODE absolute tolerance on ds/dt (inertial law)");
    v(cl.amplitude, "scene.cell.amplitude", "rad", ge(0).lt(0.5), "shear amplitude A of theta = A sin(omega t)");
    v(cl.omega, "scene.cell.omega", "rad/s", gt(0), "shear angular frequency");
    v(cl.steps_per_cycle, "scene.cell.steps_per_cycle", "", ge(10), "grain steps per shear cycle; sets dt");
    v(cl.cycles, "scene.cell.cycles", "", ge(0), "cycles of each \"shear\" phase of the timeline");
    v(cl.phases, "scene.cell.phases", "", any,
      "the timeline: deposit, cut, compress, then any sequence of shear (scene.cell.cycles cycles), "
      "shear:N (N cycles) and relax (walls held at theta = 0, load on, until at rest)");
    v(cl.sample_every, "scene.cell.sample_every", "cycles", ge(1),
      "a time-series row every this many cycles (counted over the run), and at the end of every phase");
    v(cl.checkpoint_every, "scene.cell.checkpoint_every", "cycles", ge(0),
      "a checkpoint (DIR/checkpoint.h5) every this many cycles and at the end of every phase after compress; "
      "0: none. Each forces a neighbour-list rebuild, so it is part of the trajectory");
    v(cl.frame_every, "scene.cell.frame_every", "cycles", ge(0),
      "a frame /frames/cycle_N every this many cycles (and at cycle 0); 0: only the final frame");
    v(cl.gravity_after_deposit, "scene.cell.gravity_after_deposit", "", any,
      "false: gravity (needed to pour) is switched off from the cut on, for the compress and the shear");
    v(cl.relax_each_cycle, "scene.cell.relax_each_cycle", "", any,
      "after each cycle, hold the walls at theta = 0 (load on) and let drag bring the grains to rest "
      "(scene.cell.settle) before the next cycle (the paper's SM Fig. S4)");
    v(cl.relax_method, "scene.cell.relax_method", "", any,
      "how relax brings the grains to rest (walls held, load on): damped (the drag alone) or fire (FIRE velocity "
      "mixing on the same steps, dt fixed; the kinetic energy it removes is the ledger's `quenched`)");

    ForcesConfig& f = c.forces;
    v(f.gravity, "forces.gravity", "m/s^2", ge(0), "gravitational acceleration along -y; 0 removes the term");
    v(f.fluid.model, "forces.fluid.model", "", any,
      "background fluid of the drag: still (at rest) or affine (simple shear)");
    v(f.fluid.shear_rate, "forces.fluid.shear_rate", "1/s", any,
      "affine fluid: v_fluid = shear_rate (y - y_ref) along x (box and import scenes; a cell sets it from "
      "its walls, theta_dot / cos^2 theta, and refuses a value here)");
    v(f.fluid.y_ref, "forces.fluid.y_ref", "m", any,
      "affine fluid: height where the fluid is at rest (a cell: its hinge height)");

    v(c.time.dt, "time.dt", "s", gt(0),
      "time step of box and import scenes (a cell's is its cycle over scene.cell.steps_per_cycle); "
      "default: the paper's 2 s period over 45600 steps");
    v(c.time.steps, "time.steps", "", ge(0), "number of steps to run (box and import scenes)");

    v(c.neighbor.skin, "neighbor.skin", "d", gt(0).le(1), "Verlet list radius is d (1 + skin)");

    GuardConfig& g = c.guard;
    v(g.hard_overlap, "guard.hard_overlap", "d", gt(0).lt(1), "an overlap beyond this stops the run");
    v(g.energy_growth, "guard.energy_growth", "", gt(0),
      "energy created without a source (ledger residual), as a fraction of the run's energy scale, "
      "that stops the run");
    v(g.safe_dt_fraction, "guard.safe_dt_fraction", "", gt(0).le(1),
      "`info` warns when dt exceeds this fraction of the contact time t_c");

    v(c.output.sample_every, "output.sample_every", "steps", ge(1), "steps between time-series rows");
    v(c.output.final_frame, "output.final_frame", "", any, "write the last frame");

    AnalysisConfig& an = c.analysis;
    v(an.enabled, "analysis.enabled", "", any,
      "cell runs: Voronoi phi, Steinhardt q4/q6/w6 and crystallites at every time-series row (cycle ends, "
      "theta = 0) and in every frame (notes/analysis.md)");
    v(an.neighbors, "analysis.neighbors", "", any,
      "neighbours of the Steinhardt order: voronoi-weighted (face-area weights), voronoi, cutoff:R (R in d), "
      "nearest:K");
    v(an.bond_threshold, "analysis.bond_threshold", "", ge(-1).lt(1),
      "ten Wolde-Frenkel solid bond: normalized q6 dot product above this");
    v(an.min_bonds, "analysis.min_bonds", "", ge(1), "solid bonds of a crystalline grain");
    v(an.min_neighbors, "analysis.min_neighbors", "", ge(1), "a grain with fewer neighbours has no q_l");
    IntegratorConfig& in = c.integrator;
    v(in.method, "integrator.method", "", any,
      "verlet: explicit fixed steps (velocity-Verlet; forward Euler when overdamped); cvode-bdf: implicit "
      "CVODE BDF with a sparse KLU Jacobian, adaptive steps inside each time.dt (box and import scenes)");
    v(in.rtol, "integrator.rtol", "", gt(0).lt(1), "cvode-bdf: relative tolerance");
    v(in.atol, "integrator.atol", "d", gt(0),
      "cvode-bdf: absolute tolerance of positions (velocities: atol d / t_c; ledger integrals: atol k d^2)");
    v(in.max_steps, "integrator.max_steps", "", ge(1), "cvode-bdf: internal steps allowed within one time.dt");
}

// ---- field <-> TOML node, shared by the writer and the markdown table ------

toml::value<double> to_node(double x) { return toml::value<double>{x}; }
template <Integer I>
toml::value<std::int64_t> to_node(I x) {
    // TOML integers are int64; seeds above 2^63 cannot be written.
    return toml::value<std::int64_t>{static_cast<std::int64_t>(x)};
}
toml::value<bool> to_node(bool b) { return toml::value<bool>{b}; }
template <Named E>
toml::value<std::string> to_node(E e) {
    return toml::value<std::string>{std::string(name_of(e))};
}
toml::value<std::string> to_node(const Path& p) { return toml::value<std::string>{p.string()}; }
toml::table to_node(const RoleMap& roles) {
    toml::table t;
    for (const auto& [label, role] : roles) t.insert_or_assign(label, std::string(name_of(role)));
    t.is_inline(true);
    return t;
}
toml::array to_node(const Periodic& p) { return toml::array{p[0], p[1], p[2]}; }
toml::value<std::string> to_node(const Neighbors& n) { return toml::value<std::string>{analysis::to_string(n)}; }
toml::array to_node(const PhaseList& phases) {
    toml::array a;
    for (const CellPhase& p : phases) a.push_back(phase_text(p));
    return a;
}

// A node as TOML text on one line, for messages, the dump and the key table.
// Floats are written here, shortest round-trip form, because toml++'s printer
// pads them to 17 digits (lossless but unreadable: 9.8100000000000005).
std::string show(const toml::node& n) {
    if (const auto* f = n.as_floating_point()) {
        const double x = f->get();
        if (std::isnan(x)) return "nan";
        std::string t = number_text(x);
        if (std::isfinite(x) && t.find_first_of(".e") == std::string::npos) t += ".0";
        return t;
    }
    if (const auto* t = n.as_table(); t != nullptr && !t->is_inline()) return "{...}";
    constexpr auto flags = toml::toml_formatter::default_flags & ~toml::format_flags::allow_literal_strings;
    std::ostringstream os;
    n.visit([&os, flags](const auto& x) { os << toml::toml_formatter{x, flags}; });
    return os.str();
}

bool is_bare_key(std::string_view s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '_' || ch == '-';
    });
}
std::string key_text(std::string_view k) {
    return is_bare_key(k) ? std::string(k) : show(toml::value<std::string>{std::string(k)});
}
std::string join(std::string_view prefix, std::string_view k) {
    return prefix.empty() ? key_text(k) : std::string(prefix) + "." + key_text(k);
}

// "file: key = value: why (line N)"; "(from --set)" for a command-line value.
std::string message(std::string_view file, std::string_view key, const toml::node* n, std::string_view why) {
    std::string out = std::string(file) + ": " + std::string(key);
    const bool section = n != nullptr && n->is_table() && !n->as_table()->is_inline();
    if (n != nullptr && !section) out += " = " + show(*n);
    out += ": " + std::string(why);
    if (n != nullptr) {
        const auto& src = n->source();
        if (src.path && *src.path == kOverrideSource)
            out += " (from --set)";
        else if (src.begin.line > 0)
            out += " (line " + std::to_string(src.begin.line) + ")";
    }
    return out;
}

// ---- visitors --------------------------------------------------------------

// Every key path, and the section tables above them.
struct KeyIndex {
    std::set<std::string, std::less<>> leaves, sections;

    KeyIndex() {
        Config defaults;
        describe(defaults, *this);
    }
    template <class T>
    void operator()(T&, std::string_view key, std::string_view, Range, std::string_view) {
        leaves.emplace(key);
        for (auto dot = key.find('.'); dot != std::string_view::npos; dot = key.find('.', dot + 1))
            sections.emplace(key.substr(0, dot));
    }
};

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    std::iota(row.begin(), row.end(), std::size_t{0});
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0u : 1u)});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string last_part(std::string_view key) {
    const auto dot = key.rfind('.');
    return std::string(dot == std::string_view::npos ? key : key.substr(dot + 1));
}

// A known key within edit distance 2, else one with the same last part (a key
// written in the wrong table); "" when nothing is close.
std::string suggestion(std::string_view key, const KeyIndex& idx) {
    std::string best;
    std::size_t best_d = 3;
    for (const auto* set : {&idx.leaves, &idx.sections})
        for (const auto& known : *set)
            if (const auto d = edit_distance(key, known); d < best_d) {
                best_d = d;
                best = known;
            }
    if (best.empty())
        for (const auto& known : idx.leaves)
            if (last_part(known) == last_part(key)) return known;
    return best;
}

// Unknown keys anywhere are errors; an unknown table is reported by its first
// key, so the message shows the full dotted path the user wrote.
void check_keys(const toml::table& t, const std::string& prefix, const KeyIndex& idx, std::string_view file) {
    for (auto&& [k, n] : t) {
        std::string key = join(prefix, k.str());
        if (idx.leaves.contains(key)) continue;
        if (idx.sections.contains(key)) {
            if (const auto* sub = n.as_table()) {
                check_keys(*sub, key, idx, file);
                continue;
            }
            throw InputError(message(file, key, &n, "expected a table of keys"));
        }
        const toml::node* leaf = &n;
        while (const auto* sub = leaf->as_table()) {
            if (sub->empty() || sub->is_inline()) break;
            key = join(key, sub->cbegin()->first.str());
            leaf = &sub->cbegin()->second;
        }
        std::string why = leaf->is_table() && !leaf->as_table()->is_inline() ? "unknown table" : "unknown key";
        if (const auto near = suggestion(key, idx); !near.empty()) why += " (did you mean " + near + "?)";
        throw InputError(message(file, key, leaf, why));
    }
}

class Reader {
public:
    Reader(const toml::table& root, std::string_view file) : root_(root), file_(file) {}

    template <class T>
    void operator()(T& field, std::string_view key, std::string_view, Range range, std::string_view) {
        if (const toml::node* n = toml::at_path(root_, key).node()) read(*n, field, key, range);
    }

private:
    [[noreturn]] void fail(std::string_view key, const toml::node& n, std::string_view why) const {
        throw InputError(message(file_, key, &n, why));
    }
    void check(std::string_view key, const toml::node& n, double x, Range r) const {
        if (!r.contains(x)) fail(key, n, r.lo == r.hi ? "must be " + number_text(r.lo) : "must be " + r.text());
    }

    void read(const toml::node& n, double& out, std::string_view key, Range r) const {
        double x = 0.0;
        if (const auto* f = n.as_floating_point())
            x = f->get();
        else if (const auto* i = n.as_integer())
            x = static_cast<double>(i->get());
        else
            fail(key, n, "expected a number");
        if (!std::isfinite(x)) fail(key, n, "must be finite");
        check(key, n, x, r);
        out = x;
    }
    template <Integer I>
    void read(const toml::node& n, I& out, std::string_view key, Range r) const {
        const auto* i = n.as_integer();
        if (i == nullptr) fail(key, n, n.is_floating_point() ? "expected an integer, not a float" : "expected an integer");
        check(key, n, static_cast<double>(i->get()), r);  // every range fits in I
        out = static_cast<I>(i->get());
    }
    void read(const toml::node& n, bool& out, std::string_view key, Range) const {
        const auto* b = n.as_boolean();
        if (b == nullptr) fail(key, n, "expected true or false");
        out = b->get();
    }
    template <Named E>
    void read(const toml::node& n, E& out, std::string_view key, Range) const {
        const auto* s = n.as_string();
        const auto e = s != nullptr ? parse_name<E>(s->get()) : std::nullopt;
        if (!e) fail(key, n, (s != nullptr ? "must be one of " : "expected a string, one of ") + choices<E>());
        out = *e;
    }
    void read(const toml::node& n, Path& out, std::string_view key, Range) const {
        const auto* s = n.as_string();
        if (s == nullptr) fail(key, n, "expected a string (a file path)");
        out = s->get();
    }
    void read(const toml::node& n, RoleMap& out, std::string_view key, Range r) const {
        const auto* t = n.as_table();
        if (t == nullptr) fail(key, n, "expected a table of type label = role");
        out.clear();
        for (auto&& [label, role_node] : *t) {
            const std::string sub = join(key, label.str());
            if (label.str().empty()) fail(sub, role_node, "empty type label");
            Role role{};
            read(role_node, role, sub, r);
            out[std::string(label.str())] = role;
        }
    }
    void read(const toml::node& n, Neighbors& out, std::string_view key, Range) const {
        const auto* s = n.as_string();
        if (s == nullptr) fail(key, n, "expected a string: voronoi-weighted, voronoi, cutoff:R or nearest:K");
        try {
            out = analysis::parse_neighbor_definition(s->get(), std::string(key) + " = \"" + s->get() + "\"");
        } catch (const InputError& e) {
            fail(key, n, e.what());
        }
    }
    void read(const toml::node& n, PhaseList& out, std::string_view key, Range) const {
        const auto* a = n.as_array();
        if (a == nullptr || !a->is_homogeneous<std::string>())
            fail(key, n, "expected an array of phase names, e.g. [\"deposit\", \"cut\", \"compress\", \"shear\"]");
        out.clear();
        for (std::size_t i = 0; i < a->size(); ++i) {
            const auto parsed = parse_phase(a->get(i)->as_string()->get());
            if (const auto* why = std::get_if<std::string>(&parsed)) fail(key, n, fmt_phase_error(i, *why));
            out.push_back(std::get<CellPhase>(parsed));
        }
        // The cell exists only after deposit and cut, and is loaded only after
        // compress: those three come first, once.
        const std::array<PhaseKind, 3> prefix{PhaseKind::deposit, PhaseKind::cut, PhaseKind::compress};
        for (std::size_t i = 0; i < out.size(); ++i) {
            const bool early = i < prefix.size();
            if (early ? out[i].kind != prefix[i]
                      : out[i].kind != PhaseKind::shear && out[i].kind != PhaseKind::relax)
                fail(key, n, fmt_phase_error(i, early ? "the timeline starts \"deposit\", \"cut\", \"compress\""
                                                      : "after compress come only \"shear\" and \"relax\" phases"));
        }
        if (out.size() < prefix.size())
            fail(key, n, "the timeline starts \"deposit\", \"cut\", \"compress\"");
    }
    static std::string fmt_phase_error(std::size_t i, std::string_view why) {
        return "phase " + std::to_string(i + 1) + ": " + std::string(why);
    }
    void read(const toml::node& n, Periodic& out, std::string_view key, Range) const {
        const auto* a = n.as_array();
        if (a == nullptr || a->size() != 3 || !a->is_homogeneous<bool>())
            fail(key, n, "expected an array of 3 booleans (x, y, z)");
        for (std::size_t i = 0; i < 3; ++i) out[i] = a->get(i)->as_boolean()->get();
    }

    const toml::table& root_;
    std::string_view file_;
};

// Writes keys in table order, one [section] header per run of keys; describe()
// must keep each section's keys together (the round-trip test would fail).
struct Writer {
    std::string text;
    std::string section;
    std::set<std::string, std::less<>> written{""};

    template <class T>
    void operator()(const T& field, std::string_view key, std::string_view, Range, std::string_view) {
        const auto dot = key.rfind('.');
        const std::string_view sec = dot == std::string_view::npos ? "" : key.substr(0, dot);
        if (sec != section) {
            if (!written.emplace(sec).second)
                throw std::logic_error("config describe(): keys of [" + std::string(sec) + "] are not together");
            section = sec;
            text += "\n[" + section + "]\n";
        }
        text += std::string(key.substr(dot + 1)) + " = " + show(to_node(field)) + "\n";
    }
};

class Markdown {
public:
    std::string text =
        "| key | type | unit | default | allowed | meaning |\n"
        "|-----|------|------|---------|---------|---------|\n";

    template <class T>
    void operator()(const T& field, std::string_view key, std::string_view unit, Range range,
                    std::string_view meaning) {
        const auto [type, allowed] = kind(field, range);
        text += "| `" + std::string(key) + "` | " + type + " | " + (unit.empty() ? "-" : std::string(unit)) +
                " | `" + show(to_node(field)) + "` | " + allowed + " | " + std::string(meaning) + " |\n";
    }

private:
    using Pair = std::pair<std::string, std::string>;
    static Pair kind(double, Range r) { return {"float", r.text()}; }
    template <Integer I>
    static Pair kind(I, Range r) { return {"integer", r.text()}; }
    static Pair kind(bool, Range) { return {"boolean", "true, false"}; }
    template <Named E>
    static Pair kind(E, Range) { return {"string", choices<E>()}; }
    static Pair kind(const Path&, Range) { return {"string", "a file path"}; }
    static Pair kind(const RoleMap&, Range) { return {"table", "label = " + choices<Role>()}; }
    static Pair kind(const Periodic&, Range) { return {"array", "3 booleans"}; }
    static Pair kind(const Neighbors&, Range) { return {"string", "voronoi-weighted, voronoi, cutoff:R, nearest:K"}; }
    static Pair kind(const PhaseList&, Range) {
        return {"array", "deposit, cut, compress, then shear, shear:N, relax"};
    }
};

// ---- overrides ---------------------------------------------------------------

std::string trim(std::string_view s) {
    const auto b = s.find_first_not_of(" \t");
    if (b == std::string_view::npos) return {};
    return std::string(s.substr(b, s.find_last_not_of(" \t") - b + 1));
}

// "dotted.key=value" with the value in TOML. A bare word (scene.kind=import)
// is taken as a string: a shell user would not think to type the quotes.
toml::table parse_override(std::string_view text, std::string_view file) {
    const auto eq = text.find('=');
    const std::string key = trim(text.substr(0, eq));
    const auto bad = [&](std::string_view why) {
        return InputError(std::string(file) + ": --set " + std::string(text) + ": " + std::string(why));
    };
    if (eq == std::string_view::npos || key.empty()) throw bad("expected dotted.key=value");
    const std::string value = trim(text.substr(eq + 1));
    try {
        return toml::parse(key + " = " + value, kOverrideSource);
    } catch (const toml::parse_error&) {
    }
    try {
        return toml::parse(key + " = " + show(toml::value<std::string>{value}), kOverrideSource);
    } catch (const toml::parse_error& e) {
        throw bad(e.description());
    }
}

// Tables merge key by key (so --set scene.import.type_roles.3=fixed adds one
// label); anything else replaces what the file had.
void merge(toml::table& dst, toml::table& src) {
    for (auto&& [k, n] : src) {
        if (auto* s = n.as_table())
            if (auto* d = dst.get_as<toml::table>(k.str())) {
                merge(*d, *s);
                continue;
            }
        dst.insert_or_assign(k, std::move(n));
    }
}

void check_consistency(const Config& c, std::string_view file) {
    if (c.scene.kind == SceneKind::import && c.scene.import.file.empty())
        throw InputError(std::string(file) + ": scene.import.file = \"\": required when scene.kind = \"import\"");
}

}  // namespace

Config parse_config(std::string_view toml_text, const std::filesystem::path& source,
                    const std::vector<std::string>& overrides) {
    const std::string file = source.empty() ? std::string("<config>") : source.string();
    toml::table root;
    try {
        root = toml::parse(toml_text, std::string_view(file));
    } catch (const toml::parse_error& e) {
        throw InputError(file + ":" + std::to_string(e.source().begin.line) + ":" +
                         std::to_string(e.source().begin.column) + ": TOML syntax error: " +
                         std::string(e.description()));
    }
    const KeyIndex index;
    check_keys(root, "", index, file);
    for (const auto& text : overrides) {
        toml::table doc = parse_override(text, file);
        check_keys(doc, "", index, file);
        merge(root, doc);
    }

    Config cfg;
    Reader reader(root, file);
    describe(cfg, reader);
    check_consistency(cfg, file);
    cfg.source = source;
    return cfg;
}

Config load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw InputError(file.string() + ": config file not found (or not a regular file)");
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(file.string() + ": cannot open config file");
    std::ostringstream text;
    text << in.rdbuf();
    return parse_config(text.str(), file, overrides);
}

std::string to_toml(const Config& cfg) {
    Config copy = cfg;  // describe() takes a mutable Config because the reader fills one
    Writer writer;
    writer.text = "# shearcell resolved config: every key, defaults included\n";
    describe(copy, writer);
    return writer.text;
}

std::string describe_keys_markdown() {
    Config defaults;
    Markdown table;
    describe(defaults, table);
    return table.text;
}

}  // namespace shearcell
