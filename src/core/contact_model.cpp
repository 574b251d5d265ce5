#include "shearcell/core/contact_model.hpp"

#include "shearcell/core/error.hpp"

#include <fmt/format.h>

namespace shearcell {

ContactModel make_contact_model(const Material& m) {
    if (m.contact == LinearSpring::name) return LinearSpring{m.stiffness, m.diameter};
    if (m.contact == HertzContact::name) return HertzContact{m.hertz_stiffness, m.diameter, m.hertz_overlap};
    std::string names;
    for (const std::string_view n : contact_law_names()) names += fmt::format("{}\"{}\"", names.empty() ? "" : ", ", n);
    throw InputError(fmt::format("material.contact = \"{}\": not a contact law (one of {})", m.contact, names));
}

}  // namespace shearcell
