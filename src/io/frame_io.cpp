#include "shearcell/io/frame_io.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/config.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/lammps_data.hpp"
#include "shearcell/io/xyz.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace shearcell {

Snapshot read_run_frame(const std::filesystem::path& file, const std::string& name) {
    const h5::File f(file, h5::File::Mode::read_only);
    const std::string path = "frames/" + name;
    if (!f.root().exists(path))
        throw InputError(fmt::format("{}: no frame '{}' (see /frames)", file.string(), name));
    const h5::Group g = f.root().open_group(path);
    const std::vector<std::int64_t> id = g.read_ints("id"), type = g.read_ints("type"), role = g.read_ints("role"),
                                    image = g.read_ints("image");
    const std::vector<double> x = g.read_doubles("position"), v = g.read_doubles("velocity");
    const std::size_t n = id.size();
    if (type.size() != n || role.size() != n || x.size() != 3 * n || v.size() != 3 * n || image.size() != 3 * n)
        throw InputError(fmt::format("{}: frame '{}' has datasets of inconsistent lengths", file.string(), name));
    // Every field checked: a damaged or edited file is refused, naming what is wrong.
    const auto refuse = [&](const std::string& what) {
        throw InputError(fmt::format("{}: frame '{}': {}", file.string(), name, what));
    };
    for (std::size_t k = 0; k < 3 * n; ++k) {
        if (!std::isfinite(x[k]) || !std::isfinite(v[k]))
            refuse(fmt::format("grain {} has a non-finite position or velocity", id[k / 3]));
        if (image[k] < std::numeric_limits<int>::min() || image[k] > std::numeric_limits<int>::max())
            refuse(fmt::format("grain {} has image count {}", id[k / 3], image[k]));
    }
    {
        std::vector<std::int64_t> sorted = id;
        std::sort(sorted.begin(), sorted.end());
        if (const auto dup = std::adjacent_find(sorted.begin(), sorted.end()); dup != sorted.end())
            refuse(fmt::format("grain id {} appears twice", *dup));
    }
    Snapshot s;
    s.grains.resize(n);
    s.type_label.resize(n);
    s.has_velocities = true;
    for (std::size_t k = 0; k < n; ++k) {
        const auto c = static_cast<Eigen::Index>(k);
        s.grains.id[k] = id[k];
        if (type[k] < std::numeric_limits<int>::min() || type[k] > std::numeric_limits<int>::max())
            refuse(fmt::format("grain {} has type {}", id[k], type[k]));
        s.grains.type[k] = static_cast<int>(type[k]);
        if (role[k] < 0 || role[k] > 2)
            throw InputError(fmt::format("{}: frame '{}': grain {} has role code {}", file.string(), name, id[k], role[k]));
        s.grains.role[k] = static_cast<Role>(role[k]);
        s.type_label[k] = std::to_string(type[k]);
        for (Eigen::Index a = 0; a < 3; ++a) {
            const std::size_t at = 3 * k + static_cast<std::size_t>(a);
            s.grains.x(a, c) = x[at];
            s.grains.v(a, c) = v[at];
            s.grains.image(a, c) = static_cast<int>(image[at]);
        }
    }
    const std::vector<double> lo = g.attr_doubles("box_lo"), hi = g.attr_doubles("box_hi");
    const std::vector<std::int64_t> per = g.attr_ints("periodic");
    if (lo.size() != 3 || hi.size() != 3 || per.size() != 3)
        throw InputError(fmt::format("{}: frame '{}': box attributes must have 3 entries", file.string(), name));
    for (int a = 0; a < 3; ++a) {
        const auto ua = static_cast<std::size_t>(a);
        if (!(std::isfinite(lo[ua]) && std::isfinite(hi[ua]) && lo[ua] < hi[ua]))
            refuse(fmt::format("box side {} is [{}, {}]", "xyz"[ua], lo[ua], hi[ua]));
        s.box.lo[a] = lo[ua];
        s.box.hi[a] = hi[ua];
        s.box.periodic[ua] = per[ua] != 0;
    }
    s.time = g.attr_double("time");
    if (!std::isfinite(s.time)) refuse(fmt::format("time is {}", s.time));
    return s;
}

Material read_run_material(const std::filesystem::path& file) {
    const h5::File f(file, h5::File::Mode::read_only);
    return parse_config(f.root().read_string("config"), file.string() + ":/config").material;
}

void write_configuration(const std::filesystem::path& file, const Snapshot& snap, const Material& mat) {
    const std::string ext = file.extension().string();
    if (ext == ".xyz" || ext == ".extxyz") return write_xyz(file, snap.grains, snap.box, snap.time, mat.diameter);
    if (ext == ".data" || ext == ".lmp" || ext == ".lammps") return write_lammps_data(file, snap.grains, snap.box, mat);
    throw InputError(fmt::format("{}: unknown output format '{}': use .xyz/.extxyz or .data/.lmp/.lammps",
                                 file.string(), ext));
}

}  // namespace shearcell
