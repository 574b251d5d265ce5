#include "shearcell/cell/geometry.hpp"

#include "shearcell/core/error.hpp"

#include <cmath>
#include <string>

namespace shearcell {

CellGeometry CellGeometry::make(double edge, double diameter) {
    return make(edge, diameter, diameter);
}

CellGeometry CellGeometry::make(double edge, double diameter, double thickness, double corner) {
    const CellGeometry g{edge, diameter, thickness, corner};
    const auto bad = [](const std::string& what) {
        throw InputError("cell geometry: " + what);
    };
    if (!(std::isfinite(diameter) && diameter > 0.0))
        bad("grain diameter d = " + std::to_string(diameter) + " m must be positive");
    if (!(std::isfinite(thickness) && thickness > 0.0))
        bad("wall thickness t = " + std::to_string(thickness) + " m must be positive");
    if (!(std::isfinite(edge) && edge > 0.0))
        bad("cell edge L = " + std::to_string(edge) + " m must be positive");
    if (!(std::isfinite(corner) && corner >= 0.0))
        bad("corner blocks' height c = " + std::to_string(corner) + " m must be >= 0");
    if (g.lx() - 2.0 * thickness < diameter || g.ly() - 2.0 * thickness < diameter)
        bad("walls of thickness t = " + std::to_string(thickness) + " m leave no interior in a cell of L = " +
            std::to_string(edge) + " m (need Lx - 2t >= d and Ly - 2t >= d)");
    if (corner > 0.0 && g.ly() - 2.0 * (thickness + corner) < diameter)
        bad("corner blocks of c = " + std::to_string(corner) + " m leave no sidewall between them in a cell of L = " +
            std::to_string(edge) + " m (need Ly - 2(t + c) >= d)");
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
