#pragma once
// The shear cell's wall motion as a Drive: sidewalls tilt with theta(t) = A sin(omega t),
// hinged at their top edges; the top wall is fixed; the bottom wall is translated
// along n(theta) with its one degree of freedom s, either prescribed (s(t)) or
// loaded: a BottomWall (wall/; a WallIntegrator, CVODE by default) advances s over each grain
// step under the load law
//     Q(s, tau) = sum_{j in bottom} F_j . n + (P L^2(tau) - m_b g) y . n,
// with the free grains' positions interpolated linearly between the step ends
// (spec section 1, "Coupling to the grains"); the grains then see the wall at the
// step end. Wall grains are found by id: reference positions (theta = 0, s = s0)
// and wall ids are stored per id from the cut.
//
// The bottom's contacts are taken from the engine's Verlet list (rebuilt after
// place() when needed), so on the one step where a pair first comes within the
// list radius it can be missed for that step; the list's skin makes that a pair
// still short of contact. The energy ledger books the bottom grains' work on the
// free grains (work_driven); the load's work and the wall's own drag are not yet
// separate ledger entries.
//
// Backstops (set_backstops): a flat plane at each wall's outer face (the faces
// of CellKinematics::contains), moving with its wall, pushes free grains with
// the plane law of core/planes.hpp (the force of a mirror grain): it acts only
// on a grain whose centre comes within d/2 of the outer face, that is one that
// has gone deep into the wall layer through a hole, never on grains at the
// random inner surface. The sidewalls' planes act below the hinges, fixed ones
// at x = 0 and x = Lx above them (the top wall's sides, with the corner
// blocks' heads), faded into each other over the last d below the hinges, the
// top's and the bottom's across the cell. Their energy is spring energy, and the
// power F . u they deliver (u: the wall's velocity at the grain) is booked in
// work_driven. The drive remembers every grain that ever touched one.
//
// Fixed corners (set_fixed_corners, scene.cell.corners = "fixed"): the sidewalls
// stretch along n by xi e (cell/kinematics.hpp) with the corner offset
// e = s - s0, the bottom's travel: the sidewall grains at the bottom's
// reference height move with the bottom, those at the hinge stay, and the
// bottom does not slide past the sidewalls as the packing compacts or dilates
// (a free grain in a corner under a sidewall grain was pushed into it by the
// rising bottom: the pinch of issue 15, notes/cell-geometry.md). The sidewalls
// are placed from s like the bottom's grains, at every step end. Their forces
// do not enter the load law (loads(): the paper's eq. 4 sums over the bottom's
// grains; with them it cost 40 % more per cycle at L = 13 d), and their work is
// booked in work_driven like every wall's.
//
// Containment: at every neighbour-list build the drive checks that every free
// grain lies within the walls' outer faces (CellKinematics::contains); one that
// does not stops the run (BlowUpError naming its id, position and the time).
// Between builds a grain moves less than half the skin, so an escape is caught
// within skin/2 of the outer face.
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/core/contact_model.hpp"
#include "shearcell/core/drive.hpp"
#include "shearcell/wall/wall_integrator.hpp"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

namespace shearcell {

// The external load on the bottom wall.
struct BottomLoad {
    std::function<double(double)> force;  // N: P L^2 at time t (s); a ramp during compress
    double weight = 0.0;                  // N: m_b g, the bottom wall's own weight
};

// The compress phase's load: from `from` (N, what the wall carries when the
// phase starts) linearly to `to` (N, P L^2) over `duration` (s) from `t0` (s),
// then constant. A value type, so a checkpoint can store it.
struct LoadRamp {
    double from = 0.0, to = 0.0;  // N
    double t0 = 0.0;              // s
    double duration = 1.0;        // s (> 0)
    [[nodiscard]] double operator()(double t) const {
        return from + (to - from) * std::min((t - t0) / duration, 1.0);
    }
};

class CellDrive final : public Drive {
public:
    CellDrive(const CutCell& cut, const CellKinematics& kin, const ShearDrive& shear, const ContactModel& law);

    // Prescribed bottom: s (m) and ds/dt (m/s) at time t (s). Default: s0 held.
    void set_bottom(std::function<std::pair<double, double>(double)> s_of_t);
    // Loaded bottom: `wall` starts at the drive's current time and s. A
    // WallIntegrator advances s itself in place(); a CoupledWall is moved by the
    // grains' implicit integrator (adopt).
    void set_load(std::unique_ptr<BottomWall> wall, BottomLoad load);
    // From time t0 (s) on, theta(t) = A sin(omega (t - t0)); before, theta = 0.
    void set_shear(const ShearDrive& shear, double t0);
    // Restarts the wall integrator at t from its current state (cycle boundaries).
    void reinit_wall(double t);

    void place(double t, double dt, Grains& g, const VerletList& nl) override;
    // The old positions are read in the placing pass.
    void place_recording(double t, double dt, Grains& g, const VerletList& nl, const std::vector<std::size_t>& driven,
                         Eigen::Matrix3Xd& before) override;
    // "free", "left sidewall", "right sidewall", "bottom wall", "top wall".
    [[nodiscard]] std::string grain_label(std::int64_t id, Role role) const override;

    // Fixed corners (above): on, or off (the default: the sidewalls rigid, the
    // corner offset 0, the bottom sliding between them).
    void set_fixed_corners(bool on) {
        fixed_corners_ = on;
        ++epoch_;  // the implicit integrator's e and loads change
    }
    // The bottom's grains carry the load law's Q; the fixed corners' sidewall
    // grains move with s but do not (Drive::loads).
    [[nodiscard]] bool loads(std::int64_t id) const override;
    DriveForces add_forces(double t, const Grains& g, Eigen::Matrix3Xd& f, const VerletList* nl) override;
    // The affine fluid follows the sidewalls: gamma_dot = theta_dot / cos^2 theta
    // (CellKinematics::affine_shear_rate), at rest at the hinge height.
    [[nodiscard]] double fluid_shear_rate(double t) const override;
    // With an affine fluid the overdamped bottom wall drifts with it: the load
    // law gets u_n = n . v_fluid(r_b) (off by default: a still fluid).
    void set_affine_fluid(bool on) { affine_fluid_ = on; }

    // Turns the backstop planes on or off (off by default).
    void set_backstops(bool on) { backstops_ = on; }
    // Ids of the free grains that ever touched a backstop, in id order; and
    // restoring them from a checkpoint.
    [[nodiscard]] std::vector<std::int64_t> backstop_touched() const;
    void set_backstop_touched(const std::vector<std::int64_t>& ids);

    // ---- the whole-system implicit integrator (core/drive.hpp) ----
    // With a coupled wall (make_coupled_wall) the bottom's s, and ds/dt for
    // the inertial law, are states of the grain system: 1 or 2 dofs. With a
    // prescribed bottom, none. A wall that advances itself (CVODE's or
    // Euler's own) cannot be part of an implicit run (the config refuses it;
    // driven_kinematics throws std::logic_error).
    [[nodiscard]] int dofs() const override;
    [[nodiscard]] DriveDofs dof_state() const override;
    void driven_kinematics(double t, const DriveDofs& q, const Grains& g, std::span<const Eigen::Index> driven,
                           Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& u, Eigen::Matrix3Xd& e) const override;
    // The wall law of wall_integrator.hpp with Q = force + (P L^2(t) - m_b g) n_y.
    [[nodiscard]] DofRates dof_rates(double t, const DriveDofs& q, double force) const override;
    DriveForces add_forces_at(double t, const DriveDofs& q, const Grains& g, Eigen::Matrix3Xd& f) override;
    // Takes the wall state, sets bottom_contact_force() = force, and checks
    // containment (every step end: there is no place() call per list build).
    void adopt(double t, const DriveDofs& q, double force, const Grains& g) override;
    [[nodiscard]] std::uint64_t epoch() const override { return epoch_; }

    // theta, dtheta/dt at t; s and ds/dt as last placed (loaded) or prescribed.
    [[nodiscard]] CellState state(double t) const;
    [[nodiscard]] const CellKinematics& kinematics() const { return kin_; }
    [[nodiscard]] const ShearDrive& shear() const { return shear_; }
    [[nodiscard]] double shear_start() const { return shear_start_; }  // s
    [[nodiscard]] WallId wall_of(std::int64_t id) const { return wall_[static_cast<std::size_t>(id)]; }
    [[nodiscard]] const BottomWall* wall() const { return wall_law_.get(); }
    [[nodiscard]] BottomWall* wall() { return wall_law_.get(); }
    // N: sum over the bottom grains of the contact force along n at the last
    // step end (the grains' push on the wall; -Q minus the load at rest).
    [[nodiscard]] double bottom_contact_force() const { return bottom_force_; }

private:
    struct BottomPair {
        Eigen::Index bottom, free;  // indices in the grains' current order
        Eigen::Vector3d shift;      // m: separation = r_bottom - x_free - shift
        Eigen::Vector3d r0;         // m: the bottom grain's reference position
    };
    class Load;
    // The backstop planes' forces in wall state q; `record` marks the touched
    // grains. With `nl` (add_forces), only the grains of near_ are tried.
    DriveForces backstop_forces(const CellState& q, const Grains& g, Eigen::Matrix3Xd& f, bool record,
                                const VerletList* nl = nullptr);
    // The free grains that may come within reach of a backstop before the list's
    // next build: those within reach + skin + face_budget of one at the pose
    // they were collected at. A grain outside moves at most skin since (skin / 2
    // then and now), and a face at most face_budget, or they are collected anew.
    struct NearBackstops {
        std::vector<std::size_t> grains;  // indices, ascending
        std::int64_t build = -1;          // the list build they belong to
        std::size_t count = 0;            // g.size() then
        std::uint64_t epoch = 0;
        double y_bottom = 0.0, theta = 0.0;  // m, rad: the pose then
    };
    NearBackstops near_;
    // place() with the old positions of the driven grains into `before` when given.
    void place_into(double t, double dt, Grains& g, const VerletList& nl, Eigen::Matrix3Xd* before);
    // The walls at t with the bottom at q (the implicit integrator's trial state).
    [[nodiscard]] CellState state_at(double t, const DriveDofs& q) const;
    void collect_bottom_pairs(const Grains& g, const VerletList& nl);
    void check_containment(const Grains& g, const CellState& q, double t) const;
    // The corner offset of q (e = s - s0 with fixed corners, else 0).
    void corner_offset(CellState& q) const;

    [[nodiscard]] double theta(double t) const;
    [[nodiscard]] double theta_dot(double t) const;

    CellKinematics kin_;
    ShearDrive shear_;
    double shear_start_ = 0.0;  // s
    ContactModel law_;
    std::vector<WallId> wall_;        // by id
    Eigen::Matrix3Xd reference_;      // by id, m
    std::function<std::pair<double, double>(double)> s_of_t_;
    std::unique_ptr<BottomWall> wall_law_;   // the loaded bottom's wall, none when prescribed
    WallIntegrator* advancing_ = nullptr;    // wall_law_ when it advances itself
    CoupledWall* coupled_ = nullptr;         // wall_law_ when the implicit integrator moves it
    BottomLoad load_;
    std::vector<BottomPair> pairs_;
    std::int64_t pairs_build_ = -1;   // the list build pairs_ and driven_ belong to
    std::vector<std::size_t> driven_;  // the driven grains' indices then, ascending
    std::vector<WallPoint> placed_;    // theirs, in that order
    std::size_t driven_count_ = 0;     // g.size() then
    double bottom_force_ = 0.0;
    bool backstops_ = false;
    bool affine_fluid_ = false;
    std::vector<std::uint8_t> touched_;  // by id: 1 if the grain ever touched a backstop
    std::uint64_t epoch_ = 0;            // bumped by every change of the law (Drive::epoch)
    bool fixed_corners_ = false;
};

}  // namespace shearcell
