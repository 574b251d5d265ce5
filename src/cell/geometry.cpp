#include "shearcell/cell/geometry.hpp"

#include "shearcell/core/error.hpp"

#include <cmath>
#include <string>

namespace shearcell {

CellGeometry CellGeometry::make(double edge, double diameter) {
    return make(edge, diameter, diameter);
}

CellGeometry CellGeometry::make(double edge, double diameter, double thickness) {
    const CellGeometry g{edge, diameter, thickness};
    const auto bad = [](const std::string& what) {
        throw InputError("cell geometry: " + what);
    };
    if (!(std::isfinite(diameter) && diameter > 0.0))
        bad("grain diameter d = " + std::to_string(diameter) + " m must be positive");
    if (!(std::isfinite(thickness) && thickness > 0.0))
        bad("wall thickness t = " + std::to_string(thickness) + " m must be positive");
    if (!(std::isfinite(edge) && edge > 0.0))
        bad("cell edge L = " + std::to_string(edge) + " m must be positive");
    if (g.lx() - 2.0 * thickness < diameter || g.ly() - 2.0 * thickness < diameter)
        bad("walls of thickness t = " + std::to_string(thickness) + " m leave no interior in a cell of L = " +
            std::to_string(edge) + " m (need Lx - 2t >= d and Ly - 2t >= d)");
    return g;
}

Box CellGeometry::box() const {
    Box b;
    b.lo = Eigen::Vector3d::Zero();
    b.hi = size();
    b.periodic = {false, false, true};
    return b;
}

}  // namespace shearcell
