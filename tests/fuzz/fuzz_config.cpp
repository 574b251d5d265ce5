// The TOML config loader with --set overrides: the input is a config, and
// after a line "#--set" each further line is one override (key=value).
#include "fuzz_input.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/config.hpp"

#include <string>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const std::size_t cut = text.find("\n#--set\n");
    std::vector<std::string> overrides;
    if (cut != std::string_view::npos) {
        std::string_view rest = text.substr(cut + 8);
        while (!rest.empty()) {
            const std::size_t nl = rest.find('\n');
            overrides.emplace_back(rest.substr(0, nl));
            if (nl == std::string_view::npos) break;
            rest.remove_prefix(nl + 1);
        }
    }
    try {
        const shearcell::Config cfg = shearcell::parse_config(text.substr(0, cut), "fuzz.toml", overrides);
        // What is accepted must write out and read back to the same config.
        const std::string again = shearcell::to_toml(cfg);
        if (shearcell::to_toml(shearcell::parse_config(again, "fuzz.toml")) != again) __builtin_trap();
    } catch (const shearcell::InputError&) {
    }
    return 0;
}
