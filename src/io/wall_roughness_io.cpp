#include "shearcell/io/wall_roughness_io.hpp"

#include "shearcell/core/error.hpp"

#include <fmt/format.h>

namespace shearcell {

namespace {

void write_spread(const h5::Group& g, const DistanceSpread& s) {
    g.set_attr("count", static_cast<std::int64_t>(s.count));
    g.set_attr("mean", s.mean);
    g.set_attr("sd", s.sd);
    g.set_attr("median", s.median);
    g.set_attr("near_median", s.near_median);
    std::vector<std::int64_t> h(s.histogram.begin(), s.histogram.end());
    g.write("histogram", h, h.size(), 1);
}

DistanceSpread read_spread(const h5::Group& g) {
    DistanceSpread s;
    s.count = static_cast<std::size_t>(g.attr_int("count"));
    s.mean = g.attr_double("mean");
    s.sd = g.attr_double("sd");
    s.median = g.attr_double("median");
    s.near_median = g.attr_double("near_median");
    for (const std::int64_t c : g.read_ints("histogram")) s.histogram.push_back(static_cast<std::size_t>(c));
    return s;
}

}  // namespace

void write_wall_roughness(const h5::Group& root, const WallRoughness& r, double deposit_margin) {
    const h5::Group cell = root.exists("cell") ? root.open_group("cell") : root.create_group("cell");
    const h5::Group g = cell.create_group("walls");
    g.set_attr("thickness", r.thickness);
    g.set_attr("flat_share", WallRoughness::flat_share);
    g.set_attr("deposit_margin", deposit_margin);
    for (const WallId w : cell_walls) {
        const h5::Group wg = g.create_group(wall_name(w));
        write_spread(wg, r.wall(w));
        wg.set_attr("roughness", r.roughness(w));
        wg.set_attr("flat", std::int64_t{r.flat(w) ? 1 : 0});
    }
    write_spread(g.create_group("interior_x"), r.interior_x);
    write_spread(g.create_group("interior_y"), r.interior_y);
}

StoredRoughness read_wall_roughness(const h5::Group& root) {
    if (!root.exists("cell") || !root.open_group("cell").exists("walls"))
        throw InputError(fmt::format("{}: no /cell/walls (not a cell run, or written before the walls' roughness "
                                     "was recorded)",
                                     root.file().string()));
    const h5::Group g = root.open_group("cell").open_group("walls");
    StoredRoughness out;
    out.roughness.thickness = g.attr_double("thickness");
    out.deposit_margin = g.attr_double("deposit_margin");
    for (const WallId w : cell_walls)
        out.roughness.walls[WallRoughness::wall_index(w)] = read_spread(g.open_group(wall_name(w)));
    out.roughness.interior_x = read_spread(g.open_group("interior_x"));
    out.roughness.interior_y = read_spread(g.open_group("interior_y"));
    return out;
}

}  // namespace shearcell
