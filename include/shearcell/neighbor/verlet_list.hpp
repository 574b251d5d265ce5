#pragma once
// Neighbour search: a cell list bins the grains, a Verlet (half) list with a skin
// keeps every pair closer than d (1 + skin). The list is rebuilt when the largest
// displacement of any mobile grain (free or driven) since the last build exceeds
// half the skin, which guarantees no pair within d was missed.
//
// Pairs in which neither grain is free (fixed-fixed, fixed-driven, driven-driven:
// wall-wall pairs) are never listed. Every pair with at least one free grain is.
//
// At each rebuild the grains are wrapped into the box and reordered by cell
// (spatial sort), so neighbours in the list are mostly neighbours in memory.
// Positions are wrapped only at rebuilds, so the periodic image a pair uses is
// fixed until the next one: each grain's neighbours are stored as the pairs
// inside the box first, then the pairs across a periodic face with the image
// shift they need. The pair loop then needs no minimum-image test at all.
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace shearcell {

class VerletList {
public:
    // `diameter` and `skin` in m; the list radius is diameter + skin.
    VerletList(double diameter, double skin);

    // Wrap, reorder and rebuild. `reorder` may be false for tests that track indices.
    void build(Grains& grains, const Box& box, bool reorder = true);

    // Partners j of grain i (indices into the current order; each pair is
    // listed once, under one of its two grains): entries
    // [begin, shifted) are within the box (x_i - x_j is the separation), entries
    // [shifted, end) cross a periodic face: the separation is
    // x_i - x_j - shift(code(k)).
    [[nodiscard]] std::int64_t begin(std::size_t i) const { return offsets_[i]; }
    [[nodiscard]] std::int64_t shifted(std::size_t i) const { return shifted_[i]; }
    [[nodiscard]] std::int64_t end(std::size_t i) const { return offsets_[i + 1]; }
    [[nodiscard]] const std::uint32_t* neighbors() const { return neighbors_.data(); }
    [[nodiscard]] const std::uint8_t* codes() const { return codes_.data(); }
    // 27 image shifts, 3 doubles each (m): code = (sx+1) + 3 (sy+1) + 9 (sz+1).
    [[nodiscard]] const double* shift_table() const { return shift_table_.data(); }
    [[nodiscard]] std::size_t pairs() const { return neighbors_.size(); }
    [[nodiscard]] std::size_t offsets_size() const { return offsets_.size(); }

    // Displacement of every grain since the last build, m. The integrator adds to
    // it each step; needs_rebuild() compares its largest norm with skin / 2.
    [[nodiscard]] Eigen::Matrix3Xd& displacement() { return since_build_; }
    [[nodiscard]] bool needs_rebuild(double max_displacement2) const {
        return max_displacement2 > 0.25 * skin_ * skin_;
    }

    // The positions of the last build (wrapped, in the order it left): with
    // displacement(), what a checkpoint needs to rebuild this very list.
    [[nodiscard]] const Eigen::Matrix3Xd& reference() const { return reference_; }
    [[nodiscard]] const Eigen::Matrix3Xd& displacement() const { return since_build_; }
    // The list a build at `reference` made (no reorder: `g` is already in
    // that build's order), then `displacement` as the motion since: a
    // restarted run continues with the very list, so it need not rebuild when
    // it checkpoints. g.x itself is left as it is.
    void rebuild_from(Grains& g, const Box& box, const Eigen::Matrix3Xd& reference,
                      const Eigen::Matrix3Xd& displacement);

    [[nodiscard]] std::int64_t builds() const { return builds_; }
    // Continues the build count of a checkpointed run (the count is a
    // time-series column and keys per-build caches).
    void set_builds(std::int64_t n) { builds_ = n; }
    [[nodiscard]] double radius() const { return radius_; }
    [[nodiscard]] double skin() const { return skin_; }
    // Threads of the pair search (the list is the same for every count: rows
    // are searched in fixed blocks and the blocks joined in order). Default 1.
    void set_threads(int threads) { threads_ = threads; }

private:
    // One block of rows' pairs, before they are joined.
    struct Rows {
        std::vector<std::uint32_t> neighbors;
        std::vector<std::uint8_t> codes;
        std::vector<std::int64_t> shifted, end;  // per row, relative to the block
    };
    double radius_, skin_;
    int threads_ = 1;
    std::vector<Rows> rows_;
    std::vector<std::int64_t> offsets_, shifted_;
    std::vector<std::uint32_t> neighbors_;
    std::vector<std::uint8_t> codes_;
    std::array<double, 81> shift_table_{};
    Eigen::Matrix3Xd since_build_;
    Eigen::Matrix3Xd reference_;  // positions at the last build
    std::int64_t builds_ = 0;
};

}  // namespace shearcell
