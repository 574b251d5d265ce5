#pragma once
// The shear cell's box and the places its walls hinge (spec.md section 1, "The cell").
//
// Cell frame: the cell's lower corner is the origin, x across the shear, y up
// (gravity along -y), z along the periodic axis:
//     Lx = L + 2d,   Ly = 1.675 L,   Lz = L          (m)
// periodic in z only. A grain whose centre lies within the wall thickness t of one
// of the faces x = 0, x = Lx, y = 0, y = Ly is a wall grain (cell/cut.hpp).
//
// Hinges (notes/cell-geometry.md): both sidewalls hinge on lines along z at
// y_h = Ly - t - c, at their own inner faces x = t (left) and x = Lx - t (right),
// where c is the height of the corner blocks (0: none, the hinge at the top
// wall's inner face). The interior at theta = 0 is [t, Lx - t] x [t, Ly - t] x [0, Lz).
//
// Corner blocks (c > 0): the sidewall grains within c of the bottom's inner face
// (y < t + c) belong to the bottom wall, those within c of the top's (Ly - y <
// t + c) to the top wall, so each corner is a rigid 90-degree pocket of one
// wall; the sidewall between them turns about its hinge at the head's lower end
// and meets the foot at the seam y = t + c, both straight joints. A grain
// wedged in a corner whose angle closes by theta is squeezed by about
// (d/2)(1/sin(pi/4 - theta/2) - sqrt 2) (0.039 d at theta = 0.1); at a
// straight joint that turns by theta the squeeze is of second order,
// (d/2)(1/cos(theta/2) - 1) = 6e-4 d.
#include "shearcell/core/box.hpp"

#include <Eigen/Core>

namespace shearcell {

struct CellGeometry {
    double L = 0.0;  // cell edge length, m (the paper's L = 13 d ... 20 d)
    double d = 0.0;  // grain diameter, m
    double t = 0.0;  // wall thickness, m (the paper's, and the default: d)
    double c = 0.0;  // corner blocks' height, m (0: none)

    // Throws InputError unless 0 < d, 0 < t, and the interior is at least one
    // grain wide and tall (Lx - 2t >= d, Ly - 2t >= d).
    [[nodiscard]] static CellGeometry make(double edge, double diameter);
    [[nodiscard]] static CellGeometry make(double edge, double diameter, double thickness, double corner = 0.0);

    [[nodiscard]] double lx() const { return L + 2.0 * d; }  // m
    [[nodiscard]] double ly() const { return 1.675 * L; }    // m
    [[nodiscard]] double lz() const { return L; }            // m
    [[nodiscard]] Eigen::Vector3d size() const { return {lx(), ly(), lz()}; }

    // [0, size) periodic in z only.
    [[nodiscard]] Box box() const;

    [[nodiscard]] double hinge_height() const { return ly() - t - c; }  // y_h, m
    [[nodiscard]] double seam_height() const { return t + c; }          // the feet's top at the cut, m
    [[nodiscard]] double top_inner() const { return ly() - t; }         // the top wall's inner face, m
    [[nodiscard]] double left_hinge_x() const { return t; }         // m
    [[nodiscard]] double right_hinge_x() const { return lx() - t; } // m
    // Middle of the hinge axis: s is measured from here along n-hat (kinematics.hpp).
    [[nodiscard]] Eigen::Vector3d hinge_mid() const { return {0.5 * lx(), hinge_height(), 0.0}; }

    // Interior width between the sidewalls' inner faces (L when t = d), m.
    [[nodiscard]] double inner_width() const { return lx() - 2.0 * t; }
    // Area the load P acts on, m^2: L^2 as spec.md states it (the bottom wall spans
    // the inner width, which is L at the default t = d, times Lz = L).
    [[nodiscard]] double loaded_area() const { return L * L; }
};

}  // namespace shearcell
