#include <catch2/catch.hpp>

#include <string>

#include "common/data.h"
#include "fas/formats/gltf_reader.h"

TEST_CASE("readGltf") {
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;

  SECTION("the Khronos Duck GLB loads with its normals, UVs and embedded texture") {
    FAS_REQUIRE_DATA("duck/Duck.glb");
    REQUIRE(fas::readGltf(fas::test::dataPath("duck/Duck.glb"), model, report, error));
    CHECK(report.format == "glb");
    CHECK(report.vertices == 2399);
    CHECK(model.vertexCount() == 2399);
    CHECK(model.triangleCount() == 4212);
    CHECK(report.triangles == 4212);
    CHECK(model.normals.size() == 3 * 2399);
    CHECK(model.uvs.size() == 2 * 2399);
    CHECK(model.colors.empty());
    REQUIRE(model.materials.size() == 1);
    CHECK(model.triangle_materials.empty());
    REQUIRE(model.materials[0].base_color_image == 0);
    REQUIRE(model.images.size() == 1);
    CHECK(model.images[0].width > 0);
    CHECK(model.images[0].rgba.size() == size_t(model.images[0].width) * model.images[0].height * 4);
    // Normals come out unit length after the node transform (the Duck's node scales by 0.01).
    for (size_t v = 0; v < model.vertexCount(); ++v) {
      const float* n = &model.normals[3 * v];
      REQUIRE(std::abs(n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1.f) < 1e-4f);
    }
  }
}
