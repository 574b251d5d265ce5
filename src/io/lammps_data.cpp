#include "shearcell/io/lammps_data.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/text_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

namespace shearcell {

namespace {

using textio::fail;
using textio::parse_double;
using textio::parse_int;
using textio::split_words;

using Path = std::filesystem::path;

constexpr std::array<const char*, 3> bound_keyword{"xlo xhi", "ylo yhi", "zlo zhi"};
constexpr std::string_view kWrittenBy = "written by shearcell";
constexpr std::string_view kTypeRoles = "atom types: 1 free, 2 fixed, 3 driven";

struct Row {
    std::size_t line;  // 1-based
    std::vector<std::string_view> words;
};

// A section: its header line, the text of its '#' comment, and its data rows.
struct Section {
    std::size_t line = 0;
    std::string comment;
    std::vector<Row> rows;
};

std::string_view before_comment(std::string_view s) { return s.substr(0, s.find('#')); }

// Header lines start with numbers; section names ("Atoms", "Pair Coeffs") with a letter.
bool starts_section(const std::vector<std::string_view>& words) {
    return !words.empty() && std::isalpha(static_cast<unsigned char>(words[0][0])) != 0;
}

std::string join(const std::vector<std::string_view>& words, std::size_t from = 0) {
    std::string out;
    for (std::size_t i = from; i < words.size(); ++i) {
        if (!out.empty()) out += ' ';
        out += words[i];
    }
    return out;
}

int parse_small_int(std::string_view token, const Path& file, std::size_t line, std::string_view what) {
    const std::int64_t v = parse_int(token, file, line, what);
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
        fail(file, line, fmt::format("{} {} is out of range", what, v));
    return static_cast<int>(v);
}

struct Header {
    std::optional<std::int64_t> atoms, atom_types;
    std::array<std::optional<std::array<double, 2>>, 3> bounds;
};

void read_header_line(const std::vector<std::string_view>& words, const Path& file, std::size_t line,
                      Header& h) {
    std::size_t nnum = 0;
    while (nnum < words.size() && std::isalpha(static_cast<unsigned char>(words[nnum][0])) == 0) ++nnum;
    const std::string keyword = join(words, nnum);
    for (std::size_t a = 0; a < 3; ++a) {
        if (keyword != bound_keyword[a]) continue;
        if (nnum != 2) fail(file, line, fmt::format("'{}' needs two numbers", keyword));
        h.bounds[a] = {parse_double(words[0], file, line, bound_keyword[a]),
                       parse_double(words[1], file, line, bound_keyword[a])};
        if (!((*h.bounds[a])[1] > (*h.bounds[a])[0]))
            fail(file, line, fmt::format("'{}': the upper bound must exceed the lower one", keyword));
        return;
    }
    if (keyword == "xy xz yz")
        fail(file, line, "triclinic box (xy xz yz) is not supported; only orthogonal boxes are");
    if (nnum != 1) fail(file, line, fmt::format("unrecognised header line '{}'", join(words)));
    const std::int64_t n = parse_int(words[0], file, line, keyword);
    if (n < 0) fail(file, line, fmt::format("negative count in '{}'", join(words)));
    if (keyword == "atoms") {
        h.atoms = n;
    } else if (keyword == "atom types") {
        h.atom_types = n;
    } else if (n != 0) {
        // Bonds, angles, ellipsoids, ...: a zero count is harmless, anything else
        // describes data this model has no place for.
        fail(file, line, fmt::format("'{}' is not supported (shearcell reads atoms only)", join(words)));
    }
}

enum class AtomStyle { atomic, sphere };

AtomStyle atom_style(const Section& s, const Path& file) {
    const auto hint = split_words(s.comment);
    if (!hint.empty()) {
        if (hint[0] == "atomic") return AtomStyle::atomic;
        if (hint[0] == "sphere") return AtomStyle::sphere;
        fail(file, s.line, fmt::format("atom style '{}' is not supported (atomic or sphere)", hint[0]));
    }
    if (s.rows.empty()) return AtomStyle::atomic;
    const std::size_t n = s.rows.front().words.size();
    if (n == 5 || n == 8) return AtomStyle::atomic;
    if (n == 7 || n == 10) return AtomStyle::sphere;
    fail(file, s.rows.front().line,
         fmt::format("cannot tell the atom style from {} columns: expected 5 or 8 (atomic), 7 or 10 (sphere)", n));
}

struct Atom {
    std::int64_t tag;  // the file's atom-ID
    int type;
    std::array<double, 3> x;
    std::array<int, 3> image;
    std::size_t line;
    double diameter = 0.0;  // m (sphere style)
};

Atom parse_atom(const Row& r, AtomStyle style, const Header& h, const Path& file) {
    const std::size_t base = style == AtomStyle::sphere ? 7 : 5;
    if (r.words.size() != base && r.words.size() != base + 3)
        fail(file, r.line, fmt::format("expected {} or {} columns for atom style {}, found {}", base, base + 3,
                                       style == AtomStyle::sphere ? "sphere" : "atomic", r.words.size()));
    Atom at{};
    at.line = r.line;
    at.tag = parse_int(r.words[0], file, r.line, "atom-ID");
    if (at.tag < 1) fail(file, r.line, fmt::format("atom-ID {} must be positive", at.tag));
    at.type = parse_small_int(r.words[1], file, r.line, "atom type");
    if (at.type < 1 || (h.atom_types && at.type > *h.atom_types))
        fail(file, r.line, fmt::format("atom type {} is outside 1..{}", at.type, h.atom_types.value_or(0)));
    if (style == AtomStyle::sphere) {
        // The grains' mass comes from [material]; the density is checked for
        // sense, the diameter read (Snapshot::diameter).
        at.diameter = parse_double(r.words[2], file, r.line, "diameter");
        if (!(at.diameter > 0.0))
            fail(file, r.line, fmt::format("diameter {} must be positive (a point particle is no grain)", at.diameter));
        const double density = parse_double(r.words[3], file, r.line, "density");
        if (!(density > 0.0)) fail(file, r.line, fmt::format("density {} must be positive", density));
    }
    const std::size_t xcol = base - 3;
    static constexpr std::array<const char*, 3> pos_name{"x", "y", "z"}, image_name{"ix", "iy", "iz"};
    for (std::size_t a = 0; a < 3; ++a) {
        at.x[a] = parse_double(r.words[xcol + a], file, r.line, pos_name[a]);
        at.image[a] = r.words.size() > base ? parse_small_int(r.words[base + a], file, r.line, image_name[a]) : 0;
    }
    return at;
}

}  // namespace

Snapshot read_lammps_data(const Path& file, const std::array<bool, 3>& requested) {
    const std::vector<std::string> lines = textio::read_lines(file);
    if (lines.empty()) fail(file, 0, "the file is empty");

    // Line 1 is a free-form title. The header runs up to the first section name.
    Header h;
    std::size_t l = 1;
    for (; l < lines.size(); ++l) {
        const auto words = split_words(before_comment(lines[l]));
        if (words.empty()) continue;
        if (starts_section(words)) break;
        read_header_line(words, file, l + 1, h);
    }
    std::optional<Section> atoms_sec, velocities_sec;
    while (l < lines.size()) {
        const auto words = split_words(before_comment(lines[l]));
        if (words.empty()) {
            ++l;
            continue;
        }
        Section sec;
        sec.line = l + 1;
        const std::string name = join(words);
        if (const auto hash = lines[l].find('#'); hash != std::string::npos) sec.comment = lines[l].substr(hash + 1);
        for (++l; l < lines.size(); ++l) {
            auto row = split_words(before_comment(lines[l]));
            if (row.empty()) continue;
            if (starts_section(row)) break;
            sec.rows.push_back({l + 1, std::move(row)});
        }
        std::optional<Section>* slot = nullptr;
        if (name == "Atoms") slot = &atoms_sec;
        else if (name == "Velocities") slot = &velocities_sec;
        else if (name == "Masses") continue;  // mass comes from [material]
        else
            fail(file, sec.line,
                 fmt::format("section '{}' is not supported (shearcell reads Masses, Atoms and Velocities)", name));
        if (*slot) fail(file, sec.line, fmt::format("second {} section (the first is on line {})", name, (*slot)->line));
        *slot = std::move(sec);
    }

    if (!h.atoms) fail(file, 0, "the header has no 'N atoms' line");
    Snapshot snap;
    // A file written by shearcell states its boundary and its types' roles in its title.
    std::array<bool, 3> periodic = requested;
    bool typed_roles = false;
    if (lines[0].find(kWrittenBy) != std::string::npos) {
        if (const auto b = lines[0].find("boundary "); b != std::string::npos) {
            const auto w = split_words(std::string_view(lines[0]).substr(b + 9));
            for (std::size_t a = 0; a < 3 && a < w.size(); ++a) periodic[a] = w[a].substr(0, 1) == "p";
        }
        typed_roles = lines[0].find(kTypeRoles) != std::string::npos;
    }
    snap.box.periodic = periodic;
    for (std::size_t a = 0; a < 3; ++a) {
        if (!h.bounds[a]) fail(file, 0, fmt::format("the header has no '{}' line", bound_keyword[a]));
        snap.box.lo[static_cast<Eigen::Index>(a)] = (*h.bounds[a])[0];
        snap.box.hi[static_cast<Eigen::Index>(a)] = (*h.bounds[a])[1];
    }
    const auto n = static_cast<std::size_t>(*h.atoms);
    if (n > 0 && !atoms_sec) fail(file, 0, fmt::format("the header says {} atoms but there is no Atoms section", n));
    const std::size_t found = atoms_sec ? atoms_sec->rows.size() : 0;
    if (found != n)
        fail(file, atoms_sec ? atoms_sec->line : 0,
             fmt::format("the Atoms section has {} lines; the header says {} atoms", found, n));

    std::vector<Atom> atoms;
    if (atoms_sec) {
        const AtomStyle style = atom_style(*atoms_sec, file);
        for (const Row& r : atoms_sec->rows) atoms.push_back(parse_atom(r, style, h, file));
    }
    // Grains are stored by atom-ID and numbered by rank, so IDs 1..N give id = atom-ID - 1.
    std::sort(atoms.begin(), atoms.end(), [](const Atom& p, const Atom& q) { return p.tag < q.tag; });
    for (std::size_t k = 1; k < atoms.size(); ++k)
        if (atoms[k].tag == atoms[k - 1].tag)
            fail(file, std::max(atoms[k].line, atoms[k - 1].line),
                 fmt::format("atom-ID {} appears twice (lines {} and {})", atoms[k].tag,
                             std::min(atoms[k].line, atoms[k - 1].line), std::max(atoms[k].line, atoms[k - 1].line)));

    Grains& g = snap.grains;
    g.resize(n);
    snap.type_label.resize(n);
    std::vector<std::size_t> line_of_grain(n);
    for (std::size_t k = 0; k < n; ++k) {
        const auto c = static_cast<Eigen::Index>(k);
        for (std::size_t a = 0; a < 3; ++a) {
            const auto ai = static_cast<Eigen::Index>(a);
            g.x(ai, c) = atoms[k].x[a];
            // As LAMMPS does: image flags mean nothing along a non-periodic axis.
            g.image(ai, c) = periodic[a] ? atoms[k].image[a] : 0;
        }
        g.type[k] = atoms[k].type;
        snap.type_label[k] = std::to_string(atoms[k].type);
        if (typed_roles) {
            if (atoms[k].type < 1 || atoms[k].type > 3)
                fail(file, atoms[k].line, fmt::format("atom type {}: the title maps types 1, 2, 3 to roles", atoms[k].type));
            g.role[k] = static_cast<Role>(atoms[k].type - 1);
        }
        line_of_grain[k] = atoms[k].line;
    }

    if (velocities_sec) {
        if (velocities_sec->rows.size() != n)
            fail(file, velocities_sec->line,
                 fmt::format("the Velocities section has {} lines; the header says {} atoms",
                             velocities_sec->rows.size(), n));
        std::vector<std::size_t> seen_on(n, 0);
        for (const Row& r : velocities_sec->rows) {
            if (r.words.size() != 4 && r.words.size() != 7)
                fail(file, r.line, fmt::format("expected 4 or 7 columns in Velocities, found {}", r.words.size()));
            const std::int64_t tag = parse_int(r.words[0], file, r.line, "atom-ID");
            const auto it = std::lower_bound(atoms.begin(), atoms.end(), tag,
                                             [](const Atom& at, std::int64_t t) { return at.tag < t; });
            if (it == atoms.end() || it->tag != tag)
                fail(file, r.line, fmt::format("velocity for atom-ID {}, which is not in the Atoms section", tag));
            const auto k = static_cast<std::size_t>(it - atoms.begin());
            if (seen_on[k] != 0)
                fail(file, r.line, fmt::format("second velocity for atom-ID {} (the first is on line {})", tag, seen_on[k]));
            seen_on[k] = r.line;
            static constexpr std::array<const char*, 3> vel_name{"vx", "vy", "vz"}, omega_name{"wx", "wy", "wz"};
            for (std::size_t a = 0; a < 3; ++a)
                g.v(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(k)) =
                    parse_double(r.words[1 + a], file, r.line, vel_name[a]);
            // Angular velocities (sphere style) are read for sense only: frictionless grains do not couple to them.
            if (r.words.size() == 7)
                for (std::size_t a = 0; a < 3; ++a) (void)parse_double(r.words[4 + a], file, r.line, omega_name[a]);
        }
        snap.has_velocities = true;
    }
    snap.has_roles = typed_roles;
    // shearcell's grains share one diameter: a sphere-style file gives it, once.
    for (std::size_t k = 0; k < atoms.size(); ++k) {
        if (atoms[k].diameter <= 0.0) break;  // atomic style
        if (std::abs(atoms[k].diameter - atoms[0].diameter) > 1e-9 * atoms[0].diameter)
            fail(file, atoms[k].line,
                 fmt::format("diameter {} differs from atom-ID {}'s {} (line {}): shearcell's grains have one "
                             "diameter", atoms[k].diameter, atoms[0].tag, atoms[0].diameter, atoms[0].line));
        snap.diameter = atoms[0].diameter;
    }
    textio::place_in_box(snap, file, line_of_grain);
    return snap;
}

std::string lammps_boundary(const Box& box) {
    return fmt::format("boundary {} {} {}", box.periodic[0] ? "p" : "f", box.periodic[1] ? "p" : "f",
                       box.periodic[2] ? "p" : "f");
}

void write_lammps_data(const Path& file, const Grains& grains, const Box& box, const Material& mat) {
    textio::check_finite(grains, box, file);
    if (!(std::isfinite(mat.diameter) && mat.diameter > 0.0 && std::isfinite(mat.mass) && mat.mass > 0.0))
        throw InputError(fmt::format("refusing to write {}: material diameter {} m and mass {} kg must be positive",
                                     file.string(), mat.diameter, mat.mass));
    for (std::size_t k = 0; k < grains.size(); ++k)
        if (grains.id[k] < 0)
            throw InputError(fmt::format("refusing to write {}: grain id {} is negative; atom-IDs (id + 1) must be "
                                         "positive", file.string(), grains.id[k]));
    const double density = mat.mass / (std::numbers::pi * std::pow(mat.diameter, 3) / 6.0);  // kg/m^3
    const std::vector<std::size_t> order = grains.id_order();
    textio::write_atomically(file, [&](std::FILE* out) {
        fmt::print(out, "LAMMPS data file {} (atom_style sphere, SI units); {}; {}\n\n", kWrittenBy,
                   lammps_boundary(box), kTypeRoles);
        fmt::print(out, "{} atoms\n3 atom types\n\n", grains.size());
        for (int a = 0; a < 3; ++a)
            fmt::print(out, "{:.17g} {:.17g} {}\n", box.lo[a], box.hi[a], bound_keyword[static_cast<std::size_t>(a)]);
        if (grains.size() == 0) return;  // LAMMPS rejects empty sections
        fmt::print(out, "\nAtoms # sphere\n\n");
        for (const std::size_t k : order) {
            const auto c = static_cast<Eigen::Index>(k);
            // Image flags on periodic axes only (LAMMPS warns about, and zeroes, the others).
            const auto image = [&](Eigen::Index a) { return box.periodic[static_cast<std::size_t>(a)] ? grains.image(a, c) : 0; };
            fmt::print(out, "{} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {} {} {}\n", grains.id[k] + 1,
                       static_cast<int>(grains.role[k]) + 1, mat.diameter, density, grains.x(0, c), grains.x(1, c),
                       grains.x(2, c), image(0), image(1), image(2));
        }
        // atom_style sphere expects angular velocities too; the grains do not rotate.
        fmt::print(out, "\nVelocities\n\n");
        for (const std::size_t k : order) {
            const auto c = static_cast<Eigen::Index>(k);
            fmt::print(out, "{} {:.17g} {:.17g} {:.17g} 0 0 0\n", grains.id[k] + 1, grains.v(0, c), grains.v(1, c),
                       grains.v(2, c));
        }
    });
}

}  // namespace shearcell
