#pragma once
// Grain state: Eigen 3xN columns (x, y, z contiguous per grain, so a pair loop
// gathering neighbour j touches one cache line), plus a role per grain.
// Grains are reordered spatially at neighbour rebuilds; `id` keeps the original
// identity so output is always written in id order.
#include "shearcell/core/box.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace shearcell {

enum class Role : std::uint8_t {
    free = 0,    // integrated by the equations of motion
    fixed = 1,   // static wall grain: never moves
    driven = 2,  // wall grain whose motion is prescribed by the cell
};

[[nodiscard]] constexpr bool is_mobile(Role r) { return r != Role::fixed; }
[[nodiscard]] const char* role_name(Role r);

struct Grains {
    Eigen::Matrix3Xd x;            // position, m (wrapped into the box on periodic axes)
    Eigen::Matrix3Xd v;            // velocity, m/s
    Eigen::Matrix3Xd a;            // acceleration at the current positions, m/s^2
    Eigen::Matrix3Xd f;            // contact force, N (scratch of the pair loop)
    Eigen::Matrix3Xi image;        // periodic image counts: unwrapped = x + image * L
    std::vector<Role> role;
    std::vector<std::int64_t> id;  // stable identity, 0..N-1 at creation
    std::vector<int> type;         // atom type as imported (1 when generated)

    [[nodiscard]] std::size_t size() const { return role.size(); }
    [[nodiscard]] Eigen::Index cols() const { return static_cast<Eigen::Index>(role.size()); }

    // All arrays sized for n grains, zeroed, role free, id = index, type 1.
    void resize(std::size_t n);

    // Reorder so that new index k holds old grain order[k].
    void permute(const std::vector<std::size_t>& order);

    // Indices sorted by id: iterate in this order to write files in id order.
    [[nodiscard]] std::vector<std::size_t> id_order() const;

    [[nodiscard]] std::size_t count(Role r) const;
};

// Wrap positions into [lo, hi) on the periodic axes, counting images so the
// unwrapped positions (x + image * L) are unchanged.
void wrap_positions(Grains& g, const Box& box);

// `box` with each open (non-periodic) axis widened, where needed, to hold every
// grain centre with `margin` to spare. The engine's box is the scene's; a
// driven wall may carry its grains past it (the cell's bottom wall at fast
// shear, where the packing dilates), and the engine's cell list clamps them
// into its edge cells. A frame's analysis and its stored box need a box that
// holds every grain: this one.
[[nodiscard]] Box enclosing_box(const Grains& g, const Box& box, double margin);

}  // namespace shearcell
