#pragma once
// The contact laws a run can use, chosen by material.contact. A ContactModel
// holds one of them by value; code that runs a pair loop visits it once per
// call (with_law), outside the loop, so each loop is compiled for one law and
// has no virtual call or branch on the law inside it.
//
// Adding a law (notes/ARCHITECTURE.md, "Add a contact law"): write its value
// type in contact/ (contact/hertz.hpp is the worked example), add it to the
// variant and one line to make_contact_model, and give its parameters keys in
// Material and src/io/config_table.hpp.
#include "shearcell/contact/hertz.hpp"
#include "shearcell/contact/linear_spring.hpp"
#include "shearcell/core/material.hpp"

#include <array>
#include <string_view>
#include <utility>
#include <variant>

namespace shearcell {

using ContactModel = std::variant<LinearSpring, HertzContact>;

// The law named by m.contact with m's parameters. Throws InputError naming the
// key for a name that is not a law.
ContactModel make_contact_model(const Material& m);

// The names material.contact accepts, in the variant's order.
inline constexpr std::array<std::string_view, std::variant_size_v<ContactModel>> contact_law_names() {
    return []<std::size_t... I>(std::index_sequence<I...>) {
        return std::array<std::string_view, sizeof...(I)>{std::variant_alternative_t<I, ContactModel>::name...};
    }(std::make_index_sequence<std::variant_size_v<ContactModel>>{});
}

// fn(law) with the law the model holds, as its own type.
template <class Fn>
decltype(auto) with_law(const ContactModel& model, Fn&& fn) {
    return std::visit(std::forward<Fn>(fn), model);
}

[[nodiscard]] inline double diameter(const ContactModel& model) {
    return with_law(model, [](const auto& law) { return law.diameter(); });
}

// N/m: k for eq. 1, the tangent stiffness at material.hertz_overlap for Hertz.
[[nodiscard]] inline double scale_stiffness(const ContactModel& model) {
    return with_law(model, [](const auto& law) { return law.scale_stiffness(); });
}
[[nodiscard]] inline double scale_stiffness(const Material& m) { return scale_stiffness(make_contact_model(m)); }

}  // namespace shearcell
