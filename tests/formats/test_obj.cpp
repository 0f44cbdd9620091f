#include <catch2/catch.hpp>

#include <string>

#include "common/data.h"
#include "fas/formats/obj.h"

TEST_CASE("readObj") {
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;

  SECTION("spot loads with the texture given beside it") {
    FAS_REQUIRE_DATA("spot/spot_triangulated.obj");
    REQUIRE(fas::readObj(fas::test::dataPath("spot/spot_triangulated.obj"),
                         fas::test::dataPath("spot/spot_texture.png"), model, report, error));
    CHECK(report.format == "obj");
    CHECK(report.vertices == 2930);
    CHECK(report.faces == 5856);
    CHECK(model.triangleCount() == 5856);
    // One output vertex per distinct (v, vt) pair: at least one per vt.
    CHECK(model.vertexCount() >= 3225);
    CHECK(model.uvs.size() == 2 * model.vertexCount());
    REQUIRE(model.images.size() == 1);
    CHECK(model.images[0].width == 1024);
    CHECK(model.images[0].height == 1024);
    REQUIRE(model.materials.size() == 1);
    CHECK(model.materials[0].base_color_image == 0);
    // The first face corner is "739/1": v 0.317288 -0.397295 0.364448, vt 0.800375 0.667457.
    // Output vertex 0 is that corner, with v flipped to the top-left origin.
    CHECK(model.triangles[0] == 0);
    CHECK(model.positions[0] == Approx(0.317288f));
    CHECK(model.positions[2] == Approx(0.364448f));
    CHECK(model.uvs[0] == Approx(0.800375f));
    CHECK(model.uvs[1] == Approx(1.f - 0.667457f));
  }
}
