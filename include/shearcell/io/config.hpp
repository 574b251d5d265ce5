#pragma once
// The run configuration: plain validated structs. TOML is parsed in exactly one
// place (src/io/config.cpp) and nothing else in the program sees strings.
// Every key, its unit, its default and its range are declared once, in
// `describe()` in src/io/config_table.hpp; parsing, the resolved-config dump stored in every
// output file and `notes/config-keys.md` all come from that one table.
#include "shearcell/analysis/neighbors.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/core/material.hpp"
#include "shearcell/integrate/method.hpp"
#include "shearcell/wall/wall_integrator.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace shearcell {

inline constexpr int kConfigSchemaVersion = 1;

enum class SceneKind { box, import, cell };
enum class FileFormat { automatic, xyz, lammps };

struct BoxSceneConfig {
    std::int64_t grains = 500;            // number of free grains
    double volume_fraction = 0.60;        // sets the cubic box side, dimensionless
    std::uint64_t seed = 1;               // random positions and velocities
    double initial_speed = 0.0;           // m/s, rms speed of random initial velocities
    double max_overlap = 1e-3;            // in d: the random packing is relaxed (FIRE) below this
};

struct ImportSceneConfig {
    std::filesystem::path file;           // relative paths are relative to the config file
    FileFormat format = FileFormat::automatic;
    std::map<std::string, Role> type_roles;  // type label (LAMMPS type number, XYZ species or type) -> role; unlisted: free
    std::array<bool, 3> periodic{true, true, true};  // for LAMMPS data (XYZ carries pbc)
};

// One phase of a cell run's timeline (scene.cell.phases): the program's
// phases are deposit, cut, compress, then any sequence of shear (n cycles)
// and relax (walls held at theta = 0, load on, until at rest).
enum class PhaseKind { deposit, cut, compress, shear, relax };
// How relax (the phase, and relax_each_cycle) brings the grains to rest with
// the walls held: the run's own damped dynamics, or FIRE on top of it.
enum class RelaxMethod { damped, fire };
// What a cell run does with a cut wall whose grains lie in a plane
// (cell/roughness.hpp: WallRoughness::flat, a share of at least flat_share of
// its grains within 0.02 d of one distance from the face).
enum class WallCheck { refuse, warn };
// The bottom corners (core/cell_drive.hpp, notes/cell-geometry.md): fixed, the
// sidewalls' lowest grains follow the bottom's travel (a stretch along the
// wall), so the bottom does not slide past them as the packing compacts;
// sliding, rigid sidewalls with the bottom sliding between them (the reading
// before issue 15).
enum class CornerMode { fixed, sliding };
struct CellPhase {
    PhaseKind kind = PhaseKind::shear;
    std::int64_t cycles = -1;             // shear: cycles; -1: scene.cell.cycles
    bool operator==(const CellPhase&) const = default;
};
using PhaseList = std::vector<CellPhase>;

// The shear cell (spec section 1): pour, cut, compress under P, then shear
// cycles with theta = A sin(omega t). dt is the cycle over steps_per_cycle, so
// cycle ends fall on exact steps (time.dt and time.steps are not used).
struct CellSceneConfig {
    double edge = 6.0;                    // L, in d (the paper: 13, 15, 17, 20)
    double wall_thickness = 1.0;          // t, in d (the paper's)
    // The deposit container is this much wider than the cell on each side,
    // deeper below it, and the packing must reach this far above it, so that
    // no wall grain touched the container (0: the container is the cell: its
    // walls are the monolayers that settled flat against the container).
    double deposit_margin = 4.0;          // in d
    WallCheck wall_check = WallCheck::refuse;
    CornerMode corners = CornerMode::fixed;
    double corner_height = 1.0;           // in d: the corner blocks (cell/geometry.hpp); 0: none
    std::uint64_t seed = 1;               // of the deposition
    double pressure = 954.0;              // P on the bottom wall, Pa
    double ramp = 4.0;                    // load ramp time, in drag times m/b
    double settle = 1e-6;                 // at rest: kinetic energy per grain < settle m g d
    WallLaw wall_law = WallLaw::overdamped;
    WallMethod wall_method = WallMethod::cvode_bdf;
    double wall_rtol = 1e-7;              // CVODE relative tolerance of the wall law
    double wall_atol_s = 1e-12;           // m, CVODE absolute tolerance on s
    double wall_atol_v = 1e-9;            // m/s, on ds/dt (inertial law)
    double amplitude = 0.05;              // A, rad
    double omega = 3.14159265358979323846;  // rad/s
    std::int64_t steps_per_cycle = 45600;
    std::int64_t cycles = 2;
    std::int64_t frame_every = 0;         // cycles between frames "cycle_N" (0: only the final frame)
    std::int64_t sample_every = 1;        // cycles between time-series rows (and at each phase's end)
    std::int64_t checkpoint_every = 10;   // cycles between checkpoints (and at each phase's end); 0: none
    std::int64_t error_check_every = 0;   // cycles between error checks at dt/2 and dt/4 (cell_run.cpp); 0: none
    PhaseList phases{{PhaseKind::deposit, -1}, {PhaseKind::cut, -1}, {PhaseKind::compress, -1}, {PhaseKind::shear, -1}};
    bool relax_each_cycle = false;
    RelaxMethod relax_method = RelaxMethod::damped;        // the paper's second protocol: bring the grains to rest after each cycle
    bool backstops = true;                // flat planes at the walls' outer faces, acting on free grains only
    bool gravity_after_deposit = true;    // false: g = 0 from the cut on (the paper: gravity is not essential)
};

struct SceneConfig {
    SceneKind kind = SceneKind::box;
    Dynamics dynamics = Dynamics::inertial;  // overdamped: b dx/dt = F (box and import scenes)
    BoxSceneConfig box;
    ImportSceneConfig import;
    CellSceneConfig cell;
};

struct ForcesConfig {
    double gravity = 9.81;                // m/s^2 along -y; 0 removes the term
    Fluid fluid;
};

// time.dt: a step in s, or "auto" (core/auto_dt.hpp: chosen from
// time.error_target at the run's start). Reads as the step it holds, so
// code that only runs a given dt needs nothing else.
struct TimeStep {
    double value = 2.0 / 45600.0;  // s: the paper's period 2 pi / omega = 2 s over 45600 steps
    bool automatic = false;
    TimeStep() = default;
    explicit TimeStep(double s) : value(s) {}
    TimeStep& operator=(double s) {
        value = s;
        automatic = false;
        return *this;
    }
    operator double() const { return value; }  // NOLINT
    bool operator==(const TimeStep&) const = default;
};

struct TimeConfig {
    TimeStep dt;
    std::int64_t steps = 1000;
    double error_target = 1e-4;           // d: time.dt = "auto": the rms position error of the free grains at the horizon
    double error_horizon = 10.0;          // binary collision times t_c = pi / sqrt(2k/m): that horizon
};

struct NeighborConfig {
    double skin = 0.1;                    // in d: Verlet list radius is d (1 + skin)
};

struct GuardConfig {
    double hard_overlap = 0.2;            // in d: overlap that stops the run
    double warn_fraction = 0.25;          // cell runs warn when the largest overlap passes this * hard_overlap
    double energy_growth = 0.5;           // ledger residual (energy created without a source), as a fraction of the run's energy scale, that stops the run
    double safe_dt_fraction = 0.2;        // `info` warns when dt > this * t_c
};

// The structure analysis of cell runs (analysis/frame_analysis.hpp): at every
// time-series row and into every frame.
struct AnalysisConfig {
    bool enabled = true;
    analysis::NeighborDefinition neighbors;  // default voronoi-weighted (Mickel et al. 2013)
    double bond_threshold = 0.7;             // ten Wolde solid bond: d6 above this
    std::int64_t min_bonds = 7;              // solid bonds of a crystalline grain
    std::int64_t min_neighbors = 4;          // fewer: q_l undefined
};

struct OutputConfig {
    std::int64_t sample_every = 100;      // steps between time-series rows
    bool final_frame = true;
    bool contacts = false;                // frames also hold their contact list (io/contacts_io.hpp)
};

// The integrator of box and import scenes (integrate/method.hpp).
struct IntegratorConfig {
    IntegratorMethod method = IntegratorMethod::verlet;
    double rtol = 1e-6;                   // cvode-bdf: relative tolerance
    double atol = 1e-8;                   // cvode-bdf: absolute tolerance, in d (positions)
    std::int64_t max_steps = 100000;      // cvode-bdf: internal steps allowed per time.dt
};

struct Config {
    int schema_version = kConfigSchemaVersion;
    Material material;
    SceneConfig scene;
    ForcesConfig forces;
    TimeConfig time;
    NeighborConfig neighbor;
    GuardConfig guard;
    OutputConfig output;
    AnalysisConfig analysis;
    IntegratorConfig integrator;

    std::filesystem::path source;         // the file it came from (for messages and relative paths)
};

// Parse and validate. `overrides` are "dotted.key=value" strings (from --set),
// applied before validation; the value is TOML (strings need quotes unless they
// are bare words). Throws InputError naming the key, the file and the value.
// Messages read "file: dotted.key = value: rule (line N)", or "(from --set)";
// syntax errors read "file:line:column: TOML syntax error: ...". An override on a
// table key merges into the file's table (type_roles.3=fixed adds one label).
// load_config sets Config::source to `file`; parse_config sets it to `source`.
[[nodiscard]] Config load_config(const std::filesystem::path& file,
                                 const std::vector<std::string>& overrides = {});
[[nodiscard]] Config parse_config(std::string_view toml_text, const std::filesystem::path& source,
                                  const std::vector<std::string>& overrides = {});

// The fully resolved config (every key, defaults included) as TOML text.
// Lossless: parse_config(to_toml(c)) gives back every field of c exactly.
[[nodiscard]] std::string to_toml(const Config& cfg);

// Markdown table of every key: name, unit, default, range, meaning.
[[nodiscard]] std::string describe_keys_markdown();

}  // namespace shearcell
