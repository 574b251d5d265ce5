#pragma once
// A small JSON writer and reader for the studies' machine-readable results:
// objects keep their insertion order, numbers are written with 17 significant
// digits (so a number read back is the same double), and a non-finite number
// becomes null (JSON has no NaN; `num()` of a null is NaN).
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace shearcell::validation {

class Json {
public:
    static Json object();
    static Json array();
    static Json number(double v);
    static Json string(std::string s);
    static Json boolean(bool b);
    static Json numbers(const std::vector<double>& v);  // an array of numbers

    // Objects: set a member (replacing one of the same name). Arrays: append.
    Json& set(const std::string& key, Json value);
    Json& set(const std::string& key, double v) { return set(key, number(v)); }
    Json& set(const std::string& key, int v) { return set(key, number(v)); }
    Json& set(const std::string& key, std::int64_t v) { return set(key, number(static_cast<double>(v))); }
    Json& set(const std::string& key, const char* s) { return set(key, string(s)); }
    Json& set(const std::string& key, const std::string& s) { return set(key, string(s)); }
    Json& set(const std::string& key, bool b) { return set(key, boolean(b)); }
    Json& set(const std::string& key, const std::vector<double>& v) { return set(key, numbers(v)); }
    Json& push(Json value);

    [[nodiscard]] std::string dump(int indent = 0) const;

    // Reading (a study's runs file). parse throws std::runtime_error
    // naming the offset of the first thing it cannot read; the accessors throw
    // std::runtime_error naming the member or the kind they did not find.
    [[nodiscard]] static Json parse(std::string_view text);
    [[nodiscard]] const Json& at(const std::string& key) const;  // object member
    [[nodiscard]] bool contains(const std::string& key) const;   // an object with that member
    [[nodiscard]] const Json& operator[](std::size_t i) const;   // array item
    [[nodiscard]] std::size_t size() const;                      // array items or object members
    [[nodiscard]] double num() const;                            // number; null: NaN
    [[nodiscard]] const std::string& str() const;
    [[nodiscard]] bool flag() const;
    [[nodiscard]] std::vector<double> nums() const;  // array of numbers (or nulls)

private:
    enum class Kind { null, number, string, boolean, object, array } kind_ = Kind::null;
    double number_ = 0.0;
    std::string text_;
    bool bool_ = false;
    std::vector<std::pair<std::string, Json>> members_;  // object members or array items (empty keys)
};

}  // namespace shearcell::validation
