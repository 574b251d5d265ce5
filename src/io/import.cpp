#include "shearcell/io/import.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/lammps_data.hpp"
#include "shearcell/io/xyz.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <set>
#include <string>

namespace shearcell {

namespace {

FileFormat format_from_extension(const std::filesystem::path& file) {
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".xyz" || ext == ".extxyz") return FileFormat::xyz;
    if (ext == ".data" || ext == ".lmp" || ext == ".lammps") return FileFormat::lammps;
    throw InputError(fmt::format("scene.import.file = \"{}\": cannot tell the format from the extension '{}' "
                                 "(.xyz/.extxyz or .data/.lmp/.lammps); set scene.import.format to \"xyz\" or "
                                 "\"lammps\"",
                                 file.string(), ext));
}

// At most a screenful, for messages.
std::string list_labels(const std::set<std::string>& labels) {
    std::string out;
    std::size_t shown = 0;
    for (const auto& l : labels) {
        if (shown == 20) return out + ", ...";
        out += (shown++ == 0 ? "'" : ", '") + l + "'";
    }
    return out;
}

// A grain is matched by its label (XYZ species, or the type as text) or by its
// integer type, so a species file can be mapped either way. Without
// type_roles, a file that carries roles (an XYZ `role` column) keeps them.
void assign_roles(Snapshot& snap, const std::map<std::string, Role>& type_roles,
                  const std::filesystem::path& file) {
    if (type_roles.empty() && snap.has_roles) return;  // the file's own role column (shearcell's XYZ export)
    std::set<std::string> used, present;
    Grains& g = snap.grains;
    for (std::size_t k = 0; k < g.size(); ++k) {
        const std::string& label = snap.type_label[k];
        const std::string type_text = std::to_string(g.type[k]);
        present.insert(label);
        present.insert(type_text);
        const auto by_label = type_roles.find(label);
        const auto by_type = type_roles.find(type_text);
        if (by_label != type_roles.end() && by_type != type_roles.end() && by_label->second != by_type->second)
            throw InputError(fmt::format("scene.import.type_roles: grain id {} in {} is '{}' ({}) and type '{}' "
                                         "({}); give it one role",
                                         g.id[k], file.string(), label, role_name(by_label->second), type_text,
                                         role_name(by_type->second)));
        const auto match = by_label != type_roles.end() ? by_label : by_type;
        g.role[k] = match != type_roles.end() ? match->second : Role::free;
        if (by_label != type_roles.end()) used.insert(label);
        if (by_type != type_roles.end()) used.insert(type_text);
    }
    for (const auto& [label, role] : type_roles)
        if (!used.contains(label))
            throw InputError(fmt::format("scene.import.type_roles: '{}' = \"{}\" matches no grain in {} (a typo?); "
                                         "the file has {}",
                                         label, role_name(role), file.string(),
                                         present.empty() ? std::string("no grains") : list_labels(present)));
}

}  // namespace

Snapshot import_configuration(const ImportSceneConfig& cfg, const std::filesystem::path& base_dir) {
    if (cfg.file.empty()) throw InputError("scene.import.file is not set");
    const std::filesystem::path file = cfg.file.is_absolute() ? cfg.file : base_dir / cfg.file;
    const FileFormat format = cfg.format == FileFormat::automatic ? format_from_extension(file) : cfg.format;
    Snapshot snap = format == FileFormat::xyz ? read_xyz(file) : read_lammps_data(file, cfg.periodic);
    assign_roles(snap, cfg.type_roles, file);
    if (snap.grains.count(Role::free) == 0)
        throw InputError(fmt::format("{}: none of its {} grains is free after scene.import.type_roles; there is "
                                     "nothing to simulate",
                                     file.string(), snap.grains.size()));
    return snap;
}

}  // namespace shearcell
