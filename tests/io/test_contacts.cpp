// The contact list of a frame (io/contacts_io.hpp, output.contacts): the
// pairs that touch, their overlap, the contact law's force and the branch
// vector, across a periodic boundary too.
#include "shearcell/io/contacts_io.hpp"

#include "support/scenes.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>
#include <filesystem>

using namespace shearcell;
namespace fs = std::filesystem;

TEST_CASE("a frame's contact list holds the touching pairs with the law's force", "[contacts]") {
    const Material mat = test::paper_material();
    const double d = mat.diameter, side = 10 * d;
    Scene s = test::empty_scene(4, test::cube(side, {true, true, true}), mat);
    s.grains.x.col(0) = Eigen::Vector3d(5 * d, 5 * d, 5 * d);
    s.grains.x.col(1) = Eigen::Vector3d(5.99 * d, 5 * d, 5 * d);         // delta = 0.01 with grain 0
    s.grains.x.col(2) = Eigen::Vector3d(0.02 * d, 2 * d, 2 * d);          // across x = 0 from grain 3:
    s.grains.x.col(3) = Eigen::Vector3d(side - 0.96 * d, 2 * d, 2 * d);   // r = 0.98 d, delta = 0.02
    const Engine engine(std::move(s), test::settings(1e-6, 0.3 * d));
    const fs::path file = fs::path(test::scratch_dir("contacts")) / "c.h5";
    {
        const h5::File f(file, h5::File::Mode::create_truncate);
        write_contacts(f.root().create_group("frame"), engine);
    }
    const h5::File f(file, h5::File::Mode::read_only);
    const h5::Group c = f.root().open_group("frame/contacts");
    REQUIRE(c.read_ints("id_i") == std::vector<std::int64_t>{0, 2});
    REQUIRE(c.read_ints("id_j") == std::vector<std::int64_t>{1, 3});
    const std::vector<double> delta = c.read_doubles("overlap"), force = c.read_doubles("normal_force"),
                              branch = c.read_doubles("branch");
    SHEARCELL_CHECK_CLOSE(delta[0], 0.01, 1e-12);
    SHEARCELL_CHECK_CLOSE(delta[1], 0.02, 1e-12);
    // Eq. 1: |F| = k d delta.
    SHEARCELL_CHECK_CLOSE(force[0], mat.stiffness * d * 0.01, 1e-12);
    SHEARCELL_CHECK_CLOSE(force[1], mat.stiffness * d * 0.02, 1e-12);
    // x_i - x_j, minimum image: grain 0 is left of grain 1; grain 2 is right of grain 3 through x = 0.
    SHEARCELL_CHECK_CLOSE(branch[0], -0.99 * d, 1e-12);
    SHEARCELL_CHECK_CLOSE(branch[3], 0.98 * d, 1e-12);
    CHECK(c.attr_string_of("normal_force", "unit") == "N");
}
