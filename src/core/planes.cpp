#include "shearcell/core/planes.hpp"

#include <algorithm>

namespace shearcell {

namespace {

template <ContactLaw Law>
PlaneStats plane_forces(std::span<const Plane> planes, const Law& law, const Grains& g, Eigen::Matrix3Xd& f) {
    PlaneStats st;
    const double half_d = 0.5 * law.diameter();
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
        bool touching = false;
        for (const Plane& p : planes) {
            const double h = p.normal.dot(g.x.col(i)) - p.offset;
            if (h >= half_d) continue;
            const PlaneForce pf = law.plane(h);
            f.col(i) += pf.force * p.normal;
            st.energy += pf.energy;
            if (pf.overlap > st.max_overlap) {
                st.max_overlap = pf.overlap;
                st.max_index = i;
            }
            touching = true;
        }
        st.touching += touching ? 1 : 0;
    }
    return st;
}

}  // namespace

PlaneStats add_plane_forces(std::span<const Plane> planes, const ContactModel& model, const Grains& g,
                            Eigen::Matrix3Xd& f) {
    return with_law(model, [&](const auto& law) { return plane_forces(planes, law, g, f); });
}

}  // namespace shearcell
