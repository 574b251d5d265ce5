// The one place TOML becomes a Config. Every key is declared once, in describe();
// the reader, the writer (to_toml) and the markdown key table are visitors over
// that table, so a key cannot be parsed without also being dumped and documented.
#include "shearcell/io/config.hpp"
#include "shearcell/io/safe_file.hpp"
#include "shearcell/io/toml_text.hpp"

#include "shearcell/core/contact_model.hpp"
#include "shearcell/core/error.hpp"
#include "config_table.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <concepts>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <variant>

namespace shearcell {

// Floats are written here, shortest round-trip form, because toml++'s printer
// pads them to 17 digits (lossless but unreadable: 9.8100000000000005).
std::string toml_text(const toml::node& n) {
    if (const auto* f = n.as_floating_point()) {
        const double x = f->get();
        if (std::isnan(x)) return "nan";
        std::string t = config_detail::number_text(x);
        if (std::isfinite(x) && t.find_first_of(".e") == std::string::npos) t += ".0";
        return t;
    }
    if (const auto* t = n.as_table(); t != nullptr && !t->is_inline()) return "{...}";
    constexpr auto flags = toml::toml_formatter::default_flags & ~toml::format_flags::allow_literal_strings;
    std::ostringstream os;
    n.visit([&os, flags](const auto& x) { os << toml::toml_formatter{x, flags}; });
    return os.str();
}

namespace {

using namespace config_detail;
constexpr std::string_view kOverrideSource = "--set";

// ---- field <-> TOML node, shared by the writer and the markdown table ------

toml::value<double> to_node(double x) { return toml::value<double>{x}; }
// time.dt: its number, or "auto".
std::string toml_text_of(const TimeStep& t) {
    return t.automatic ? std::string("\"auto\"") : toml_text(toml::value<double>{t.value});
}
template <Integer I>
toml::value<std::int64_t> to_node(I x) {
    // TOML integers are int64; seeds above 2^63 cannot be written.
    return toml::value<std::int64_t>{static_cast<std::int64_t>(x)};
}
toml::value<bool> to_node(bool b) { return toml::value<bool>{b}; }
template <Named E>
toml::value<std::string> to_node(E e) {
    return toml::value<std::string>{std::string(name_of(e))};
}
toml::value<std::string> to_node(const Path& p) { return toml::value<std::string>{p.string()}; }
toml::value<std::string> to_node(const std::string& s) { return toml::value<std::string>{s}; }
toml::table to_node(const RoleMap& roles) {
    toml::table t;
    for (const auto& [label, role] : roles) t.insert_or_assign(label, std::string(name_of(role)));
    t.is_inline(true);
    return t;
}
toml::array to_node(const Periodic& p) { return toml::array{p[0], p[1], p[2]}; }
toml::value<std::string> to_node(const Neighbors& n) { return toml::value<std::string>{analysis::to_string(n)}; }
toml::array to_node(const PhaseList& phases) {
    toml::array a;
    for (const CellPhase& p : phases) a.push_back(phase_text(p));
    return a;
}

// A field's value as TOML text (the writer's and the markdown table's).
template <class T>
std::string value_text(const T& field) {
    return toml_text(to_node(field));
}
std::string value_text(const TimeStep& t) { return toml_text_of(t); }

bool is_bare_key(std::string_view s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '_' || ch == '-';
    });
}
std::string key_text(std::string_view k) {
    return is_bare_key(k) ? std::string(k) : toml_text(toml::value<std::string>{std::string(k)});
}
std::string join(std::string_view prefix, std::string_view k) {
    return prefix.empty() ? key_text(k) : std::string(prefix) + "." + key_text(k);
}

// "file: key = value: why (line N)"; "(from --set)" for a command-line value.
std::string message(std::string_view file, std::string_view key, const toml::node* n, std::string_view why) {
    std::string out = std::string(file) + ": " + std::string(key);
    const bool section = n != nullptr && n->is_table() && !n->as_table()->is_inline();
    if (n != nullptr && !section) out += " = " + toml_text(*n);
    out += ": " + std::string(why);
    if (n != nullptr) {
        const auto& src = n->source();
        if (src.path && *src.path == kOverrideSource)
            out += " (from --set)";
        else if (src.begin.line > 0)
            out += " (line " + std::to_string(src.begin.line) + ")";
    }
    return out;
}

// ---- visitors --------------------------------------------------------------

// Every key path, and the section tables above them.
struct KeyIndex {
    std::set<std::string, std::less<>> leaves, sections;

    KeyIndex() {
        Config defaults;
        describe(defaults, *this);
    }
    template <class T>
    void operator()(T&, std::string_view key, std::string_view, Range, std::string_view) {
        leaves.emplace(key);
        for (auto dot = key.find('.'); dot != std::string_view::npos; dot = key.find('.', dot + 1))
            sections.emplace(key.substr(0, dot));
    }
};

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    std::iota(row.begin(), row.end(), std::size_t{0});
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0u : 1u)});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string last_part(std::string_view key) {
    const auto dot = key.rfind('.');
    return std::string(dot == std::string_view::npos ? key : key.substr(dot + 1));
}

// A known key within edit distance 2, else one with the same last part (a key
// written in the wrong table); "" when nothing is close.
std::string suggestion(std::string_view key, const KeyIndex& idx) {
    std::string best;
    std::size_t best_d = 3;
    for (const auto* set : {&idx.leaves, &idx.sections})
        for (const auto& known : *set)
            if (const auto d = edit_distance(key, known); d < best_d) {
                best_d = d;
                best = known;
            }
    if (best.empty())
        for (const auto& known : idx.leaves)
            if (last_part(known) == last_part(key)) return known;
    return best;
}

// Unknown keys anywhere are errors; an unknown table is reported by its first
// key, so the message shows the full dotted path the user wrote.
void check_keys(const toml::table& t, const std::string& prefix, const KeyIndex& idx, std::string_view file) {
    for (auto&& [k, n] : t) {
        std::string key = join(prefix, k.str());
        if (idx.leaves.contains(key)) continue;
        if (idx.sections.contains(key)) {
            if (const auto* sub = n.as_table()) {
                check_keys(*sub, key, idx, file);
                continue;
            }
            throw InputError(message(file, key, &n, "expected a table of keys"));
        }
        const toml::node* leaf = &n;
        while (const auto* sub = leaf->as_table()) {
            if (sub->empty() || sub->is_inline()) break;
            key = join(key, sub->cbegin()->first.str());
            leaf = &sub->cbegin()->second;
        }
        std::string why = leaf->is_table() && !leaf->as_table()->is_inline() ? "unknown table" : "unknown key";
        if (const auto near = suggestion(key, idx); !near.empty()) why += " (did you mean " + near + "?)";
        throw InputError(message(file, key, leaf, why));
    }
}

class Reader {
public:
    Reader(const toml::table& root, std::string_view file) : root_(root), file_(file) {}

    template <class T>
    void operator()(T& field, std::string_view key, std::string_view, Range range, std::string_view) {
        if (const toml::node* n = toml::at_path(root_, key).node()) read(*n, field, key, range);
    }

private:
    [[noreturn]] void fail(std::string_view key, const toml::node& n, std::string_view why) const {
        throw InputError(message(file_, key, &n, why));
    }
    void check(std::string_view key, const toml::node& n, double x, Range r) const {
        if (!r.contains(x)) fail(key, n, r.lo == r.hi ? "must be " + number_text(r.lo) : "must be " + r.text());
    }

    void read(const toml::node& n, double& out, std::string_view key, Range r) const {
        double x = 0.0;
        if (const auto* f = n.as_floating_point())
            x = f->get();
        else if (const auto* i = n.as_integer())
            x = static_cast<double>(i->get());
        else
            fail(key, n, "expected a number");
        if (!std::isfinite(x)) fail(key, n, "must be finite");
        check(key, n, x, r);
        out = x;
    }
    void read(const toml::node& n, TimeStep& out, std::string_view key, Range r) const {
        if (const auto* s = n.as_string()) {
            if (s->get() != "auto") fail(key, n, "expected a number (s) or \"auto\"");
            out.automatic = true;
            return;
        }
        double x = 0.0;
        read(n, x, key, r);
        out = x;
    }
    template <Integer I>
    void read(const toml::node& n, I& out, std::string_view key, Range r) const {
        const auto* i = n.as_integer();
        if (i == nullptr) fail(key, n, n.is_floating_point() ? "expected an integer, not a float" : "expected an integer");
        check(key, n, static_cast<double>(i->get()), r);  // every range fits in I
        out = static_cast<I>(i->get());
    }
    void read(const toml::node& n, bool& out, std::string_view key, Range) const {
        const auto* b = n.as_boolean();
        if (b == nullptr) fail(key, n, "expected true or false");
        out = b->get();
    }
    template <Named E>
    void read(const toml::node& n, E& out, std::string_view key, Range) const {
        const auto* s = n.as_string();
        const auto e = s != nullptr ? parse_name<E>(s->get()) : std::nullopt;
        if (!e) fail(key, n, (s != nullptr ? "must be one of " : "expected a string, one of ") + choices<E>());
        out = *e;
    }
    // A name checked where its meaning lives (material.contact: check_consistency).
    void read(const toml::node& n, std::string& out, std::string_view key, Range) const {
        const auto* s = n.as_string();
        if (s == nullptr) fail(key, n, "expected a string");
        out = s->get();
    }
    void read(const toml::node& n, Path& out, std::string_view key, Range) const {
        const auto* s = n.as_string();
        if (s == nullptr) fail(key, n, "expected a string (a file path)");
        out = s->get();
    }
    void read(const toml::node& n, RoleMap& out, std::string_view key, Range r) const {
        const auto* t = n.as_table();
        if (t == nullptr) fail(key, n, "expected a table of type label = role");
        out.clear();
        for (auto&& [label, role_node] : *t) {
            const std::string sub = join(key, label.str());
            if (label.str().empty()) fail(sub, role_node, "empty type label");
            Role role{};
            read(role_node, role, sub, r);
            out[std::string(label.str())] = role;
        }
    }
    void read(const toml::node& n, Neighbors& out, std::string_view key, Range) const {
        const auto* s = n.as_string();
        if (s == nullptr) fail(key, n, "expected a string: voronoi-weighted, voronoi, cutoff:R or nearest:K");
        try {
            out = analysis::parse_neighbor_definition(s->get(), std::string(key) + " = \"" + s->get() + "\"");
        } catch (const InputError& e) {
            fail(key, n, e.what());
        }
    }
    void read(const toml::node& n, PhaseList& out, std::string_view key, Range) const {
        const auto* a = n.as_array();
        if (a == nullptr || !a->is_homogeneous<std::string>())
            fail(key, n, "expected an array of phase names, e.g. [\"deposit\", \"cut\", \"compress\", \"shear\"]");
        out.clear();
        for (std::size_t i = 0; i < a->size(); ++i) {
            const auto parsed = parse_phase(a->get(i)->as_string()->get());
            if (const auto* why = std::get_if<std::string>(&parsed)) fail(key, n, fmt_phase_error(i, *why));
            out.push_back(std::get<CellPhase>(parsed));
        }
        // The cell exists only after deposit and cut, and is loaded only after
        // compress: those three come first, once.
        const std::array<PhaseKind, 3> prefix{PhaseKind::deposit, PhaseKind::cut, PhaseKind::compress};
        for (std::size_t i = 0; i < out.size(); ++i) {
            const bool early = i < prefix.size();
            if (early ? out[i].kind != prefix[i]
                      : out[i].kind != PhaseKind::shear && out[i].kind != PhaseKind::relax)
                fail(key, n, fmt_phase_error(i, early ? "the timeline starts \"deposit\", \"cut\", \"compress\""
                                                      : "after compress come only \"shear\" and \"relax\" phases"));
        }
        if (out.size() < prefix.size())
            fail(key, n, "the timeline starts \"deposit\", \"cut\", \"compress\"");
    }
    static std::string fmt_phase_error(std::size_t i, std::string_view why) {
        return "phase " + std::to_string(i + 1) + ": " + std::string(why);
    }
    void read(const toml::node& n, Periodic& out, std::string_view key, Range) const {
        const auto* a = n.as_array();
        if (a == nullptr || a->size() != 3 || !a->is_homogeneous<bool>())
            fail(key, n, "expected an array of 3 booleans (x, y, z)");
        for (std::size_t i = 0; i < 3; ++i) out[i] = a->get(i)->as_boolean()->get();
    }

    const toml::table& root_;
    std::string_view file_;
};

// Writes keys in table order, one [section] header per run of keys; describe()
// must keep each section's keys together (the round-trip test would fail).
struct Writer {
    std::string text;
    std::string section;
    std::set<std::string, std::less<>> written{""};

    template <class T>
    void operator()(const T& field, std::string_view key, std::string_view, Range, std::string_view) {
        const auto dot = key.rfind('.');
        const std::string_view sec = dot == std::string_view::npos ? "" : key.substr(0, dot);
        if (sec != section) {
            if (!written.emplace(sec).second)
                throw std::logic_error("config describe(): keys of [" + std::string(sec) + "] are not together");
            section = sec;
            text += "\n[" + section + "]\n";
        }
        text += std::string(key.substr(dot + 1)) + " = " + value_text(field) + "\n";
    }
};

class Markdown {
public:
    std::string text =
        "| key | type | unit | default | allowed | meaning |\n"
        "|-----|------|------|---------|---------|---------|\n";

    template <class T>
    void operator()(const T& field, std::string_view key, std::string_view unit, Range range,
                    std::string_view meaning) {
        const auto [type, allowed] = kind(field, range);
        text += "| `" + std::string(key) + "` | " + type + " | " + (unit.empty() ? "-" : std::string(unit)) +
                " | `" + value_text(field) + "` | " + allowed + " | " + std::string(meaning) + " |\n";
    }

private:
    using Pair = std::pair<std::string, std::string>;
    static Pair kind(double, Range r) { return {"float", r.text()}; }
    static Pair kind(const TimeStep&, Range r) { return {"float or \"auto\"", r.text() + " or \"auto\""}; }
    template <Integer I>
    static Pair kind(I, Range r) { return {"integer", r.text()}; }
    static Pair kind(bool, Range) { return {"boolean", "true, false"}; }
    template <Named E>
    static Pair kind(E, Range) { return {"string", choices<E>()}; }
    static Pair kind(const Path&, Range) { return {"string", "a file path"}; }
    static Pair kind(const std::string&, Range) { return {"string", "a name (see meaning)"}; }
    static Pair kind(const RoleMap&, Range) { return {"table", "label = " + choices<Role>()}; }
    static Pair kind(const Periodic&, Range) { return {"array", "3 booleans"}; }
    static Pair kind(const Neighbors&, Range) { return {"string", "voronoi-weighted, voronoi, cutoff:R, nearest:K"}; }
    static Pair kind(const PhaseList&, Range) {
        return {"array", "deposit, cut, compress, then shear, shear:N, relax"};
    }
};

// ---- overrides ---------------------------------------------------------------

std::string trim(std::string_view s) {
    const auto b = s.find_first_not_of(" \t");
    if (b == std::string_view::npos) return {};
    return std::string(s.substr(b, s.find_last_not_of(" \t") - b + 1));
}

// "dotted.key=value" with the value in TOML. A bare word (scene.kind=import)
// is taken as a string: a shell user would not think to type the quotes.
toml::table parse_override(std::string_view text, std::string_view file) {
    const auto eq = text.find('=');
    const std::string key = trim(text.substr(0, eq));
    const auto bad = [&](std::string_view why) {
        return InputError(std::string(file) + ": --set " + std::string(text) + ": " + std::string(why));
    };
    if (eq == std::string_view::npos || key.empty()) throw bad("expected dotted.key=value");
    const std::string value = trim(text.substr(eq + 1));
    try {
        return toml::parse(key + " = " + value, kOverrideSource);
    } catch (const toml::parse_error&) {
    }
    try {
        return toml::parse(key + " = " + toml_text(toml::value<std::string>{value}), kOverrideSource);
    } catch (const toml::parse_error& e) {
        throw bad(e.description());
    }
}

// Tables merge key by key (so --set scene.import.type_roles.3=fixed adds one
// label); anything else replaces what the file had.
void merge(toml::table& dst, toml::table& src) {
    for (auto&& [k, n] : src) {
        if (auto* s = n.as_table())
            if (auto* d = dst.get_as<toml::table>(k.str())) {
                merge(*d, *s);
                continue;
            }
        dst.insert_or_assign(k, std::move(n));
    }
}

void check_consistency(const Config& c, std::string_view file) {
    try {
        (void)make_contact_model(c.material);
    } catch (const InputError& e) {
        throw InputError(std::string(file) + ": " + e.what());
    }
    // Each law reads its own stiffness: a value given for the other law's would be ignored.
    const Material defaults;
    if (c.material.contact == HertzContact::name && c.material.stiffness != defaults.stiffness)
        throw InputError(fmt::format("{}: material.stiffness = {} is the linear law's k; with material.contact = "
                                     "\"hertz\" the stiffness is material.hertz_stiffness (k_h, N/m^1.5)",
                                     file, c.material.stiffness));
    if (c.material.contact == LinearSpring::name &&
        (c.material.hertz_stiffness != defaults.hertz_stiffness || c.material.hertz_overlap != defaults.hertz_overlap))
        throw InputError(fmt::format("{}: material.hertz_stiffness and material.hertz_overlap belong to the Hertz law; "
                                     "set material.contact = \"hertz\" to use them, or material.stiffness for the "
                                     "linear law", file));
    if (c.scene.kind == SceneKind::import && c.scene.import.file.empty())
        throw InputError(std::string(file) + ": scene.import.file = \"\": required when scene.kind = \"import\"");
}

}  // namespace

Config parse_config(std::string_view toml_text, const std::filesystem::path& source,
                    const std::vector<std::string>& overrides) {
    const std::string file = source.empty() ? std::string("<config>") : source.string();
    toml::table root;
    try {
        root = toml::parse(toml_text, std::string_view(file));
    } catch (const toml::parse_error& e) {
        throw InputError(file + ":" + std::to_string(e.source().begin.line) + ":" +
                         std::to_string(e.source().begin.column) + ": TOML syntax error: " +
                         std::string(e.description()));
    }
    const KeyIndex index;
    check_keys(root, "", index, file);
    for (const auto& text : overrides) {
        toml::table doc = parse_override(text, file);
        check_keys(doc, "", index, file);
        merge(root, doc);
    }

    Config cfg;
    Reader reader(root, file);
    describe(cfg, reader);
    check_consistency(cfg, file);
    cfg.source = source;
    return cfg;
}

Config load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw InputError(file.string() + ": config file not found (or not a regular file)");
    (void)checked_input_size(file, std::uintmax_t{16} << 20, "the config file");
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(file.string() + ": cannot open config file");
    std::ostringstream text;
    text << in.rdbuf();
    return parse_config(text.str(), file, overrides);
}

std::string to_toml(const Config& cfg) {
    Config copy = cfg;  // describe() takes a mutable Config because the reader fills one
    Writer writer;
    writer.text = "# shearcell resolved config: every key, defaults included\n";
    describe(copy, writer);
    return writer.text;
}

std::string describe_keys_markdown() {
    Config defaults;
    Markdown table;
    describe(defaults, table);
    return table.text;
}

}  // namespace shearcell
