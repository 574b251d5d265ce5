#include "shearcell/cell/roughness.hpp"

#include <algorithm>
#include <cmath>

namespace shearcell {

namespace {

// Distances (m) to a spread in d, with a histogram over [0, t).
DistanceSpread spread(std::vector<double> h, double d, double t) {
    DistanceSpread s;
    s.count = h.size();
    s.histogram.assign(WallRoughness::bins, 0);
    if (h.empty()) return s;
    double sum = 0.0;
    for (double& v : h) {
        v /= d;
        sum += v;
        const auto bin = static_cast<std::size_t>(std::floor(v / (t / d) * static_cast<double>(WallRoughness::bins)));
        ++s.histogram[std::min(bin, WallRoughness::bins - 1)];
    }
    s.mean = sum / static_cast<double>(h.size());
    double ss = 0.0;
    for (const double v : h) ss += (v - s.mean) * (v - s.mean);
    s.sd = h.size() > 1 ? std::sqrt(ss / static_cast<double>(h.size() - 1)) : 0.0;
    std::sort(h.begin(), h.end());
    const std::size_t n = h.size();
    s.median = n % 2 ? h[n / 2] : 0.5 * (h[n / 2 - 1] + h[n / 2]);
    const auto near = std::count_if(h.begin(), h.end(), [&](double v) { return std::abs(v - s.median) <= 0.02; });
    s.near_median = static_cast<double>(near) / static_cast<double>(n);
    return s;
}

}  // namespace

std::size_t WallRoughness::wall_index(WallId w) {
    switch (w) {
        case WallId::left: return 0;
        case WallId::right: return 1;
        case WallId::bottom: return 2;
        case WallId::top:
        case WallId::none: break;
    }
    return 3;
}

const DistanceSpread& WallRoughness::interior(WallId w) const {
    return w == WallId::left || w == WallId::right ? interior_x : interior_y;
}

double WallRoughness::roughness(WallId w) const {
    const DistanceSpread &a = wall(w), &b = interior(w);
    if (a.count < 2 || b.count < 2 || !(b.sd > 0.0)) return 0.0;
    return a.sd / b.sd;
}

WallRoughness wall_roughness(const CellGeometry& geo, std::span<const WallId> wall, const Eigen::Matrix3Xd& x) {
    std::array<std::vector<double>, 4> h;
    std::vector<double> hx, hy;
    const double xm = 0.5 * geo.lx(), ym = 0.5 * geo.ly();
    for (std::size_t k = 0; k < wall.size(); ++k) {
        const auto i = static_cast<Eigen::Index>(k);
        const double px = x(0, i), py = x(1, i);
        switch (wall[k]) {
            case WallId::left: h[0].push_back(px); break;
            case WallId::right: h[1].push_back(geo.lx() - px); break;
            // The plates only: the corner blocks' grains (cell/geometry.hpp)
            // lie beyond t from the bottom's and the top's faces.
            case WallId::bottom:
                if (py < geo.t) h[2].push_back(py);
                break;
            case WallId::top:
                if (geo.ly() - py < geo.t) h[3].push_back(geo.ly() - py);
                break;
            case WallId::none:
                if (px >= xm && px < xm + geo.t) hx.push_back(px - xm);
                if (py >= ym && py < ym + geo.t) hy.push_back(py - ym);
                break;
        }
    }
    WallRoughness r;
    r.thickness = geo.t / geo.d;
    for (std::size_t w = 0; w < 4; ++w) r.walls[w] = spread(std::move(h[w]), geo.d, geo.t);
    r.interior_x = spread(std::move(hx), geo.d, geo.t);
    r.interior_y = spread(std::move(hy), geo.d, geo.t);
    return r;
}

}  // namespace shearcell
