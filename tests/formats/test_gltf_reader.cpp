#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>

#include "common/data.h"
#include "common/scratch_dir.h"
#include "common/synthetic.h"
#include "fas/formats/gltf_reader.h"
#include "fas/formats/image.h"
#include "fas/formats/io.h"
#include "gltf_builder.h"

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using fas::test::bytesOf;
using fas::test::GltfBuilder;
using Json = nlohmann::json;

namespace {

constexpr int kFloat = 5126, kUByte = 5121, kUShort = 5123;

// 2x2 texture, rows top to bottom: red, green / blue, half-transparent white.
const uint8_t kTexels[16] = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128};

std::vector<uint8_t> texturePng() {
  std::vector<uint8_t> png;
  std::string error;
  REQUIRE(fas::encodePng(kTexels, 2, 2, 4, png, error));
  return png;
}

// A unit quad in z = 0 with glTF UVs (v down), two triangles, material 0.
const std::vector<float> kQuadPositions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
const std::vector<float> kQuadUvs = {0, 1, 1, 1, 1, 0, 0, 0};

GltfBuilder texturedQuad(bool image_in_buffer) {
  GltfBuilder b;
  const int pos = b.floats(kQuadPositions, "VEC3", 3);
  const int uv = b.floats(kQuadUvs, "VEC2", 2);
  const int idx = b.indices({0, 1, 2, 0, 2, 3});
  b.primitive({{"attributes", {{"POSITION", pos}, {"TEXCOORD_0", uv}}}, {"indices", idx}, {"material", 0}});
  b.doc["materials"] = {{{"pbrMetallicRoughness",
                          {{"baseColorFactor", {0.5, 0.25, 1.0, 1.0}}, {"baseColorTexture", {{"index", 0}}}}}}};
  b.doc["textures"] = {{{"source", 0}}};
  const std::vector<uint8_t> png = texturePng();
  if (image_in_buffer)
    b.doc["images"] = {{{"bufferView", b.view(png.data(), png.size())}, {"mimeType", "image/png"}}};
  else
    b.doc["images"] = {{{"uri", "data:image/png;base64," + fas::test::base64(png)}}};
  return b;
}

bool read(const std::vector<uint8_t>& bytes, const std::string& name, fas::InputModel& model,
          fas::ReadReport& report, std::string& error) {
  return fas::readGltfFromMemory(bytes.data(), bytes.size(), name, model, report, error);
}

bool read(const GltfBuilder& b, fas::InputModel& model, fas::ReadReport& report, std::string& error) {
  return read(bytesOf(b.gltf()), "mem.gltf", model, report, error);
}

void writeText(const std::string& path, const std::string& text) {
  std::string error;
  REQUIRE(fas::writeFileAtomic(path, text.data(), text.size(), error));
}

void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::string error;
  REQUIRE(fas::writeFileAtomic(path, bytes.data(), bytes.size(), error));
}

bool hasWarning(const fas::ReadReport& report, const std::string& part) {
  for (const std::string& w : report.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

}  // namespace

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
    CHECK(report.attributes == std::vector<std::string>{"position", "normal", "uv", "texture"});
    // Normals come out unit length after the node transform (the Duck's node scales by 0.01).
    for (size_t v = 0; v < model.vertexCount(); ++v) {
      const float* n = &model.normals[3 * v];
      REQUIRE(std::abs(n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1.f) < 1e-4f);
    }
  }

  const fas::test::ScratchDir scratch("fas_test_gltf");
  const std::string& dir = scratch.path();
  const std::vector<uint8_t> png = texturePng();
  GltfBuilder b;
  const int pos = b.floats(kQuadPositions, "VEC3", 3);
  const int uv = b.floats(kQuadUvs, "VEC2", 2);
  b.primitive({{"attributes", {{"POSITION", pos}, {"TEXCOORD_0", uv}}}, {"material", 0}});
  b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  b.doc["textures"] = {{{"source", 0}}};
  b.doc["images"] = {{{"uri", "tex.png"}}};
  b.doc["buffers"] = {{{"byteLength", b.bin.size()}, {"uri", "quad.bin"}}};
  const std::string path = dir + "/quad.gltf";

  SECTION("external buffer and image files beside the .gltf are loaded") {
    writeText(path, b.doc.dump());
    writeBytes(dir + "/quad.bin", b.bin);
    writeBytes(dir + "/tex.png", png);
    REQUIRE(fas::readGltf(path, model, report, error));
    CHECK(report.format == "gltf");
    CHECK(model.vertexCount() == 4);
    REQUIRE(model.images.size() == 1);
    CHECK(model.images[0].rgba == std::vector<uint8_t>(kTexels, kTexels + 16));
  }
  SECTION("a missing .bin is an error naming the .gltf and the buffer file") {
    writeText(path, b.doc.dump());
    REQUIRE_FALSE(fas::readGltf(path, model, report, error));
    CHECK(error == path + ": buffer file 'quad.bin' not found beside the glTF");
    CHECK(model.positions.empty());
  }
  SECTION("a buffer outside the .gltf's folder is refused") {
    b.doc["buffers"][0]["uri"] = "../quad.bin";
    writeText(path, b.doc.dump());
    writeBytes(dir + "/quad.bin", b.bin);
    REQUIRE_FALSE(fas::readGltf(path, model, report, error));
    CHECK(error == path + ": external file '../quad.bin' lies outside the glTF's folder (refused)");
  }
  SECTION("a missing texture image used by a material is an error") {
    writeText(path, b.doc.dump());
    writeBytes(dir + "/quad.bin", b.bin);
    REQUIRE_FALSE(fas::readGltf(path, model, report, error));
    CHECK(error == path + ": material 0: image 0 ('tex.png'): file not found beside the glTF (or outside its folder)");
  }
  SECTION("an image that does not decode is an error") {
    writeText(path, b.doc.dump());
    writeBytes(dir + "/quad.bin", b.bin);
    writeText(dir + "/tex.png", "this is not a PNG");
    REQUIRE_FALSE(fas::readGltf(path, model, report, error));
    CHECK_THAT(error, StartsWith(path + ": material 0: image 0 ('tex.png'): cannot decode image"));
  }
  SECTION("a missing file is an error naming it") {
    REQUIRE_FALSE(fas::readGltf(dir + "/none.glb", model, report, error));
    CHECK_THAT(error, StartsWith(dir + "/none.glb: cannot open file"));
  }
}

TEST_CASE("readGltfFromMemory") {
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;

  SECTION("a textured quad keeps its UVs, texture and baseColorFactor (data URIs)") {
    REQUIRE(read(texturedQuad(false), model, report, error));
    CHECK(report.format == "gltf");
    CHECK(model.positions == kQuadPositions);
    CHECK(model.uvs == kQuadUvs);
    CHECK(model.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3});
    CHECK(model.normals.empty());
    REQUIRE(model.materials.size() == 1);
    CHECK(model.materials[0].base_color_factor[0] == 0.5f);
    CHECK(model.materials[0].base_color_factor[1] == 0.25f);
    CHECK(model.materials[0].base_color_factor[2] == 1.f);
    CHECK(model.materials[0].base_color_factor[3] == 1.f);
    REQUIRE(model.materials[0].base_color_image == 0);
    REQUIRE(model.images.size() == 1);
    CHECK(model.images[0].width == 2);
    CHECK(model.images[0].height == 2);
    CHECK(model.images[0].rgba == std::vector<uint8_t>(kTexels, kTexels + 16));
    CHECK(report.faces == 2);
    CHECK(report.triangles == 2);
  }
  SECTION("a GLB with the texture in a bufferView reads the same") {
    const GltfBuilder b = texturedQuad(true);
    REQUIRE(read(b.glb(), "mem.glb", model, report, error));
    CHECK(report.format == "glb");
    CHECK(model.uvs == kQuadUvs);
    REQUIRE(model.images.size() == 1);
    CHECK(model.images[0].rgba == std::vector<uint8_t>(kTexels, kTexels + 16));
  }
  SECTION("KHR_texture_transform is applied to the base color UVs") {
    GltfBuilder b = texturedQuad(false);
    b.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
        {"KHR_texture_transform", {{"offset", {0.5, 0.0}}, {"scale", {0.5, 1.0}}}}};
    b.doc["extensionsUsed"] = {"KHR_texture_transform"};
    REQUIRE(read(b, model, report, error));
    CHECK(model.uvs == std::vector<float>{0.5f, 1, 1, 1, 1, 0, 0.5f, 0});
  }
  SECTION("KHR_texture_transform with a rotation follows the extension's T * R * S") {
    GltfBuilder b = texturedQuad(false);
    // rotation pi/2, scale (2, 1): u' = sin * 1 * v = v, v' = -sin * 2 * u = -2u.
    b.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
        {"KHR_texture_transform", {{"rotation", 1.5707963267948966}, {"scale", {2.0, 1.0}}}}};
    REQUIRE(read(b, model, report, error));
    REQUIRE(model.uvs.size() == 8);
    for (size_t v = 0; v < 4; ++v) {
      CHECK(model.uvs[2 * v] == Approx(kQuadUvs[2 * v + 1]).margin(1e-6));
      CHECK(model.uvs[2 * v + 1] == Approx(-2.f * kQuadUvs[2 * v]).margin(1e-6));
    }
  }
  SECTION("KHR_materials_pbrSpecularGlossiness gives its diffuse factor and texture") {
    GltfBuilder b = texturedQuad(false);
    b.doc["materials"][0] = {{"extensions", {{"KHR_materials_pbrSpecularGlossiness",
                                               {{"diffuseFactor", {0.25, 0.5, 0.75, 1.0}}, {"diffuseTexture", {{"index", 0}}}}}}}};
    REQUIRE(read(b, model, report, error));
    REQUIRE(model.materials.size() == 1);
    CHECK(model.materials[0].base_color_factor[0] == 0.25f);
    CHECK(model.materials[0].base_color_factor[2] == 0.75f);
    CHECK(model.materials[0].base_color_image == 0);
    CHECK(model.uvs == kQuadUvs);
  }
  SECTION("a texture on TEXCOORD_1 reads that UV set") {
    GltfBuilder b = texturedQuad(false);
    const int uv1 = b.floats({0.25f, 0, 0.25f, 0, 0.25f, 0, 0.25f, 0}, "VEC2", 2);
    b.doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_1"] = uv1;
    b.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = 1;
    REQUIRE(read(b, model, report, error));
    CHECK(model.uvs == std::vector<float>{0.25f, 0, 0.25f, 0, 0.25f, 0, 0.25f, 0});
  }
  SECTION("a translated and scaled node transforms positions and renormalizes normals") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const float s = std::sqrt(0.5f);
    const int n = b.floats({s, 0, s, s, 0, s, s, 0, s}, "VEC3", 3);
    b.primitive({{"attributes", {{"POSITION", p}, {"NORMAL", n}}}},
                {{"translation", {1.0, 2.0, 3.0}}, {"scale", {2.0, 1.0, 0.5}}});
    REQUIRE(read(b, model, report, error));
    CHECK(model.positions == std::vector<float>{1, 2, 3, 3, 2, 3, 1, 3, 3});
    // Inverse transpose of diag(2, 1, 0.5) is diag(0.5, 1, 2): (1, 0, 1) -> (0.5, 0, 2) / |.|.
    const float len = std::sqrt(0.25f + 4.f);
    for (int v = 0; v < 3; ++v) {
      CHECK(model.normals[3 * v] == Approx(0.5f / len));
      CHECK(model.normals[3 * v + 1] == Approx(0.f).margin(1e-7));
      CHECK(model.normals[3 * v + 2] == Approx(2.f / len));
    }
    CHECK(model.triangles == std::vector<uint32_t>{0, 1, 2});
    CHECK(model.materials.size() == 1);  // the default material: no material in the file
  }
  SECTION("child nodes compose with their parents' transforms, rotation included") {
    GltfBuilder b;
    const int p = b.floats({1, 0, 0, 0, 1, 0, 0, 0, 1}, "VEC3", 3);
    b.doc["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", p}}}}}}}};
    const double h = std::sqrt(0.5);
    b.doc["nodes"] = {{{"children", {1}}, {"translation", {10.0, 0.0, 0.0}}},
                      {{"mesh", 0}, {"rotation", {0.0, 0.0, h, h}}}};  // 90 degrees about +z
    b.doc["scenes"] = {{{"nodes", {0}}}};
    REQUIRE(read(b, model, report, error));
    const std::vector<float> expected = {10, 1, 0, 9, 0, 0, 10, 0, 1};
    REQUIRE(model.positions.size() == 9);
    for (size_t k = 0; k < 9; ++k) CHECK(model.positions[k] == Approx(expected[k]).margin(1e-6));
  }
  SECTION("a node matrix is applied column-major") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    b.primitive({{"attributes", {{"POSITION", p}}}},
                {{"matrix", {3.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 5.0, 6.0, 7.0, 1.0}}});
    REQUIRE(read(b, model, report, error));
    CHECK(model.positions == std::vector<float>{5, 6, 7, 8, 6, 7, 5, 9, 7});
  }
  SECTION("a mirroring node flips the triangle winding") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const int n = b.floats({0, 0, 1, 0, 0, 1, 0, 0, 1}, "VEC3", 3);
    b.primitive({{"attributes", {{"POSITION", p}, {"NORMAL", n}}}}, {{"scale", {-1.0, 1.0, 1.0}}});
    REQUIRE(read(b, model, report, error));
    CHECK(model.positions == std::vector<float>{0, 0, 0, -1, 0, 0, 0, 1, 0});
    CHECK(model.triangles == std::vector<uint32_t>{0, 2, 1});
    CHECK(model.normals[2] == 1.f);
  }
  SECTION("without a scene every root node is read") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    b.doc["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", p}}}}}}}};
    b.doc["nodes"] = {{{"mesh", 0}}, {{"mesh", 0}, {"translation", {0.0, 0.0, 1.0}}}};
    REQUIRE(read(b, model, report, error));
    CHECK(model.vertexCount() == 6);
    CHECK(model.positions[3 * 3 + 2] == 1.f);
    CHECK(model.triangles == std::vector<uint32_t>{0, 1, 2, 3, 4, 5});
  }
  SECTION("COLOR_0 as normalized unsigned bytes is read as linear floats, no sRGB conversion") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const uint8_t colors[12] = {255, 128, 0, 255, 0, 64, 255, 0, 10, 20, 30, 40};
    const int c = b.accessor(b.view(colors, 12), kUByte, 3, "VEC4", true);
    b.primitive({{"attributes", {{"POSITION", p}, {"COLOR_0", c}}}});
    REQUIRE(read(b, model, report, error));
    REQUIRE(model.colors.size() == 9);
    const float expected[9] = {1.f, 128 / 255.f, 0.f, 0.f, 64 / 255.f, 1.f, 10 / 255.f, 20 / 255.f, 30 / 255.f};
    for (int k = 0; k < 9; ++k) CHECK(model.colors[size_t(k)] == Approx(expected[k]));
    CHECK(report.warnings.empty());
  }
  SECTION("COLOR_0 as normalized unsigned shorts VEC3 is read") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const uint16_t colors[12] = {65535, 0, 32768, 0, 0, 65535, 0, 0, 0, 0, 0, 0};  // stride 8
    const int c = b.accessor(b.view(colors, sizeof(colors), 8), kUShort, 3, "VEC3", true);
    b.primitive({{"attributes", {{"POSITION", p}, {"COLOR_0", c}}}});
    REQUIRE(read(b, model, report, error));
    CHECK(model.colors[0] == 1.f);
    CHECK(model.colors[2] == Approx(32768 / 65535.f));
    CHECK(model.colors[4] == 1.f);
  }
  SECTION("interleaved attributes are read through the bufferView's byteStride") {
    GltfBuilder b;
    const std::vector<float> data = {0, 0, 0, 0, 0, 1, 2, 0, 0, 0, 1, 0, 0, 2, 0, 1, 0, 0};
    const int v = b.view(data.data(), data.size() * 4, 24);
    const int p = b.accessor(v, kFloat, 3, "VEC3");
    const int n = b.accessor(v, kFloat, 3, "VEC3", false, 12);
    b.primitive({{"attributes", {{"POSITION", p}, {"NORMAL", n}}}});
    REQUIRE(read(b, model, report, error));
    CHECK(model.positions == std::vector<float>{0, 0, 0, 2, 0, 0, 0, 2, 0});
    CHECK(model.normals == std::vector<float>{0, 0, 1, 0, 1, 0, 1, 0, 0});
  }
  SECTION("sparse accessors override their base values") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const uint16_t idx[2] = {2, 0};
    const float values[3] = {5, 5, 5};
    const int iv = b.view(idx, 2);  // one index; the view holds it (padding aside)
    const int vv = b.view(values, 12);
    b.doc["accessors"][size_t(p)]["sparse"] = {{"count", 1},
                                               {"indices", {{"bufferView", iv}, {"componentType", kUShort}}},
                                               {"values", {{"bufferView", vv}}}};
    b.primitive({{"attributes", {{"POSITION", p}}}});
    REQUIRE(read(b, model, report, error));
    CHECK(model.positions == std::vector<float>{0, 0, 0, 1, 0, 0, 5, 5, 5});
  }
  SECTION("triangle strips and fans are triangulated with a consistent winding") {
    GltfBuilder b;
    const int strip = b.floats({0, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1, 0}, "VEC3", 3);
    const int fan = b.floats({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, -1, 1, 0}, "VEC3", 3);
    b.doc["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", strip}}}, {"mode", 5}},
                                        {{"attributes", {{"POSITION", fan}}}, {"mode", 6}}}}}};
    b.doc["nodes"] = {{{"mesh", 0}}};
    REQUIRE(read(b, model, report, error));
    CHECK(model.triangles == std::vector<uint32_t>{0, 1, 2, 2, 1, 3, 5, 6, 4, 6, 7, 4, 7, 8, 4});
    CHECK(report.faces == 2);
    CHECK(report.triangles == 5);
  }
  SECTION("primitives with different materials get per-triangle material indices") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    b.doc["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", p}}}, {"material", 1}},
                                        {{"attributes", {{"POSITION", p}}}, {"material", 0}},
                                        {{"attributes", {{"POSITION", p}}}, {"material", 1}}}}}};
    b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorFactor", {1.0, 0.0, 0.0, 1.0}}}}},
                          {{"pbrMetallicRoughness", {{"baseColorFactor", {0.0, 1.0, 0.0, 1.0}}}}}};
    b.doc["nodes"] = {{{"mesh", 0}}};
    REQUIRE(read(b, model, report, error));
    // Materials in order of first use: glTF material 1 first.
    REQUIRE(model.materials.size() == 2);
    CHECK(model.materials[0].base_color_factor[1] == 1.f);
    CHECK(model.materials[1].base_color_factor[0] == 1.f);
    CHECK(model.triangle_materials == std::vector<uint32_t>{0, 1, 0});
  }
  SECTION("POINTS primitives read as a point set with _RADIUS radii, scaled by the node") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const int n = b.floats({0, 0, 1, 0, 0, 1, 0, 0, 1}, "VEC3", 3);
    const int r = b.floats({0.1f, 0.2f, 0.3f}, "SCALAR", 1);
    const float rgb[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const int c = b.accessor(b.view(rgb, sizeof(rgb)), kFloat, 3, "VEC3");
    b.primitive({{"attributes", {{"POSITION", p}, {"NORMAL", n}, {"_RADIUS", r}, {"COLOR_0", c}}}, {"mode", 0}},
                {{"scale", {2.0, 2.0, 2.0}}});
    REQUIRE(read(b, model, report, error));
    CHECK_FALSE(model.isMesh());
    CHECK(model.positions == std::vector<float>{0, 0, 0, 2, 0, 0, 0, 2, 0});
    CHECK(model.normals == std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1});
    REQUIRE(model.radii.size() == 3);
    CHECK(model.radii[0] == Approx(0.2f));
    CHECK(model.radii[2] == Approx(0.6f));
    CHECK(model.colors == std::vector<float>{1, 0, 0, 0, 1, 0, 0, 0, 1});
    CHECK(report.attributes == std::vector<std::string>{"position", "normal", "color", "radius"});
  }
  SECTION("a file mixing triangles and points keeps the triangles and warns") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    b.doc["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", p}}}, {"mode", 0}},
                                        {{"attributes", {{"POSITION", p}}}, {"mode", 4}}}}}};
    b.doc["nodes"] = {{{"mesh", 0}}};
    REQUIRE(read(b, model, report, error));
    CHECK(model.triangleCount() == 1);
    CHECK(model.vertexCount() == 3);
    CHECK(hasWarning(report, "mixes triangles and points"));
  }
  SECTION("a GLB whose JSON chunk is not padded to 4 bytes reads with a warning") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    b.primitive({{"attributes", {{"POSITION", p}}}});
    Json doc = b.doc;
    doc["buffers"] = {{{"byteLength", b.bin.size()}}};
    std::string json = doc.dump();
    if (json.size() % 4 == 0) json += "\n";
    std::vector<uint8_t> glb;
    fas::test::appendU32(glb, 0x46546C67);
    fas::test::appendU32(glb, 2);
    fas::test::appendU32(glb, uint32_t(12 + 8 + json.size() + 8 + b.bin.size()));
    fas::test::appendU32(glb, uint32_t(json.size()));
    fas::test::appendU32(glb, 0x4E4F534A);
    glb.insert(glb.end(), json.begin(), json.end());
    fas::test::appendU32(glb, uint32_t(b.bin.size()));
    fas::test::appendU32(glb, 0x004E4942);
    glb.insert(glb.end(), b.bin.begin(), b.bin.end());
    REQUIRE(read(glb, "mem.glb", model, report, error));
    CHECK(model.triangleCount() == 1);
    CHECK(hasWarning(report, "is not a multiple of 4 (read anyway)"));
  }
  SECTION("degenerate triangles are dropped with a warning") {
    GltfBuilder b;
    const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const int i = b.indices({0, 1, 2, 0, 0, 1});
    b.primitive({{"attributes", {{"POSITION", p}}}, {"indices", i}});
    REQUIRE(read(b, model, report, error));
    CHECK(model.triangles == std::vector<uint32_t>{0, 1, 2});
    CHECK(report.faces == 2);
    CHECK(report.triangles == 1);
    CHECK(hasWarning(report, "dropped 1 degenerate triangle"));
  }
}

TEST_CASE("readGltfFromMemory rejects bad input with one line naming the file") {
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;
  GltfBuilder b;
  const int p = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
  const int i = b.indices({0, 1, 2});
  b.primitive({{"attributes", {{"POSITION", p}}}, {"indices", i}});

  auto rejects = [&](const std::vector<uint8_t>& bytes, const std::string& name) {
    const bool ok = read(bytes, name, model, report, error);
    CHECK(model.positions.empty());
    CHECK(error.find('\n') == std::string::npos);
    return !ok;
  };

  SECTION("text that is not glTF JSON") {
    REQUIRE(rejects(bytesOf("hello, world"), "mem.gltf"));
    CHECK(error == "mem.gltf: not a glTF file (neither the GLB magic nor a JSON object)");
  }
  SECTION("JSON that does not parse") {
    REQUIRE(rejects(bytesOf("{\"asset\": {\"version\": \"2.0\"}, "), "mem.gltf"));
    CHECK_THAT(error, StartsWith("mem.gltf: invalid glTF JSON: parse error at line 1"));
  }
  SECTION("JSON that is not glTF 2.0") {
    REQUIRE(rejects(bytesOf("{\"asset\": {\"version\": \"1.0\"}}"), "mem.gltf"));
    CHECK(error == "mem.gltf: glTF version 1.0 is not supported (only glTF 2.x)");
    REQUIRE(rejects(bytesOf("{\"meshes\": []}"), "mem.gltf"));
    CHECK(error == "mem.gltf: not a glTF 2.0 file (no 'asset' object)");
  }
  SECTION("a GLB shorter than its header says") {
    std::vector<uint8_t> glb = b.glb();
    glb.resize(glb.size() - 8);
    REQUIRE(rejects(glb, "mem.glb"));
    CHECK_THAT(error, StartsWith("mem.glb: truncated GLB: the header says "));
  }
  SECTION("a GLB whose JSON chunk length lies") {
    std::vector<uint8_t> glb = b.glb();
    glb[12] = 0xff;
    glb[13] = 0xff;
    REQUIRE(rejects(glb, "mem.glb"));
    CHECK_THAT(error, StartsWith("mem.glb: truncated GLB: chunk 0 declares "));
  }
  SECTION("a GLB whose BIN chunk length lies by the size of its header") {
    std::vector<uint8_t> glb = b.glb();
    const uint32_t json_length = uint32_t(glb[12]) | uint32_t(glb[13]) << 8;
    const size_t bin_header = 20 + json_length;
    const uint32_t lie = uint32_t(glb.size() - bin_header);  // 8 more than what follows the header
    for (int k = 0; k < 4; ++k) glb[bin_header + size_t(k)] = uint8_t(lie >> (8 * k));
    REQUIRE(rejects(glb, "mem.glb"));
    CHECK_THAT(error, StartsWith("mem.glb: truncated GLB: chunk 1 declares "));
  }
  SECTION("a buffer longer than the GLB's BIN chunk") {
    Json doc = b.doc;
    doc["buffers"] = {{{"byteLength", b.bin.size() + 64}}};
    REQUIRE(rejects(fas::test::makeGlb(doc.dump(), b.bin), "mem.glb"));
    CHECK_THAT(error, StartsWith("mem.glb: buffer 0 declares "));
  }
  SECTION("a bufferView outside its buffer") {
    b.doc["bufferViews"][0]["byteLength"] = 4096;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK_THAT(error, StartsWith("mem.gltf: bufferView 0 (byteOffset 0, byteLength 4096) lies outside buffer 0"));
  }
  SECTION("an accessor that reads past its bufferView") {
    b.doc["accessors"][size_t(p)]["count"] = 4;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: mesh 0 primitive 0 POSITION (accessor 0): 4 elements from byteOffset 0 run past the end of bufferView 0 (36 bytes)");
  }
  SECTION("an index out of range, naming mesh, primitive and index") {
    b.doc["meshes"][0]["name"] = "tri";
    const int bad = b.indices({0, 1, 7});
    b.doc["meshes"][0]["primitives"][0]["indices"] = bad;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: mesh 0 ('tri') primitive 0: index 2 is 7, out of range (the primitive has 3 vertices)");
  }
  SECTION("NaN or infinite positions") {
    GltfBuilder n;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const int q = n.floats({0, 0, 0, nan, 0, 0, 0, 1, 0}, "VEC3", 3);
    n.primitive({{"attributes", {{"POSITION", q}}}});
    REQUIRE(rejects(bytesOf(n.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: mesh 0 primitive 0: POSITION of vertex 1 is not finite (NaN or Inf)");
    GltfBuilder f;
    const int r = f.floats({0, 0, 0, 1, 0, 0, 0, std::numeric_limits<float>::infinity(), 0}, "VEC3", 3);
    f.primitive({{"attributes", {{"POSITION", r}}}});
    REQUIRE(rejects(bytesOf(f.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: mesh 0 primitive 0: POSITION of vertex 2 is not finite (NaN or Inf)");
  }
  SECTION("no mesh at all") {
    REQUIRE(rejects(bytesOf("{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [{}]}"), "mem.gltf"));
    CHECK(error == "mem.gltf: no mesh in the file (nothing to read)");
  }
  SECTION("a primitive without POSITION") {
    b.doc["meshes"][0]["primitives"][0]["attributes"] = {{"NORMAL", p}};
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: mesh 0 primitive 0: no POSITION attribute");
  }
  SECTION("an unsupported primitive mode") {
    b.doc["meshes"][0]["primitives"][0]["mode"] = 1;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: mesh 0 primitive 0: mode 1 (LINES) is not supported (only TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN and POINTS)");
  }
  SECTION("compressed geometry extensions marked required") {
    for (const char* ext : {"KHR_draco_mesh_compression", "EXT_meshopt_compression"}) {
      b.doc["extensionsUsed"] = {ext};
      b.doc["extensionsRequired"] = {ext};
      REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
      CHECK(error == std::string("mem.gltf: requires extension ") + ext +
                         ", which is not supported (compressed geometry: decompress the file first)");
    }
  }
  SECTION("a node tree with a cycle") {
    b.doc["nodes"][0]["children"] = {1};
    b.doc["nodes"].push_back({{"children", {0}}});
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: node 0 is reached twice in the node tree (a cycle, or a node with two parents)");
  }
  SECTION("a node referring to a mesh that does not exist") {
    b.doc["nodes"][0]["mesh"] = 3;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: node 0 refers to mesh 3, which does not exist");
  }
  SECTION("an accessor index that does not exist") {
    b.doc["meshes"][0]["primitives"][0]["indices"] = 9;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    // tinygltf checks this one itself.
    CHECK(error == "mem.gltf: glTF parse error: primitive indices accessor out of bounds");
  }
  SECTION("float indices") {
    b.doc["meshes"][0]["primitives"][0]["indices"] = p;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK_THAT(error, StartsWith("mem.gltf: mesh 0 primitive 0 indices (accessor 0): indices must be SCALAR"));
  }
  SECTION("a NORMAL accessor with fewer elements than POSITION") {
    const int n = b.floats({0, 0, 1}, "VEC3", 3);
    b.doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = n;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: mesh 0 primitive 0: NORMAL has 1 elements but POSITION has 3");
  }
  SECTION("a texture whose image does not decode") {
    GltfBuilder t = texturedQuad(false);
    t.doc["images"][0]["uri"] = "data:image/png;base64," + fas::test::base64({1, 2, 3, 4, 5, 6, 7, 8});
    REQUIRE(rejects(bytesOf(t.gltf()), "mem.gltf"));
    CHECK_THAT(error, StartsWith("mem.gltf: material 0: image 0: cannot decode image"));
  }
  SECTION("a primitive material that does not exist") {
    b.doc["meshes"][0]["primitives"][0]["material"] = 2;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: material 2 does not exist (the file has 0)");
  }
  SECTION("a mode that is not a glTF mode") {
    b.doc["meshes"][0]["primitives"][0]["mode"] = 7;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: mesh 0 primitive 0: primitive mode 7 is not a glTF mode");
  }
  SECTION("a bufferView of byteLength 0") {
    b.doc["bufferViews"][0]["byteLength"] = 0;
    REQUIRE(rejects(bytesOf(b.gltf()), "mem.gltf"));
    CHECK(error == "mem.gltf: bufferView 0 has byteLength 0 (glTF requires at least 1)");
  }
  SECTION("an empty input") {
    REQUIRE(rejects({}, "mem.gltf"));
    CHECK(error == "mem.gltf: not a glTF file (empty)");
  }
}

TEST_CASE("readGltfFromMemory survives random damage") {
  // Seeded byte damage of a small textured GLB and .gltf: every result is either a one-line error
  // naming the input, or a model whose indices are in range. Run under ASan/UBSan in CI.
  const std::vector<uint8_t> glb = texturedQuad(true).glb();
  const std::vector<uint8_t> gltf = bytesOf(texturedQuad(false).gltf());
  fas::test::Rng rng(20261213);
  int ok_count = 0, error_count = 0;
  for (int round = 0; round < 600; ++round) {
    std::vector<uint8_t> bytes = round % 2 ? glb : gltf;
    const int edits = 1 + int(rng.next() % 4);
    for (int e = 0; e < edits; ++e) {
      const size_t at = size_t(rng.next() % bytes.size());
      switch (rng.next() % 4) {
        case 0: bytes[at] = uint8_t(rng.next()); break;                 // overwrite
        case 1: bytes[at] ^= uint8_t(1u << (rng.next() % 8)); break;    // flip a bit
        case 2: bytes.resize(at + 1); break;                            // truncate
        default: bytes[at] = uint8_t("0123456789{}[]\",:-e."[rng.next() % 20]); break;  // JSON-ish
      }
    }
    fas::InputModel model;
    fas::ReadReport report;
    std::string error;
    if (read(bytes, "damaged", model, report, error)) {
      ++ok_count;
      for (uint32_t index : model.triangles) REQUIRE(index < model.vertexCount());
      for (uint32_t m : model.triangle_materials) REQUIRE(m < model.materials.size());
      for (const fas::Material& m : model.materials)
        REQUIRE((m.base_color_image < 0 || size_t(m.base_color_image) < model.images.size()));
      if (!model.uvs.empty()) REQUIRE(model.uvs.size() == 2 * model.vertexCount());
    } else {
      ++error_count;
      REQUIRE_THAT(error, StartsWith("damaged: "));
      REQUIRE(error.find('\n') == std::string::npos);
      REQUIRE(model.positions.empty());
    }
  }
  CHECK(error_count > 100);  // the damage is real
  CHECK(ok_count + error_count == 600);
}
