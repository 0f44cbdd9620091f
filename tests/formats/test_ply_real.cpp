// The real PLY files beside the checkout load with the counts their SOURCES.md gives.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "common/data.h"
#include "fas/formats/model_reader.h"
#include "fas/formats/ply.h"

namespace {

struct Loaded {
  fas::InputModel model;
  fas::ReadReport report;
  fas::PlyReadStats stats;
};

Loaded load(const std::string& relative) {
  Loaded l;
  std::string error;
  const bool ok = fas::readPly(fas::test::dataPath(relative), l.model, l.report, error, &l.stats);
  INFO(error);
  REQUIRE(ok);
  REQUIRE(l.report.file_bytes > 0);
  return l;
}

void requireFinite(const std::vector<float>& v) {
  REQUIRE(std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); }));
}

}  // namespace

TEST_CASE("readPly loads the real models with their published counts") {
  SECTION("bunny: ASCII, 35,947 vertices, 69,451 triangles, no attributes") {
    FAS_REQUIRE_DATA("bunny/bun_zipper.ply");
    const Loaded l = load("bunny/bun_zipper.ply");
    REQUIRE(l.report.format == "ply-ascii");
    REQUIRE(l.model.vertexCount() == 35947);
    REQUIRE(l.model.triangleCount() == 69451);
    REQUIRE(l.report.faces == 69451);
    REQUIRE(l.report.attributes == std::vector<std::string>{"position"});
    REQUIRE(l.report.warnings.empty());
    requireFinite(l.model.positions);
  }
  SECTION("igea: tristrips give 268,686 triangles, none degenerate, in 35,048 strips") {
    FAS_REQUIRE_DATA("igea/igea.ply");
    const Loaded l = load("igea/igea.ply");
    REQUIRE(l.report.format == "ply-binary-le");
    REQUIRE(l.model.vertexCount() == 134345);
    REQUIRE(l.stats.strip_triangles == 268686);
    REQUIRE(l.stats.degenerate_dropped == 0);
    REQUIRE(l.stats.strips == 35048);
    REQUIRE(l.report.faces == 35048);
    REQUIRE(l.model.triangleCount() == 268686);
    REQUIRE(l.report.warnings.empty());
  }
  SECTION("frag_115: 64,365 vertices, 127,229 triangles, normals and colors") {
    FAS_REQUIRE_DATA("open3d_frag115/frag_115.ply");
    const Loaded l = load("open3d_frag115/frag_115.ply");
    REQUIRE(l.model.vertexCount() == 64365);
    REQUIRE(l.model.triangleCount() == 127229);
    REQUIRE(l.report.attributes == std::vector<std::string>{"position", "normal", "color"});
    REQUIRE(l.model.normals.size() == 3 * 64365);
    REQUIRE(l.model.colors.size() == 3 * 64365);
    REQUIRE(std::all_of(l.model.colors.begin(), l.model.colors.end(), [](float c) { return c >= 0.f && c <= 1.f; }));
  }
  SECTION("sven: 45,428 surfels with radii in 0.000526..0.001562, normals and colors") {
    FAS_REQUIRE_DATA("standardcyborg_sven/Expected.ply");
    const Loaded l = load("standardcyborg_sven/Expected.ply");
    REQUIRE(l.report.format == "ply-ascii");
    REQUIRE(l.model.vertexCount() == 45428);
    REQUIRE(l.model.triangles.empty());
    REQUIRE(l.report.attributes == std::vector<std::string>{"position", "normal", "color", "radius"});
    const auto [lo, hi] = std::minmax_element(l.model.radii.begin(), l.model.radii.end());
    REQUIRE(*lo == 0.000526f);
    REQUIRE(*hi == 0.001562f);
    // The first surfel, as printed in the file.
    REQUIRE(l.model.positions[0] == -0.1253f);
    REQUIRE(l.model.normals[2] == -0.9177f);
    REQUIRE(l.model.radii[0] == 0.000627f);
  }
  SECTION("office1: 254,456 colored points") {
    FAS_REQUIRE_DATA("pcl_office1/office1.ply");
    const Loaded l = load("pcl_office1/office1.ply");
    REQUIRE(l.model.vertexCount() == 254456);
    REQUIRE(l.model.triangles.empty());
    REQUIRE(l.report.attributes == std::vector<std::string>{"position", "color"});
    requireFinite(l.model.positions);
  }
  SECTION("readModel picks this reader for PLY files") {
    FAS_REQUIRE_DATA("pcl_office1/office1.ply");
    fas::InputModel model;
    fas::ReadReport report;
    std::string error;
    REQUIRE(fas::readModel(fas::test::dataPath("pcl_office1/office1.ply"), {}, model, report, error));
    REQUIRE(report.format == "ply-binary-le");
    REQUIRE(model.vertexCount() == 254456);
    REQUIRE(report.file_bytes == 3817085);
  }
}
