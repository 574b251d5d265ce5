#pragma once
// A scene: the grains, the box and the force terms a run needs, and nothing else.
// Terms that are zero (g = 0, b = 0, a still fluid) are not built: the integrator
// is instantiated without them.
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/core/material.hpp"
#include "shearcell/core/planes.hpp"

#include <string>
#include <vector>

namespace shearcell {

struct Scene {
    Grains grains;
    Box box;
    Material material;
    double gravity = 0.0;   // m/s^2 along -y
    Fluid fluid;
    std::vector<Plane> planes;  // flat walls acting on free grains (deposition container); usually none
    std::string description;  // one line for logs: "periodic box, 500 free grains"

    [[nodiscard]] bool has_gravity() const { return gravity != 0.0; }
    [[nodiscard]] bool has_drag() const { return material.drag != 0.0; }
};

// Sanity checks every scene must pass before a run: a periodic axis at least two
// list radii long (minimum image is unique), at least one free grain, finite
// values, grains inside the box on open axes. Throws InputError naming the cause.
// (Coincident grains are refused by the Engine once its neighbour list exists.)
// With `drive_places_driven` (the engine has a Drive, which sets its driven
// grains' positions: a shear cell's bottom wall and the sidewalls' lowest grains
// can sit below y = 0 when the packing dilates), driven grains are not held to
// the box; the cell list bins a grain outside it into the nearest cell.
void validate_scene(const Scene& scene, double list_radius, bool drive_places_driven = false);

}  // namespace shearcell
