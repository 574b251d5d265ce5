#include "shearcell/core/overlap_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <string_view>

namespace shearcell {

const char* contact_kind_name(ContactKind k) {
    switch (k) {
        case ContactKind::free_free: return "free-free";
        case ContactKind::free_top: return "free-top";
        case ContactKind::free_side: return "free-side";
        case ContactKind::free_bottom: return "free-bottom";
    }
    return "?";
}

std::array<OverlapEvent, contact_kinds> largest_overlaps(const Engine& e, const CellDrive& drive) {
    std::array<OverlapEvent, contact_kinds> out{};
    const Grains& g = e.grains();
    const VerletList& nl = e.neighbors();
    const Box& box = e.box();
    const double d = e.scene().material.diameter, d2 = d * d;
    auto kind_of = [&](std::size_t k) -> int {  // -1: free
        if (g.role[k] == Role::free) return -1;
        switch (drive.wall_of(g.id[k])) {
            case WallId::top: return static_cast<int>(ContactKind::free_top);
            case WallId::left:
            case WallId::right: return static_cast<int>(ContactKind::free_side);
            case WallId::bottom: return static_cast<int>(ContactKind::free_bottom);
            case WallId::none: break;
        }
        return static_cast<int>(ContactKind::free_top);  // a fixed grain that is no wall's
    };
    // The contact point in the cell's frame at theta = 0: the affine shear that
    // tilts the sidewalls undone, x - (y - y_h) tan theta (y kept), so a place
    // next to a sidewall reads as next to x = 0 or Lx at any tilt.
    const double tan_theta = std::tan(drive.state(e.time()).theta);
    const double y_h = drive.kinematics().geometry().hinge_height();
    auto unshear = [&](const Eigen::Vector3d& r) {
        return Eigen::Vector3d(r.x() - (r.y() - y_h) * tan_theta, r.y(), r.z());
    };
    for (std::size_t i = 0; i + 1 < nl.offsets_size(); ++i)
        for (std::int64_t k = nl.begin(i); k < nl.end(i); ++k) {
            const std::uint32_t j = nl.neighbors()[k];
            const auto ci = static_cast<Eigen::Index>(i), cj = static_cast<Eigen::Index>(j);
            const Eigen::Vector3d dr = box.min_image(Eigen::Vector3d(g.x.col(ci) - g.x.col(cj)));
            const double r2 = dr.squaredNorm();
            if (r2 >= d2) continue;
            const double overlap = 1.0 - std::sqrt(r2) / d;
            const int ki = kind_of(i), kj = kind_of(j);
            const int kind = ki < 0 && kj < 0 ? static_cast<int>(ContactKind::free_free) : std::max(ki, kj);
            OverlapEvent& ev = out[static_cast<std::size_t>(kind)];
            if (overlap <= ev.overlap) continue;
            // i is the free one (wall-wall pairs are never listed).
            const bool swap = ki >= 0;
            const Eigen::Index a = swap ? cj : ci, b = swap ? ci : cj;
            const Eigen::Vector3d sep = swap ? Eigen::Vector3d(-dr) : dr;  // x_a - x_b
            ev.overlap = overlap;
            ev.id_i = g.id[static_cast<std::size_t>(a)];
            ev.id_j = g.id[static_cast<std::size_t>(b)];
            ev.x_i = g.x.col(a) / d;
            ev.x_j = (g.x.col(a) - sep) / d;  // the partner's image next to the free grain
            ev.place = unshear(g.x.col(a) - 0.5 * sep) / d;
            ev.step = e.step_index();
        }
    return out;
}

const OverlapEvent& OverlapMonitor::Window::largest() const { return by_kind[static_cast<std::size_t>(largest_kind())]; }

ContactKind OverlapMonitor::Window::largest_kind() const {
    std::size_t best = 0;
    for (std::size_t k = 1; k < contact_kinds; ++k)
        if (by_kind[k].overlap > by_kind[best].overlap) best = k;
    return static_cast<ContactKind>(best);
}

std::string describe_contact(const CellDrive& drive, const OverlapEvent& ev) {
    auto one = [&](std::int64_t id, const Eigen::Vector3d& x) {
        const std::string what = drive.wall_of(id) == WallId::none ? "free" : drive.grain_label(id, Role::driven);
        return fmt::format("{} grain {} at ({:.3f}, {:.3f}, {:.3f}) d", what, id, x.x(), x.y(), x.z());
    };
    return one(ev.id_i, ev.x_i) + " and " + one(ev.id_j, ev.x_j);
}

void OverlapMonitor::sample(Engine& e, const CellDrive& drive, const Where& where, bool warn) {
    const double exact = e.take_peak_overlap();  // the largest at any step since the last sample
    w_.peak = std::max(w_.peak, exact);
    const std::array<OverlapEvent, contact_kinds> now = largest_overlaps(e, drive);
    std::size_t top = 0;
    for (std::size_t k = 0; k < contact_kinds; ++k) {
        if (now[k].overlap > w_.by_kind[k].overlap) w_.by_kind[k] = now[k];
        if (now[k].overlap > now[top].overlap) top = k;
    }
    // The exact peak since the last sample may lie between samples; the pair
    // named is the largest one now.
    const double largest = std::max(exact, now[top].overlap);
    if (!warn || !(largest > warn_at_) || !(largest > 1.2 * w_.warned)) return;
    w_.warned = largest;
    ++w_.warnings;
    const std::string when =
        std::string_view(where.phase) == "shear"
            ? fmt::format("cycle {} + {:.3f}", where.cycle,
                          static_cast<double>(e.step_index() - where.cycle_start_step) /
                              static_cast<double>(steps_per_cycle_))
            : std::string(where.phase);
    const std::string peak = largest > now[top].overlap
                                 ? fmt::format("{:.4g} d at a step since the last sample (now {:.4g} d", largest,
                                               now[top].overlap)
                                 : fmt::format("{:.4g} d (", largest);
    fmt::print(stderr,
               "warning: step {} (t = {:.6g} s, {}): overlap {}{}) between {}; past {:.4g} d, the warning level "
               "(guard.warn_fraction of guard.hard_overlap)\n",
               e.step_index(), e.time(), when, peak,
               largest > now[top].overlap ? std::string(", ") + contact_kind_name(static_cast<ContactKind>(top))
                                          : std::string(contact_kind_name(static_cast<ContactKind>(top))),
               describe_contact(drive, now[top]), warn_at_);
    std::fflush(stderr);
}

OverlapMonitor::Window OverlapMonitor::take_row() {
    Window w = w_;
    w_ = Window{};
    w_.warnings = w.warnings;
    return w;
}

}  // namespace shearcell
