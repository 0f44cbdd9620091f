#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <string>

#include "common/data.h"
#include "common/scratch_dir.h"
#include "common/synthetic.h"
#include "fas/data/color.h"
#include "fas/formats/image.h"
#include "fas/formats/io.h"
#include "fas/formats/obj.h"

using Catch::Matchers::StartsWith;

namespace {

// Writes `text` to the file `name` in `dir` and returns its path.
std::string writeIn(const fas::test::ScratchDir& dir, const std::string& name, const std::string& text) {
  const std::string p = dir.file(name);
  std::string error;
  REQUIRE(fas::writeFileAtomic(p, text.data(), text.size(), error));
  return p;
}

void makeDirIn(const fas::test::ScratchDir& dir, const std::string& name) {
  REQUIRE(mkdir(dir.file(name).c_str(), 0700) == 0);
}

// 2x1 texture: red, blue.
std::string texturePng() {
  const uint8_t texels[8] = {255, 0, 0, 255, 0, 0, 255, 255};
  std::vector<uint8_t> png;
  std::string error;
  REQUIRE(fas::encodePng(texels, 2, 1, 4, png, error));
  return std::string(png.begin(), png.end());
}

// A unit quad (one polygon, triangulated by the reader) with OBJ UVs (v up).
const char* kQuadObj =
    "mtllib quad.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "usemtl textured\n"
    "f 1/1 2/2 3/3 4/4\n";

bool hasWarning(const fas::ReadReport& report, const std::string& part) {
  for (const std::string& w : report.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("readObj") {
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;
  const fas::test::ScratchDir tmp("fas_test_obj");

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
    CHECK(model.normals.empty());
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
  SECTION("spot without a texture is geometry only and warns that its UVs are unused") {
    FAS_REQUIRE_DATA("spot/spot_triangulated.obj");
    REQUIRE(fas::readObj(fas::test::dataPath("spot/spot_triangulated.obj"), "", model, report, error));
    CHECK(model.vertexCount() == 2930);
    CHECK(model.triangleCount() == 5856);
    CHECK(model.uvs.empty());
    CHECK(model.images.empty());
    CHECK(hasWarning(report, "UVs unused"));
  }
  SECTION("map_Kd of the .mtl is found relative to the .mtl and UVs flip to v down") {
    makeDirIn(tmp, "tex");
    writeIn(tmp, "tex/quad.png", texturePng());
    writeIn(tmp, "quad.mtl", "newmtl textured\nKd 0.5 0.5 0.5\nmap_Kd tex/quad.png\n");
    const std::string obj = writeIn(tmp, "quad.obj", kQuadObj);
    REQUIRE(fas::readObj(obj, "", model, report, error));
    // Each corner's vt equals its (x, y) here, so every vertex must have uv = (x, 1 - y).
    REQUIRE(model.vertexCount() == 4);
    REQUIRE(model.uvs.size() == 8);
    for (size_t v = 0; v < 4; ++v) {
      CHECK(model.uvs[2 * v] == model.positions[3 * v]);
      CHECK(model.uvs[2 * v + 1] == 1.f - model.positions[3 * v + 1]);
    }
    // The polygon became two counter-clockwise triangles covering the unit square.
    REQUIRE(model.triangleCount() == 2);
    float area = 0;
    for (size_t t = 0; t < 2; ++t) {
      const float* a = &model.positions[3 * model.triangles[3 * t]];
      const float* b = &model.positions[3 * model.triangles[3 * t + 1]];
      const float* c = &model.positions[3 * model.triangles[3 * t + 2]];
      area += 0.5f * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
    }
    CHECK(area == 1.f);
    CHECK(report.faces == 1);
    REQUIRE(model.images.size() == 1);
    CHECK(model.images[0].width == 2);
    CHECK(model.images[0].rgba[2] == 0);
    CHECK(model.images[0].rgba[6] == 255);
    REQUIRE(model.materials.size() == 1);
    CHECK(model.materials[0].base_color_image == 0);
    CHECK(model.materials[0].base_color_factor[0] == 1.f);  // the texture alone, not times Kd
    CHECK(report.attributes == std::vector<std::string>{"position", "uv", "texture"});
  }
  SECTION("the texture argument overrides the .mtl's map_Kd") {
    writeIn(tmp, "quad.mtl", "newmtl textured\nmap_Kd missing.png\n");
    const std::string png = writeIn(tmp, "given.png", texturePng());
    const std::string obj = writeIn(tmp, "quad.obj", kQuadObj);
    REQUIRE(fas::readObj(obj, png, model, report, error));
    REQUIRE(model.images.size() == 1);
    CHECK(model.images[0].width == 2);
    CHECK(hasWarning(report, "overrides the .mtl's map_Kd"));
  }
  SECTION("a position used with two UVs becomes two vertices, in first-use order") {
    const std::string obj = writeIn(tmp, "seam.obj",
                                    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                                    "vt 0 0\nvt 1 0\nvt 0 1\nvt 0.5 0.5\n"
                                    "f 1/1 2/2 3/3\nf 2/4 4/2 3/3\n");
    const std::string png = writeIn(tmp, "t.png", texturePng());
    REQUIRE(fas::readObj(obj, png, model, report, error));
    // Corners (1,1) (2,2) (3,3) (2,4) (4,2) (3,3): five distinct pairs.
    CHECK(model.vertexCount() == 5);
    CHECK(model.triangles == std::vector<uint32_t>{0, 1, 2, 3, 4, 2});
    CHECK(model.positions[3 * 3] == 1.f);
    CHECK(model.uvs[2 * 3] == 0.5f);
    CHECK(model.uvs[2 * 3 + 1] == 0.5f);
  }
  SECTION("normals are read per corner and relative indices resolve") {
    const std::string obj = writeIn(tmp, "n.obj",
                                    "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 -1\n"
                                    "f -3//1 -2//1 -1//1\nf 1//2 3//2 2//2\n");
    REQUIRE(fas::readObj(obj, "", model, report, error));
    CHECK(model.vertexCount() == 6);
    CHECK(model.triangles == std::vector<uint32_t>{0, 1, 2, 3, 4, 5});
    CHECK(model.normals[2] == 1.f);
    CHECK(model.normals[3 * 3 + 2] == -1.f);
    CHECK(report.attributes == std::vector<std::string>{"position", "normal"});
  }
  SECTION("vertex colors are read as sRGB and converted to linear") {
    const std::string obj = writeIn(tmp, "c.obj", "v 0 0 0 1 0.5 0\nv 1 0 0 0 0 1\nv 0 1 0 0.2 0.2 0.2\nf 1 2 3\n");
    REQUIRE(fas::readObj(obj, "", model, report, error));
    REQUIRE(model.colors.size() == 9);
    CHECK(model.colors[0] == 1.f);
    CHECK(model.colors[1] == Approx(fas::srgbToLinear(0.5f)));
    CHECK(model.colors[8] == Approx(fas::srgbToLinear(0.2f)));
    CHECK(report.attributes == std::vector<std::string>{"position", "color"});
  }
  SECTION("vertex colors written as 0..255 are scaled, with a warning") {
    const std::string obj = writeIn(tmp, "c.obj", "v 0 0 0 255 0 0\nv 1 0 0 0 51 0\nv 0 1 0 0 0 0\nf 1 2 3\n");
    REQUIRE(fas::readObj(obj, "", model, report, error));
    CHECK(model.colors[0] == 1.f);
    CHECK(model.colors[4] == Approx(fas::srgbToLinear(0.2f)));
    CHECK(hasWarning(report, "0..255"));
  }
  SECTION("untextured materials keep Kd and give per-triangle material indices") {
    writeIn(tmp, "m.mtl", "newmtl red\nKd 1 0 0\nnewmtl green\nKd 0 1 0\n");
    const std::string obj = writeIn(tmp, "m.obj",
                                    "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                    "usemtl green\nf 1 2 3\nusemtl red\nf 1 3 2\nusemtl green\nf 2 3 1\n");
    REQUIRE(fas::readObj(obj, "", model, report, error));
    REQUIRE(model.materials.size() == 2);
    CHECK(model.materials[0].base_color_factor[1] == 1.f);
    CHECK(model.materials[1].base_color_factor[0] == 1.f);
    CHECK(model.materials[0].base_color_image == -1);
    CHECK(model.triangle_materials == std::vector<uint32_t>{0, 1, 0});
  }
  SECTION("an OBJ with vertices and no faces is a point set") {
    const std::string obj = writeIn(tmp, "p.obj", "v 0 0 0\nv 1 0 0\nvn 0 0 1\nvn 0 1 0\n");
    REQUIRE(fas::readObj(obj, "", model, report, error));
    CHECK_FALSE(model.isMesh());
    CHECK(model.vertexCount() == 2);
    CHECK(model.normals == std::vector<float>{0, 0, 1, 0, 1, 0});
  }
  SECTION("a convex pentagon becomes three triangles of the same total area") {
    const std::string obj = writeIn(tmp, "pent.obj", "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv -1 1 0\nf 1 2 3 4 5\n");
    REQUIRE(fas::readObj(obj, "", model, report, error));
    REQUIRE(model.triangleCount() == 3);
    float area = 0;
    for (size_t t = 0; t < 3; ++t) {
      const float* a = &model.positions[3 * model.triangles[3 * t]];
      const float* b = &model.positions[3 * model.triangles[3 * t + 1]];
      const float* c = &model.positions[3 * model.triangles[3 * t + 2]];
      area += 0.5f * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
    }
    CHECK(area == Approx(5.f));  // shoelace area of the pentagon, counter-clockwise
  }
  SECTION("CRLF line ends and a UTF-8 byte order mark are accepted") {
    const std::string obj = writeIn(tmp, "crlf.obj", "\xEF\xBB\xBFv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nvn 0 0 1\r\nf 1//1 2//1 3//1\r\n");
    REQUIRE(fas::readObj(obj, "", model, report, error));
    CHECK(model.positions == std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0});
    CHECK(model.normals == std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1});
    CHECK(model.triangles == std::vector<uint32_t>{0, 1, 2});
  }
  SECTION("a missing .mtl is a warning, not an error") {
    const std::string obj = writeIn(tmp, "quad.obj", kQuadObj);
    REQUIRE(fas::readObj(obj, "", model, report, error));
    CHECK(model.triangleCount() == 2);
    CHECK(hasWarning(report, "material file 'quad.mtl' not found"));
  }
}

TEST_CASE("readObj rejects bad input with one line naming the file") {
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;
  const fas::test::ScratchDir tmp("fas_test_obj");
  auto rejects = [&](const std::string& text, const std::string& texture = "") {
    const std::string obj = writeIn(tmp, "bad.obj", text);
    const bool ok = fas::readObj(obj, texture, model, report, error);
    CHECK(model.positions.empty());
    CHECK(error.find('\n') == std::string::npos);
    return !ok;
  };
  const std::string obj = tmp.path() + "/bad.obj";

  SECTION("a texture file that does not exist") {
    REQUIRE(rejects(kQuadObj, tmp.path() + "/none.png"));
    CHECK_THAT(error, StartsWith(obj + ": texture " + tmp.path() + "/none.png: cannot open file"));
  }
  SECTION("a map_Kd that does not exist") {
    writeIn(tmp, "quad.mtl", "newmtl textured\nmap_Kd none.png\n");
    REQUIRE(rejects(std::string("mtllib quad.mtl\n") + kQuadObj));
    CHECK_THAT(error, StartsWith(obj + ": texture 'none.png' (map_Kd of material 'textured'): " + tmp.path() +
                                 "/none.png: cannot open file"));
  }
  SECTION("a texture that does not decode") {
    const std::string png = writeIn(tmp, "bad.png", "not an image at all");
    REQUIRE(rejects(kQuadObj, png));
    CHECK_THAT(error, StartsWith(obj + ": texture " + png + ": cannot decode image"));
  }
  SECTION("a texture but no UVs") {
    const std::string png = writeIn(tmp, "t.png", texturePng());
    REQUIRE(rejects("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", png));
    CHECK(error == obj + ": a texture is given but no face has UVs (vt)");
  }
  SECTION("a face index past the last vertex") {
    REQUIRE(rejects("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n"));
    CHECK(error == obj + ": line 5: face refers to vertex 9, but the file has 3");
  }
  SECTION("a relative face index before the first vertex") {
    REQUIRE(rejects("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n"));
    CHECK(error == obj + ": line 3: face refers to vertex -3, but only 2 are defined before it");
  }
  SECTION("a UV index out of range") {
    REQUIRE(rejects("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n"));
    CHECK(error == obj + ": line 5: face refers to texture coordinate 2, but the file has 1");
  }
  SECTION("face index 0") {
    REQUIRE(rejects("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"));
    CHECK(error == obj + ": line 4: face index 0 is invalid (OBJ indices start at 1)");
  }
  SECTION("no vertices") {
    REQUIRE(rejects("# nothing here\no empty\n"));
    CHECK(error == obj + ": no vertices ('v' lines): not an OBJ model");
  }
  SECTION("NaN or infinite coordinates") {
    REQUIRE(rejects("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"));
    CHECK(error == obj + ": line 2: 'v' has a non-finite value (nan)");
    REQUIRE(rejects("v 0 0 0\nv 1 0 0\nv 0 1e39 0\nf 1 2 3\n"));
    CHECK(error == obj + ": line 3: 'v' has a non-finite value (1e39)");
    REQUIRE(rejects("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt inf 0\nf 1 2 3\n"));
    CHECK(error == obj + ": line 4: 'vt' has a non-finite value (inf)");
  }
  SECTION("a coordinate that is not a number") {
    REQUIRE(rejects("v 0 0 0\nv 1 x 0\n"));
    CHECK(error == obj + ": line 2: cannot read 'x' as a number in a 'v' line");
    REQUIRE(rejects("v 0 0\n"));
    CHECK(error == obj + ": line 1: 'v' line has 2 number(s), expected at least 3");
  }
  SECTION("an empty file") {
    REQUIRE(rejects(""));
    CHECK(error == obj + ": file is empty (0 bytes)");
  }
  SECTION("a file that does not exist") {
    REQUIRE_FALSE(fas::readObj(tmp.path() + "/none.obj", "", model, report, error));
    CHECK_THAT(error, StartsWith(tmp.path() + "/none.obj: cannot open file"));
  }
}

TEST_CASE("readObj survives random damage") {
  // Seeded damage of a small OBJ with UVs, normals and faces of several sizes: either a one-line
  // error or a model with every index in range.
  const std::string base =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nvn 0 0 -1\n"
      "f 1/1/1 2/2/1 3/3/1 4/4/1\nf 1/1/2 2/2/2 5/3/2\nf -1/-1/-1 -2/-2/-2 -3/-3/-2\n";
  const fas::test::ScratchDir tmp("fas_test_obj");
  const uint8_t texel[4] = {9, 9, 9, 255};
  std::vector<uint8_t> png;
  std::string error;
  REQUIRE(fas::encodePng(texel, 1, 1, 4, png, error));
  const std::string texture = writeIn(tmp, "t.png", std::string(png.begin(), png.end()));
  fas::test::Rng rng(7);
  int errors = 0;
  for (int round = 0; round < 300; ++round) {
    std::string text = base;
    const int edits = 1 + int(rng.next() % 3);
    for (int e = 0; e < edits; ++e) {
      const size_t at = size_t(rng.next() % text.size());
      const char* alphabet = "0123456789-/ .\nvftn#e";
      text[at] = alphabet[rng.next() % 21];
    }
    const std::string path = writeIn(tmp, "d.obj", text);
    fas::InputModel model;
    fas::ReadReport report;
    if (fas::readObj(path, round % 2 ? texture : "", model, report, error)) {
      for (uint32_t index : model.triangles) REQUIRE(index < model.vertexCount());
      if (!model.uvs.empty()) REQUIRE(model.uvs.size() == 2 * model.vertexCount());
      if (!model.normals.empty()) REQUIRE(model.normals.size() == 3 * model.vertexCount());
    } else {
      ++errors;
      REQUIRE_THAT(error, StartsWith(path + ": "));
      REQUIRE(error.find('\n') == std::string::npos);
    }
  }
  CHECK(errors > 30);
}
