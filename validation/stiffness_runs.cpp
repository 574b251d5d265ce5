// The stiffness study's runs file (stiffness_parts.hpp): its sizes and every
// run with its samples, as JSON and back. Each struct's fields are listed once,
// as a table of member pointers that both directions walk.
#include "stiffness_parts.hpp"

#include <utility>

namespace shearcell::validation {

namespace {

template <class T, class M>
using Fields = std::initializer_list<std::pair<const char*, M T::*>>;

const Fields<CellSample, double> sample_doubles{
    {"time", &CellSample::time},
    {"theta", &CellSample::theta},
    {"s", &CellSample::s},
    {"height", &CellSample::height},
    {"phi_occupied", &CellSample::phi_occupied},
    {"kinetic", &CellSample::kinetic},
    {"mean_overlap", &CellSample::mean_overlap},
    {"max_overlap", &CellSample::max_overlap},
    {"contacts", &CellSample::contacts},
    {"load_residual", &CellSample::load_residual},
    {"mean_overlap_free", &CellSample::mean_overlap_free},
    {"mean_overlap_wall", &CellSample::mean_overlap_wall},
    {"contacts_free", &CellSample::contacts_free},
    {"contacts_wall", &CellSample::contacts_wall},
    {"max_hinge_distance", &CellSample::max_hinge_distance},
};

const Fields<KRun, double> run_doubles{
    {"factor", &KRun::factor},
    {"omega", &KRun::omega},
    {"dt", &KRun::dt},
    {"steps_per_collision", &KRun::steps_per_collision},
    {"shear_mean_overlap", &KRun::shear_mean_overlap},
    {"shear_max_overlap", &KRun::shear_max_overlap},
    {"shear_kinetic", &KRun::shear_kinetic},
    {"zero_mean_overlap", &KRun::zero_mean_overlap},
    {"zero_kinetic", &KRun::zero_kinetic},
    {"seconds", &KRun::seconds},
};
const Fields<KRun, std::int64_t> run_ints{
    {"steps_per_cycle", &KRun::steps_per_cycle},
    {"settle0", &KRun::settle0},
    {"settle1", &KRun::settle1},
};
const Fields<KRun, CellSample> run_samples{
    {"rest0", &KRun::rest0},
    {"end_cycles", &KRun::end_cycles},
    {"rest_cycles", &KRun::rest_cycles},
    {"shear_max", &KRun::shear_max},
};
const Fields<KRun, CellSample[2]> run_sample_pairs{
    {"arrive", &KRun::arrive},
    {"quenched", &KRun::quenched},
};
const Fields<KRun, double[2]> run_double_pairs{
    {"turn_mean_overlap", &KRun::turn_mean_overlap},
    {"turn_kinetic", &KRun::turn_kinetic},
};
const Fields<KRun, VoronoiPhi> run_phis{
    {"phi0", &KRun::phi0},
    {"phi_end", &KRun::phi_end},
    {"phi_rest", &KRun::phi_rest},
};

Json sample_json(const CellSample& c) {
    Json j = Json::object();
    for (const auto& [name, m] : sample_doubles) j.set(name, c.*m);
    j.set("stress", std::vector<double>(c.stress.begin(), c.stress.end()));
    j.set("max_partner", static_cast<int>(c.max_partner));
    return j;
}

CellSample sample_from_json(const Json& j) {
    CellSample c;
    for (const auto& [name, m] : sample_doubles) c.*m = j.at(name).num();
    const std::vector<double> stress = j.at("stress").nums();
    for (std::size_t a = 0; a < 3; ++a) c.stress[a] = stress.at(a);
    c.max_partner = static_cast<Role>(static_cast<int>(j.at("max_partner").num()));
    return c;
}

}  // namespace

Json sizes_json(const StiffnessSizes& sz) {
    std::vector<double> seeds;
    for (const std::uint64_t s : sz.seeds) seeds.push_back(static_cast<double>(s));
    Json j = Json::object();
    j.set("edge", sz.edge).set("amplitude", sz.amplitude).set("omega", sz.omega);
    j.set("base_steps", sz.base_steps).set("cycles", sz.cycles).set("factors", sz.factors).set("seeds", seeds);
    j.set("omega_k", sz.omega_k).set("omega_factors", sz.omega_factors);
    j.set("omega_seeds", static_cast<std::int64_t>(sz.omega_seeds));
    return j;
}

StiffnessSizes sizes_from_json(const Json& j) {
    StiffnessSizes sz;
    sz.edge = j.at("edge").num();
    sz.amplitude = j.at("amplitude").num();
    sz.omega = j.at("omega").num();
    sz.base_steps = static_cast<std::int64_t>(j.at("base_steps").num());
    sz.cycles = static_cast<int>(j.at("cycles").num());
    sz.factors = j.at("factors").nums();
    sz.seeds.clear();
    for (const double s : j.at("seeds").nums()) sz.seeds.push_back(static_cast<std::uint64_t>(s));
    sz.omega_k = j.at("omega_k").nums();
    sz.omega_factors = j.at("omega_factors").nums();
    sz.omega_seeds = static_cast<std::size_t>(j.at("omega_seeds").num());
    return sz;
}

Json krun_json(const KRun& k) {
    Json j = Json::object();
    j.set("seed", static_cast<std::int64_t>(k.seed));
    for (const auto& [name, m] : run_doubles) j.set(name, k.*m);
    for (const auto& [name, m] : run_ints) j.set(name, k.*m);
    for (const auto& [name, m] : run_double_pairs) j.set(name, std::vector<double>{(k.*m)[0], (k.*m)[1]});
    j.set("quench_steps", std::vector<double>{static_cast<double>(k.quench_steps[0]), static_cast<double>(k.quench_steps[1])});
    for (const auto& [name, m] : run_samples) j.set(name, sample_json(k.*m));
    for (const auto& [name, m] : run_sample_pairs) {
        Json pair = Json::array();
        pair.push(sample_json((k.*m)[0]));
        pair.push(sample_json((k.*m)[1]));
        j.set(name, std::move(pair));
    }
    for (const auto& [name, m] : run_phis) {
        Json p = Json::object();
        p.set("phi", (k.*m).phi).set("nominal", (k.*m).nominal).set("crystalline", (k.*m).crystalline);
        j.set(name, std::move(p));
    }
    return j;
}

KRun krun_from_json(const Json& j) {
    KRun k;
    k.seed = static_cast<std::uint64_t>(j.at("seed").num());
    for (const auto& [name, m] : run_doubles) k.*m = j.at(name).num();
    for (const auto& [name, m] : run_ints) k.*m = static_cast<std::int64_t>(j.at(name).num());
    for (const auto& [name, m] : run_double_pairs) {
        const std::vector<double> v = j.at(name).nums();
        (k.*m)[0] = v.at(0);
        (k.*m)[1] = v.at(1);
    }
    const std::vector<double> q = j.at("quench_steps").nums();
    k.quench_steps[0] = static_cast<std::int64_t>(q.at(0));
    k.quench_steps[1] = static_cast<std::int64_t>(q.at(1));
    for (const auto& [name, m] : run_samples) k.*m = sample_from_json(j.at(name));
    for (const auto& [name, m] : run_sample_pairs) {
        (k.*m)[0] = sample_from_json(j.at(name)[0]);
        (k.*m)[1] = sample_from_json(j.at(name)[1]);
    }
    for (const auto& [name, m] : run_phis) {
        const Json& p = j.at(name);
        k.*m = VoronoiPhi{p.at("phi").num(), p.at("nominal").num(), p.at("crystalline").num()};
    }
    return k;
}

}  // namespace shearcell::validation
