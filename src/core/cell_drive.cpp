#include "shearcell/core/cell_drive.hpp"

#include "shearcell/core/error.hpp"

#include <fmt/format.h>

namespace shearcell {

CellDrive::CellDrive(const CutCell& cut, const CellKinematics& kin, const ShearDrive& shear)
    : kin_(kin), shear_(shear), wall_(cut.grains.size(), WallId::none), reference_(3, cut.grains.cols()) {
    for (std::size_t i = 0; i < cut.grains.size(); ++i) {
        const std::int64_t id = cut.grains.id[i];
        if (id < 0 || static_cast<std::size_t>(id) >= cut.grains.size())
            throw InputError(fmt::format("cell drive: grain id {} outside 0..{}", id, cut.grains.size() - 1));
        wall_[static_cast<std::size_t>(id)] = cut.wall[i];
        reference_.col(id) = cut.grains.x.col(static_cast<Eigen::Index>(i));
    }
    const double s0 = kin_.s0();
    s_of_t_ = [s0](double) { return std::pair<double, double>{s0, 0.0}; };
}

CellState CellDrive::state(double t) const {
    const auto [s, s_dot] = s_of_t_(t);
    return {shear_.theta(t), shear_.theta_dot(t), s, s_dot};
}

void CellDrive::place(double t, Grains& g) const {
    const CellState q = state(t);
    for (Eigen::Index i = 0; i < g.cols(); ++i) {
        if (g.role[static_cast<std::size_t>(i)] != Role::driven) continue;
        const auto id = g.id[static_cast<std::size_t>(i)];
        const WallId w = wall_[static_cast<std::size_t>(id)];
        g.x.col(i) = kin_.position(w, reference_.col(id), q);
        g.v.col(i) = kin_.velocity(w, reference_.col(id), q);
    }
}

}  // namespace shearcell
