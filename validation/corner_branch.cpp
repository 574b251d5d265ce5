// corner_branch: rerun the cycles after a cell run's checkpoint with another
// stiffness or time step, and say where the overlaps are and who carries the
// bottom wall's load (notes/cell-geometry.md, issue 15).
//
// The checkpoint must be at a cycle boundary of a shear phase (theta = 0, the
// load at P L^2): the branch continues with theta = A sin(omega t) from there
// (validation/cell_fixture.hpp: shear_from), at k x F and dt x G, with the run's
// wall integrator, fluid and corners (velocity-Verlet runs only). With F = G = 1
// it is the run itself up to the rounding of the restarted clock; the dynamics
// are chaotic, so the branch and the run part within a cycle or two (compare
// the first cycle, or the branches' statistics). An overlap set by the
// kinematics of the walls does not change with k or dt; one set by the load
// shrinks as 1/k; a time-step artifact changes with dt.
//
// Every 1/M of a cycle (M = --samples, default 100) one tab-separated line:
//   cycle phase, theta (rad), (s - s0) (d), peak overlap since the last line
//   (exact, every step), the largest overlap of each kind now (free-free,
//   free-top, free-side, free-bottom; d), the contact point of the largest
//   (x with the shear undone, y; d), its grains (ids), the bottom wall's
//   contact force along n (N), the share of it carried by its 10 largest
//   contacts and by the contacts within 2 d of a sidewall (the corners).
// Then per cycle: the peak, the peak by kind, where.
//
//   corner_branch CHECKPOINT.h5 [--cycles N] [--stiffness-factor F] [--dt-factor G] [--samples M] [--out FILE]
#include "validation/cell_fixture.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/core/overlap_monitor.hpp"
#include "shearcell/io/checkpoint.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/io/hdf5_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fmt/format.h>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

using namespace shearcell;
using namespace shearcell::validation;

namespace {

struct BottomLoadShares {
    double total = 0.0;        // N, sum over bottom contacts of F . n (the grains' push)
    double top10 = 0.0;        // share of the 10 largest
    double corners = 0.0;      // share within 2 d of a sidewall's inner face
};

BottomLoadShares bottom_shares(const CellSim& sim) {
    const Engine& e = *sim.engine;
    const CellDrive& drive = *sim.drive;
    const Grains& g = e.grains();
    const VerletList& nl = e.neighbors();
    const double d = e.scene().material.diameter, k = e.scene().material.stiffness;
    const CellState q = drive.state(e.time());
    const Eigen::Vector3d n = sidewall_direction(q.theta);
    const CellGeometry& geo = drive.kinematics().geometry();
    const double tan_theta = std::tan(q.theta), y_h = geo.hinge_height();
    std::vector<double> forces;
    double corner = 0.0;
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t m = nl.begin(i); m < nl.end(i); ++m) {
            const std::uint32_t j = nl.neighbors()[m];
            const bool bi = drive.wall_of(g.id[i]) == WallId::bottom, bj = drive.wall_of(g.id[j]) == WallId::bottom;
            if (bi == bj) continue;
            const std::size_t b = bi ? i : j, f = bi ? j : i;
            if (g.role[f] != Role::free) continue;
            const Eigen::Vector3d sep =
                e.box().min_image(Eigen::Vector3d(g.x.col(static_cast<Eigen::Index>(b)) - g.x.col(static_cast<Eigen::Index>(f))));
            const double r = sep.norm();
            if (r >= d) continue;
            const double push = -k * (d - r) * sep.dot(n) / r;  // the free grain's push on the wall, along -n ... as + load
            forces.push_back(push);
            const double x_ref = g.x(0, static_cast<Eigen::Index>(f)) - (g.x(1, static_cast<Eigen::Index>(f)) - y_h) * tan_theta;
            if (x_ref < geo.t + 2.0 * d || x_ref > geo.lx() - geo.t - 2.0 * d) corner += push;
        }
    BottomLoadShares out;
    for (const double v : forces) out.total += v;
    std::sort(forces.begin(), forces.end(), std::greater<>());
    double top = 0.0;
    for (std::size_t m = 0; m < std::min<std::size_t>(10, forces.size()); ++m) top += forces[m];
    if (out.total > 0.0) {
        out.top10 = top / out.total;
        out.corners = corner / out.total;
    }
    return out;
}

[[noreturn]] void usage(const char* why) {
    fmt::print(stderr, "corner_branch: {}\nusage: corner_branch CHECKPOINT.h5 [--cycles N] [--stiffness-factor F] "
                       "[--dt-factor G] [--samples M] [--out FILE]\n", why);
    std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) usage("no checkpoint");
    std::string path = argv[1], out_path;
    long cycles = 5, samples = 100;
    double k_factor = 1.0, dt_factor = 1.0;
    for (int a = 2; a < argc; ++a) {
        auto next = [&]() -> const char* {
            if (a + 1 >= argc) usage("a flag without its value");
            return argv[++a];
        };
        if (!std::strcmp(argv[a], "--cycles")) cycles = std::atol(next());
        else if (!std::strcmp(argv[a], "--stiffness-factor")) k_factor = std::atof(next());
        else if (!std::strcmp(argv[a], "--dt-factor")) dt_factor = std::atof(next());
        else if (!std::strcmp(argv[a], "--samples")) samples = std::atol(next());
        else if (!std::strcmp(argv[a], "--out")) out_path = next();
        else usage("unknown flag");
    }
    if (cycles < 1 || samples < 1 || !(k_factor > 0.0) || !(dt_factor > 0.0)) usage("bad value");
    try {
        CompressedCell c;
        {
            const h5::File f(path, h5::File::Mode::read_only);
            c.cfg = parse_config(f.root().read_string("config"), path + ":/config");
            c.state = read_checkpoint(f.root());
        }
        const CellSceneConfig& cc = c.cfg.scene.cell;
        if (c.cfg.integrator.method != IntegratorMethod::verlet)
            throw InputError(path + ": corner_branch reruns velocity-Verlet runs only (integrator.method = \"verlet\")");
        CellSimOptions opt;
        opt.stiffness_factor = k_factor;
        opt.wall_method = cc.wall_method;  // the run's; the drag scheme is the engine's default, as a run's
        const double dt0 = 2.0 * std::numbers::pi / cc.omega / static_cast<double>(cc.steps_per_cycle);
        const auto steps = static_cast<std::int64_t>(std::llround(static_cast<double>(cc.steps_per_cycle) / dt_factor));
        opt.dt = 2.0 * std::numbers::pi / cc.omega / static_cast<double>(steps);
        CellSim sim = shear_from(c, opt);
        const double d = c.cfg.material.diameter, s0 = sim.drive->kinematics().s0();
        std::FILE* out = out_path.empty() ? stdout : std::fopen(out_path.c_str(), "w");
        if (!out) usage("cannot open --out");
        fmt::print(out, "# corner_branch {} from cycle {} (step {}): k = {} x {:.4g} N/m, dt = {:.6g} s ({} steps a "
                        "cycle; the run's {:.6g} s), A = {}, {} cycles\n",
                   path, c.state.cycle, c.state.engine.step, k_factor, c.cfg.material.stiffness, opt.dt, steps, dt0,
                   cc.amplitude, cycles);
        fmt::print(out, "# phase\ttheta\tds_d\tpeak\tff\tftop\tfside\tfbottom\tx\ty\tid_i\tid_j\tbottom_N\ttop10\tcorners\n");
        OverlapMonitor monitor(1.0, steps);  // no warnings here
        const std::int64_t chunk = std::max<std::int64_t>(1, steps / samples);
        for (long cyc = 0; cyc < cycles; ++cyc) {
            OverlapMonitor::Window cycle_peaks;
            for (std::int64_t done = 0; done < steps;) {
                const std::int64_t n = std::min(chunk, steps - done);
                sim.engine->run(n);
                done += n;
                monitor.sample(*sim.engine, *sim.drive, {"shear", cyc + 1, cyc * steps});
                const OverlapMonitor::Window w = monitor.take_row();
                for (std::size_t kk = 0; kk < contact_kinds; ++kk)
                    if (w.by_kind[kk].overlap > cycle_peaks.by_kind[kk].overlap) cycle_peaks.by_kind[kk] = w.by_kind[kk];
                cycle_peaks.peak = std::max(cycle_peaks.peak, w.peak);
                const CellState q = sim.drive->state(sim.engine->time());
                const BottomLoadShares b = bottom_shares(sim);
                const OverlapEvent& top = w.largest();
                fmt::print(out, "{:.4f}\t{:.5f}\t{:.5f}\t{:.5f}\t{:.5f}\t{:.5f}\t{:.5f}\t{:.5f}\t{:.3f}\t{:.3f}\t{}\t{}\t{:.4f}\t{:.3f}\t{:.3f}\n",
                           static_cast<double>(cyc) + static_cast<double>(done) / static_cast<double>(steps), q.theta,
                           (q.s - s0) / d, w.peak, w.by_kind[0].overlap, w.by_kind[1].overlap, w.by_kind[2].overlap,
                           w.by_kind[3].overlap, top.place.x(), top.place.y(), top.id_i, top.id_j, b.total, b.top10,
                           b.corners);
            }
            const OverlapEvent& top = cycle_peaks.largest();
            fmt::print(stderr, "cycle {}: peak {:.4f} d; by kind ff {:.4f} top {:.4f} side {:.4f} bottom {:.4f}; largest "
                               "sampled: {} at ({:.2f}, {:.2f}) d, grains {} and {}\n",
                       cyc + 1, cycle_peaks.peak, cycle_peaks.by_kind[0].overlap, cycle_peaks.by_kind[1].overlap,
                       cycle_peaks.by_kind[2].overlap, cycle_peaks.by_kind[3].overlap,
                       contact_kind_name(cycle_peaks.largest_kind()), top.place.x(), top.place.y(), top.id_i, top.id_j);
            std::fflush(out);
        }
        if (out != stdout) std::fclose(out);
    } catch (const std::exception& e) {
        fmt::print(stderr, "corner_branch: {}\n", e.what());
        return 3;
    }
    return 0;
}
