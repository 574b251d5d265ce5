// The validation harness's JSON (validation/json.hpp): a staged study's runs
// file is written and read back, and `validate --reanalyze` must see the same
// numbers to the bit, so the writer's 17 digits and the reader must round-trip.
#include "validation/json.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

using shearcell::validation::Json;

TEST_CASE("the harness's JSON reads back what it wrote, every double to the bit", "[validation]") {
    const std::vector<double> xs{0.1, 1.0 / 3.0, -2.5e-300, 6.02214076e23, 4.9406564584124654e-324,
                                 std::numeric_limits<double>::max(), -0.0, 0.63445081234567891};
    Json j = Json::object();
    j.set("xs", xs).set("name", "a \"quoted\"\tline\nand \\ a \x01 control").set("on", true).set("off", false);
    j.set("nan", std::nan("")).set("nested", Json::array().push(Json::object().set("k", 3)).push(Json::array()));
    const Json back = Json::parse(j.dump());
    const std::vector<double> ys = back.at("xs").nums();
    REQUIRE(ys.size() == xs.size());
    for (std::size_t i = 0; i < xs.size(); ++i) CHECK(std::memcmp(&xs[i], &ys[i], sizeof(double)) == 0);
    CHECK(back.at("name").str() == "a \"quoted\"\tline\nand \\ a \x01 control");
    CHECK(back.at("on").flag());
    CHECK_FALSE(back.at("off").flag());
    CHECK(std::isnan(back.at("nan").num()));  // written as null
    CHECK(back.at("nested")[0].at("k").num() == 3.0);
    CHECK(back.at("nested")[1].size() == 0);
    CHECK(back.dump() == Json::parse(back.dump()).dump());
}

TEST_CASE("the harness's JSON refuses what it cannot read, naming where", "[validation]") {
    CHECK_THROWS_WITH(Json::parse("{\"a\": 1,}"), Catch::Matchers::Contains("offset 8"));
    CHECK_THROWS_WITH(Json::parse("[1, 2"), Catch::Matchers::Contains("offset 5"));
    CHECK_THROWS_WITH(Json::parse("[1, "), Catch::Matchers::Contains("unexpected end"));
    CHECK_THROWS_WITH(Json::parse("{\"a\": 1} x"), Catch::Matchers::Contains("text after the value"));
    CHECK_THROWS_WITH(Json::parse("\"open"), Catch::Matchers::Contains("unterminated string"));
    const Json j = Json::parse("{\"a\": [1, 2]}");
    CHECK_THROWS_WITH(j.at("b"), Catch::Matchers::Contains("no member 'b'"));
    CHECK_THROWS_WITH(j.at("a")[2], Catch::Matchers::Contains("no array item 2"));
    CHECK_THROWS_AS(j.at("a").str(), std::runtime_error);
}
