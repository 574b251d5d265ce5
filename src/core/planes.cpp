#include "shearcell/core/planes.hpp"

#include <algorithm>

namespace shearcell {

PlaneStats add_plane_forces(std::span<const Plane> planes, const LinearSpring& law, const Grains& g,
                            Eigen::Matrix3Xd& f) {
    PlaneStats st;
    const double half_d = 0.5 * law.d;
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::free) continue;
        bool touching = false;
        for (const Plane& p : planes) {
            const double h = p.normal.dot(g.x.col(i)) - p.offset;
            if (h >= half_d) continue;
            const double delta = 1.0 - h / half_d;
            f.col(i) += law.k * law.d * delta * p.normal;
            st.energy += 0.5 * law.half_kd2 * delta * delta;  // (1/4) k d^2 delta^2: see planes.hpp
            if (delta > st.max_overlap) {
                st.max_overlap = delta;
                st.max_index = i;
            }
            touching = true;
        }
        st.touching += touching ? 1 : 0;
    }
    return st;
}

}  // namespace shearcell
