#pragma once
// The shear cell's wall motion as a Drive: sidewalls tilt with theta(t) = A sin(omega t),
// hinged at their top edges; the bottom wall is translated along n(theta) at a
// prescribed s (the CVODE load law replaces the prescribed s in issue 3); the top
// wall is fixed. Wall grains are found by id: reference positions (theta = 0,
// s = s0) and wall ids are stored per id from the cut.
#include "shearcell/cell/cut.hpp"
#include "shearcell/cell/kinematics.hpp"
#include "shearcell/core/drive.hpp"

#include <functional>
#include <vector>

namespace shearcell {

class CellDrive final : public Drive {
public:
    // `cut`: the cut cell (ids 0..N-1); `s_of_t`: the bottom wall's s (m) and ds/dt
    // (m/s) at time t (s); by default s stays at the cut's s0.
    CellDrive(const CutCell& cut, const CellKinematics& kin, const ShearDrive& shear);
    void set_bottom(std::function<std::pair<double, double>(double)> s_of_t) { s_of_t_ = std::move(s_of_t); }

    void place(double t, Grains& g) const override;

    [[nodiscard]] CellState state(double t) const;
    [[nodiscard]] const CellKinematics& kinematics() const { return kin_; }
    [[nodiscard]] WallId wall_of(std::int64_t id) const { return wall_[static_cast<std::size_t>(id)]; }

private:
    CellKinematics kin_;
    ShearDrive shear_;
    std::vector<WallId> wall_;        // by id
    Eigen::Matrix3Xd reference_;      // by id, m
    std::function<std::pair<double, double>(double)> s_of_t_;
};

}  // namespace shearcell
