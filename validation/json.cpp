#include "json.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <stdexcept>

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

namespace {

class Reader {
public:
    explicit Reader(std::string_view t) : t_(t) {}
    Json document() {
        Json j = value();
        space();
        if (at_ != t_.size()) fail("text after the value");
        return j;
    }

private:
    [[noreturn]] void fail(const char* what) const {
        throw std::runtime_error(fmt::format("JSON: {} at offset {}", what, at_));
    }
    void space() {
        while (at_ < t_.size() && (t_[at_] == ' ' || t_[at_] == '\n' || t_[at_] == '\r' || t_[at_] == '\t')) ++at_;
    }
    bool take(std::string_view word) {
        if (t_.substr(at_, word.size()) != word) return false;
        at_ += word.size();
        return true;
    }
    Json value() {
        space();
        if (at_ >= t_.size()) fail("unexpected end");
        const char c = t_[at_];
        if (c == '{' || c == '[') {
            const bool obj = c == '{';
            ++at_;
            Json j = obj ? Json::object() : Json::array();
            space();
            if (take(obj ? "}" : "]")) return j;
            while (true) {
                space();
                if (obj) {
                    if (at_ >= t_.size() || t_[at_] != '"') fail("expected a member name");
                    const std::string key = text();
                    space();
                    if (!take(":")) fail("expected ':'");
                    j.set(key, value());
                } else {
                    j.push(value());
                }
                space();
                if (take(",")) continue;
                if (take(obj ? "}" : "]")) return j;
                fail("expected ',' or the end of the object or array");
            }
        }
        if (c == '"') return Json::string(text());
        if (take("true")) return Json::boolean(true);
        if (take("false")) return Json::boolean(false);
        if (take("null")) return Json();
        char* end = nullptr;
        const std::string copy(t_.substr(at_, std::min<std::size_t>(64, t_.size() - at_)));
        const double v = std::strtod(copy.c_str(), &end);
        if (end == copy.c_str()) fail("expected a value");
        at_ += static_cast<std::size_t>(end - copy.c_str());
        return Json::number(v);
    }
    std::string text() {
        ++at_;  // the opening quote
        std::string out;
        while (at_ < t_.size() && t_[at_] != '"') {
            char c = t_[at_++];
            if (c == '\\') {
                if (at_ >= t_.size()) fail("unterminated escape");
                const char e = t_[at_++];
                switch (e) {
                    case 'n': c = '\n'; break;
                    case 't': c = '\t'; break;
                    case 'r': c = '\r'; break;
                    case 'u': {
                        if (at_ + 4 > t_.size()) fail("short \\u escape");
                        const unsigned long code = std::stoul(std::string(t_.substr(at_, 4)), nullptr, 16);
                        at_ += 4;
                        if (code >= 0x80) fail("\\u escape beyond ASCII (the writer emits only control characters)");
                        c = static_cast<char>(code);
                        break;
                    }
                    default: c = e;  // \" \\ \/
                }
            }
            out += c;
        }
        if (at_ >= t_.size()) fail("unterminated string");
        ++at_;
        return out;
    }
    std::string_view t_;
    std::size_t at_ = 0;
};

}  // namespace

Json Json::parse(std::string_view text) { return Reader(text).document(); }

const Json& Json::at(const std::string& key) const {
    if (kind_ != Kind::object) throw std::runtime_error(fmt::format("JSON: not an object (looking for '{}')", key));
    for (const auto& [k, v] : members_)
        if (k == key) return v;
    throw std::runtime_error(fmt::format("JSON: no member '{}'", key));
}
const Json& Json::operator[](std::size_t i) const {
    if (kind_ != Kind::array || i >= members_.size())
        throw std::runtime_error(fmt::format("JSON: no array item {}", i));
    return members_[i].second;
}
bool Json::contains(const std::string& key) const {
    if (kind_ != Kind::object) return false;
    for (const auto& m : members_)
        if (m.first == key) return true;
    return false;
}
std::size_t Json::size() const { return members_.size(); }
double Json::num() const {
    if (kind_ == Kind::null) return std::nan("");
    if (kind_ != Kind::number) throw std::runtime_error("JSON: not a number");
    return number_;
}
const std::string& Json::str() const {
    if (kind_ != Kind::string) throw std::runtime_error("JSON: not a string");
    return text_;
}
bool Json::flag() const {
    if (kind_ != Kind::boolean) throw std::runtime_error("JSON: not a boolean");
    return bool_;
}
std::vector<double> Json::nums() const {
    if (kind_ != Kind::array) throw std::runtime_error("JSON: not an array");
    std::vector<double> out;
    for (const auto& m : members_) out.push_back(m.second.num());
    return out;
}

}  // namespace shearcell::validation
