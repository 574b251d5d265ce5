#include "shearcell/protocol/deposit.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/core/interrupt.hpp"
#include "shearcell/core/packing.hpp"
#include "shearcell/io/progress.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>

namespace shearcell {

DepositResult deposit(const Material& mat, double gravity, const EngineSettings& engine_settings,
                      const DepositSettings& s) {
    const double d = mat.diameter;
    if (!(gravity > 0.0)) throw InputError("deposit: gravity must be > 0 to pour grains");
    // A loose lattice, 1.25 d apart (no contacts at the start), jittered by up to
    // 0.1 d: it tiles W and the z period, and rises as high as it needs.
    const double spacing = 1.25 * d;
    const int nx = static_cast<int>(std::floor((s.width - d) / spacing)) + 1;
    const int nz = static_cast<int>(std::floor(s.depth / spacing));
    if (nx < 1 || nz < 1 || s.width < d)
        throw InputError(fmt::format("deposit: a container {:.4g} m wide and {:.4g} m deep holds no grain of {:.4g} m",
                                     s.width, s.depth, d));
    const double ax = nx > 1 ? (s.width - d) / (nx - 1) : 0.0, az = s.depth / nz;
    const auto per_layer = static_cast<std::size_t>(nx) * static_cast<std::size_t>(nz);
    const auto layers = static_cast<std::size_t>((s.grains + per_layer - 1) / per_layer);
    const double height = 0.5 * d + static_cast<double>(layers) * spacing + d;

    Scene scene;
    scene.material = mat;
    scene.gravity = gravity;
    scene.grains.resize(s.grains);
    scene.box.lo.setZero();
    scene.box.hi = Eigen::Vector3d(s.width, height, s.depth);
    scene.box.periodic = {false, false, true};
    scene.planes = {Plane{{1.0, 0.0, 0.0}, 0.0}, Plane{{-1.0, 0.0, 0.0}, -s.width}, Plane{{0.0, 1.0, 0.0}, 0.0}};
    scene.description = fmt::format("deposition of {} grains", s.grains);
    Random rng(s.seed);
    for (std::size_t k = 0; k < s.grains; ++k) {
        const std::size_t layer = k / per_layer, in = k % per_layer;
        const auto ix = static_cast<double>(in % static_cast<std::size_t>(nx));
        const auto iz = static_cast<double>(in / static_cast<std::size_t>(nx));
        const auto c = static_cast<Eigen::Index>(k);
        const double jx = 0.1 * d * (2.0 * rng.uniform() - 1.0), jy = 0.1 * d * (2.0 * rng.uniform() - 1.0),
                     jz = 0.1 * d * (2.0 * rng.uniform() - 1.0);
        scene.grains.x(0, c) = std::clamp(0.5 * d + ix * ax + jx, 0.5 * d, s.width - 0.5 * d);
        scene.grains.x(1, c) = 0.5 * d + spacing + static_cast<double>(layer) * spacing + jy;
        scene.grains.x(2, c) = std::fmod((iz + 0.5) * az + jz + s.depth, s.depth);
    }
    random_velocities(scene.grains, s.initial_speed, s.seed);

    Engine engine(std::move(scene), engine_settings);
    const double threshold = s.settle_fraction * mat.mass * gravity * d;  // J per grain
    const auto n = static_cast<double>(s.grains);
    fmt::print("deposit: pouring {} grains into a container {:.3g} d wide until at rest\n", s.grains, s.width / d);
    // A line every 10 s of wall time, so a long pour shows in a batch log that it is alive.
    auto last_line = std::chrono::steady_clock::now();
    StatusLine status;  // on a terminal: the kinetic energy and an ETA from its decay
    SettleEta eta;
    bool started = false;
    while (true) {
        check_interrupt();
        engine.run(s.check_every);
        const double ke = engine.ledger().kinetic / n;
        if (ke < threshold) break;
        if (!started) {
            started = true;
            eta.start(engine.step_index(), ke);
        }
        if (status.due()) {
            const double left = eta.seconds_left(engine.step_index(), ke, threshold);
            status.draw(fmt::format("deposit: step {}, kinetic energy per grain {:.3g} J, at rest below {:.3g} J; {}",
                                    engine.step_index(), ke, threshold,
                                    left >= 0.0 ? "about " + duration_text(left) + " left" : "no ETA yet"));
        }
        if (std::chrono::steady_clock::now() - last_line > std::chrono::seconds(10)) {
            last_line = std::chrono::steady_clock::now();
            status.clear();
            fmt::print("deposit: step {} of at most {}, kinetic energy per grain {:.3g} J (at rest below {:.3g} J)\n",
                       engine.step_index(), s.max_steps, ke, threshold);
        }
        if (engine.step_index() >= s.max_steps)
            throw BlowUpError(fmt::format(
                "deposit: not at rest after {} steps ({:.4g} s): kinetic energy per grain {:.3g} J, the settle "
                "threshold is {:.3g} J", engine.step_index(), engine.time(), ke, threshold));
    }

    status.clear();
    DepositResult out;
    out.grains = engine.grains();
    out.steps = engine.step_index();
    out.kinetic_per_grain = engine.ledger().kinetic / n;
    wrap_positions(out.grains, engine.box());
    out.top = out.grains.x.row(1).maxCoeff();
    out.box = engine.box();
    out.box.hi.y() = out.top + d;
    return out;
}

}  // namespace shearcell
