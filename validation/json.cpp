#include "json.hpp"

#include <cmath>
#include <fmt/format.h>

namespace shearcell::validation {

Json Json::object() {
    Json j;
    j.kind_ = Kind::object;
    return j;
}
Json Json::array() {
    Json j;
    j.kind_ = Kind::array;
    return j;
}
Json Json::number(double v) {
    Json j;
    j.kind_ = Kind::number;
    j.number_ = v;
    return j;
}
Json Json::string(std::string s) {
    Json j;
    j.kind_ = Kind::string;
    j.text_ = std::move(s);
    return j;
}
Json Json::boolean(bool b) {
    Json j;
    j.kind_ = Kind::boolean;
    j.bool_ = b;
    return j;
}
Json Json::numbers(const std::vector<double>& v) {
    Json j = array();
    for (const double x : v) j.push(number(x));
    return j;
}

Json& Json::set(const std::string& key, Json value) {
    for (auto& [k, v] : members_)
        if (k == key) {
            v = std::move(value);
            return *this;
        }
    members_.emplace_back(key, std::move(value));
    return *this;
}

Json& Json::push(Json value) {
    members_.emplace_back(std::string(), std::move(value));
    return *this;
}

namespace {

std::string quoted(const std::string& s) {
    std::string out = "\"";
    for (const char ch : s) {
        switch (ch) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\t': out += "\\t"; break;
            default:
                if (static_cast<unsigned char>(ch) < 0x20)
                    out += fmt::format("\\u{:04x}", static_cast<unsigned char>(ch));
                else
                    out += ch;
        }
    }
    return out + "\"";
}

}  // namespace

std::string Json::dump(int indent) const {
    switch (kind_) {
        case Kind::null: return "null";
        case Kind::number: return std::isfinite(number_) ? fmt::format("{:.17g}", number_) : "null";
        case Kind::string: return quoted(text_);
        case Kind::boolean: return bool_ ? "true" : "false";
        case Kind::object:
        case Kind::array: {
            const bool obj = kind_ == Kind::object;
            if (members_.empty()) return obj ? "{}" : "[]";
            // Arrays of plain numbers stay on one line.
            bool flat = !obj;
            for (const auto& m : members_) flat = flat && m.second.kind_ == Kind::number;
            const std::string pad(static_cast<std::size_t>(indent + 2), ' '), end_pad(static_cast<std::size_t>(indent), ' ');
            std::string out = obj ? "{" : "[";
            for (std::size_t i = 0; i < members_.size(); ++i) {
                out += i ? "," : "";
                out += flat ? (i ? " " : "") : "\n" + pad;
                if (obj) out += quoted(members_[i].first) + ": ";
                out += members_[i].second.dump(indent + 2);
            }
            out += flat ? "" : "\n" + end_pad;
            return out + (obj ? "}" : "]");
        }
    }
    return "null";
}

}  // namespace shearcell::validation
