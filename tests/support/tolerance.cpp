#include "support/tolerance.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace shearcell::test {

std::string Comparison::describe() const {
    std::ostringstream os;
    os.precision(17);
    os << (ok ? "agree" : "DIFFER") << ": worst element " << worst_index << ": " << a << " vs " << b
       << " (scaled error " << worst_error << ")";
    return os.str();
}

Comparison compare(double a, double b, double tol, double floor) {
    return compare(std::span<const double>(&a, 1), std::span<const double>(&b, 1), tol, floor);
}

Comparison compare(std::span<const double> a, std::span<const double> b, double tol, double floor) {
    if (a.size() != b.size()) throw std::invalid_argument("compare: sizes differ");
    Comparison c{true, 0.0, 0, 0.0, 0.0};
    for (std::size_t i = 0; i < a.size(); ++i) {
        const double scale = std::max({std::abs(a[i]), std::abs(b[i]), floor});
        double err = std::abs(a[i] - b[i]) / scale;
        if (std::isnan(err)) err = INFINITY;  // NaN never agrees with anything
        if (i == 0 || err > c.worst_error) c = {true, err, i, a[i], b[i]};
    }
    c.ok = a.empty() || c.worst_error <= tol;
    return c;
}

std::string scratch_dir(const std::string& name) {
    const std::filesystem::path dir = std::filesystem::path(SHEARCELL_TEST_TMP) / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir.string();
}

}  // namespace shearcell::test
