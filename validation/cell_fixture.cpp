#include "cell_fixture.hpp"

#include "shearcell/analysis/frame_analysis.hpp"
#include "shearcell/cell/geometry.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/run_output.hpp"
#include "shearcell/protocol/cell_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

namespace shearcell::validation {

Config cell_config(double edge, double amplitude, double omega, std::int64_t steps_per_cycle, std::uint64_t seed) {
    Config cfg;
    cfg.scene.kind = SceneKind::cell;
    CellSceneConfig& c = cfg.scene.cell;
    c.edge = edge;
    c.amplitude = amplitude;
    c.omega = omega;
    c.steps_per_cycle = steps_per_cycle;
    c.seed = seed;
    c.cycles = 0;
    c.frame_every = 0;
    c.checkpoint_every = 1;
    cfg.analysis.enabled = false;
    cfg.source = "validation";
    return cfg;
}

CompressedCell compressed_cell(Config cfg, const std::filesystem::path& work) {
    cfg.scene.cell.phases = {{PhaseKind::deposit, -1}, {PhaseKind::cut, -1}, {PhaseKind::compress, -1}};
    cfg.scene.cell.checkpoint_every = 1;
    std::filesystem::remove_all(work);
    RunOutputInfo info;
    info.resolved_config = to_toml(cfg);
    info.set_columns(cell_columns(cfg));
    {
        RunOutput out(work, info, true);
        (void)run_cell(cfg, out);
        (void)out.finish("completed");
    }
    const h5::File f(checkpoint_path(work), h5::File::Mode::read_only);
    return {cfg, read_checkpoint(f.root())};
}

Eigen::Matrix3Xd CellSim::positions_by_id() const {
    const Grains& g = engine->grains();
    Eigen::Matrix3Xd x(3, g.cols());
    for (Eigen::Index i = 0; i < g.cols(); ++i) x.col(g.id[static_cast<std::size_t>(i)]) = g.x.col(i) + g.image.col(i).cast<double>().cwiseProduct(engine->box().length());
    return x;
}

namespace {

// The protocol's bottom wall (protocol/cell_parts.hpp) with opt's method and tolerance.
std::unique_ptr<BottomWall> make_wall(const CompressedCell& c, const CellSimOptions& opt,
                                          const CellKinematics& kin, double t, WallState state) {
    WallSettings ws = cell_wall_settings(c.cfg, c.state.cut, kin);
    if (opt.wall_rtol > 0.0) ws.rtol = opt.wall_rtol;
    return make_cell_wall(opt.method, opt.wall_method, ws, t, state);
}

// The engine and drive of `c` at stiffness factor x k, from `grains` (the
// compressed state, or the cut) at t = 0. With `held`, the bottom wall starts
// there under the load P L^2 (the engine's first placement sees it); without,
// it is held at s0 (the cut's, until a load is set).
CellSim build_sim(const CompressedCell& c, const CellSimOptions& opt, const Grains& grains, const WallState* held) {
    const Config& cfg = c.cfg;
    const CellSceneConfig& cc = cfg.scene.cell;
    Material mat = cfg.material;
    mat.stiffness *= opt.stiffness_factor;
    const double d = mat.diameter;
    const CellGeometry geo = cell_geometry(cfg);
    const CellKinematics kin = CellKinematics::from_cut(geo, c.state.cut.wall, c.state.cut.grains.x);
    CellSim sim;
    sim.drive = make_cell_drive(cfg, c.state.cut, kin, mat);
    sim.drive->set_shear(ShearDrive{cc.amplitude, cc.omega}, 0.0);
    if (held) {
        const LoadRamp load{c.state.load.to, c.state.load.to, 0.0, 1.0};
        sim.drive->set_load(make_wall(c, opt, kin, 0.0, *held), BottomLoad{load, c.state.wall_weight});
    }

    Scene scene = cell_scene(cfg, geo, kin, grains);
    scene.material = mat;
    if (!opt.drag) scene.material.drag = 0.0;
    scene.gravity = c.state.engine.gravity;
    const double dt = opt.dt > 0.0 ? opt.dt : 2.0 * std::numbers::pi / cc.omega / static_cast<double>(cc.steps_per_cycle);
    EngineSettings es{dt, cfg.neighbor.skin * d, cfg.guard.hard_overlap, cfg.guard.energy_growth, opt.drag_scheme};
    es.method = opt.method;
    es.tolerances = opt.tolerances;
    sim.engine = std::make_unique<Engine>(std::move(scene), es, sim.drive);
    return sim;
}

}  // namespace

std::vector<std::int64_t> free_ids(const CellSim& sim) {
    const Grains& g = sim.engine->grains();
    std::vector<std::int64_t> ids;
    for (std::size_t i = 0; i < g.id.size(); ++i)
        if (g.role[i] == Role::free) ids.push_back(g.id[i]);
    std::sort(ids.begin(), ids.end());
    return ids;
}

double run_timed(CellSim& sim, std::int64_t steps) {
    const auto t0 = std::chrono::steady_clock::now();
    sim.engine->run(steps);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

CellSim shear_from(const CompressedCell& c, const CellSimOptions& opt) {
    // The load held at P L^2 from t = 0 (compress is over).
    return build_sim(c, opt, c.state.grains, &c.state.wall);
}

CellSim compress_from_cut(const CompressedCell& c, const CellSimOptions& opt) {
    CellSim sim = build_sim(c, opt, c.state.cut.grains, nullptr);
    sim.drive->set_shear(ShearDrive{0.0, c.cfg.scene.cell.omega}, 0.0);
    // As CellRun::compress: one step with the bottom held at s0 gives the force
    // it carries; the load ramps from that to P L^2 over scene.cell.ramp drag times.
    sim.engine->step();
    const Material& mat = c.cfg.material;
    const double t = sim.engine->time();
    const LoadRamp ramp{-sim.drive->bottom_contact_force() + c.state.wall_weight, c.state.load.to, t,
                        c.cfg.scene.cell.ramp * mat.mass / mat.drag};
    const CellKinematics& kin = sim.drive->kinematics();
    sim.drive->set_load(make_wall(c, opt, kin, t, WallState{kin.s0(), 0.0}), BottomLoad{ramp, c.state.wall_weight});
    (void)settle(sim, c, ramp.duration, 200.0 * 2.0 * std::numbers::pi / c.cfg.scene.cell.omega);
    return sim;
}

CellSample sample(const CellSim& sim, const CompressedCell& c) {
    const Engine& e = *sim.engine;
    const CellKinematics& kin = sim.drive->kinematics();
    const CellGeometry& geo = kin.geometry();
    const CellState q = sim.drive->state(e.time());
    const double n_free = static_cast<double>(e.grains().count(Role::free));
    CellSample out;
    out.time = e.time();
    out.theta = q.theta;
    out.s = q.s;
    out.height = occupied_height(geo, kin, q);
    out.phi_occupied = occupied_fraction(e, geo, kin, q);
    out.kinetic = e.ledger().kinetic / n_free;
    out.mean_overlap = e.contacts().mean_overlap();
    out.max_overlap = e.contacts().max_overlap;
    out.contacts = static_cast<double>(e.contacts().contacts);
    out.load_residual = load_residual(*sim.drive, c.state.load.to, c.state.wall_weight, e.time());
    return out;
}

CellSample sample_contacts(const CellSim& sim, const CompressedCell& c) {
    CellSample out = sample(sim, c);
    const Engine& e = *sim.engine;
    const CellGeometry& geo = sim.drive->kinematics().geometry();
    const double d = e.scene().material.diameter;
    const Grains& g = e.grains();
    const Box& box = e.box();
    const double k = e.scene().material.stiffness;
    double sum_free = 0.0, sum_wall = 0.0, worst = 0.0;
    Eigen::Index worst_free = 0;
    Eigen::Vector3d sigma = Eigen::Vector3d::Zero();
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        for (Eigen::Index j = i + 1; j < g.cols(); ++j) {
            const bool fi = g.role[static_cast<std::size_t>(i)] == Role::free;
            const bool fj = g.role[static_cast<std::size_t>(j)] == Role::free;
            if (!fi && !fj) continue;
            const Eigen::Vector3d r = box.min_image(Eigen::Vector3d(g.x.col(i) - g.x.col(j)));
            const double dist = r.norm(), delta = 1.0 - dist / d;
            if (delta <= 0.0) continue;
            (fi && fj ? sum_free : sum_wall) += delta;
            (fi && fj ? out.contacts_free : out.contacts_wall) += 1.0;
            const Eigen::Vector3d n = r / dist;
            sigma += k * d * delta * dist * n.cwiseProduct(n);
            if (delta > worst) {
                worst = delta;
                worst_free = fi ? i : j;
                out.max_partner = g.role[static_cast<std::size_t>(fi ? j : i)];
            }
        }
    const Eigen::Vector2d at(g.x(0, worst_free), g.x(1, worst_free));
    out.max_hinge_distance = std::min((at - Eigen::Vector2d(geo.left_hinge_x(), geo.hinge_height())).norm(),
                                      (at - Eigen::Vector2d(geo.right_hinge_x(), geo.hinge_height())).norm()) / d;
    out.mean_overlap_free = out.contacts_free > 0.0 ? sum_free / out.contacts_free : 0.0;
    out.mean_overlap_wall = out.contacts_wall > 0.0 ? sum_wall / out.contacts_wall : 0.0;
    const double pressure = c.cfg.scene.cell.pressure;
    for (int a = 0; a < 3; ++a)
        out.stress[static_cast<std::size_t>(a)] = sigma[a] / (geo.L * geo.L * out.height) / pressure;
    return out;
}

VoronoiPhi voronoi_phi(const CellSim& sim, const CompressedCell& c) {
    analysis::AnalysisOptions o;
    o.diameter = c.cfg.material.diameter;
    o.neighbors = c.cfg.analysis.neighbors;
    o.crystal.bond_threshold = c.cfg.analysis.bond_threshold;
    o.crystal.min_bonds = static_cast<std::size_t>(c.cfg.analysis.min_bonds);
    o.min_neighbors = static_cast<std::size_t>(c.cfg.analysis.min_neighbors);
    const Grains& g = sim.engine->grains();
    const analysis::FrameAnalysis a = analysis::analyze_frame(g, enclosing_box(g, sim.engine->box(), o.diameter), o);
    const double v0 = std::numbers::pi * o.diameter * o.diameter * o.diameter / 6.0;
    double nominal = 0.0;
    for (const double v : a.cell_volume) nominal += v0 / v;
    return {a.phi_mean, a.cell_volume.empty() ? 0.0 : nominal / static_cast<double>(a.cell_volume.size()),
            a.crystalline_fraction};
}

namespace {

// Steps until at rest by the protocol's criterion with the walls at theta_c
// (already held there).
std::int64_t until_rest(CellSim& sim, const CompressedCell& c, double theta_c, double min_time, double max_time,
                        bool fire = false) {
    Engine& e = *sim.engine;
    const RestCriterion rest = RestCriterion::of(c.cfg);  // the protocol's (CellRun::settle)
    const std::int64_t start = e.step_index();
    const auto chunk = std::max<std::int64_t>(static_cast<std::int64_t>(std::lround(1e-3 / e.dt())), 10);  // ~1 ms
    const auto min_steps = static_cast<std::int64_t>(std::ceil(min_time / e.dt()));
    const auto max_steps = static_cast<std::int64_t>(std::ceil(max_time / e.dt()));
    Engine::FireState fire_state;
    while (true) {
        for (std::int64_t k = 0; k < chunk; ++k) {
            e.step();
            if (fire) e.fire_update(fire_state);
        }
        const CellSample q = sample(sim, c);
        const double residual = q.load_residual;
        const std::int64_t done = e.step_index() - start;
        if (done >= min_steps && rest.holds(q.kinetic, sim.drive->state(e.time()).s_dot, residual)) return done;
        if (done > max_steps)
            throw BlowUpError(fmt::format("settle: walls held at theta = {:.4g}, not at rest after {} steps ({:.3g} s): "
                                          "kinetic energy per grain {:.3g} J (tolerance {:.3g}), |Q|/(P L^2) = {:.3g}",
                                          theta_c, done, static_cast<double>(done) * e.dt(), q.kinetic, rest.ke_tol, residual));
    }
}

}  // namespace

namespace {

// From now on the sidewalls stay at tilt theta (rad): theta(t) = theta cos(w (t -
// t_now)) with w = 1e-3 rad/s, within 1e-6 theta of it over the 1 s a relaxation may
// take, with dtheta/dt = 0 now; the wall's integrator restarts from its state.
void hold_at(CellSim& sim, double theta) {
    const double t = sim.engine->time();
    constexpr double w = 1e-3;  // rad/s
    sim.drive->set_shear(ShearDrive{theta, w}, t - 0.5 * std::numbers::pi / w);
    sim.drive->reinit_wall(t);
}

}  // namespace

std::int64_t settle(CellSim& sim, const CompressedCell& c, double min_time, double max_time) {
    Engine& e = *sim.engine;
    sim.drive->set_shear(ShearDrive{0.0, c.cfg.scene.cell.omega}, e.time());
    sim.drive->reinit_wall(e.time());
    return until_rest(sim, c, 0.0, min_time, max_time);
}

std::int64_t hold_until_rest(CellSim& sim, const CompressedCell& c, double min_time, double max_time) {
    const double theta_c = sim.drive->state(sim.engine->time()).theta;
    hold_at(sim, theta_c);
    return until_rest(sim, c, theta_c, min_time, max_time);
}

std::int64_t quasistatic_step(CellSim& sim, const CompressedCell& c, double theta_to, bool fire, double max_time) {
    Engine& e = *sim.engine;
    const double theta = sim.drive->state(e.time()).theta;
    hold_at(sim, theta_to);
    const double y_h = sim.drive->kinematics().geometry().hinge_height();
    const double ds = std::sin(theta_to) - std::sin(theta), c_from = std::cos(theta), c_to = std::cos(theta_to);
    e.impose([&](Grains& g) {
        for (Eigen::Index i = 0; i < g.cols(); ++i) {
            if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
            const double lambda = (g.x(1, i) - y_h) / c_from;
            g.x(0, i) += lambda * ds;
            g.x(1, i) = y_h + lambda * c_to;
        }
    });
    return until_rest(sim, c, theta_to, 0.0, max_time, fire);
}

std::filesystem::path continue_protocol(const CompressedCell& c, Config cfg, const std::filesystem::path& dir) {
    const Material &a = c.cfg.material, &b = cfg.material;
    if (a != b)
        throw InputError("continue_protocol: the material differs from the compressed cell's");
    const auto cell_dt = [](const CellSceneConfig& s) { return 2.0 * std::numbers::pi / s.omega / static_cast<double>(s.steps_per_cycle); };
    const double dt0 = cell_dt(c.cfg.scene.cell), dt1 = cell_dt(cfg.scene.cell);
    if (std::abs(dt1 - dt0) > 1e-12 * dt0)
        throw InputError(fmt::format("continue_protocol: dt {:.6g} s differs from the compressed cell's {:.6g} s", dt1, dt0));
    if (cfg.scene.cell.phases.size() < 4)
        throw InputError("continue_protocol: no phase after compress");
    std::filesystem::remove_all(dir);
    RunOutputInfo info;
    info.resolved_config = to_toml(cfg);
    info.set_columns(cell_columns(cfg));
    // The checkpoint's rows belong to the compress run's file; this file starts empty.
    CellCheckpoint from = c.state;
    from.rows = 0;
    RunOutput out(dir, info, true);
    CellRunControl control;
    control.resume = &from;
    (void)run_cell(cfg, out, control);
    return out.finish("completed");
}

Json material_json(const Material& m) {
    Json j = Json::object();
    j.set("mass", m.mass).set("diameter", m.diameter).set("stiffness", m.stiffness).set("drag", m.drag);
    j.set("contact", m.contact).set("hertz_stiffness", m.hertz_stiffness).set("hertz_overlap", m.hertz_overlap);
    return j;
}

Material material_from_json(const Json& j) {
    Material m;
    m.mass = j.at("mass").num();
    m.diameter = j.at("diameter").num();
    m.stiffness = j.at("stiffness").num();
    m.drag = j.at("drag").num();
    m.contact = j.at("contact").str();
    m.hertz_stiffness = j.at("hertz_stiffness").num();
    m.hertz_overlap = j.at("hertz_overlap").num();
    return m;
}

}  // namespace shearcell::validation
