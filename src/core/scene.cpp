#include "shearcell/core/scene.hpp"

#include "shearcell/core/error.hpp"

#include <cmath>
#include <fmt/format.h>

namespace shearcell {

void validate_scene(const Scene& scene, double list_radius, bool drive_places_driven) {
    const Grains& g = scene.grains;
    const Box& box = scene.box;
    for (int a = 0; a < 3; ++a) {
        const double len = box.length()[a];
        if (!(len > 0.0))
            throw InputError(fmt::format("scene: box length along {} is {} m; it must be > 0", "xyz"[a], len));
        if (box.periodic[static_cast<std::size_t>(a)] && len < 2.0 * list_radius)
            throw InputError(fmt::format(
                "scene: the periodic box is {:.4g} m long along {}, shorter than two neighbour-list radii "
                "({:.4g} m = 2 d (1 + skin)); use more grains or a larger box",
                len, "xyz"[a], 2.0 * list_radius));
    }
    if (g.count(Role::free) == 0) throw InputError("scene: there are no free grains to integrate");
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (!g.x.col(i).allFinite() || !g.v.col(i).allFinite())
            throw InputError(fmt::format("scene: grain {} has a non-finite position or velocity",
                                         g.id[static_cast<std::size_t>(i)]));
        if (drive_places_driven && g.role[static_cast<std::size_t>(i)] == Role::driven) continue;
        for (int a = 0; a < 3; ++a) {
            const double xa = g.x(a, i);
            if (!box.periodic[static_cast<std::size_t>(a)] && (xa < box.lo[a] || xa > box.hi[a]))
                throw InputError(fmt::format(
                    "scene: grain {} lies outside the box along the non-periodic axis {} ({} = {:.6g} m, box [{:.6g}, {:.6g}])",
                    g.id[static_cast<std::size_t>(i)], "xyz"[a], "xyz"[a], xa, box.lo[a], box.hi[a]));
        }
    }
}

}  // namespace shearcell
