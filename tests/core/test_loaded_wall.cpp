// The loaded bottom wall: a poured packing is cut into a small cell (L = 6 d), the
// load on the bottom wall is ramped from what the wall already carries up to
// P L^2 (the `compress` protocol of spec section 1), and the overdamped wall law
// is integrated with CVODE over every grain step. At rest:
//  - the bottom wall's force balance holds: the grains' push along n balances
//    P L^2 - m_b g (Q = 0), to the settle tolerance;
//  - the walls together carry the free grains' weight (global force balance).
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/geometry.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/core/cell_drive.hpp"
#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/protocol/deposit.hpp"
#include "shearcell/wall/wall_integrator.hpp"

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

using namespace shearcell;

namespace {

// 700 grains poured into a container as wide and deep as a cell of L = 6 d, and
// the cell cut out of it.
CutCell poured_cell(const Material& mat, const CellGeometry& geo, const EngineSettings& es) {
    DepositSettings ds;
    ds.grains = 700;
    ds.width = geo.lx();
    ds.depth = geo.lz();
    ds.seed = 5;
    const DepositResult dep = deposit(mat, 9.81, es, ds);
    REQUIRE(dep.top > geo.ly());  // the packing fills the cell's height
    return cut_cell(dep.grains, geo, Eigen::Vector3d::Zero());
}

}  // namespace

TEST_CASE("compress: the ramped load comes to rest in force balance on the bottom wall", "[engine][cell][wall]") {
    const Material mat;  // the paper's Table I
    const double d = mat.diameter, g = 9.81, dt = 2.0 / 45600.0;
    const EngineSettings es{dt, 0.1 * d, 0.2, 0.5};
    const CellGeometry geo = CellGeometry::make(6.0 * d, d);
    const CutCell cut = poured_cell(mat, geo, es);
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    const auto counts = count_walls(cut.wall);
    const auto n_bottom = static_cast<double>(counts[static_cast<std::size_t>(WallId::bottom)]);
    REQUIRE(n_bottom > 0);

    // The paper's P = 954 Pa on L^2; the wall drag b_w = N_b b and mass m_b = N_b m.
    const double load = 954.0 * geo.loaded_area();
    const double weight_b = n_bottom * mat.mass * g;
    WallSettings ws;
    ws.law = WallLaw::overdamped;
    ws.b_w = n_bottom * mat.drag;
    ws.m_b = n_bottom * mat.mass;
    auto drive = std::make_shared<CellDrive>(cut, kin, ShearDrive{0.0, 3.14159265358979}, LinearSpring{mat.stiffness, d});

    Scene scene;
    scene.grains = cut.grains;
    scene.box = geo.box();
    scene.material = mat;
    scene.gravity = g;
    // What the bottom already carries at the cut (wall held at s0): the load
    // that makes Q = 0 at the start.
    Engine probe(scene, es, drive);
    probe.step();
    const double carried = -drive->bottom_contact_force() + weight_b;
    INFO("the bottom carries " << carried << " N before the load; P L^2 = " << load << " N");
    REQUIRE(carried > 0.0);

    // Ramp from `carried` to P L^2 over 4 drag times, then hold.
    const double ramp = 4.0 * mat.mass / mat.drag;
    auto drive2 = std::make_shared<CellDrive>(cut, kin, ShearDrive{0.0, 3.14159265358979}, LinearSpring{mat.stiffness, d});
    drive2->set_load(make_wall_integrator(WallMethod::cvode_bdf, ws, 0.0, {kin.s0(), 0.0}),
                     BottomLoad{[=](double t) { return carried + (load - carried) * std::min(t / ramp, 1.0); }, weight_b});
    Engine engine(scene, es, drive2);
    const double n_free = static_cast<double>(engine.grains().count(Role::free));
    const double ke_tol = 1e-6 * mat.mass * g * d;  // J per grain
    bool settled = false;
    double ke_max = 0.0, s_prev = kin.s0(), s_drop = 0.0;
    while (engine.step_index() < 40000 && !settled) {
        engine.run(200);
        ke_max = std::max(ke_max, engine.ledger().kinetic / n_free);
        s_drop = std::max(s_drop, s_prev - drive2->wall()->state().s);  // the wall moving down, m
        s_prev = drive2->wall()->state().s;
        settled = engine.time() > ramp && engine.ledger().kinetic / n_free < ke_tol &&
                  std::abs(drive2->wall()->state().v) < 1e-6 * d / (mat.mass / mat.drag);
    }
    REQUIRE(settled);
    // The ramp neither drops the wall nor fluidizes the packing: s never falls by
    // more than a thousandth of a grain between checks, and the kinetic energy
    // per grain stays far below m g d (the energy of lifting a grain by d).
    INFO("largest drop of s between checks " << s_drop / d << " d; largest kinetic energy per grain "
                                             << ke_max / (mat.mass * g * d) << " m g d");
    CHECK(s_drop < 1e-3 * d);
    CHECK(ke_max < 1e-2 * mat.mass * g * d);

    // Bottom force balance: Q = grains' push along n + P L^2 - m_b g = 0 at rest.
    const double residual = (drive2->bottom_contact_force() + load - weight_b) / load;
    INFO("settled after " << engine.step_index() << " steps; |Q|/(P L^2) = " << std::abs(residual)
                          << "; CVODE steps " << drive2->wall()->stats().steps);
    CHECK(std::abs(residual) < 1e-3);

    // Global balance: the forces of the free grains on all wall grains add up to
    // minus the free grains' weight.
    const Grains& gr = engine.grains();
    double wall_fy = 0.0;
    for (Eigen::Index i = 0; i < gr.cols(); ++i)
        if (gr.role[static_cast<std::size_t>(i)] != Role::free) wall_fy += gr.f(1, i);
    CHECK(wall_fy == Approx(-n_free * mat.mass * g).epsilon(1e-2));
    CHECK(engine.contacts().max_overlap < 0.05);
}

// The overdamped wall law is stiff: dt K / b_w ~ 20 at the paper's dt. Explicit
// Euler on it diverges (its error grows by |1 - dt K / b_w| per step), and the
// wall stops the run with an error naming the method and that factor as soon
// as the wall touches the grains; CVODE on the same coupled run is stable (above).
TEST_CASE("compress with an explicit-Euler wall at the paper's dt diverges and is caught", "[engine][cell][wall]") {
    const Material mat;
    const double d = mat.diameter, dt = 2.0 / 45600.0;
    const EngineSettings es{dt, 0.1 * d, 0.2, 0.5};
    const CellGeometry geo = CellGeometry::make(6.0 * d, d);
    const CutCell cut = poured_cell(mat, geo, es);
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    const double n_bottom = static_cast<double>(count_walls(cut.wall)[static_cast<std::size_t>(WallId::bottom)]);
    WallSettings ws;
    ws.b_w = n_bottom * mat.drag;
    ws.m_b = n_bottom * mat.mass;
    ws.s_min = kin.s0() - 0.5 * d;  // half a grain below or above the cut: the wall left the cell
    ws.s_max = kin.s0() + 0.5 * d;
    auto drive = std::make_shared<CellDrive>(cut, kin, ShearDrive{}, LinearSpring{mat.stiffness, d});
    const double load = 954.0 * geo.loaded_area(), weight_b = n_bottom * mat.mass * 9.81;
    drive->set_load(make_wall_integrator(WallMethod::explicit_euler, ws, 0.0, {kin.s0(), 0.0}),
                    BottomLoad{[=](double) { return load; }, weight_b});
    Scene scene;
    scene.grains = cut.grains;
    scene.box = geo.box();
    scene.material = mat;
    scene.gravity = 9.81;
    Engine engine(scene, es, drive);
    std::string message;
    try {
        engine.run(200);
    } catch (const BlowUpError& e) {
        message = e.what();
    }
    INFO("stopped at step " << engine.step_index() << ": " << message);
    CHECK_THAT(message, Catch::Matchers::Contains("explicit-euler") && Catch::Matchers::Contains("unstable") &&
                            Catch::Matchers::Contains("> 2"));
    CHECK(engine.step_index() < 20);  // |1 - dt K/b_w| ~ 20 per step: a few steps suffice
}

TEST_CASE("the force the held bottom carries is the same with velocity-Verlet and cvode-bdf",
          "[engine][cell][wall][implicit]") {
    // The compress ramp starts from this force (CellRun::compress). With
    // cvode-bdf the drive reports it from the implicit system's Q_c, which
    // once left out a bottom without degrees of freedom (reporting 0 N).
    const Material mat;
    const double d = mat.diameter, dt = 2.0 / 45600.0;
    EngineSettings es{dt, 0.1 * d, 0.2, 0.5};
    const CellGeometry geo = CellGeometry::make(6.0 * d, d);
    const CutCell cut = poured_cell(mat, geo, es);
    const CellKinematics kin = CellKinematics::from_cut(geo, cut.wall, cut.grains.x);
    Scene scene;
    scene.grains = cut.grains;
    scene.box = geo.box();
    scene.material = mat;
    scene.gravity = 9.81;
    auto carried = [&](IntegratorMethod method) {
        auto drive = std::make_shared<CellDrive>(cut, kin, ShearDrive{0.0, 3.14159265358979}, LinearSpring{mat.stiffness, d});
        EngineSettings s = es;
        s.method = method;
        s.tolerances.rtol = 1e-9;
        s.tolerances.atol = 1e-11;
        Engine e(scene, s, drive);
        e.step();
        return drive->bottom_contact_force();
    };
    const double verlet = carried(IntegratorMethod::verlet), cvode = carried(IntegratorMethod::cvode_bdf);
    INFO("bottom contact force: verlet " << verlet << " N, cvode-bdf " << cvode << " N");
    CHECK(verlet < 0.0);  // the grains push the bottom down
    // One step of dt apart from the same state: the two differ by Verlet's
    // local error in the overlaps, far below 1e-3 of the force.
    CHECK(std::abs(cvode - verlet) < 1e-3 * std::abs(verlet));
}
