#include "shearcell/io/xyz.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/text_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <string>

namespace shearcell {

namespace {

using textio::fail;
using textio::parse_double;
using textio::parse_int;
using textio::split_words;

std::string lowercase(std::string_view s) {
    std::string out(s);
    std::transform(out.begin(), out.end(), out.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return out;
}

// The comment line as key -> value, keys lowercased. Grammar (ASE's): key=value
// or key="quoted value" with \" and \\ escapes; spaces around '=' allowed; a
// bare key is a flag (value "T").
std::map<std::string, std::string> parse_comment(std::string_view s, const std::filesystem::path& file) {
    constexpr std::size_t line = 2;
    std::map<std::string, std::string> kv;
    std::size_t i = 0;
    const auto skip_space = [&] {
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    };
    while (true) {
        skip_space();
        if (i >= s.size()) break;
        const std::size_t key_start = i;
        while (i < s.size() && s[i] != '=' && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
        const std::string key = lowercase(s.substr(key_start, i - key_start));
        if (key.empty()) fail(file, line, fmt::format("'=' without a key at column {}", i + 1));
        skip_space();
        std::string value = "T";
        if (i < s.size() && s[i] == '=') {
            ++i;
            skip_space();
            value.clear();
            if (i < s.size() && s[i] == '"') {
                ++i;
                bool closed = false;
                for (; i < s.size(); ++i) {
                    if (s[i] == '\\' && i + 1 < s.size()) {
                        value += s[++i];
                    } else if (s[i] == '"') {
                        closed = true;
                        ++i;
                        break;
                    } else {
                        value += s[i];
                    }
                }
                if (!closed) fail(file, line, fmt::format("unterminated quote in the value of '{}'", key));
            } else {
                while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) value += s[i++];
            }
        }
        if (!kv.emplace(key, value).second) fail(file, line, fmt::format("key '{}' given twice", key));
    }
    return kv;
}

std::vector<double> numbers(const std::string& value, std::size_t count, std::string_view key,
                            const std::filesystem::path& file) {
    const auto words = split_words(value);
    if (words.size() != count)
        fail(file, 2, fmt::format("{} needs {} numbers, found {} ('{}')", key, count, words.size(), value));
    std::vector<double> out;
    for (const auto w : words) out.push_back(parse_double(w, file, 2, key));
    return out;
}

std::array<bool, 3> parse_pbc(const std::string& value, const std::filesystem::path& file) {
    const auto words = split_words(value);
    if (words.size() != 3) fail(file, 2, fmt::format("pbc needs 3 flags, found '{}'", value));
    std::array<bool, 3> out{};
    for (std::size_t a = 0; a < 3; ++a) {
        const std::string w = lowercase(words[a]);
        if (w == "t" || w == "true" || w == "1") out[a] = true;
        else if (w == "f" || w == "false" || w == "0") out[a] = false;
        else fail(file, 2, fmt::format("pbc flag '{}' is not T/F, true/false or 1/0", words[a]));
    }
    return out;
}

// The columns this reader uses; -1 where absent. Others are skipped.
struct Layout {
    int pos = -1, velo = -1, species = -1, type = -1, id = -1, role = -1, radius = -1;
    std::size_t width = 0;  // total number of columns per row
};

Layout parse_properties(const std::string& value, const std::filesystem::path& file) {
    std::vector<std::string> parts;
    for (std::size_t start = 0;;) {
        const std::size_t colon = value.find(':', start);
        parts.push_back(value.substr(start, colon - start));
        if (colon == std::string::npos) break;
        start = colon + 1;
    }
    if (parts.size() % 3 != 0)
        fail(file, 2, fmt::format("Properties must be name:type:count triples, found '{}'", value));
    Layout lay;
    for (std::size_t p = 0; p < parts.size(); p += 3) {
        const std::string name = lowercase(parts[p]);
        const std::string type = lowercase(parts[p + 1]);
        const std::int64_t count = parse_int(parts[p + 2], file, 2, fmt::format("the column count of '{}'", parts[p]));
        if (type != "s" && type != "r" && type != "i" && type != "l")
            fail(file, 2, fmt::format("property '{}' has type '{}'; expected S, R, I or L", parts[p], parts[p + 1]));
        if (count < 1 || count > 1000)
            fail(file, 2, fmt::format("property '{}' has {} columns", parts[p], count));
        struct Known {
            const char* name;
            int Layout::*slot;
            const char* type;  // lowercase, as `type` is
            std::int64_t count;
        };
        static constexpr std::array<Known, 9> known{{{"pos", &Layout::pos, "r", 3},
                                                     {"radius", &Layout::radius, "r", 1},
                                                     {"velo", &Layout::velo, "r", 3},
                                                     {"vel", &Layout::velo, "r", 3},
                                                     {"velocities", &Layout::velo, "r", 3},
                                                     {"species", &Layout::species, "s", 1},
                                                     {"type", &Layout::type, "i", 1},
                                                     {"id", &Layout::id, "i", 1},
                                                     {"role", &Layout::role, "s", 1}}};
        const auto it = std::find_if(known.begin(), known.end(), [&](const Known& k) { return name == k.name; });
        if (it != known.end()) {
            if (lay.*(it->slot) >= 0) fail(file, 2, fmt::format("property '{}' given twice", parts[p]));
            if (type != it->type || count != it->count)
                fail(file, 2, fmt::format("property '{}' must be {}:{}:{}, found {}:{}:{}", parts[p], parts[p],
                                          static_cast<char>(std::toupper(it->type[0])), it->count, parts[p],
                                          parts[p + 1], count));
            lay.*(it->slot) = static_cast<int>(lay.width);
        }
        lay.width += static_cast<std::size_t>(count);
    }
    if (lay.pos < 0) fail(file, 2, fmt::format("Properties has no pos:R:3 column ('{}')", value));
    return lay;
}

}  // namespace

Snapshot read_xyz(const std::filesystem::path& file) {
    const std::vector<std::string> lines = textio::read_lines(file);
    if (lines.empty()) fail(file, 0, "the file is empty");
    const auto first = split_words(lines[0]);
    if (first.size() != 1) fail(file, 1, fmt::format("expected the number of grains, found '{}'", lines[0]));
    const std::int64_t n_read = parse_int(first[0], file, 1, "the number of grains");
    if (n_read < 0) fail(file, 1, fmt::format("negative number of grains {}", n_read));
    const auto n = static_cast<std::size_t>(n_read);
    if (lines.size() < 2) fail(file, 0, "the comment line (line 2) is missing");

    auto kv = parse_comment(lines[1], file);
    Snapshot snap;
    const auto lattice_it = kv.find("lattice");
    if (lattice_it == kv.end())
        fail(file, 2, "no Lattice in the comment line; the box is needed (Lattice=\"Lx 0 0 0 Ly 0 0 0 Lz\")");
    const auto lattice = numbers(lattice_it->second, 9, "Lattice", file);
    for (std::size_t r = 0; r < 3; ++r)
        for (std::size_t c = 0; c < 3; ++c)
            if (r != c && lattice[3 * r + c] != 0.0)
                fail(file, 2, fmt::format("Lattice is not orthogonal (entry {},{} = {}); only orthogonal boxes "
                                          "are supported", r + 1, c + 1, lattice[3 * r + c]));
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    if (const auto it = kv.find("origin"); it != kv.end()) {
        const auto o = numbers(it->second, 3, "Origin", file);
        origin = {o[0], o[1], o[2]};
    }
    for (int a = 0; a < 3; ++a) {
        const double len = lattice[4 * static_cast<std::size_t>(a)];
        if (!(len > 0.0)) fail(file, 2, fmt::format("Lattice side {} is {}; it must be positive", a + 1, len));
        snap.box.lo[a] = origin[a];
        snap.box.hi[a] = origin[a] + len;
    }
    // ASE's default when a Lattice is given: periodic on every axis.
    if (const auto it = kv.find("pbc"); it != kv.end()) snap.box.periodic = parse_pbc(it->second, file);
    if (const auto it = kv.find("time"); it != kv.end()) snap.time = parse_double(it->second, file, 2, "Time");
    const auto props_it = kv.find("properties");
    const Layout lay = parse_properties(props_it != kv.end() ? props_it->second : "species:S:1:pos:R:3", file);

    if (lines.size() < n + 2)
        fail(file, lines.size() + 1, fmt::format("the file ends after {} of {} grain lines", lines.size() - 2, n));
    for (std::size_t l = n + 2; l < lines.size(); ++l)
        if (!split_words(lines[l]).empty())
            fail(file, l + 1, "text after the last grain line; only single-frame files can be read");

    Grains& g = snap.grains;
    g.resize(n);
    snap.type_label.resize(n);
    snap.has_velocities = lay.velo >= 0;
    snap.has_roles = lay.role >= 0;
    std::map<std::string, int> species_type;  // species -> type, numbered in order of first appearance
    std::map<std::int64_t, std::size_t> line_of_id;
    std::vector<std::size_t> line_of_grain(n);
    for (std::size_t k = 0; k < n; ++k) {
        const std::size_t line = k + 3;
        line_of_grain[k] = line;
        const auto w = split_words(lines[k + 2]);
        if (w.size() != lay.width)
            fail(file, line, fmt::format("expected {} columns (from Properties), found {}", lay.width, w.size()));
        const auto col = [&](int c, int offset = 0) { return w[static_cast<std::size_t>(c + offset)]; };
        const auto ki = static_cast<Eigen::Index>(k);
        static constexpr std::array<const char*, 3> pos_name{"x", "y", "z"}, vel_name{"vx", "vy", "vz"};
        for (int a = 0; a < 3; ++a) {
            g.x(a, ki) = parse_double(col(lay.pos, a), file, line, pos_name[static_cast<std::size_t>(a)]);
            if (lay.velo >= 0)
                g.v(a, ki) = parse_double(col(lay.velo, a), file, line, vel_name[static_cast<std::size_t>(a)]);
        }
        if (lay.type >= 0) {
            const std::int64_t t = parse_int(col(lay.type), file, line, "type");
            if (t < std::numeric_limits<int>::min() || t > std::numeric_limits<int>::max())
                fail(file, line, fmt::format("type {} is out of range", t));
            g.type[k] = static_cast<int>(t);
        }
        if (lay.species >= 0) {
            const std::string species(col(lay.species));
            const auto it = species_type.emplace(species, static_cast<int>(species_type.size()) + 1).first;
            if (lay.type < 0) g.type[k] = it->second;
            snap.type_label[k] = species;
        } else {
            snap.type_label[k] = std::to_string(g.type[k]);
        }
        if (lay.role >= 0) {
            const std::string_view r = col(lay.role);
            const auto role = r == "free" ? Role::free : r == "fixed" ? Role::fixed : r == "driven" ? Role::driven
                                                                                           : static_cast<Role>(255);
            if (role == static_cast<Role>(255))
                fail(file, line, fmt::format("role '{}' is not free, fixed or driven", r));
            g.role[k] = role;
        }
        if (lay.radius >= 0) {
            // shearcell's grains share one diameter: the column gives it, once.
            const double r = parse_double(col(lay.radius), file, line, "radius");
            if (!(r > 0.0)) fail(file, line, fmt::format("radius {} must be positive", r));
            if (k == 0) snap.diameter = 2.0 * r;
            if (std::abs(2.0 * r - snap.diameter) > 1e-9 * snap.diameter)
                fail(file, line, fmt::format("radius {} differs from the first grain's {} (line 3): shearcell's "
                                             "grains have one diameter", r, 0.5 * snap.diameter));
        }
        if (lay.id >= 0) {
            g.id[k] = parse_int(col(lay.id), file, line, "id");
            if (const auto [it, added] = line_of_id.emplace(g.id[k], line); !added)
                fail(file, line, fmt::format("id {} already used on line {}", g.id[k], it->second));
        }
    }
    textio::place_in_box(snap, file, line_of_grain);
    return snap;
}

const char* xyz_species(Role r) {
    switch (r) {
        case Role::free: return "C";
        case Role::fixed: return "Si";
        case Role::driven: return "O";
    }
    return "X";
}

void write_xyz(const std::filesystem::path& file, const Grains& grains, const Box& box, double time, double diameter) {
    textio::check_finite(grains, box, file);
    if (!std::isfinite(time)) throw InputError(fmt::format("refusing to write {}: time is {}", file.string(), time));
    if (!(diameter >= 0.0) || !std::isfinite(diameter))
        throw InputError(fmt::format("refusing to write {}: grain diameter {}", file.string(), diameter));
    textio::write_atomically(file, [&](std::FILE* out) {
        fmt::print(out, "{}\n", grains.size());
        // The box at the origin (ASE ignores an Origin key); the shift is kept
        // as shearcell_origin for the record.
        const Eigen::Vector3d len = box.hi - box.lo;
        const auto flag = [&](std::size_t a) { return box.periodic[a] ? 'T' : 'F'; };
        fmt::print(out,
                   "Lattice=\"{:.17g} 0 0 0 {:.17g} 0 0 0 {:.17g}\" pbc=\"{} {} {}\" Time={:.17g} "
                   "shearcell_origin=\"{:.17g} {:.17g} {:.17g}\" shearcell_species=\"C:free Si:fixed O:driven\" "
                   "Properties=species:S:1:pos:R:3:velo:R:3:role:S:1:type:I:1:id:I:1{}\n",
                   len.x(), len.y(), len.z(), flag(0), flag(1), flag(2), time, box.lo.x(), box.lo.y(), box.lo.z(),
                   diameter > 0.0 ? ":radius:R:1" : "");
        const std::string radius = diameter > 0.0 ? fmt::format(" {:.17g}", 0.5 * diameter) : std::string();
        for (const std::size_t k : grains.id_order()) {
            const auto c = static_cast<Eigen::Index>(k);
            fmt::print(out, "{} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {} {} {}{}\n", xyz_species(grains.role[k]),
                       grains.x(0, c) - box.lo.x(), grains.x(1, c) - box.lo.y(), grains.x(2, c) - box.lo.z(),
                       grains.v(0, c), grains.v(1, c), grains.v(2, c), role_name(grains.role[k]), grains.type[k],
                       grains.id[k], radius);
        }
    });
}

}  // namespace shearcell
