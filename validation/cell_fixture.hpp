#pragma once
// Shear-cell scenes for the studies. `compressed_cell` runs the protocol
// (deposit, cut, compress) once and keeps its checkpoint; `shear_from` starts
// an engine from that state at t = 0 with any time step, stiffness or wall
// method, the load held at P L^2 and theta = A sin(omega t) from t = 0, so runs
// that differ only in dt start from the same grains; `compress_from_cut` runs
// the compress again from the cut at any k and dt. `sample`, `voronoi_phi` and
// `settle` read and relax such an engine as the protocol does; and
// `continue_protocol` runs the protocol itself on from the compressed state
// with other shear settings.
#include "json.hpp"

#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/config.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace shearcell::validation {

// A cell config for the studies: L = `edge` d, the paper's material, P, g and
// dt (45600 steps per cycle of omega = pi: at omega = 10 pi, 4560 steps), seed.
[[nodiscard]] Config cell_config(double edge, double amplitude, double omega, std::int64_t steps_per_cycle,
                                 std::uint64_t seed);

struct CompressedCell {
    Config cfg;
    CellCheckpoint state;  // at the end of compress
};
// Runs deposit, cut, compress of `cfg` in `work` (its output is kept there).
[[nodiscard]] CompressedCell compressed_cell(Config cfg, const std::filesystem::path& work);

struct CellSimOptions {
    double dt = 0.0;                     // s (0: the config's cell dt)
    double stiffness_factor = 1.0;       // k = factor x the config's
    WallMethod wall_method = WallMethod::cvode_bdf;
    double wall_rtol = 0.0;              // 0: the config's
    bool drag = true;                    // false: b = 0 for the grains (the wall keeps N_b b)
    DragScheme drag_scheme = DragScheme::trapezoidal;
    // cvode_bdf: the whole system (grains and bottom wall) by CVODE BDF at
    // `tolerances`; dt is then the sampling interval, and wall_method unused.
    IntegratorMethod method = IntegratorMethod::verlet;
    ImplicitTolerances tolerances{};
};

struct CellSim {
    std::shared_ptr<CellDrive> drive;
    std::unique_ptr<Engine> engine;
    // Free grains' positions by id, m (3 x N; wall columns hold the walls').
    [[nodiscard]] Eigen::Matrix3Xd positions_by_id() const;
};
[[nodiscard]] CellSim shear_from(const CompressedCell& c, const CellSimOptions& opt);
// The compress phase again, with opt's dt and stiffness, from c's cut (the
// grains as deposited): the load ramps from what the bottom wall carries to
// P L^2 over scene.cell.ramp drag times, then `settle` (below) until at rest.
// So runs at different k share one deposited packing and each is compressed by
// the protocol at its own k.
[[nodiscard]] CellSim compress_from_cut(const CompressedCell& c, const CellSimOptions& opt);

// What a study reads off a CellSim at one instant: the cell run's row columns
// (protocol/cell_run.cpp), computed the same way.
struct CellSample {
    double time = 0.0;          // s
    double theta = 0.0;         // rad
    double s = 0.0;             // m, the bottom wall's coordinate along n
    double height = 0.0;        // m, between the bottom's and the top's inner faces
    double phi_occupied = 0.0;  // free grains' volume / (L^2 height)
    double kinetic = 0.0;       // J per free grain
    double mean_overlap = 0.0;  // d, over contacts
    double max_overlap = 0.0;   // d
    double contacts = 0.0;      // pairs with delta > 0 (free-free and free-wall)
    double load_residual = 0.0; // |Q| / (P L^2): the wall's force balance along n (the load's part cos theta)
    // Filled by sample_contacts only (a direct pair loop over every grain pair
    // with a free grain in it, independent of the engine's lists): the mean overlap
    // over free-free and over free-wall contacts, and the contact stress
    // sigma_aa = (1/V) sum_c F_c r_c n_a^2 (V = L^2 h) in units of P, so a
    // lateral stress locked in by the walls shows apart from the loaded axis y.
    double mean_overlap_free = 0.0, mean_overlap_wall = 0.0;  // d
    double contacts_free = 0.0, contacts_wall = 0.0;
    std::array<double, 3> stress{0.0, 0.0, 0.0};  // sigma_xx, sigma_yy, sigma_zz over P
    // The contact with the largest overlap: its partner's role (free, fixed = the
    // top, driven = a sidewall or the bottom), and the distance of its free
    // grain from the nearer hinge line, in d.
    Role max_partner = Role::free;
    double max_hinge_distance = 0.0;
};
[[nodiscard]] CellSample sample(const CellSim& sim, const CompressedCell& c);
// `sample` plus the contact breakdown (O(N^2): for a few samples, not a loop).
[[nodiscard]] CellSample sample_contacts(const CellSim& sim, const CompressedCell& c);
// The Voronoi phi (mean phi_local over free grains, analysis::analyze_frame
// with the config's analysis options, in the box widened to hold every grain):
// `phi` with the spec's grain volume (pi d^3/6)(1 - delta_max)^3, and
// `nominal` with pi d^3/6, so a change of the cells alone (compaction) shows
// apart from the overlap's correction to the grain volume.
// `crystalline`: the frame's crystalline fraction (ten Wolde bonds) from the
// same analysis.
struct VoronoiPhi {
    double phi = 0.0, nominal = 0.0, crystalline = 0.0;
};
[[nodiscard]] VoronoiPhi voronoi_phi(const CellSim& sim, const CompressedCell& c);

// Holds the sidewalls at theta = 0 (load on) and steps until at rest by the
// protocol's criterion (the relax and compress phases): kinetic energy per free
// grain below scene.cell.settle x m g d, |ds/dt| below the speed of a grain
// with that energy, |Q| < 1e-3 P L^2, and at least `min_time` (s) stepped.
// Returns the steps taken; BlowUpError when not at rest within `max_time` (s).
std::int64_t settle(CellSim& sim, const CompressedCell& c, double min_time, double max_time);
// The same with the sidewalls held at their present tilt theta_c instead:
// theta(t) = theta_c cos(w (t - t_now)) with w = 1e-3 rad/s, so theta stays
// within 1e-6 theta_c of theta_c over the 1 s a relaxation may take (call it
// at a turning point, where dtheta/dt = 0 already); the wall's balance is
// taken along n at that tilt.
std::int64_t hold_until_rest(CellSim& sim, const CompressedCell& c, double min_time, double max_time);

// Quasistatic shear by steps (athermal quasistatic shear, Maloney and
// Lemaitre, PRE 74, 016118 (2006), here under the load and gravity): the
// sidewalls jump from their present tilt theta to theta_to, the free grains
// move affinely with the cell (each keeps its coordinates along e_x and n(theta)
// from the hinge line: lambda = (y - y_h) / cos theta, x += lambda (sin theta_to
// - sin theta), y = y_h + lambda cos theta_to; the bottom wall keeps s, so it
// moves the same way), and then the walls are held at theta_to and the grains
// relaxed to rest by hold_until_rest's criterion: by the drag alone (the
// dynamics' own dissipation, so a rearrangement follows the equations of the
// finite-rate runs) or, with `fire`, by FIRE. Returns the steps taken.
std::int64_t quasistatic_step(CellSim& sim, const CompressedCell& c, double theta_to, bool fire, double max_time);

// Continues the protocol of `c` from its compressed state with `cfg`: the
// phases of cfg after deposit, cut, compress (shear:N, relax; with
// relax_each_cycle, omega, steps_per_cycle, amplitude as cfg has them), run by
// run_cell itself, so the protocol's own code is what is measured. The
// material and the time step must be c's (the checkpoint's clock counts steps
// of that dt): InputError otherwise. Writes DIR/run.h5 and returns its path.
std::filesystem::path continue_protocol(const CompressedCell& c, Config cfg, const std::filesystem::path& dir);

// A study's material in its runs file and back (its analysis reads the
// material the runs used, not today's defaults).
[[nodiscard]] Json material_json(const Material& m);
[[nodiscard]] Material material_from_json(const Json& j);

// Ids of the free grains of a sim, ascending (columns of positions_by_id()).
[[nodiscard]] std::vector<std::int64_t> free_ids(const CellSim& sim);
// Steps the engine `steps` times and returns the wall-clock time spent, s
// (std::chrono::steady_clock around the stepping only).
double run_timed(CellSim& sim, std::int64_t steps);

}  // namespace shearcell::validation
