#pragma once
// A TOML node as TOML text on one line (floats in shortest round-trip form),
// as the config's messages, its dump and the ensemble's --set strings write it.
#include <string>
#include <toml++/toml.h>

namespace shearcell {

[[nodiscard]] std::string toml_text(const toml::node& n);

}  // namespace shearcell
