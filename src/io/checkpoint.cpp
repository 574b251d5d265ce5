#include "shearcell/io/checkpoint.hpp"

#include "shearcell/core/error.hpp"

#include <fmt/format.h>
#include <limits>

#include <algorithm>
#include <cmath>
#include <system_error>
#include <utility>
#include <vector>

namespace shearcell {

namespace {

// 2: the overlap monitor's window; 3: the neighbour list's reference positions
// and displacement (a checkpoint no longer rebuilds the list; version 2, written
// right after a rebuild, still resumes exactly and is read too).
constexpr std::int64_t checkpoint_version = 4;  // 4: the clock (dt, its origin) and steps_per_cycle

// Eigen's 3xN column-major storage is the row-major N x 3 array of the file.
std::vector<double> flat(const Eigen::Matrix3Xd& m) { return {m.data(), m.data() + m.size()}; }
std::vector<std::int64_t> flat(const Eigen::Matrix3Xi& m) { return {m.data(), m.data() + m.size()}; }

Eigen::Matrix3Xd matrix(const h5::Group& g, const std::string& name, std::size_t n) {
    const std::vector<double> v = g.read_doubles(name);
    if (v.size() != 3 * n)
        throw InputError(fmt::format("{}: {}/{} holds {} values, expected {} x 3", g.file().string(), g.path(), name,
                                     v.size(), n));
    return Eigen::Map<const Eigen::Matrix3Xd>(v.data(), 3, static_cast<Eigen::Index>(n));
}

void write_grains(const h5::Group& g, const Grains& gr) {
    const std::size_t n = gr.size();
    g.write("x", flat(gr.x), n, 3);
    g.write("v", flat(gr.v), n, 3);
    g.write("a", flat(gr.a), n, 3);
    g.write("f", flat(gr.f), n, 3);
    g.write("image", flat(gr.image), n, 3);
    std::vector<std::uint8_t> role(n);
    std::vector<std::int64_t> type(n);
    for (std::size_t i = 0; i < n; ++i) {
        role[i] = static_cast<std::uint8_t>(gr.role[i]);
        type[i] = gr.type[i];
    }
    g.write("role", role);
    g.write("id", gr.id, n, 1);
    g.write("type", type, n, 1);
}

Grains read_grains(const h5::Group& g) {
    const std::vector<std::int64_t> id = g.read_ints("id");
    const std::size_t n = id.size();
    Grains gr;
    gr.resize(n);
    gr.x = matrix(g, "x", n);
    gr.v = matrix(g, "v", n);
    gr.a = matrix(g, "a", n);
    gr.f = matrix(g, "f", n);
    const std::vector<std::int64_t> image = g.read_ints("image"), role = g.read_ints("role"),
                                    type = g.read_ints("type");
    if (image.size() != 3 * n || role.size() != n || type.size() != n)
        throw InputError(fmt::format("{}: {}: grain arrays of different lengths", g.file().string(), g.path()));
    // Image counts and types are ints in memory: a value past that range is a
    // damaged file, not one to wrap around.
    const auto as_int = [&](std::int64_t v, const char* what, std::size_t i) {
        if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
            throw InputError(fmt::format("{}: {}/{}: grain {} has {} {}, past the range of an int",
                                         g.file().string(), g.path(), what, id[i], what, v));
        return static_cast<int>(v);
    };
    for (std::size_t k = 0; k < 3 * n; ++k) gr.image.data()[k] = as_int(image[k], "image", k / 3);
    for (std::size_t i = 0; i < n; ++i) {
        if (role[i] < 0 || role[i] > 2)
            throw InputError(fmt::format("{}: {}/role: {} is not a role", g.file().string(), g.path(), role[i]));
        gr.role[i] = static_cast<Role>(role[i]);
        gr.id[i] = id[i];
        gr.type[i] = as_int(type[i], "type", i);
    }
    return gr;
}

void set_stats(const h5::Group& g, const WallStats& s) {
    g.set_attr("wall_advances", std::int64_t{s.advances});
    g.set_attr("wall_reinits", std::int64_t{s.reinits});
    g.set_attr("wall_steps", std::int64_t{s.steps});
    g.set_attr("wall_rhs_evals", std::int64_t{s.rhs_evals});
    g.set_attr("wall_jac_evals", std::int64_t{s.jac_evals});
    g.set_attr("wall_error_test_failures", std::int64_t{s.error_test_failures});
    g.set_attr("wall_nonlinear_conv_failures", std::int64_t{s.nonlinear_conv_failures});
}

WallStats get_stats(const h5::Group& g) {
    WallStats s;
    s.advances = g.attr_int("wall_advances");
    s.reinits = g.attr_int("wall_reinits");
    s.steps = g.attr_int("wall_steps");
    s.rhs_evals = g.attr_int("wall_rhs_evals");
    s.jac_evals = g.attr_int("wall_jac_evals");
    s.error_test_failures = g.attr_int("wall_error_test_failures");
    s.nonlinear_conv_failures = g.attr_int("wall_nonlinear_conv_failures");
    return s;
}

// The doubles of the engine state and the drive, by name: one list for both
// directions, so the writer and the reader cannot drift apart.
template <class C, class F>
void each_double(C& c, F&& f) {
    f("ledger_kinetic", c.engine.ledger.kinetic);
    f("ledger_spring", c.engine.ledger.spring);
    f("ledger_gravity", c.engine.ledger.gravity);
    f("ledger_work_driven", c.engine.ledger.work_driven);
    f("ledger_work_load", c.engine.ledger.work_load);
    f("ledger_drag_dissipated", c.engine.ledger.drag_dissipated);
    f("ledger_fluid_work", c.engine.ledger.fluid_work);
    f("ledger_quenched", c.engine.ledger.quenched);
    f("ledger_initial_mechanical", c.engine.ledger.initial_mechanical);
    f("kick_kinetic", c.engine.last_kick.kinetic);
    f("kick_drag_power", c.engine.last_kick.drag_power);
    f("kick_fluid_power", c.engine.last_kick.fluid_power);
    f("kick_driven_power", c.engine.last_kick.driven_power);
    f("drive_power", c.engine.drive_power);
    f("gravity", c.engine.gravity);
    f("gravity0", c.engine.gravity0);
    f("energy_scale", c.engine.energy_scale);
    f("shear_amplitude", c.shear.amplitude);
    f("shear_omega", c.shear.omega);
    f("shear_start", c.shear_start);
    f("wall_s", c.wall.s);
    f("wall_v", c.wall.v);
    f("wall_time", c.wall_time);
    f("load_from", c.load.from);
    f("load_to", c.load.to);
    f("load_t0", c.load.t0);
    f("load_duration", c.load.duration);
    f("wall_weight", c.wall_weight);
    f("overlap_peak", c.overlaps.peak);
    f("overlap_warned", c.overlaps.warned);
}

// The overlap monitor's sampled contacts, one row per kind: overlap, ids,
// step, contact point and both centres (d).
constexpr std::size_t event_fields = 13;
std::vector<double> event_rows(const OverlapMonitor::Window& w) {
    std::vector<double> v;
    for (const OverlapEvent& e : w.by_kind) {
        v.insert(v.end(), {e.overlap, static_cast<double>(e.id_i), static_cast<double>(e.id_j),
                           static_cast<double>(e.step)});
        for (const Eigen::Vector3d* p : {&e.place, &e.x_i, &e.x_j}) v.insert(v.end(), p->data(), p->data() + 3);
    }
    return v;
}
void read_event_rows(const std::vector<double>& v, OverlapMonitor::Window& w, const std::string& file) {
    if (v.size() != contact_kinds * event_fields)
        throw InputError(fmt::format("{}: /checkpoint/overlap_events holds {} values, expected {} x {}", file,
                                     v.size(), contact_kinds, event_fields));
    for (const double x : v)
        if (!std::isfinite(x))
            throw InputError(fmt::format("{}: /checkpoint/overlap_events holds {} (a damaged or edited checkpoint)",
                                         file, x));
    // Ids and steps are stored as doubles: whole numbers from -1 (none) up to 2^53.
    const auto whole = [&](double x, const char* what) {
        if (!(x >= -1.0 && x <= 9007199254740992.0 && x == std::floor(x)))
            throw InputError(fmt::format("{}: /checkpoint/overlap_events: {} {} is not a whole number in range "
                                         "(a damaged or edited checkpoint)", file, what, x));
        return static_cast<std::int64_t>(x);
    };
    for (std::size_t k = 0; k < contact_kinds; ++k) {
        const double* r = v.data() + k * event_fields;
        OverlapEvent& e = w.by_kind[k];
        e.overlap = r[0];
        e.id_i = whole(r[1], "a grain id");
        e.id_j = whole(r[2], "a grain id");
        e.step = whole(r[3], "a step");
        e.place = Eigen::Vector3d(r + 4);
        e.x_i = Eigen::Vector3d(r + 7);
        e.x_j = Eigen::Vector3d(r + 10);
    }
}

}  // namespace

std::filesystem::path checkpoint_path(const std::filesystem::path& dir) { return dir / "checkpoint.h5"; }
std::filesystem::path checkpoint_prev_path(const std::filesystem::path& dir) { return dir / "checkpoint.prev.h5"; }

bool has_checkpoint(const std::filesystem::path& dir) {
    return std::filesystem::exists(checkpoint_path(dir)) || std::filesystem::exists(checkpoint_prev_path(dir));
}

void write_checkpoint(const h5::Group& root, const CellCheckpoint& c) {
    const h5::Group g = root.create_group("checkpoint");
    g.set_attr("format", "shearcell-checkpoint");
    g.set_attr("format_version", checkpoint_version);
    g.set_attr("phase", c.phase);
    g.set_attr("phase_cycles", c.phase_cycles);
    g.set_attr("cycle", c.cycle);
    g.set_attr("rows", c.rows);
    g.set_attr("step", c.engine.step);
    g.set_attr("builds", c.engine.builds);
    g.set_attr("steps_per_cycle", c.steps_per_cycle);
    g.set_attr("step_origin", c.engine.step_origin);
    g.set_attr("dt", c.engine.dt);
    g.set_attr("time_origin", c.engine.time_origin);
    each_double(c, [&](const char* name, double v) { g.set_attr(name, v); });
    set_stats(g, c.wall_stats);
    write_grains(g.create_group("grains"), c.grains);
    g.write("list_reference", flat(c.engine.list_reference), c.grains.size(), 3);
    g.set_attr_of("list_reference", "unit", "m");
    g.write("list_displacement", flat(c.engine.list_displacement), c.grains.size(), 3);
    g.set_attr_of("list_displacement", "unit", "m");
    const h5::Group cut = g.create_group("cut");
    write_grains(cut, c.cut.grains);
    std::vector<std::uint8_t> wall(c.cut.wall.size());
    for (std::size_t i = 0; i < wall.size(); ++i) wall[i] = static_cast<std::uint8_t>(c.cut.wall[i]);
    cut.write("wall", wall);
    cut.write("source_id", c.cut.source_id, c.cut.source_id.size(), 1);
    g.write("backstop_touched", c.backstop_touched, c.backstop_touched.size(), 1);
    g.set_attr("overlap_warnings", c.overlaps.warnings);
    g.write("overlap_events", event_rows(c.overlaps), contact_kinds, event_fields);
    g.set_attr("complete", std::int64_t{1});
}

CellCheckpoint read_checkpoint(const h5::Group& root) {
    const std::string file = root.file().string();
    if (!root.exists("checkpoint")) throw InputError(fmt::format("{}: no /checkpoint group", file));
    const h5::Group g = root.open_group("checkpoint");
    const std::int64_t version = g.attr_string("format") == "shearcell-checkpoint" ? g.attr_int("format_version") : 0;
    if (version < 2 || version > checkpoint_version)
        throw InputError(fmt::format("{}: /checkpoint is not a version 2 to {} shearcell checkpoint", file,
                                     checkpoint_version));
    if (g.attr_int("complete") != 1) throw InputError(fmt::format("{}: /checkpoint is incomplete", file));
    CellCheckpoint c;
    const auto refuse = [&](const std::string& what) {
        throw InputError(fmt::format("{}: /checkpoint: {} (a damaged or edited checkpoint)", file, what));
    };
    c.phase = g.attr_int("phase");
    c.phase_cycles = g.attr_int("phase_cycles");
    c.cycle = g.attr_int("cycle");
    c.rows = g.attr_int("rows");
    c.engine.step = g.attr_int("step");
    c.engine.builds = g.attr_int("builds");
    for (const auto& [name, v] : {std::pair{"phase", c.phase}, {"phase_cycles", c.phase_cycles}, {"cycle", c.cycle},
                                  {"rows", c.rows}, {"step", c.engine.step}, {"builds", c.engine.builds}})
        if (v < 0) refuse(fmt::format("@{} = {} is negative", name, v));
    each_double(c, [&](const char* name, double& v) {
        v = g.attr_double(name);
        if (!std::isfinite(v)) refuse(fmt::format("@{} is {}", name, v));
    });
    if (version >= 4) {  // the clock; before, dt was the config's and the origin 0
        c.steps_per_cycle = g.attr_int("steps_per_cycle");
        c.engine.step_origin = g.attr_int("step_origin");
        c.engine.dt = g.attr_double("dt");
        c.engine.time_origin = g.attr_double("time_origin");
        if (c.steps_per_cycle < 10) refuse(fmt::format("@steps_per_cycle = {} is below 10", c.steps_per_cycle));
        if (c.engine.step_origin < 0 || c.engine.step_origin > c.engine.step)
            refuse(fmt::format("@step_origin = {} is not within 0 .. @step = {}", c.engine.step_origin, c.engine.step));
        if (!(c.engine.dt > 0.0) || !std::isfinite(c.engine.dt)) refuse(fmt::format("@dt = {} is not a time step", c.engine.dt));
        if (!(c.engine.time_origin >= 0.0) || !std::isfinite(c.engine.time_origin))
            refuse(fmt::format("@time_origin = {} is not a time", c.engine.time_origin));
    }
    c.wall_stats = get_stats(g);
    c.grains = read_grains(g.open_group("grains"));
    for (const Eigen::Matrix3Xd* m : {&c.grains.x, &c.grains.v, &c.grains.a, &c.grains.f})
        if (!m->allFinite()) refuse("a grain's position, velocity, acceleration or force is not finite");
    {
        std::vector<std::int64_t> ids(c.grains.id.begin(), c.grains.id.end());
        std::sort(ids.begin(), ids.end());
        for (std::size_t k = 0; k < ids.size(); ++k)
            if (ids[k] != static_cast<std::int64_t>(k))
                refuse(fmt::format("the grain ids are not 0 .. {} once each", ids.size() - 1));
    }
    if (version >= 3) {
        c.engine.list_reference = matrix(g, "list_reference", c.grains.size());
        c.engine.list_displacement = matrix(g, "list_displacement", c.grains.size());
        if (!c.engine.list_reference.allFinite() || !c.engine.list_displacement.allFinite())
            refuse("the neighbour list's positions are not finite");
    }
    c.backstop_touched = g.read_ints("backstop_touched");
    c.overlaps.warnings = g.attr_int("overlap_warnings");
    read_event_rows(g.read_doubles("overlap_events"), c.overlaps, file);
    const h5::Group cut = g.open_group("cut");
    c.cut.grains = read_grains(cut);
    const std::vector<std::int64_t> wall = cut.read_ints("wall");
    c.cut.source_id = cut.read_ints("source_id");
    if (wall.size() != c.cut.grains.size() || c.cut.source_id.size() != c.cut.grains.size() ||
        c.grains.size() != c.cut.grains.size())
        throw InputError(fmt::format("{}: /checkpoint/cut and /checkpoint/grains disagree in size", file));
    for (const std::int64_t w : wall) {
        if (w < 0 || w > 4) throw InputError(fmt::format("{}: /checkpoint/cut/wall: {} is not a wall", file, w));
        c.cut.wall.push_back(static_cast<WallId>(w));
    }
    return c;
}

FoundCheckpoint find_checkpoint(const std::filesystem::path& dir) {
    FoundCheckpoint found;
    for (const auto& path : {checkpoint_path(dir), checkpoint_prev_path(dir)}) {
        std::error_code ec;
        if (!std::filesystem::exists(path, ec)) {
            found.rejected.push_back(fmt::format("{}: not there", path.string()));
            continue;
        }
        try {
            const h5::File f(path, h5::File::Mode::read_only);
            (void)read_checkpoint(f.root());
            found.path = path;
            return found;
        } catch (const InputError& e) {
            found.rejected.push_back(e.what());
        }
    }
    throw InputError(fmt::format("{}: no complete checkpoint to resume from ({})", dir.string(),
                                 fmt::join(found.rejected, "; ")));
}

}  // namespace shearcell
