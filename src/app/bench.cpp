// `shearcell bench`: grain-steps per second of the engine on a dense random
// packing (phi ~ 0.64) with the paper's k, m, d, b and dt, g = 0 (a periodic box
// has no floor), and small random velocities so the contact network evolves.
#include "shearcell/app/commands.hpp"

#include "shearcell/core/engine.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/contact/wide_pass.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/core/packing.hpp"

#include <algorithm>
#include <chrono>
#include <fmt/format.h>
#include <string>
#include <vector>

#ifndef SHEARCELL_BUILD_FLAGS
#define SHEARCELL_BUILD_FLAGS "unknown"
#endif

namespace shearcell {

double quick_throughput(const Material& material, double dt) {
    Scene scene;
    scene.material = material;
    scene.gravity = 0.0;
    scene.grains.resize(1000);
    scene.box = cubic_box(scene.grains.size(), material.diameter, 0.62);
    (void)random_packing(scene.grains, scene.box, material, 1e-3, 1, 1e-5);
    random_velocities(scene.grains, 6e-3, 2);
    EngineSettings settings{dt, 0.1 * material.diameter, 0.5, 1e6};
    settings.threads = 1;  // 1000 grains gain nothing from threads; info scales for them
    std::vector<double> rates;
    for (int r = 0; r < 3; ++r) {
        Engine engine(scene, settings);
        const auto t0 = std::chrono::steady_clock::now();
        engine.run(300);
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        rates.push_back(1000.0 * 300.0 / secs);
    }
    std::sort(rates.begin(), rates.end());
    return rates[1];
}

namespace {

// FIRE's iterations grow with N near jamming (the set-up took 13.7 s at N = 1e4,
// 45 s at 2e4 and 183 s at 4e4), so a larger packing is tiled: k^3 copies of a
// random packing of about N / k^3 <= max_relaxed grains, in a periodic box k
// times wider. Every copy is in the same force balance, so each grain has the
// base packing's contacts; the quench's random velocities then make the
// copies differ. O(N) beyond the base. Returns k.
constexpr std::size_t max_relaxed = 10000;

int tiled_packing(Scene& scene, std::size_t n, double phi, std::uint64_t seed, PackingResult& pack) {
    std::size_t k = 1;
    while (n > max_relaxed * k * k * k) ++k;
    const std::size_t copies = k * k * k, n0 = (n + copies / 2) / copies;
    Grains base;
    base.resize(n0);
    const Box box0 = cubic_box(n0, scene.material.diameter, phi);
    pack = random_packing(base, box0, scene.material, 1e-6, seed, 1e-5);
    scene.grains.resize(n0 * copies);
    scene.box = box0;
    scene.box.hi = box0.lo + static_cast<double>(k) * box0.length();
    Eigen::Index c = 0;
    for (std::size_t t = 0; t < copies; ++t) {
        const Eigen::Vector3d shift =
            Eigen::Vector3d(static_cast<double>(t % k), static_cast<double>((t / k) % k), static_cast<double>(t / (k * k)))
                .cwiseProduct(box0.length());
        for (Eigen::Index i = 0; i < base.x.cols(); ++i) scene.grains.x.col(c++) = base.x.col(i) + shift;
    }
    return static_cast<int>(k);
}

}  // namespace

int bench_command(const BenchOptions& opt) {
    if (opt.grains < 20) throw InputError(fmt::format("bench: --grains {} is too few (at least 20)", opt.grains));
    if (opt.steps < 1 || opt.repeat < 1) throw InputError("bench: --steps and --repeat must be >= 1");
    if (opt.threads < 0) throw InputError(fmt::format("bench: --threads {} must be >= 1", opt.threads));
    if (opt.threads > 0) set_default_threads(opt.threads);  // the packing's FIRE too
    // What the engine does on this many threads: every pass on all of them
    // (a run instead times its passes and may put some on one, core/pass_threads.hpp).
    set_adaptive_threads(false);
    const int threads = default_threads();
    Scene scene;
    scene.material = Material{};  // the paper's Table I
    scene.gravity = 0.0;
    const auto t_pack = std::chrono::steady_clock::now();
    PackingResult pack;
    const int tiles = tiled_packing(scene, static_cast<std::size_t>(opt.grains), opt.volume_fraction, opt.seed, pack);
    const double pack_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_pack).count();
    const auto grains = static_cast<double>(scene.grains.size());

    EngineSettings settings{2.0 / 45600.0, 0.1 * scene.material.diameter, 0.2, 0.5};
    settings.threads = threads;
    fmt::print("bench: {} free grains, phi = {:.3f}, periodic box, k = {} N/m, dt = {:.4g} s, skin = 0.1 d\n",
               scene.grains.size(), opt.volume_fraction, scene.material.stiffness, settings.dt);
    const std::string tiling =
        tiles > 1 ? fmt::format(", tiled {0} x {0} x {0} (copies of {1} grains)", tiles,
                                scene.grains.size() / static_cast<std::size_t>(tiles * tiles * tiles))
                  : std::string();
    fmt::print("bench: packing relaxed in {} FIRE iterations{} ({:.2f} s), max overlap {:.2e} d\n",
               pack.fire_iterations, tiling, pack_s, pack.max_overlap);
    // Threaded: the contact-force pass, the drift and the kick; the list build runs on one.
    fmt::print("bench: build {}; threads {} (contact forces, drift, kick, all on every thread); contact law on {}\n",
               SHEARCELL_BUILD_FLAGS, threads, pair_pass_name());

    // FIRE relaxes the packing only to 1e-2 d (it is slow near jamming). A quench
    // with 100x the paper's drag (overdamped: k / b = 5e3 1/s) then removes the
    // remaining stored energy, and fresh random velocities start the timed steps
    // in the slow, dense motion of a production run.
    {
        Scene quench = scene;
        quench.material.drag *= 100.0;
        Engine q(quench, settings);
        q.run(2000);
        scene.grains = q.grains();
        random_velocities(scene.grains, 6e-3, opt.seed + 1);
    }
    const Engine warm(scene, settings);
    fmt::print("bench: after the quench: max overlap {:.2e} d, {:.2f} contacts/grain\n",
               warm.contacts().max_overlap,
               static_cast<double>(warm.contacts().contacts) / grains);

    std::vector<double> rates;
    StepPhases phases;  // over every timed repeat
    for (int r = 0; r < opt.repeat; ++r) {
        Engine engine = warm;
        engine.time_phases(true);
        const std::int64_t builds0 = engine.neighbors().builds();
        const auto t0 = std::chrono::steady_clock::now();
        engine.run(opt.steps);
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double rate = grains * static_cast<double>(opt.steps) / secs;
        rates.push_back(rate);
        fmt::print("bench: repeat {}: {:.3f} s, {:.4g} grain-steps/s, {} list builds, {:.2f} pairs/grain, "
                   "{:.2f} contacts/grain, max overlap {:.2e} d\n",
                   r + 1, secs, rate, engine.neighbors().builds() - builds0,
                   static_cast<double>(engine.neighbors().pairs()) / grains,
                   static_cast<double>(engine.contacts().contacts) / grains,
                   engine.contacts().max_overlap);
        phases += engine.phase_times();
    }
    // Where a step's time goes, and what one threaded pass costs with nothing
    // in it (each step has three: drift, contacts, kick): notes/performance.md.
    const double us = 1e6 / static_cast<double>(std::max<std::int64_t>(phases.steps, 1));
    fmt::print("bench: per step: drift {:.1f} us, list builds {:.1f} us, contacts {:.1f} us, kick {:.1f} us",
               phases.drift * us, phases.neighbours * us, phases.contacts * us, phases.kick * us);
    if (threads > 1)
        fmt::print("; an empty threaded pass on {} threads costs {:.2f} us here", threads,
                   1e6 * region_overhead_seconds(threads));
    fmt::print("\n");
    std::sort(rates.begin(), rates.end());
    const std::size_t m = rates.size();
    const double median = m % 2 ? rates[m / 2] : 0.5 * (rates[m / 2 - 1] + rates[m / 2]);
    fmt::print("grain-steps/s: {:.4g}\n", median);
    return 0;
}

}  // namespace shearcell
