// io/contacts_io.hpp
#include "shearcell/io/contacts_io.hpp"

#include "shearcell/core/contact_model.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace shearcell {

void write_contacts(const h5::Group& frame, const Engine& engine) {
    const Grains& g = engine.grains();
    const VerletList& nl = engine.neighbors();
    const ContactModel model = make_contact_model(engine.scene().material);
    const double d = diameter(model);
    struct Contact {
        std::int64_t a, b;
        double overlap, force;
        Eigen::Vector3d branch;
    };
    std::vector<Contact> found;
    with_law(model, [&](const auto& law) {
        for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
            for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
                const std::uint32_t j = nl.neighbors()[static_cast<std::size_t>(k)];
                Eigen::Vector3d r = engine.box().min_image(
                    Eigen::Vector3d(g.x.col(static_cast<Eigen::Index>(i)) - g.x.col(static_cast<Eigen::Index>(j))));
                const double r2 = r.squaredNorm();
                if (!(r2 < d * d)) continue;
                const auto f = law(r2);
                std::int64_t a = g.id[i], b = g.id[j];
                if (a > b) {
                    std::swap(a, b);
                    r = -r;
                }
                found.push_back({a, b, f.overlap, f.f_over_r * std::sqrt(r2), r});
            }
    });
    std::sort(found.begin(), found.end(), [](const Contact& p, const Contact& q) { return p.a != q.a ? p.a < q.a : p.b < q.b; });
    const std::size_t m = found.size();
    std::vector<std::int64_t> id_i(m), id_j(m);
    std::vector<double> overlap(m), force(m), branch(3 * m);
    for (std::size_t c = 0; c < m; ++c) {
        id_i[c] = found[c].a;
        id_j[c] = found[c].b;
        overlap[c] = found[c].overlap;
        force[c] = found[c].force;
        for (int a = 0; a < 3; ++a) branch[3 * c + static_cast<std::size_t>(a)] = found[c].branch[a];
    }
    const h5::Group out = frame.create_group("contacts");
    out.write("id_i", id_i, m, 1);
    out.write("id_j", id_j, m, 1);
    out.write("overlap", overlap, m, 1);
    out.write("normal_force", force, m, 1);
    out.set_attr_of("normal_force", "unit", "N");
    out.write("branch", branch, m, 3);
    out.set_attr_of("branch", "unit", "m");
}

}  // namespace shearcell
