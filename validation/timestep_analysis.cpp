// Study 1, its analysis (study_timestep.cpp has the runs): the observed
// orders, the divergence, the tolerance sweeps, the implicit integrator and
// time.dt = "auto" from the runs file alone; the report and the criteria.
#include "cell_fixture.hpp"
#include "study.hpp"

#include "shearcell/core/auto_dt.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

namespace shearcell::validation {

namespace {

// The observed order from the points with y above `floor` (NaN when fewer than 3).
double slope_above(const std::vector<double>& x, const std::vector<double>& y, double floor) {
    std::vector<double> xs, ys;
    for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
        if (y[i] > floor) {
            xs.push_back(x[i]);
            ys.push_back(y[i]);
        }
    return xs.size() >= 3 ? loglog_slope(xs, ys) : std::nan("");
}
std::size_t count_above(const std::vector<double>& y, double floor) {
    return static_cast<std::size_t>(std::count_if(y.begin(), y.end(), [&](double v) { return v > floor; }));
}

// A dt series of the runs file: one run per k, its errors at the horizon.
struct DtSeries {
    std::vector<double> dt, max, rms, s, residual, seconds, contacts_differ, wall_steps;
    explicit DtSeries(const Json& j)
        : dt(j.at("dt").nums()), max(j.at("max").nums()), rms(j.at("rms").nums()), s(j.at("s").nums()),
          residual(j.at("residual").nums()), seconds(j.at("seconds").nums()),
          contacts_differ(j.at("contacts_differing").nums()), wall_steps(j.at("wall_steps").nums()) {}
};

}  // namespace

StudyResult timestep_analysis(const Json& in, const StudyContext& ctx) {
    StudyResult r;
    const bool q = ctx.quick();
    const Material mat = material_from_json(in.at("material"));
    const double edge = in.at("edge").num(), dt0 = in.at("dt0").num(), t_h = in.at("horizon_s").num();
    const auto n_free = static_cast<std::size_t>(in.at("free_grains").num());
    const auto per_cycle = static_cast<std::int64_t>(in.at("per_cycle").num());
    const auto every = static_cast<std::int64_t>(in.at("every").num());
    const auto horizon = static_cast<std::int64_t>(in.at("horizon").num());
    const int kmax = static_cast<int>(in.at("kmax").num()), kref = static_cast<int>(in.at("kref").num());
    const double wall_atol_s = in.at("wall_atol_s").num(), rtol_default = in.at("wall_rtol_default").num();
    const double overlap_scale = in.at("overlap_scale").num(), s_floor = in.at("s_floor").num();
    const auto ref_contacts = static_cast<std::size_t>(in.at("reference_contacts").num());
    const auto wall_advances = static_cast<long>(in.at("wall_advances").num());
    const DtSeries mod(in.at("modified")), pla(in.at("plain")), dfl(in.at("default_rtol"));
    const double eps = in.at("perturbation").num(), lam = in.at("lyapunov_rate").num();
    const std::vector<double> growth = in.at("perturbed_growth").nums();
    const double cpu = in.at("cpu_seconds").num();

    const double p_max = loglog_slope(mod.dt, mod.max), p_rms = loglog_slope(mod.dt, mod.rms);
    const double p_s = slope_above(mod.dt, mod.s, s_floor), p_res = loglog_slope(mod.dt, mod.residual);
    const double x_max = loglog_slope(pla.dt, pla.max), x_rms = loglog_slope(pla.dt, pla.rms);
    const double x_s = slope_above(pla.dt, pla.s, s_floor), x_res = loglog_slope(pla.dt, pla.residual);

    // The order against the horizon, and the coarsest run's error along the run.
    const Json& along = in.at("along");
    const std::vector<double> t_ms = along.at("t_ms").nums(), c0 = along.at("contacts_differing_k0").nums();
    std::vector<std::vector<double>> err_t, err_s, err_res;  // [k][sample]
    for (int k = 0; k <= kmax; ++k) {
        const auto i = static_cast<std::size_t>(k);
        err_t.push_back(along.at("max")[i].nums());
        err_s.push_back(along.at("s")[i].nums());
        err_res.push_back(along.at("residual")[i].nums());
    }
    std::vector<double> o_max, o_s, o_res;
    for (std::size_t j = 0; j < t_ms.size(); ++j) {
        std::vector<double> mx, ss, rs;
        for (int k = 0; k <= kmax; ++k) {
            const auto i = static_cast<std::size_t>(k);
            mx.push_back(err_t[i][j]);
            ss.push_back(err_s[i][j]);
            rs.push_back(err_res[i][j]);
        }
        o_max.push_back(loglog_slope(mod.dt, mx));
        o_s.push_back(slope_above(mod.dt, ss, s_floor));
        o_res.push_back(loglog_slope(mod.dt, rs));
    }
    double t_order = 0.0;  // ms: the last sample before the positions' order leaves 2 +- 0.3 for good
    for (std::size_t j = o_max.size(); j-- > 0;)
        if (t_order == 0.0 && std::abs(o_max[j] - 2.0) <= 0.3) t_order = t_ms[j];
    if (t_order == t_ms.back()) t_order = 0.0;
    double t_div = 0.0;  // ms: the first sample where the coarsest run's error passes the overlap scale
    for (std::size_t j = 0; j < err_t[0].size(); ++j)
        if (t_div == 0.0 && err_t[0][j] > overlap_scale) t_div = t_ms[j];

    // The CVODE wall's tolerance sweep at dt0.
    const Json& ws = in.at("wall_sweep");
    const std::vector<double> rtols = ws.at("rtol").nums(), w_s = ws.at("s").nums(), w_x = ws.at("max").nums();
    const std::vector<double> w_sec = ws.at("seconds").nums(), w_steps = ws.at("steps").nums(), w_rhs = ws.at("rhs").nums();
    const std::vector<double> w_jac = ws.at("jacobians").nums();
    std::vector<std::vector<std::string>> w_rows;
    for (std::size_t i = 0; i < rtols.size(); ++i)
        w_rows.push_back({fmt::format("{:.0e}", rtols[i]), g3(w_s[i]), g3(w_x[i]), fmt::format("{:.0f}", w_steps[i]),
                          fmt::format("{:.0f}", w_rhs[i]), fmt::format("{:.0f}", w_jac[i]), fmt::format("{:.4f}", w_sec[i])});
    // The implicit whole-system integrator's tolerance sweep.
    const Json& im = in.at("implicit");
    const std::vector<double> imp_rtols = im.at("rtol").nums(), i_max = im.at("max").nums(), i_rms = im.at("rms").nums();
    const std::vector<double> i_s = im.at("s").nums(), i_res = im.at("residual").nums(), i_sec = im.at("seconds").nums();
    const std::vector<double> i_steps = im.at("steps").nums(), i_rhs = im.at("rhs").nums(), i_jac = im.at("jacobians").nums();
    const std::vector<double> i_fact = im.at("factorizations").nums(), i_etf = im.at("error_test_failures").nums();
    std::vector<std::vector<std::string>> i_rows;
    for (std::size_t i = 0; i < imp_rtols.size(); ++i)
        i_rows.push_back({fmt::format("{:.0e}", imp_rtols[i]), g3(i_max[i]), g3(i_rms[i]), g3(i_s[i]), g3(i_res[i]),
                          fmt::format("{:.0f}", i_steps[i]), fmt::format("{:.0f}", i_rhs[i]), fmt::format("{:.0f}", i_jac[i]),
                          fmt::format("{:.0f}", i_fact[i]), fmt::format("{:.0f}", i_etf[i]), fmt::format("{:.3f}", i_sec[i])});
    // time.dt = "auto": the network the chooser read, and each target's run.
    NetworkFrequency net;
    net.omega_max = in.at("network").at("omega_max").num();
    net.omega_0 = in.at("network").at("omega_0").num();
    net.mean_overlap = in.at("network").at("mean_overlap").num();
    net.contacts = static_cast<std::size_t>(in.at("network").at("contacts").num());
    net.iterations = static_cast<int>(in.at("network").at("iterations").num());
    const double measured_c = mod.rms[0] / predicted_error(net, dt0, t_h) * auto_dt_error_constant();
    std::vector<std::vector<std::string>> a_rows;
    double auto_worst = 0.0;  // the largest |log2(error / target)|
    for (std::size_t i = 0; i < in.at("auto_dt").size(); ++i) {
        const Json& a = in.at("auto_dt")[i];
        const double target = a.at("target").num(), err = a.at("error").num();
        auto_worst = std::max(auto_worst, std::abs(std::log2(err / target)));
        a_rows.push_back({g3(target), g3(a.at("dt").num()), fmt::format("{:.0f}", a.at("steps").num()),
                          g3(a.at("predicted").num()), g3(err), fmt::format("{:.2f}", err / target),
                          fmt::format("{:.3f}", a.at("omega_dt").num()), a.at("stability_limited").flag() ? "stability" : "error"});
    }

    // s error at the config's default rtol (from the sweep).
    double s_default = std::nan("");
    for (std::size_t i = 0; i < rtols.size(); ++i)
        if (std::abs(rtols[i] / rtol_default - 1.0) < 1e-9) s_default = w_s[i];

    // The report.
    std::vector<std::vector<std::string>> rows;
    for (int k = 0; k <= kmax; ++k) {
        const auto i = static_cast<std::size_t>(k);
        rows.push_back({fmt::format("{}", k), fmt::format("{:.4g}", mod.dt[i]), g3(mod.max[i]), g3(mod.rms[i]), g3(mod.s[i]),
                        g3(mod.residual[i]), fmt::format("{:.0f}", mod.contacts_differ[i]), g3(pla.max[i]), g3(pla.rms[i]),
                        g3(pla.s[i]), g3(pla.residual[i]), fmt::format("{:.4f} / {:.4f}", mod.seconds[i], pla.seconds[i])});
    }
    r.markdown = fmt::format(
        "A cell of L = {} d ({} free grains, seed 1, A = 0.1, omega = 10 pi rad/s, the paper's material, P and "
        "dt0 = {:.4g} s = 1/{} cycle) is compressed once and sheared from that state at t = 0 (load held at P L^2, "
        "the overdamped bottom wall integrated by CVODE at rtol 1e-12, atol_s {:.0e} m, so the wall's tolerance error "
        "stays below the splitting error of the smallest dt), at dt = dt0 2^-k, k = 0..{}. The reference is the modified scheme at "
        "k = {} (the smallest dt, not a Richardson estimate); its own error is about the k = {} error / 16 = {:.2g} d. "
        "Errors are taken at the horizon t_h = {:.3g} ms = 1/60 cycle ({} steps of dt0, {:.1f} binary collision "
        "times t_c = pi/sqrt(2k/m)): positions of the free grains by id (max and rms, in d), the wall coordinate s "
        "(m: the maximum of |s - s_ref| over [0, t_h] at every multiple of dt0, since one scalar error can pass "
        "through zero at one instant), and the ledger residual |(E - E0) - (W_walls - D_drag)| (J; exact: 0). Seconds are wall-clock "
        "time of the stepping to t_h (std::chrono, one core, the least of 3 fresh runs).\n\n{}\n",
        edge, n_free, dt0, per_cycle, wall_atol_s, kmax, kref, kmax, mod.max.back() / 16.0, 1e3 * t_h,
        every * horizon, t_h / (std::numbers::pi / std::sqrt(2.0 * mat.stiffness / mat.mass)),
        md_table({"k", "dt (s)", "modified: max dx (d)", "rms dx (d)", "max ds (m)", "|residual| (J)", "contacts differing",
                  "plain VV: max dx (d)", "rms dx (d)", "max ds (m)", "|residual| (J)", "seconds mod / plain"},
                 rows));
    r.markdown += fmt::format(
        "\nObserved orders (least-squares slope over k = 0..{}; for s over the errors above 10 atol_s = {:.0e} m, "
        "{} of {} points for the modified scheme, {} for the plain one):\n\n{}\n"
        "Pairwise ratios e(dt)/e(dt/2), modified scheme: positions (max) {}; s {}; residual {}. "
        "Plain velocity-Verlet: positions (max) {}; s {}; residual {}. A ratio far from 4 (or 2) marks an error "
        "that changes sign between dt and dt/2, so that one of the two is a cancellation.\n\n",
        kmax, s_floor, count_above(mod.s, s_floor), mod.s.size(), count_above(pla.s, s_floor),
        md_table({"quantity", "modified velocity-Verlet (trapezoidal drag)", "plain velocity-Verlet (explicit half-step drag)"},
                 {{"positions, max over grains", g3(p_max), g3(x_max)},
                  {"positions, rms over grains", g3(p_rms), g3(x_rms)},
                  {"wall coordinate s", g3(p_s), g3(x_s)},
                  {"ledger residual", g3(p_res), g3(x_res)}}),
        pairwise_ratios(mod.max), pairwise_ratios(mod.s), pairwise_ratios(mod.residual), pairwise_ratios(pla.max), pairwise_ratios(pla.s), pairwise_ratios(pla.residual));
    r.markdown += fmt::format(
        "The plain scheme lags the drag by half a step, an error b/m dt/2 per unit time (b/m = {:.3g} 1/s) that is "
        "first order; at the largest dt the second-order contact error still dominates its positions, so their slope "
        "lies between 1 and 2 ({:.3g}), while s and the ledger, which see the drag of every grain, have orders {:.3g} "
        "and {:.3g}.\n\n",
        mat.drag / mat.mass, x_max, x_s, x_res);
    r.markdown += fmt::format(
        "**Why a short horizon.** The sheared packing is chaotic. The k = 2 run repeated from positions moved by "
        "{:.0e} d diverges with a rate of {:.3g} 1/s (least squares of ln max|dx| against t while it is below "
        "P d / k / 100), an e-folding time of {:.3g} ms. The coarsest run's position error passes the overlap scale "
        "P d / k = {:.3g} d at t = {} ms; from there the runs go through different rearrangements (the contact sets "
        "of the k = 0 run and the reference differ in {:.0f} pairs at t_h, {:.0f} at 1/8 cycle, of {} contacts), and the "
        "error saturates at the grain scale whatever dt is. The observed order of the positions against the horizon "
        "(figure) is within 2 +- 0.3 for the last time at t = {} ms and is {:.2g} at 1/8 cycle ({:.3g} ms): that fall is the "
        "divergence of chaotic trajectories (the finer runs reach the saturation later, which flattens the slope), "
        "not a loss of order of the scheme. Contact switching inside the horizon (the linear "
        "spring's force is continuous with a kink at contact) adds an O(dt^2) local velocity error per opening or "
        "closing, and a bounded number of them in a fixed horizon keep the global order 2, which is what the "
        "measurement at t_h shows. The ledger residual, a sum over all grains, has order {:.2g} at 1/8 cycle, and s "
        "{:.2g}.\n\n",
        eps, lam, 1e3 / lam, overlap_scale, t_div > 0.0 ? fmt::format("{:.3g}", t_div) : "(never)",
        mod.contacts_differ[0], c0.back(), ref_contacts, t_order > 0.0 ? fmt::format("{:.3g}", t_order) : "the end",
        o_max.back(), t_ms.back(), o_res.back(), o_s.back());
    double time_ratio_lo = 1e300, time_ratio_hi = 0.0;  // plain / modified seconds
    for (std::size_t i = 0; i < mod.seconds.size(); ++i) {
        time_ratio_lo = std::min(time_ratio_lo, pla.seconds[i] / mod.seconds[i]);
        time_ratio_hi = std::max(time_ratio_hi, pla.seconds[i] / mod.seconds[i]);
    }
    r.markdown += fmt::format(
        "**CVODE tolerance sweep** of the wall law at dt0, against rtol 1e-12 at dt0 (the same grain step, so only "
        "the wall's tolerance error remains), at t_h; CVODE's counters over the {} advances (one per grain step):\n\n{}\n"
        "For scale: the dt0 discretisation error of s is {:.3g} m (table above); the config's default rtol is {:.0e}. "
        "At the default rtol the wall's tolerance error of s is {:.2g} of the dt0 discretisation error. "
        "The wall's internal steps at rtol 1e-12 are {} at k = 0 and {} at k = {} (with {} times the advances): CVODE "
        "resolves the wall's own relaxation (rate k N_c / b_w), so its work grows far less than the number of grain "
        "steps. At rtol 1e-12 the wall takes {:.0f}% of the stepping time at dt0 (the time at rtol 1e-3 is the grains' "
        "share), so the dt sweeps' timings, all at rtol 1e-12, include that cost. At k = {} the plain scheme's position error is {:.3g} times the "
        "modified one's, in {:.2g} times its time; the two schemes evaluate the same forces per step, so that ratio "
        "is the noise of a shared machine ({:.2f} to {:.2f} over k = 0..{}).\n\n",
        wall_advances, md_table({"rtol", "max ds (m)", "max dx (d)", "CVODE steps", "rhs evaluations", "Jacobians", "seconds"}, w_rows),
        mod.s[0], rtol_default, s_default / mod.s[0], mod.wall_steps.front(), mod.wall_steps.back(), kmax,
        std::ldexp(1.0, kmax), 100.0 * (1.0 - w_sec.front() / mod.seconds[0]), kmax, pla.max.back() / mod.max.back(),
        pla.seconds.back() / mod.seconds.back(), time_ratio_lo, time_ratio_hi, kmax);
    std::vector<std::vector<std::string>> d_rows;
    for (std::size_t i = 0; i < dfl.dt.size(); ++i)
        d_rows.push_back({fmt::format("{}", i), g3(dfl.max[i]), g3(dfl.s[i]), fmt::format("{:.4f}", dfl.seconds[i]),
                          fmt::format("{:.4f}", mod.seconds[i])});
    // Where the default tolerance shows: the first k at which an error exceeds twice the rtol 1e-12 one.
    double x_ratio_hi = 0.0;
    int s_floor_k = -1;
    for (std::size_t i = 0; i < dfl.dt.size(); ++i) {
        x_ratio_hi = std::max(x_ratio_hi, dfl.max[i] / mod.max[i]);
        if (s_floor_k < 0 && dfl.s[i] > 2.0 * mod.s[i]) s_floor_k = static_cast<int>(i);
    }
    r.markdown += fmt::format(
        "The modified scheme at the default rtol {:.0e}, as a user runs it (work-precision panels). At k = 0 it "
        "takes {:.2g} of the time at rtol 1e-12; at k = {} its position error is {:.3g} times and its error of s "
        "{:.3g} times the ones at rtol 1e-12. So the default tolerance sets no visible floor on the positions in "
        "this range (at most {:.3g} times the rtol 1e-12 error at any k), and {}. "
        "Timings are the least of 3 runs on a shared machine.\n\n{}\n",
        rtol_default, dfl.seconds[0] / mod.seconds[0], kmax, dfl.max.back() / mod.max.back(), dfl.s.back() / mod.s.back(),
        x_ratio_hi,
        s_floor_k < 0 ? std::string("none on s either (within a factor 2 at every k)")
                      : fmt::format("it does set one on s from k = {} on (more than twice the rtol 1e-12 error "
                                    "there; {:.2g} m at k = {}), {:.2g} times the dt0 error of s",
                                    s_floor_k, dfl.s.back(), kmax, dfl.s.back() / mod.s[0]),
        md_table({"k", "max dx (d)", "max ds (m)", "seconds", "seconds at rtol 1e-12"}, d_rows));
    // How the tightest implicit run compares with the reference's own error.
    const double ref_err = mod.max.back() / 16.0;
    std::size_t best = 0;
    for (std::size_t i = 0; i < i_max.size(); ++i)
        if (i_max[i] < i_max[best]) best = i;
    const double p_imp = loglog_slope(imp_rtols, i_max);
    r.markdown += fmt::format(
        "**The implicit whole-system integrator** (integrator.method = \"cvode-bdf\": CVODE BDF with Newton and the "
        "sparse KLU Jacobian; the grains and the bottom wall's s are one ODE system, so there is no splitting between "
        "them), sampled at every dt0 (the engine's dt is only its output interval), from the same compressed state, "
        "against the same velocity-Verlet reference, atol = rtol / 100 d. Counters are CVODE's over the horizon; "
        "seconds of that one run:\n\n{}\n"
        "The position error falls with the tolerance as rtol^{:.2g} (least squares over the sweep); the "
        "smallest, {:.3g} d at rtol {:.0e}, is {:.2g} times the reference's own error estimate ({:.2g} d) and "
        "{:.2g} times that plus the implicit run's tolerance scale rtol L ({:.2g} d), the ratio the criterion "
        "below bounds: the two integrators, built independently, agree to within their error estimates combined. "
        "At equal position error "
        "the implicit integrator costs more than velocity-Verlet at this stiffness (work-precision panels): a "
        "contact is about 180 times underdamped, so BDF has to resolve the ringing with steps shorter than a "
        "collision, and each step costs Newton iterations with a sparse factorization (notes/performance.md). It is "
        "the reference and the solver for stiff and overdamped cases, not the production integrator at the paper's "
        "k.\n",
        md_table({"rtol", "max dx (d)", "rms dx (d)", "max ds (m)", "|residual| (J)", "CVODE steps", "rhs evaluations",
                  "Jacobians", "factorizations", "error-test failures", "seconds"},
                 i_rows),
        p_imp, i_max[best], imp_rtols[best], i_max[best] / ref_err, ref_err,
        i_max[best] / (ref_err + imp_rtols[best] * edge), imp_rtols[best] * edge);

    r.markdown += fmt::format(
        "\n**time.dt = \"auto\"** (core/auto_dt.hpp). The chooser reads this cell's contact network at t = 0: "
        "omega_max = {:.4g} 1/s (power iteration, {} iterations; omega_0 = sqrt(2k/m) = {:.4g} 1/s), {} contacts "
        "with a free grain, mean overlap {:.3g} d. Its model of the rms position error of the free grains at t_h is "
        "C delta_mean (omega_max dt)^2 (omega_max t_h) with C = {:.4g}; at dt0 this cell gives C = {:.4g} (the "
        "modified scheme's rms error {:.3g} d). For each target, the chosen dt (rounded down to a whole number of "
        "steps to t_h) is run and measured against the reference:\n\n{}\n",
        net.omega_max, net.iterations, net.omega_0, net.contacts, net.mean_overlap, auto_dt_error_constant(),
        measured_c, mod.rms[0],
        md_table({"target (d, rms)", "chosen dt (s)", "steps to t_h", "predicted (d)", "measured (d)", "measured / target",
                  "omega_max dt", "limited by"},
                 a_rows));

    const std::string why = "velocity-Verlet is second order for forces that are Lipschitz in x (the linear spring "
                            "with its kink at contact is); the trapezoidal drag is second order; the wall splitting "
                            "(linear interpolation of the grains over a step) is second order. 0.3 allows the "
                            "curvature of a fit whose largest dt is near the edge of the asymptotic range";
    r.check("order_positions_max", "observed order, positions (max over grains), modified velocity-Verlet, at t_h", p_max, 1.7, 2.3, "2 +- 0.3", why);
    r.check("order_positions_rms", "observed order, positions (rms over grains), modified velocity-Verlet, at t_h", p_rms, 1.7, 2.3, "2 +- 0.3", why);
    r.check("order_wall", "observed order, wall coordinate s, modified velocity-Verlet, at t_h", p_s, 1.7, 2.3, "2 +- 0.3", why);
    r.check("order_ledger", "observed order, ledger residual, modified velocity-Verlet, at t_h", p_res, 1.7, 2.3, "2 +- 0.3",
            "the ledger's path integrals are trapezoidal and the integrator's energy error is O(dt^2)");
    r.check("wall_tolerance", "wall tolerance error of s at the default rtol / dt0 discretisation error of s", s_default / mod.s[0], 0.0, 1.0,
            "< 1", "the default CVODE tolerance must not be what limits the accuracy at the paper's dt");
    r.check("implicit_tightest", "implicit (cvode-bdf) at its tightest rtol: max position error against the Verlet reference, over the "
            "reference's own error estimate plus the implicit run's tolerance scale",
            i_max[best] / (ref_err + imp_rtols[best] * edge), 0.0, 10.0, "< 10",
            fmt::format("independent integrators of one ODE system agree to within their error estimates: the "
                        "reference's (the k = kmax error / 16, order 2) and CVODE's (rtol |x|, |x| ~ L = edge d, in "
                        "d, a local error per step); 10 allows the growth of local errors over the horizon, e^(lambda "
                        "t_h) = {:.2g} at the measured divergence rate lambda", std::exp(lam * t_h)));
    r.check("auto_dt_meets_target", "time.dt = \"auto\": the largest |log2(measured error / target)| over the "
            "targets 1e-4, 1e-5, 1e-6 d at t_h",
            auto_worst, 0.0, 1.0, "<= 1",
            "the chosen dt meets its error target within a factor of two either way (issue 21); the model's C is "
            "this study's full-mode measurement, so the quick mode's smaller cell and other packing test how it "
            "carries over");
    if (q)
        r.check("cpu_time", "quick-mode CPU time of this study (s)", cpu, 0.0, 120.0, "< 120",
                "the whole quick harness must run in under 5 minutes on one core; CPU time, so that a loaded "
                "machine does not fail it");

    // Plots.
    auto both = [&](const std::vector<double>& a, const std::vector<double>& b, const std::string& la, const std::string& lb) {
        return std::vector<validation::Series>{{la, mod.dt, a, "o-"}, {lb, pla.dt, b, "s--"}};
    };
    std::vector<double> dt2;
    for (const double h : mod.dt) dt2.push_back(mod.max[0] * (h / mod.dt[0]) * (h / mod.dt[0]));
    auto pos = both(mod.max, pla.max, "modified VV, max", "plain VV, max");
    pos.push_back({"modified VV, rms", mod.dt, mod.rms, "o:"});
    pos.push_back({"plain VV, rms", pla.dt, pla.rms, "s:"});
    pos.push_back({"dt^2", mod.dt, dt2, "k-"});
    r.plots.push_back({"timestep_positions.png", fmt::format("Free grains' position error at t = {:.3g} ms", 1e3 * t_h),
                       "dt (s)", "position error (d)", true, true, pos});
    r.plots.push_back({"timestep_wall.png", fmt::format("Wall coordinate error at t = {:.3g} ms", 1e3 * t_h), "dt (s)",
                       "|s - s_ref| (m)", true, true, both(mod.s, pla.s, "modified VV", "plain VV")});
    r.plots.push_back({"timestep_ledger.png", fmt::format("Energy ledger residual at t = {:.3g} ms", 1e3 * t_h), "dt (s)",
                       "|residual| (J)", true, true, both(mod.residual, pla.residual, "modified VV", "plain VV")});
    r.plots.push_back({"timestep_horizon.png", "Observed order (modified VV) against the horizon", "t (ms)",
                       "observed order", false, false,
                       {{"positions, max", t_ms, o_max, "o-"}, {"wall s", t_ms, o_s, "s-"}, {"ledger residual", t_ms, o_res, "^-"}}});
    std::vector<validation::Series> div;
    for (int k = 0; k <= kmax; ++k)
        div.push_back({fmt::format("dt = {:.3g} s", mod.dt[static_cast<std::size_t>(k)]), t_ms,
                       err_t[static_cast<std::size_t>(k)], "-"});
    div.push_back({fmt::format("dt = {:.3g} s, from a {:.0e} d perturbation", mod.dt[2], eps), t_ms, growth, "k--"});
    div.push_back({"overlap scale P d / k", {t_ms.front(), t_ms.back()}, {overlap_scale, overlap_scale}, "r:"});
    r.plots.push_back({"timestep_divergence.png", "Max position error against the reference along the run", "t (ms)",
                       "max |dx| (d)", false, true, div});
    r.plots.push_back({"timestep_work_precision.png", fmt::format("Work-precision: positions at t = {:.3g} ms", 1e3 * t_h),
                       "wall-clock seconds", "max position error (d)", true, true,
                       {{"modified VV (dt sweep, rtol 1e-12)", mod.seconds, mod.max, "o-"},
                        {"plain VV (dt sweep, rtol 1e-12)", pla.seconds, pla.max, "s--"},
                        {fmt::format("modified VV (dt sweep, default rtol {:.0e})", rtol_default), dfl.seconds, dfl.max, "d-."},
                        {"cvode-bdf whole system (rtol sweep)", i_sec, i_max, "^-"}}});
    r.plots.push_back({"timestep_work_precision_wall.png", fmt::format("Work-precision: wall s at t = {:.3g} ms", 1e3 * t_h),
                       "wall-clock seconds", "|s - s_ref| (m)", true, true,
                       {{"modified VV (dt sweep, rtol 1e-12)", mod.seconds, mod.s, "o-"},
                        {"plain VV (dt sweep, rtol 1e-12)", pla.seconds, pla.s, "s--"},
                        {fmt::format("modified VV (dt sweep, default rtol {:.0e})", rtol_default), dfl.seconds, dfl.s, "d-."},
                        {"CVODE rtol 1e-3..1e-10 at dt0 (vs rtol 1e-12)", w_sec, w_s, "^-"},
                        {"cvode-bdf whole system (rtol sweep)", i_sec, i_s, "v-"}}});
    r.plots.push_back({"timestep_cvode.png", "CVODE wall at dt0: error of s against its work (rtol 1e-3 left ... 1e-10 right)",
                       "right-hand-side evaluations to t_h", "|s - s_ref| (m)", true, true, {{"", w_rhs, w_s, "o-"}}});

    Json j = Json::object();
    j.set("edge_d", edge).set("free_grains", static_cast<std::int64_t>(n_free)).set("dt0", dt0);
    j.set("horizon_s", t_h).set("kmax", kmax).set("kref", kref);
    j.set("dt", mod.dt).set("modified_max", mod.max).set("modified_rms", mod.rms).set("modified_s", mod.s);
    j.set("modified_residual", mod.residual).set("modified_seconds", mod.seconds).set("contacts_differing", mod.contacts_differ);
    j.set("plain_max", pla.max).set("plain_rms", pla.rms).set("plain_s", pla.s).set("plain_residual", pla.residual);
    j.set("plain_seconds", pla.seconds);
    j.set("default_rtol_max", dfl.max).set("default_rtol_s", dfl.s).set("default_rtol_seconds", dfl.seconds);
    j.set("order_modified", Json::object().set("max", p_max).set("rms", p_rms).set("s", p_s).set("residual", p_res));
    j.set("order_plain", Json::object().set("max", x_max).set("rms", x_rms).set("s", x_s).set("residual", x_res));
    j.set("horizon_ms", t_ms).set("order_max_vs_horizon", o_max).set("order_s_vs_horizon", o_s).set("order_residual_vs_horizon", o_res);
    j.set("lyapunov_rate", lam).set("divergence_ms", t_div);
    j.set("cvode_rtol", rtols).set("cvode_s_error", w_s).set("cvode_max_error", w_x).set("cvode_seconds", w_sec);
    j.set("cvode_steps", w_steps).set("cvode_rhs", w_rhs);
    j.set("implicit_rtol", imp_rtols).set("implicit_max", i_max).set("implicit_rms", i_rms).set("implicit_s", i_s);
    j.set("implicit_residual", i_res).set("implicit_seconds", i_sec).set("implicit_steps", i_steps);
    j.set("implicit_rhs", i_rhs).set("implicit_factorizations", i_fact).set("implicit_order_in_rtol", p_imp);
    j.set("auto_dt", in.at("auto_dt")).set("auto_dt_measured_c", measured_c);
    j.set("network_omega_max", net.omega_max).set("network_mean_overlap", net.mean_overlap);
    r.json = std::move(j);
    return r;
}

}  // namespace shearcell::validation
