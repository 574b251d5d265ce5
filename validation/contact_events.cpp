#include "contact_events.hpp"

#include "study.hpp"

#include "shearcell/core/derived.hpp"
#include "shearcell/core/packing.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

namespace shearcell::validation {

// In units omega = 1, v = 1: the gap x (> 0 apart) starts at phase * dt from
// contact, closing at unit speed.
double vv_collision_energy_change(double steps_per_collision, double phase) {
    const double dt = std::numbers::pi / steps_per_collision;
    double x = phase * dt, v = -1.0, a = 0.0;
    const auto max_steps = static_cast<int>(10.0 * std::numbers::pi / dt) + 10;
    for (int i = 0; i < max_steps; ++i) {
        x += v * dt + 0.5 * a * dt * dt;
        const double an = x < 0.0 ? -x : 0.0;
        v += 0.5 * (a + an) * dt;
        a = an;
        if (x > 0.0 && v > 0.0) return v * v - 1.0;
    }
    return std::nan("");  // not reached for dt < 2
}

CollisionError vv_collision_error(double steps_per_collision, int phases) {
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < phases; ++i) {
        const double e = vv_collision_energy_change(steps_per_collision, (i + 0.5) / phases);
        sum += e;
        sum2 += e * e;
    }
    return {sum / phases, std::sqrt(sum2 / phases)};
}

CollisionError vv_collision_error_band(double steps_per_collision, double band, int points, int phases) {
    double mean = 0.0, ms = 0.0;
    for (int j = 0; j < points; ++j) {
        const double f = 1.0 - band + 2.0 * band * j / (points - 1);
        const CollisionError c = vv_collision_error(steps_per_collision * f, phases);
        mean += c.mean / points;
        ms += c.rms * c.rms / points;
    }
    return {mean, std::sqrt(ms)};
}

void OnsetCounter::after_step(const Engine& e) {
    const Grains& g = e.grains();
    const VerletList& nl = e.neighbors();
    current_.clear();
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t q = nl.begin(i); q < nl.end(i); ++q) {
            const std::size_t j = nl.neighbors()[q];
            Eigen::Vector3d r = g.x.col(static_cast<Eigen::Index>(i)) - g.x.col(static_cast<Eigen::Index>(j));
            if (q >= nl.shifted(i)) r -= Eigen::Map<const Eigen::Vector3d>(nl.shift_table() + 3 * nl.codes()[q]);
            const double dist = r.norm();
            if (dist >= diameter_) continue;
            const std::uint64_t a = g.id[i], b = g.id[j];
            const std::uint64_t key = std::min(a, b) << 32 | std::max(a, b);
            current_.insert(key);
            if (first_ || previous_.count(key)) continue;
            const bool both_free = g.role[i] == Role::free && g.role[j] == Role::free;
            const double vn = (g.v.col(static_cast<Eigen::Index>(i)) - g.v.col(static_cast<Eigen::Index>(j))).dot(r / dist);
            const double energy = 0.5 * (both_free ? 0.5 * mass_ : mass_) * vn * vn;
            ++count_.onsets;
            count_.energy += energy;
            count_.energy2 += energy * energy;
            if (both_free) {
                ++count_.onsets_free;
                count_.energy_free += energy;
                count_.energy2_free += energy * energy;
            }
        }
    std::swap(previous_, current_);
    first_ = false;
}

GasCheck gas_check(double steps_per_collision, double phi, double time, std::size_t grains, std::uint64_t seed) {
    Material mat;
    mat.drag = 0.0;
    const double d = mat.diameter;
    Scene scene;
    scene.grains.resize(grains);
    scene.box = cubic_box(grains, d, phi);
    scene.material = mat;
    scene.gravity = 0.0;
    (void)random_packing(scene.grains, scene.box, mat, 1e-6, seed);
    random_velocities(scene.grains, 0.05, seed);
    const double dt = derive(mat, 0.0, 1.0, {}).collision_time / steps_per_collision;
    // No drag and no walls: nothing to guard against but a blow-up, which the
    // hard-overlap bound still catches; the energy-growth guard is off (the
    // drift is what is measured).
    Engine e(std::move(scene), EngineSettings{dt, 0.2 * d, 0.5, 1e300});
    OnsetCounter counter(mat.mass, d);
    counter.after_step(e);
    const double e0 = e.ledger().mechanical();
    const auto steps = static_cast<std::int64_t>(std::llround(time / dt));
    for (std::int64_t i = 0; i < steps; ++i) {
        e.step();
        counter.after_step(e);
    }
    GasCheck g;
    g.steps_per_collision = steps_per_collision;
    g.phi = phi;
    g.time = time;
    g.onsets = counter.count();
    g.energy_change = e.ledger().mechanical() - e0;
    g.model = vv_collision_error(steps_per_collision);
    g.coherent = g.model.mean * g.onsets.energy;
    g.random = g.model.rms * std::sqrt(g.onsets.energy2);
    return g;
}

EventAnalysis contact_event_analysis(const std::vector<EventSeed>& seeds, const std::vector<double>& dt, const Material& mat) {
    EventAnalysis out;
    const double t_c = derive(mat, 0.0, 1.0, {}).collision_time;  // s, two free grains
    std::vector<CollisionError> model_free, model_wall, band_free;
    std::vector<std::vector<std::string>> mrows;
    for (std::size_t k = 0; k < dt.size(); ++k) {
        const double n = t_c / dt[k];
        model_free.push_back(vv_collision_error(n));
        model_wall.push_back(vv_collision_error(std::sqrt(2.0) * n));  // against a wall grain, mu = m
        band_free.push_back(vv_collision_error_band(n, 0.25));
        mrows.push_back({fmt::format("{}", k), fmt::format("{:.4g}", n), fmt::format("{:+.3g}", model_free[k].mean),
                         g3(model_free[k].rms), fmt::format("{:+.3g}", model_wall[k].mean), g3(model_wall[k].rms),
                         fmt::format("{:+.3g}", band_free[k].mean), g3(band_free[k].rms)});
    }
    std::vector<double> band_means, band_rms;
    for (const CollisionError& c : band_free) band_means.push_back(c.mean), band_rms.push_back(c.rms);
    // Model: each onset an isolated binary collision, its energy error mean x E_n
    // (coherent) with a spread rms x E_n (random, adds in quadrature).
    const auto coherent = [&](const OnsetCount& o, std::size_t k) {
        return model_free[k].mean * o.energy_free + model_wall[k].mean * (o.energy - o.energy_free);
    };
    const auto random = [&](const OnsetCount& o, std::size_t k) {
        const CollisionError& f = model_free[k];
        const CollisionError& w = model_wall[k];
        return std::sqrt(f.rms * f.rms * o.energy2_free + w.rms * w.rms * (o.energy2 - o.energy2_free));
    };
    std::vector<std::vector<std::string>> orows;
    double ratio_sum = 0.0, ratio_lo = 1e300, ratio_hi = -1e300, band_ratio_sum = 0.0, sig_sum = 0.0;
    int positive0 = 0, positive1 = 0;
    for (const EventSeed& es : seeds) {
        const OnsetCount& o0 = es.at_dt0;
        const OnsetCount& o1 = es.at_dt0_half;
        const double res0 = es.end_residual[0], res1 = es.end_residual[1];
        const double pred0 = coherent(o0, 0), pred1 = coherent(o1, 1);
        const double ratio = res0 / pred0;
        ratio_sum += ratio;
        ratio_lo = std::min(ratio_lo, ratio);
        ratio_hi = std::max(ratio_hi, ratio);
        band_ratio_sum += res0 / (band_free[0].mean * o0.energy);
        sig_sum += pred0 / random(o0, 0);
        positive0 += res0 > 0.0 ? 1 : 0;
        positive1 += res1 > 0.0 ? 1 : 0;
        orows.push_back({fmt::format("{}", es.seed), fmt::format("{}", o0.onsets),
                         fmt::format("{:.2f}", static_cast<double>(o0.onsets_free) / static_cast<double>(o0.onsets)),
                         g3(o0.energy), fmt::format("{:+.3g}", res0), fmt::format("{:+.3g}", pred0),
                         g3(random(o0, 0)), fmt::format("{:.3g}", ratio), fmt::format("{:+.3g}", res1),
                         fmt::format("{:+.3g}", pred1), g3(random(o1, 1))});
    }
    const double n_ens = static_cast<double>(seeds.size());
    out.ratio_mean = ratio_sum / n_ens;
    out.markdown += fmt::format(
        "\n**Where the part at the paper's dt comes from: the mean error of a contact event.** One binary "
        "collision of two grains with the linear spring, integrated as the engine does (drift, force, "
        "trapezoidal kick) in the pair's normal coordinate and averaged over the phase at which contact "
        "begins within a step, changes the pair's normal kinetic energy E_n by a relative amount whose spread "
        "over phases (rms) goes as dt^2 and whose mean is positive and falls much faster. The table gives both "
        "at each dt, for n = t_c / dt steps per collision of two free grains (t_c = pi / sqrt(2k/m) = {:.4g} s) "
        "and sqrt(2) n against a wall grain (mu = m); and averaged over contact times spread by +-25 % (a "
        "contact in a packing is stiffened or softened by the grain's other contacts). The mean of one exact n "
        "oscillates with the fraction of a step the collision lasts (it nearly vanishes where n is close to 25); "
        "spread over contact times it falls by {} per halving of dt (16 for dt^4), the rms by {} (4 for "
        "dt^2):\n\n{}\n",
        t_c, pairwise_ratios(band_means), pairwise_ratios(band_rms),
        md_table({"k", "n (free-free)", "mean, free-free", "rms, free-free", "mean, free-wall", "rms, free-wall",
                  "mean, n +-25 %", "rms, n +-25 %"},
                 mrows));
    out.markdown += fmt::format(
        "\nSo over N events of energy E_n the model's coherent part is mean x sum E_n, against a random part "
        "rms x sqrt(sum E_n^2) that grows only as sqrt(N). The coherent part falls by about 16 per halving of dt "
        "and the random part by 4, so when N is large the coherent part wins at the largest dt and loses within "
        "a halving or two ({:.3g} times from dt0 to dt0/2 for one exact n, free-free). The b = 0 runs at k = 0 "
        "and 1 count every contact onset (a pair within d that was not at the step before) and the "
        "E_n = (1/2) mu v_n^2 it brings in (mu = m/2 between free grains, m against a wall grain), and the "
        "model's coherent and random parts follow from those sums; the residual is the signed value at the "
        "cycle's end:\n\n{}\n"
        "At the paper's dt the residual is positive in {} of {} seeds, and the measured residual over the "
        "model's coherent part is {:.3g} on average over the seeds ({:.3g} to {:.3g}; {:.3g} against the "
        "contact-time-spread model), where the model's coherent part is {:.3g} times its random part on average.\n",
        model_free[0].mean / model_free[1].mean,
        md_table({"seed", "onsets per cycle, k = 0", "free-free share", "sum E_n (J)", "residual, k = 0 (J)",
                  "model coherent, k = 0 (J)", "model random, k = 0 (J)", "residual / coherent, k = 0", "residual, k = 1 (J)",
                  "model coherent, k = 1 (J)", "model random, k = 1 (J)"},
                 orows),
        positive0, seeds.size(), out.ratio_mean, ratio_lo, ratio_hi, band_ratio_sum / n_ens, sig_sum / n_ens);
    // The rest of the residual: its seed mean at each dt, its sign below dt0, and
    // the event part at dt0 once a negative dt^2 term fixed at dt0/2 is added back.
    std::vector<double> mean_signed(dt.size(), 0.0);
    int negative_below = 0, runs_below = 0;
    double coh0_mean = 0.0, coh1_mean = 0.0, coh2_mean = 0.0, band0_mean = 0.0, rnd1_mean = 0.0;
    for (const EventSeed& es : seeds) {
        for (std::size_t k = 0; k < es.end_residual.size(); ++k) {
            const double res = es.end_residual[k];
            mean_signed[k] += res / n_ens;
            if (k == 0) continue;
            ++runs_below;
            negative_below += res < 0.0 ? 1 : 0;
        }
        coh0_mean += coherent(es.at_dt0, 0) / n_ens;
        coh1_mean += coherent(es.at_dt0_half, 1) / n_ens;
        band0_mean += band_free[0].mean * es.at_dt0.energy / n_ens;
        rnd1_mean += random(es.at_dt0_half, 1) / n_ens;
        if (dt.size() > 2) coh2_mean += coherent(es.at_dt0_half, 2) / n_ens;  // onsets as counted at dt0/2
    }
    const double q1 = coh1_mean - mean_signed[1];  // J: the negative dt^2 term at dt0/2, if the event part is the model's
    const double event0 = mean_signed[0] + 4.0 * q1;
    std::string means;
    for (const double m : mean_signed) means += fmt::format("{}{:+.3g}", means.empty() ? "" : ", ", m);
    out.markdown += fmt::format(
        "\nAt dt0/2 the model's coherent part is {:.3g} times its random part (means over the seeds), the "
        "residual there is positive in {} of {} seeds, and below the paper's dt it is negative in {} of {} runs; "
        "its mean over the seeds is {} J at k = 0..{}. So a negative part is there as well, which the event "
        "model does not contain (with the paper's b the end residual is negative at every dt, a coherent dt^2 "
        "term of the ledger's path integrals and the integrator). Read as such a term plus the event model, the "
        "mean at dt0/2 fixes it: C1 - M1 = {:.3g} J there (C the model's coherent part, M the measured mean), "
        "{:.3g} J at dt0 if it goes as dt^2, and the event part at dt0 is then M0 + 4 (C1 - M1) = {:.3g} J, "
        "{:.3g} times the model's coherent part ({:.3g} against the contact-time-spread model). A check at "
        "dt0/4: the same reading predicts C2 - (C1 - M1)/4 = {:+.3g} J there (C2 from the onsets counted at "
        "dt0/2), and the measured mean is {:+.3g} J. That is the "
        "first ratio: at the paper's dt the events' mean error, positive and falling about as dt^4, outweighs "
        "the negative dt^2 terms; from dt0/2 down the dt^2 terms (the ledger's and the events' scatter) take "
        "over, which the ensemble order measures.\n",
        coh1_mean / rnd1_mean, positive1, seeds.size(), negative_below, runs_below, means, dt.size() - 1, q1, 4.0 * q1, event0,
        event0 / coh0_mean, event0 / band0_mean, coh2_mean - q1 / 4.0, mean_signed.size() > 2 ? mean_signed[2] : 0.0);

    std::vector<double> mf, rf, mw, rw, mb, rb;
    for (std::size_t k = 0; k < dt.size(); ++k) {
        mf.push_back(model_free[k].mean), rf.push_back(model_free[k].rms);
        mw.push_back(model_wall[k].mean), rw.push_back(model_wall[k].rms);
        mb.push_back(band_free[k].mean), rb.push_back(band_free[k].rms);
    }
    Json per = Json::array();
    for (const EventSeed& es : seeds) {
        Json x = Json::object();
        x.set("seed", static_cast<double>(es.seed)).set("signed_end_residual", es.end_residual);
        std::vector<double> onsets, onsets_free, energy, coh, rnd;
        for (std::size_t k = 0; k < 2; ++k) {
            const OnsetCount& o = k == 0 ? es.at_dt0 : es.at_dt0_half;
            onsets.push_back(static_cast<double>(o.onsets));
            onsets_free.push_back(static_cast<double>(o.onsets_free));
            energy.push_back(o.energy);
            coh.push_back(coherent(o, k));
            rnd.push_back(random(o, k));
        }
        x.set("onsets_k01", onsets).set("onsets_free_k01", onsets_free).set("onset_energy_k01", energy);
        x.set("model_coherent_k01", coh).set("model_random_k01", rnd);
        per.push(std::move(x));
    }
    out.json = Json::object();
    out.json.set("collision_model_mean_free", mf).set("collision_model_rms_free", rf);
    out.json.set("collision_model_mean_wall", mw).set("collision_model_rms_wall", rw);
    out.json.set("collision_model_mean_band25", mb).set("collision_model_rms_band25", rb);
    out.json.set("residual_over_coherent_k0_mean", out.ratio_mean).set("mean_signed_end_residual", mean_signed);
    out.json.set("negative_dt2_term_at_dt0_half", q1).set("event_part_at_dt0", event0).set("per_seed", std::move(per));
    return out;
}

}  // namespace shearcell::validation
