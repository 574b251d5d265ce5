#pragma once
// One tolerance helper for all tests (after OpenMM's ASSERT_EQUAL_TOL): values
// agree when |a - b| <= tol * max(|a|, |b|, floor). The floor keeps a relative
// tolerance meaningful near zero. For arrays it reports the worst element.
#include <cstddef>
#include <span>
#include <string>

namespace shearcell::test {

struct Comparison {
    bool ok;
    double worst_error;     // |a - b| / max(|a|, |b|, floor) at the worst element
    std::size_t worst_index;
    double a, b;            // the values at the worst element
    [[nodiscard]] std::string describe() const;
};

[[nodiscard]] Comparison compare(double a, double b, double tol, double floor = 1.0);
[[nodiscard]] Comparison compare(std::span<const double> a, std::span<const double> b, double tol,
                                 double floor = 1.0);

// A fresh, empty directory under the build tree for one test. ctest runs
// each test case in its own process, in parallel: a name per test case (two
// sharing one remove each other's files).
[[nodiscard]] std::string scratch_dir(const std::string& name);

}  // namespace shearcell::test

// CHECK_CLOSE(a, b, tol[, floor]): fails with the worst element described.
#define SHEARCELL_CHECK_CLOSE(...)                                          \
    do {                                                                    \
        const auto shearcell_cmp_ = ::shearcell::test::compare(__VA_ARGS__); \
        INFO(shearcell_cmp_.describe());                                    \
        CHECK(shearcell_cmp_.ok);                                           \
    } while (false)
