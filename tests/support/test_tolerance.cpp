// The tolerance helper must be able to fail: a helper that always passes makes
// every test built on it worthless.
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

using shearcell::test::compare;

TEST_CASE("tolerance helper: relative agreement above the floor", "[support]") {
    CHECK(compare(1.0e6, 1.0e6 * (1 + 1e-9), 1e-8).ok);
    CHECK_FALSE(compare(1.0e6, 1.0e6 * (1 + 1e-7), 1e-8).ok);
}

TEST_CASE("tolerance helper: the floor sets the absolute scale near zero", "[support]") {
    CHECK(compare(1e-12, 2e-12, 1e-9, 1.0).ok);       // both tiny against a floor of 1
    CHECK_FALSE(compare(1e-12, 2e-12, 1e-9, 1e-12).ok);  // floor as small as the values
}

TEST_CASE("tolerance helper: NaN never agrees, worst element is reported", "[support]") {
    CHECK_FALSE(compare(NAN, NAN, 1.0).ok);
    const std::vector<double> a{1.0, 2.0, 3.0}, b{1.0, 2.5, 3.0};
    const auto c = compare(a, b, 1e-3);
    CHECK_FALSE(c.ok);
    CHECK(c.worst_index == 1);
    CHECK(c.worst_error == Approx(0.2));
}
