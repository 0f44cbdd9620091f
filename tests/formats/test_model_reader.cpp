#include <catch2/catch.hpp>

#include <string>

#include "common/data.h"
#include "common/scratch_dir.h"
#include "fas/formats/image.h"
#include "fas/formats/io.h"
#include "fas/formats/model_reader.h"
#include "gltf_builder.h"

using Catch::Matchers::StartsWith;

namespace {

// Writes the bytes to the file `name` in `dir` and returns its path.
std::string writeIn(const fas::test::ScratchDir& dir, const std::string& name, const void* data, size_t size) {
  const std::string p = dir.file(name);
  std::string error;
  REQUIRE(fas::writeFileAtomic(p, data, size, error));
  return p;
}
std::string writeIn(const fas::test::ScratchDir& dir, const std::string& name, const std::string& text) {
  return writeIn(dir, name, text.data(), text.size());
}
std::string writeIn(const fas::test::ScratchDir& dir, const std::string& name, const std::vector<uint8_t>& b) {
  return writeIn(dir, name, b.data(), b.size());
}

const char* kTriangleObj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
const char* kTrianglePly =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

std::vector<uint8_t> triangleGlb() {
  fas::test::GltfBuilder b;
  const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
  b.primitive({{"attributes", {{"POSITION", p}}}});
  return b.glb();
}

}  // namespace

TEST_CASE("readModel") {
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;
  fas::ReadOptions options;
  const fas::test::ScratchDir tmp("fas_test_model");

  SECTION("a 0-byte file is an error") {
    const std::string path = writeIn(tmp, "empty.ply", "");
    REQUIRE_FALSE(fas::readModel(path, options, model, report, error));
    CHECK(error == path + ": file is empty (0 bytes)");
  }
  SECTION("a directory is an error") {
    REQUIRE_FALSE(fas::readModel(tmp.path(), options, model, report, error));
    CHECK(error == tmp.path() + ": is a directory, not a file");
  }
  SECTION("a missing file is an error") {
    REQUIRE_FALSE(fas::readModel(tmp.path() + "/none.glb", options, model, report, error));
    CHECK_THAT(error, StartsWith(tmp.path() + "/none.glb: cannot open file"));
  }
  SECTION("an unknown extension and content is an error") {
    const std::string path = writeIn(tmp, "notes.txt", "v 0 0 0\n");
    REQUIRE_FALSE(fas::readModel(path, options, model, report, error));
    CHECK(error == path + ": unknown input format (expected .ply, .pcd, .gltf, .glb or .obj)");
  }
  SECTION("a PNG renamed .ply says what it is") {
    const uint8_t pixel[4] = {1, 2, 3, 255};
    std::vector<uint8_t> png;
    REQUIRE(fas::encodePng(pixel, 1, 1, 4, png, error));
    const std::string path = writeIn(tmp, "texture.ply", png);
    REQUIRE_FALSE(fas::readModel(path, options, model, report, error));
    CHECK(error == path + ": this is a PNG image, not a 3D model (expected PLY, PCD, glTF/GLB or OBJ)");
  }
  SECTION("a PCD is found by its first line, or by its extension") {
    const std::string pcd = "FIELDS x y z\nPOINTS 1\nDATA ascii\n1 2 3\n";
    for (const std::string& text : {"# .PCD v0.7 - Point Cloud Data file format\n" + pcd, "VERSION 0.7\n" + pcd, pcd}) {
      REQUIRE(fas::readModel(writeIn(tmp, "cloud.bin", text), options, model, report, error));
      CHECK(report.format == "pcd-ascii");
      CHECK(model.positions == std::vector<float>{1, 2, 3});
    }
    const std::string commented = "# my depth frame\n" + pcd;  // no magic: the extension decides
    REQUIRE(fas::readModel(writeIn(tmp, "frame.pcd", commented), options, model, report, error));
    CHECK(report.format == "pcd-ascii");
    const std::string path = writeIn(tmp, "frame.txt", commented);
    REQUIRE_FALSE(fas::readModel(path, options, model, report, error));
    CHECK(error == path + ": unknown input format (expected .ply, .pcd, .gltf, .glb or .obj)");
    const std::string bad = writeIn(tmp, "bad.pcd", "solid ascii\n");
    REQUIRE_FALSE(fas::readModel(bad, options, model, report, error));
    CHECK(error == bad + ": header line 1: unknown keyword 'solid'");
  }
  SECTION("a .ply without the ply magic is an error") {
    const std::string path = writeIn(tmp, "bad.ply", "solid ascii\n");
    REQUIRE_FALSE(fas::readModel(path, options, model, report, error));
    CHECK(error == path + ": not a PLY file (missing 'ply' magic line)");
    CHECK(model.positions.empty());
  }
  SECTION("a .gltf that is not glTF JSON is reported by the glTF reader") {
    const std::string path = writeIn(tmp, "bad.gltf", "<html></html>");
    REQUIRE_FALSE(fas::readModel(path, options, model, report, error));
    CHECK(error == path + ": not a glTF file (neither the GLB magic nor a JSON object)");
  }
  SECTION("PLY, GLB and OBJ files are dispatched to their readers") {
    const std::string ply = writeIn(tmp, "t.ply", kTrianglePly);
    REQUIRE(fas::readModel(ply, options, model, report, error));
    CHECK(report.format == "ply-ascii");
    CHECK(model.triangleCount() == 1);
    const std::string glb = writeIn(tmp, "t.glb", triangleGlb());
    REQUIRE(fas::readModel(glb, options, model, report, error));
    CHECK(report.format == "glb");
    CHECK(model.triangleCount() == 1);
    CHECK(report.file_bytes == triangleGlb().size());
    const std::string obj = writeIn(tmp, "t.obj", kTriangleObj);
    REQUIRE(fas::readModel(obj, options, model, report, error));
    CHECK(report.format == "obj");
    CHECK(model.triangleCount() == 1);
  }
  SECTION("a GLB is recognized by its magic whatever its extension") {
    const std::string path = writeIn(tmp, "model.bin", triangleGlb());
    REQUIRE(fas::readModel(path, options, model, report, error));
    CHECK(report.format == "glb");
  }
  SECTION("the texture option reaches the OBJ reader and is ignored, with a warning, elsewhere") {
    const uint8_t pixel[4] = {1, 2, 3, 255};
    std::vector<uint8_t> png;
    REQUIRE(fas::encodePng(pixel, 1, 1, 4, png, error));
    options.texture_path = writeIn(tmp, "t.png", png);
    const std::string obj = writeIn(tmp, "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n");
    REQUIRE(fas::readModel(obj, options, model, report, error));
    CHECK(model.images.size() == 1);
    const std::string glb = writeIn(tmp, "t.glb", triangleGlb());
    REQUIRE(fas::readModel(glb, options, model, report, error));
    REQUIRE(report.warnings.size() == 1);
    CHECK(report.warnings[0] == "the texture option applies to OBJ input only: " + options.texture_path + " ignored");
  }
  SECTION("the real models load through the dispatch") {
    FAS_REQUIRE_DATA("duck/Duck.glb");
    REQUIRE(fas::readModel(fas::test::dataPath("duck/Duck.glb"), options, model, report, error));
    CHECK(model.triangleCount() == 4212);
    FAS_REQUIRE_DATA("spot/spot_triangulated.obj");
    options.texture_path = fas::test::dataPath("spot/spot_texture.png");
    REQUIRE(fas::readModel(fas::test::dataPath("spot/spot_triangulated.obj"), options, model, report, error));
    CHECK(model.triangleCount() == 5856);
    CHECK(model.images.size() == 1);
  }
}
