#pragma once
// The key table of the config (describe()) and what it is written with: the
// numeric ranges, the enum spellings, the phase tokens. Private to
// src/io/config.cpp, which holds the TOML reader, the writer and the markdown
// table that visit it; split out so that the table reads on its own.
#include "shearcell/io/config.hpp"

#include <array>
#include <charconv>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace shearcell::config_detail {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Shortest text that reads back to the same double.
inline std::string number_text(double x) {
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
struct Names<WallCheck> {
    static constexpr std::array<std::pair<std::string_view, WallCheck>, 2> list{
        {{"refuse", WallCheck::refuse}, {"warn", WallCheck::warn}}};
};
template <>
struct Names<CornerMode> {
    static constexpr std::array<std::pair<std::string_view, CornerMode>, 2> list{
        {{"fixed", CornerMode::fixed}, {"sliding", CornerMode::sliding}}};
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
inline std::string phase_text(const CellPhase& p) {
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
inline std::variant<CellPhase, std::string> parse_phase(std::string_view text) {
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
    v(m.stiffness, "material.stiffness", "N/m", gt(0), "contact spring constant k of eq. 1 (material.contact = \"linear\")");
    v(m.drag, "material.drag", "kg/s", ge(0), "Stokes drag constant b; 0 removes the drag term (box and imported scenes; a shear cell needs b > 0 to come to rest)");
    v(m.contact, "material.contact", "", any,
      "contact law: \"linear\" (eq. 1, F = k d delta) or \"hertz\" (F = k_h (d delta)^{3/2}, material.hertz_stiffness)");
    v(m.hertz_stiffness, "material.hertz_stiffness", "N/m^1.5", gt(0),
      "k_h of the Hertz law (material.contact = \"hertz\"); the default is about k = 654 N/m at an overlap of 0.01 d");
    v(m.hertz_overlap, "material.hertz_overlap", "d", gt(0).lt(1),
      "Hertz law: the overlap whose tangent stiffness 3/2 k_h (delta d)^{1/2} stands for k in the time-step checks, "
      "the collision time and the overlap scales");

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
    v(cl.deposit_margin, "scene.cell.deposit_margin", "d", ge(0).le(20),
      "the deposit's container is this much wider than the cell on both sides and deeper below it, and the "
      "packing reaches this far above it, so the cut walls come from the packing's interior (random); 0: the "
      "container is the cell, and its walls are the flat monolayers that settled against the container");
    v(cl.wall_check, "scene.cell.wall_check", "", any,
      "refuse: stop after the cut when a wall's grains lie in a plane (40 % or more of them within 0.02 d of one "
      "distance from the face; 4 % when random); warn: print a warning and run on");
    v(cl.corners, "scene.cell.corners", "", any,
      "fixed: the sidewalls stretch along themselves so that their lowest grains follow the bottom wall's travel, "
      "and the bottom does not slide past them as the packing compacts or dilates; sliding: "
      "rigid sidewalls, the bottom slides between them (before issue 15; a grain in a bottom corner is then "
      "squeezed under a sidewall grain as the packing compacts, notes/cell-geometry.md)");
    v(cl.corner_height, "scene.cell.corner_height", "d", ge(0).le(5),
      "corner blocks: the sidewall grains within this of the bottom's inner face belong to the bottom wall, "
      "those within this of the top's to the top, so each corner is a rigid pocket and the sidewalls turn about "
      "straight joints at the blocks' ends (the hinge at Ly - t - this); 0: the sidewalls reach the corners");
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
    v(cl.steps_per_cycle, "scene.cell.steps_per_cycle", "", ge(10), "grain steps per shear cycle; sets dt (with time.dt = \"auto\": only the pour's)");
    v(cl.cycles, "scene.cell.cycles", "", ge(0), "cycles of each \"shear\" phase of the timeline");
    v(cl.phases, "scene.cell.phases", "", any,
      "the timeline: deposit, cut, compress, then any sequence of shear (scene.cell.cycles cycles), "
      "shear:N (N cycles) and relax (walls held at theta = 0, load on, until at rest)");
    v(cl.sample_every, "scene.cell.sample_every", "cycles", ge(1),
      "a time-series row every this many cycles (counted over the run), and at the end of every phase");
    v(cl.checkpoint_every, "scene.cell.checkpoint_every", "cycles", ge(0),
      "a checkpoint (DIR/checkpoint.h5) every this many cycles and at the end of every phase after compress; "
      "0: none. Each forces a neighbour-list rebuild, so it is part of the trajectory");
    v(cl.error_check_every, "scene.cell.error_check_every", "cycles", ge(0),
      "every this many cycles, the cycle's start is rerun over 10 binary collision times at dt, dt/2 and dt/4 (copies of the "
      "state; the run itself is unchanged): the rows' error_* columns estimate the discretization error of "
      "the positions and of phi_occupied. 0: none; integrator.method = \"verlet\" only");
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
      "default: the paper's 2 s period over 45600 steps. \"auto\": chosen from the contact network for "
      "time.error_target (velocity-Verlet, inertial; notes/validation, auto dt): at the start of a box or "
      "import run; in a cell at the compress and at each shear phase's start, a whole number of steps per "
      "cycle (the rows' dt column)");
    v(c.time.steps, "time.steps", "", ge(0), "number of steps to run (box and import scenes)");
    v(c.time.error_target, "time.error_target", "d", gt(0).lt(1),
      "time.dt = \"auto\": the rms position error of the free grains at the horizon below, in d");
    v(c.time.error_horizon, "time.error_horizon", "t_c", gt(0).le(1e6),
      "time.dt = \"auto\": the horizon of that error, in binary collision times t_c = pi / sqrt(2k/m) "
      "(short of a packing's chaotic divergence: the timestep study's 3.33 ms is 8.6 t_c)");

    v(c.neighbor.skin, "neighbor.skin", "d", gt(0).le(1), "Verlet list radius is d (1 + skin)");

    GuardConfig& g = c.guard;
    v(g.hard_overlap, "guard.hard_overlap", "d", gt(0).lt(1), "an overlap beyond this stops the run");
    v(g.warn_fraction, "guard.warn_fraction", "", gt(0).le(1),
      "cell runs: a warning line (with both grains and where) when the largest overlap passes this fraction of "
      "guard.hard_overlap; the rows count them (overlap_warnings)");
    v(g.energy_growth, "guard.energy_growth", "", gt(0),
      "energy created without a source (ledger residual), as a fraction of the run's energy scale, "
      "that stops the run");
    v(g.safe_dt_fraction, "guard.safe_dt_fraction", "", gt(0).le(1),
      "`info` warns when dt exceeds this fraction of the contact time t_c");

    v(c.output.sample_every, "output.sample_every", "steps", ge(1), "steps between time-series rows");
    v(c.output.final_frame, "output.final_frame", "", any, "write the last frame");
    v(c.output.contacts, "output.contacts", "", any,
      "every frame also holds its contact list, FRAME/contacts (id_i, id_j, overlap, normal_force, branch), for "
      "force-chain studies");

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
      "CVODE BDF with a sparse KLU Jacobian, adaptive steps inside each time.dt (in a cell: the grains and the "
      "bottom wall as one system; the pour stays verlet)");
    v(in.rtol, "integrator.rtol", "", gt(0).lt(1), "cvode-bdf: relative tolerance");
    v(in.atol, "integrator.atol", "d", gt(0),
      "cvode-bdf: absolute tolerance of positions (velocities: atol d / t_c; ledger integrals: atol k d^2)");
    v(in.max_steps, "integrator.max_steps", "", ge(1), "cvode-bdf: internal steps allowed within one time.dt");
}

}  // namespace shearcell::config_detail
