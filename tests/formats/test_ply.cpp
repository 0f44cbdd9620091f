#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "common/scratch_dir.h"
#include "common/synthetic.h"
#include "fas/data/color.h"
#include "fas/formats/io.h"
#include "fas/formats/ply.h"
#include "ply_fixture.h"

using fas::test::emitPly;
using fas::test::PlyElement;
using fas::test::PlyEncoding;
using fas::test::PlyProp;
using fas::test::toBytes;

namespace {

const PlyEncoding kEncodings[] = {PlyEncoding::kAscii, PlyEncoding::kBinaryLe, PlyEncoding::kBinaryBe};

const char* encodingName(PlyEncoding e) {
  return e == PlyEncoding::kAscii ? "ascii" : e == PlyEncoding::kBinaryLe ? "binary_little_endian" : "binary_big_endian";
}

struct Result {
  bool ok = false;
  fas::InputModel model;
  fas::ReadReport report;
  fas::PlyReadStats stats;
  std::string error;
};

Result readBytes(const std::vector<uint8_t>& bytes, const std::string& name = "t.ply") {
  Result r;
  r.ok = fas::readPlyFromMemory(bytes.data(), bytes.size(), name, r.model, r.report, r.error, &r.stats);
  return r;
}
Result readText(const std::string& text) { return readBytes(toBytes(text)); }

// Surfel data with exactly representable values (float positions, uchar colors).
struct Surfels {
  std::vector<float> xyz, n, radius;
  std::vector<uint8_t> rgb;
  size_t size() const { return radius.size(); }
};

Surfels makeSurfels(size_t count, uint64_t seed) {
  fas::test::Rng rng(seed);
  Surfels s;
  for (size_t i = 0; i < count; ++i) {
    for (int c = 0; c < 3; ++c) s.xyz.push_back(rng.uniform(-10.f, 10.f));
    for (int c = 0; c < 3; ++c) s.n.push_back(rng.uniform(-1.f, 1.f) + (c == 2 ? 2.f : 0.f));
    s.radius.push_back(rng.uniform(0.01f, 0.1f));
    for (int c = 0; c < 3; ++c) s.rgb.push_back(uint8_t(rng.next() & 0xff));
  }
  return s;
}

// The vertex element of `s` with its properties in a seeded shuffled order, plus an unknown
// float scalar and an unknown list property.
PlyElement vertexElement(const Surfels& s, uint64_t seed, const std::string& radius_name = "radius") {
  std::vector<PlyProp> props = {{"float", "x"},     {"float", "y"},        {"float", "z"},
                                {"float", "nx"},    {"float", "ny"},       {"float", "nz"},
                                {"uchar", "red"},   {"uchar", "green"},    {"uchar", "blue"},
                                {"float", radius_name}, {"double", "confidence"}, {"int", "extra_list", true, "uchar"},
                                {"uchar", "alpha"}};
  fas::test::Rng rng(seed);
  for (size_t i = props.size() - 1; i > 0; --i) std::swap(props[i], props[size_t(rng.next() % (i + 1))]);
  PlyElement e{"vertex", props, {}};
  for (size_t v = 0; v < s.size(); ++v) {
    std::vector<std::vector<double>> row;
    for (const PlyProp& p : props) {
      const std::string& nm = p.name;
      if (nm == "x") row.push_back({s.xyz[3 * v]});
      else if (nm == "y") row.push_back({s.xyz[3 * v + 1]});
      else if (nm == "z") row.push_back({s.xyz[3 * v + 2]});
      else if (nm == "nx") row.push_back({s.n[3 * v]});
      else if (nm == "ny") row.push_back({s.n[3 * v + 1]});
      else if (nm == "nz") row.push_back({s.n[3 * v + 2]});
      else if (nm == "red") row.push_back({double(s.rgb[3 * v])});
      else if (nm == "green") row.push_back({double(s.rgb[3 * v + 1])});
      else if (nm == "blue") row.push_back({double(s.rgb[3 * v + 2])});
      else if (nm == radius_name) row.push_back({s.radius[v]});
      else if (nm == "confidence") row.push_back({0.25 * double(v)});
      else if (nm == "alpha") row.push_back({255});
      else {
        std::vector<double> list;
        for (size_t k = 0; k < v % 4; ++k) list.push_back(double(k) - 7);
        row.push_back(list);
      }
    }
    e.rows.push_back(row);
  }
  return e;
}

// Elements nobody asked for, with scalars and lists, to put before and after the vertices.
PlyElement unknownElement(const std::string& name, size_t rows) {
  PlyElement e{name, {{"short", "id"}, {"float", "values", true, "int"}, {"double", "w"}}, {}};
  for (size_t r = 0; r < rows; ++r) e.rows.push_back({{double(r)}, std::vector<double>(r % 3, 1.5), {2.0}});
  return e;
}

PlyElement faceElement(const std::vector<std::vector<double>>& polys, const std::string& count_type = "uchar",
                       const std::string& index_type = "int", const std::string& name = "vertex_indices") {
  PlyElement e{"face", {{"uchar", "flags"}, {index_type, name, true, count_type}}, {}};
  for (const auto& p : polys) e.rows.push_back({{1}, p});
  return e;
}

PlyElement simpleVertices(size_t n) {
  PlyElement e{"vertex", {{"float", "x"}, {"float", "y"}, {"float", "z"}}, {}};
  for (size_t i = 0; i < n; ++i) e.rows.push_back({{double(i)}, {double(i % 2)}, {0}});
  return e;
}

bool startsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

}  // namespace

TEST_CASE("readPlyFromMemory reads every encoding, property order and extra content") {
  const Surfels s = makeSurfels(57, 1);
  for (PlyEncoding enc : kEncodings) {
    for (uint64_t seed : {11u, 12u, 13u}) {
      INFO(encodingName(enc) << " seed " << seed);
      const std::vector<PlyElement> elements = {unknownElement("camera", 3), vertexElement(s, seed),
                                                faceElement({{0, 1, 2}, {2, 3, 4, 5}}), unknownElement("material", 4)};
      const Result r = readBytes(emitPly(elements, enc, {"made by a test", "TextureFile none.png"}));
      REQUIRE(r.ok);
      REQUIRE(r.model.positions == s.xyz);
      REQUIRE(r.model.normals == s.n);
      REQUIRE(r.model.radii == s.radius);
      REQUIRE(r.model.colors.size() == 3 * s.size());
      for (size_t i = 0; i < s.rgb.size(); ++i) REQUIRE(r.model.colors[i] == fas::srgbByteToLinear(s.rgb[i]));
      REQUIRE(r.model.triangles == std::vector<uint32_t>{0, 1, 2, 2, 3, 4, 2, 4, 5});
      REQUIRE(r.report.vertices == s.size());
      REQUIRE(r.report.faces == 2);
      REQUIRE(r.report.triangles == 3);
      REQUIRE(r.report.format ==
              std::string(enc == PlyEncoding::kAscii ? "ply-ascii" : enc == PlyEncoding::kBinaryLe ? "ply-binary-le" : "ply-binary-be"));
      REQUIRE(r.report.attributes == std::vector<std::string>{"position", "normal", "color", "radius"});
      REQUIRE(r.report.warnings == std::vector<std::string>{"TextureFile comment ignored (PLY textures are not loaded)"});
    }
  }
}

TEST_CASE("readPlyFromMemory converts every scalar type") {
  // One vertex per type pair; x holds the value in the tested type.
  const std::vector<std::pair<std::string, double>> cases = {
      {"char", -100},  {"int8", 100},       {"uchar", 250},        {"uint8", 7},           {"short", -30000},
      {"int16", 1234}, {"ushort", 60000},   {"uint16", 3},         {"int", -2000000000},   {"int32", 5},
      {"uint", 4000000000.0}, {"uint32", 9}, {"float", 0.125},     {"float32", -3.5},      {"double", 1e30},
      {"float64", -2.25}};
  for (PlyEncoding enc : kEncodings) {
    for (const auto& [type, value] : cases) {
      INFO(encodingName(enc) << " " << type);
      PlyElement e{"vertex", {{type, "x"}, {"float", "y"}, {type, "z"}}, {{{value}, {1}, {value}}}};
      const Result r = readBytes(emitPly({e}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.positions == std::vector<float>{float(value), 1.f, float(value)});
    }
  }
  SECTION("a vertex with only x y z is a point set without other attributes") {
    const Result r = readBytes(emitPly({simpleVertices(4)}, PlyEncoding::kBinaryLe));
    REQUIRE(r.ok);
    REQUIRE(r.model.normals.empty());
    REQUIRE(r.model.colors.empty());
    REQUIRE(r.model.radii.empty());
    REQUIRE(r.model.triangles.empty());
    REQUIRE(r.report.attributes == std::vector<std::string>{"position"});
  }
}

TEST_CASE("readPlyFromMemory accepts alternative attribute names") {
  for (PlyEncoding enc : kEncodings) {
    INFO(encodingName(enc));
    DYNAMIC_SECTION("surfel_radius, normal_x.. and r g b name radius, normal and color" << " (" << encodingName(enc) << ")") {
      PlyElement e{"vertex",
                   {{"float", "x"}, {"float", "y"}, {"float", "z"}, {"float", "normal_x"}, {"float", "normal_y"},
                    {"float", "normal_z"}, {"uchar", "r"}, {"uchar", "g"}, {"uchar", "b"}, {"float", "surfel_radius"}},
                   {{{1}, {2}, {3}, {0}, {0}, {1}, {10}, {20}, {30}, {0.5}}}};
      const Result r = readBytes(emitPly({e}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.normals == std::vector<float>{0, 0, 1});
      REQUIRE(r.model.radii == std::vector<float>{0.5f});
      REQUIRE(r.model.colors == std::vector<float>{fas::srgbByteToLinear(10), fas::srgbByteToLinear(20),
                                                   fas::srgbByteToLinear(30)});
    }
    DYNAMIC_SECTION("float colors are sRGB-encoded in [0, 1], ushort colors use 0..65535" << " (" << encodingName(enc) << ")") {
      PlyElement e{"vertex",
                   {{"float", "x"}, {"float", "y"}, {"float", "z"}, {"float", "diffuse_red"},
                    {"double", "diffuse_green"}, {"float", "diffuse_blue"}},
                   {{{0}, {0}, {0}, {0.5}, {1.0}, {0.0}}}};
      Result r = readBytes(emitPly({e}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.colors == std::vector<float>{fas::srgbToLinear(0.5f), 1.f, 0.f});
      PlyElement u{"vertex",
                   {{"float", "x"}, {"float", "y"}, {"float", "z"}, {"ushort", "red"}, {"ushort", "green"},
                    {"ushort", "blue"}},
                   {{{0}, {0}, {0}, {65535}, {0}, {65535}}}};
      r = readBytes(emitPly({u}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.colors == std::vector<float>{1.f, 0.f, 1.f});
    }
    DYNAMIC_SECTION("u v texture coordinates are read with v flipped to point down" << " (" << encodingName(enc) << ")") {
      PlyElement e{"vertex", {{"float", "x"}, {"float", "y"}, {"float", "z"}, {"float", "s"}, {"float", "t"}},
                   {{{0}, {0}, {0}, {0.25}, {0.75}}}};
      const Result r = readBytes(emitPly({e}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.uvs == std::vector<float>{0.25f, 0.25f});
      REQUIRE(r.report.attributes == std::vector<std::string>{"position", "uv"});
    }
  }
}

TEST_CASE("readPlyFromMemory triangulates faces and strips") {
  for (PlyEncoding enc : kEncodings) {
    INFO(encodingName(enc));
    DYNAMIC_SECTION("polygons are fanned and degenerate triangles dropped and counted" << " (" << encodingName(enc) << ")") {
      // Quad 0 1 2 3 -> (0 1 2) (0 2 3); pentagon with a repeated index drops one fan triangle.
      const Result r = readBytes(
          emitPly({simpleVertices(6), faceElement({{0, 1, 2, 3}, {0, 1, 1, 4, 5}, {5, 4}}, "uint", "uint")}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 1, 4, 0, 4, 5});
      REQUIRE(r.stats.face_triangles == 5);
      REQUIRE(r.stats.degenerate_dropped == 1);
      REQUIRE(r.stats.short_faces_dropped == 1);
      REQUIRE(r.report.faces == 3);
      REQUIRE(r.report.triangles == 4);
      REQUIRE(r.report.warnings ==
              std::vector<std::string>{"1 faces with fewer than 3 vertices dropped",
                                       "1 degenerate triangles (repeated vertex index) dropped"});
    }
    DYNAMIC_SECTION("the face list may be called vertex_index and use any integer types" << " (" << encodingName(enc) << ")") {
      const Result r =
          readBytes(emitPly({faceElement({{2, 1, 0}}, "short", "ushort", "vertex_index"), simpleVertices(3)}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.triangles == std::vector<uint32_t>{2, 1, 0});
    }
    DYNAMIC_SECTION("tristrips alternate winding, restart at -1 and drop degenerate triangles" << " (" << encodingName(enc) << ")") {
      // Strip 0 1 2 3 4 -> (0 1 2) (2 1 3) (2 3 4); strip 5 5 6 7 -> (5 5 6) dropped, (6 5 7).
      PlyElement strips{"tristrips", {{"int", "vertex_indices", true, "int"}},
                        {{{0, 1, 2, 3, 4, -1, 5, 5, 6, 7}}}};
      const Result r = readBytes(emitPly({simpleVertices(8), strips}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.triangles == std::vector<uint32_t>{0, 1, 2, 2, 1, 3, 2, 3, 4, 6, 5, 7});
      REQUIRE(r.stats.strips == 2);
      REQUIRE(r.stats.strip_triangles == 5);
      REQUIRE(r.stats.degenerate_dropped == 1);
      REQUIRE(r.report.faces == 2);
      REQUIRE(r.report.triangles == 4);
    }
  }
}

TEST_CASE("readPlyFromMemory rejects bad input with a one-line message") {
  const std::string v3 = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  auto expectError = [](const Result& r, const std::string& message) {
    INFO(r.error);
    REQUIRE_FALSE(r.ok);
    REQUIRE(startsWith(r.error, "t.ply: "));
    REQUIRE(r.error == "t.ply: " + message);
    REQUIRE(r.error.find('\n') == std::string::npos);
    REQUIRE(r.model.positions.empty());
  };
  SECTION("a file without the ply magic line") {
    expectError(readText("plx\nformat ascii 1.0\nend_header\n"), "missing 'ply' magic line");
    expectError(readText(""), "missing 'ply' magic line");
  }
  SECTION("a missing or unknown format line") {
    expectError(readText("ply\nelement vertex 1\nend_header\n"), "missing format line");
    expectError(readText("ply\nformat binary_middle_endian 1.0\nend_header\n"),
                "unknown format 'binary_middle_endian'");
  }
  SECTION("a header without end_header") {
    expectError(readText("ply\nformat ascii 1.0\nelement vertex 1\n"), "header has no end_header line");
  }
  SECTION("an unsupported property type") {
    expectError(readText("ply\nformat ascii 1.0\nelement vertex 1\nproperty int64 x\nend_header\n"),
                "header line 4: unsupported property type 'int64'");
    expectError(readText("ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n"),
                "header line 4: list count type 'float' is not an integer type");
  }
  SECTION("missing x, y or z") {
    expectError(readText("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n"),
                "element vertex has no 'z' property");
  }
  SECTION("no vertices") {
    expectError(readText("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                         "property float z\nend_header\n"),
                "no vertices (element vertex has count 0)");
    expectError(readText("ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n"),
                "no 'vertex' element");
  }
  SECTION("ASCII with too few lines or values, or too many values") {
    expectError(readText(v3 + "end_header\n0.5 0.5 0.5\n1.5 1.5 1.5\n"), "vertex 2: file ends early (2 of 3 records present)");
    expectError(readText(v3 + "end_header\n0.5 0.5 0.5\n1.5 1.5\n2.5 2.5 2.5\n"), "vertex 1: too few values (line 9)");
    expectError(readText(v3 + "end_header\n0.5 0.5 0.5\n1.5 1.5 1.5 1.5\n2.5 2.5 2.5\n"),
                "vertex 1: more values than the header declares (line 9)");
    expectError(readText(v3 + "end_header\n0.5 0.5 0.5\n1.5 zz 1.5\n2.5 2.5 2.5\n"), "vertex 1: invalid float value 'zz' (line 9)");
  }
  SECTION("binary data that ends early") {
    for (PlyEncoding enc : {PlyEncoding::kBinaryLe, PlyEncoding::kBinaryBe}) {
      std::vector<uint8_t> bytes = emitPly({simpleVertices(10), faceElement({{0, 1, 2}, {1, 2, 3}})}, enc);
      bytes.resize(bytes.size() - 3);
      expectError(readBytes(bytes), "face 1: list of 3 entries runs past the end of the data");
      bytes.resize(bytes.size() - 2 * 14 + 2);  // cut inside the vertices
      expectError(readBytes(bytes), "element vertex claims 10 records but only 119 bytes of data remain");
    }
  }
  SECTION("NaN or infinite coordinates") {
    for (PlyEncoding enc : kEncodings) {
      PlyElement e = simpleVertices(5);
      e.rows[3][1] = {std::numeric_limits<double>::quiet_NaN()};
      expectError(readBytes(emitPly({e}, enc)), "vertex 3: non-finite coordinate");
      e = simpleVertices(5);
      e.rows[4][2] = {std::numeric_limits<double>::infinity()};
      expectError(readBytes(emitPly({e}, enc)), "vertex 4: non-finite coordinate");
    }
    expectError(readText(v3 + "end_header\n0 0 0\n1 1 1\n2 inf 2\n"), "vertex 2: non-finite coordinate");
  }
  SECTION("zero, negative or non-finite radii") {
    for (PlyEncoding enc : kEncodings) {
      for (double bad : {0.0, -0.5, std::numeric_limits<double>::infinity()}) {
        PlyElement e = simpleVertices(3);
        e.props.push_back({"float", "radius"});
        for (auto& row : e.rows) row.push_back({0.1});
        e.rows[1][3] = {bad};
        const Result r = readBytes(emitPly({e}, enc));
        REQUIRE_FALSE(r.ok);
        REQUIRE(startsWith(r.error, "t.ply: vertex 1: radius must be finite and > 0 (got "));
      }
    }
  }
  SECTION("face indices out of range name the face and the index") {
    for (PlyEncoding enc : kEncodings) {
      expectError(readBytes(emitPly({simpleVertices(4), faceElement({{0, 1, 2}, {0, 2, 4}})}, enc)),
                  "face 1: vertex index 4 out of range (4 vertices)");
      expectError(readBytes(emitPly({simpleVertices(4), faceElement({{0, -1, 2}})}, enc)),
                  "face 0: vertex index -1 out of range (4 vertices)");
      PlyElement strips{"tristrips", {{"int", "vertex_indices", true, "int"}}, {{{0, 1, 2, 9}}}};
      expectError(readBytes(emitPly({simpleVertices(4), strips}, enc)),
                  "tristrips 0: vertex index 9 out of range (4 vertices)");
    }
  }
  SECTION("malformed header lines") {
    expectError(readText("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float x\nend_header\n"),
                "header line 5: duplicate property 'x' in element 'vertex'");
    expectError(readText("ply\nformat ascii 1.0\nelement vertex 1\nelement vertex 2\nend_header\n"),
                "header line 4: duplicate element 'vertex'");
    expectError(readText("ply\nformat ascii 1.0\nproperty float x\nend_header\n"),
                "header line 3: property before any element");
    expectError(readText("ply\nformat ascii 1.0\nelemnt vertex 1\nend_header\n"),
                "header line 3: unknown header keyword 'elemnt'");
    expectError(readText("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n"),
                "header line 3: invalid element count '-3'");
    expectError(readText("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nelement junk 5\nend_header\n"),
                "element 'junk' has 5 records but no properties");
  }
  SECTION("ASCII values that do not fit their type") {
    const std::string h = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                          "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
    expectError(readText(h + "0 0 1e400 1 2 3\n"), "vertex 0: invalid float value '1e400' (line 11)");
    expectError(readText(h + "0 0 0 1 300 3\n"), "vertex 0: invalid uchar value '300' (line 11)");
    expectError(readText(h + "0 0 0 1 -1 3\n"), "vertex 0: invalid uchar value '-1' (line 11)");
    expectError(readText(h + "0 0 0 1 2.5 3\n"), "vertex 0: invalid uchar value '2.5' (line 11)");
  }
  SECTION("a negative binary list count") {
    std::vector<uint8_t> bytes = emitPly({simpleVertices(3), faceElement({{0, 1, 2}}, "char")}, PlyEncoding::kBinaryLe);
    bytes[bytes.size() - 13] = 0xff;  // the count byte: -1
    expectError(readBytes(bytes), "face 0: negative list count -1");
  }
  SECTION("a face index list of float type") {
    expectError(readBytes(emitPly({simpleVertices(3), faceElement({{0, 1, 2}}, "uchar", "float")}, PlyEncoding::kBinaryLe)),
                "element face: index list 'vertex_indices' has non-integer type float");
  }
}

TEST_CASE("readPlyFromMemory fails fast on hostile sizes") {
  SECTION("a header claiming 2^62 vertices fails before allocating") {
    for (const char* fmt : {"ascii", "binary_little_endian", "binary_big_endian"}) {
      const Result r = readText(std::string("ply\nformat ") + fmt +
                                " 1.0\nelement vertex 4611686018427387904\nproperty float x\nproperty float y\n"
                                "property float z\nend_header\n0 0 0\n");
      REQUIRE_FALSE(r.ok);
      REQUIRE(startsWith(r.error, "t.ply: element vertex claims 4611686018427387904 records but only "));
    }
  }
  SECTION("a count too large for 64 bits is an invalid count") {
    const Result r = readText("ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\nend_header\n");
    REQUIRE(r.error == "t.ply: header line 3: invalid element count '99999999999999999999999'");
  }
  SECTION("a face list claiming 4 billion entries fails without reading them") {
    std::vector<uint8_t> bytes = emitPly({simpleVertices(3), faceElement({{0, 1, 2}}, "uint")}, PlyEncoding::kBinaryLe);
    const uint32_t huge = 4000000000u;
    std::memcpy(bytes.data() + bytes.size() - 16, &huge, 4);
    Result r = readBytes(bytes);
    REQUIRE(r.error == "t.ply: face 0: list of 4000000000 entries runs past the end of the data");
    r = readText("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 1\nproperty list uint int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                 "4000000000 0 1 2\n");
    REQUIRE(r.error == "t.ply: face 0: list claims 4000000000 entries but the line has 3 (line 13)");
  }
  SECTION("a 5 MB comment line exceeds the header limit") {
    std::string text = "ply\nformat ascii 1.0\ncomment " + std::string(5u << 20, 'a') +
                       "\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
    const Result r = readText(text);
    REQUIRE(r.error == "t.ply: header longer than 1048576 bytes (no end_header within the limit)");
  }
  SECTION("an unknown element claiming 2^40 records fails before skipping them") {
    std::vector<uint8_t> bytes = toBytes(
        "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
        "element junk 1099511627776\nproperty list uint uchar stuff\nend_header\n");
    bytes.resize(bytes.size() + 12 + 64, 0);
    const Result r = readBytes(bytes);
    REQUIRE(r.error == "t.ply: element junk claims 1099511627776 records but only 64 bytes of data remain");
  }
}

TEST_CASE("readPlyFromMemory fixes record-level problems with one warning each") {
  for (PlyEncoding enc : kEncodings) {
    INFO(encodingName(enc));
    DYNAMIC_SECTION("zero-length and non-finite normals become (0, 0, 0), counted in one line" << " (" << encodingName(enc) << ")") {
      PlyElement e = simpleVertices(4);
      for (const char* n : {"nx", "ny", "nz"}) e.props.push_back({"float", n});
      const double nan = std::numeric_limits<double>::quiet_NaN();
      const double normals[4][3] = {{0, 0, 1}, {0, 0, 0}, {nan, 0, 1}, {0, 0, 0}};
      for (size_t i = 0; i < 4; ++i)
        for (int c = 0; c < 3; ++c) e.rows[i].push_back({normals[i][c]});
      const Result r = readBytes(emitPly({e}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.normals == std::vector<float>{0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0});
      REQUIRE(r.stats.normals_zeroed == 3);
      REQUIRE(r.report.warnings ==
              std::vector<std::string>{"3 zero-length or non-finite normals set to (0, 0, 0) for re-estimation"});
    }
    DYNAMIC_SECTION("float colors outside [0, 1] are clamped, counted in one line" << " (" << encodingName(enc) << ")") {
      PlyElement e = simpleVertices(2);
      for (const char* n : {"red", "green", "blue"}) e.props.push_back({"float", n});
      e.rows[0].insert(e.rows[0].end(), {{1.5}, {-0.25}, {0.5}});
      e.rows[1].insert(e.rows[1].end(), {{1.0}, {2.0}, {0.0}});
      const Result r = readBytes(emitPly({e}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.colors == std::vector<float>{1.f, 0.f, fas::srgbToLinear(0.5f), 1.f, 1.f, 0.f});
      REQUIRE(r.report.warnings == std::vector<std::string>{"3 color values outside [0, 1] clamped"});
    }
    DYNAMIC_SECTION("an incomplete normal is ignored with a warning" << " (" << encodingName(enc) << ")") {
      PlyElement e = simpleVertices(2);
      e.props.push_back({"float", "nx"});
      for (auto& row : e.rows) row.push_back({1});
      const Result r = readBytes(emitPly({e}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.normals.empty());
      REQUIRE(r.report.warnings == std::vector<std::string>{"incomplete normal properties ignored"});
    }
  }
  SECTION("binary data after the last element is ignored with a warning") {
    std::vector<uint8_t> bytes = emitPly({simpleVertices(2)}, PlyEncoding::kBinaryLe);
    bytes.resize(bytes.size() + 5, 0);
    const Result r = readBytes(bytes);
    REQUIRE(r.ok);
    REQUIRE(r.report.warnings == std::vector<std::string>{"5 bytes after the last element ignored"});
  }
  SECTION("ASCII records beyond the header's count are ignored with a warning") {
    const Result r = readText("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                              "property float z\nend_header\n0 1 2\n3 4 5\n \n");
    REQUIRE(r.ok);
    REQUIRE(r.model.positions == std::vector<float>{0, 1, 2});
    REQUIRE(r.report.warnings == std::vector<std::string>{"8 bytes after the last element ignored"});
  }
  SECTION("a face element without an index list is ignored with a warning") {
    PlyElement faces{"face", {{"int", "material"}}, {{{1}}, {{2}}}};
    const Result r = readBytes(emitPly({simpleVertices(3), faces}, PlyEncoding::kBinaryBe));
    REQUIRE(r.ok);
    REQUIRE(r.model.triangles.empty());
    REQUIRE(r.report.warnings ==
            std::vector<std::string>{"element face has no vertex_indices list; its 2 records are ignored"});
  }
  SECTION("an empty element without properties is accepted in every encoding [fuzz]") {
    for (PlyEncoding enc : kEncodings) {
      const Result r = readBytes(emitPly({simpleVertices(2), PlyElement{"tristrips", {}, {}}}, enc));
      REQUIRE(r.ok);
      REQUIRE(r.model.vertexCount() == 2);
    }
  }
  SECTION("CRLF line ends, blank lines and obj_info are accepted in ASCII") {
    const Result r = readText("ply\r\nformat ascii 1.0\r\nobj_info scanner 1\r\nelement vertex 2\r\nproperty float x\r\n"
                              "property float y\r\nproperty float z\r\nend_header\r\n0 1 2\r\n\r\n3 4 5\r\n");
    REQUIRE(r.ok);
    REQUIRE(r.model.positions == std::vector<float>{0, 1, 2, 3, 4, 5});
    REQUIRE(r.report.warnings.empty());
  }
}

TEST_CASE("readPly") {
  const fas::test::ScratchDir scratch("fas_test_ply");
  const std::string& dir = scratch.path();
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;
  SECTION("a missing file is an error naming the file") {
    REQUIRE_FALSE(fas::readPly(dir + "/none.ply", model, report, error));
    REQUIRE(startsWith(error, dir + "/none.ply: cannot open file"));
  }
  SECTION("an empty file is an error saying so") {
    const std::string path = dir + "/empty.ply";
    REQUIRE(fas::writeFileAtomic(path, "", 0, error));
    REQUIRE_FALSE(fas::readPly(path, model, report, error));
    REQUIRE(error == path + ": file is empty (0 bytes)");
  }
  SECTION("errors and warnings name the file by its path") {
    const std::string path = dir + "/bad.ply";
    const std::string text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n";
    REQUIRE(fas::writeFileAtomic(path, text.data(), text.size(), error));
    REQUIRE_FALSE(fas::readPly(path, model, report, error));
    REQUIRE(error == path + ": element vertex has no 'z' property");
  }
}

TEST_CASE("writePlyToMemory") {
  fas::SurfelCloud cloud = fas::test::makeSphere(200, 2.f);
  fas::test::Rng rng(7);
  for (float& c : cloud.colors) c = rng.uniform();
  SECTION("the reader gets positions, normals and radii back bit for bit and the same color bytes") {
    std::vector<uint8_t> bytes;
    fas::writePlyToMemory(cloud, bytes);
    const Result r = readBytes(bytes);
    REQUIRE(r.ok);
    REQUIRE(r.report.format == "ply-binary-le");
    REQUIRE(std::memcmp(r.model.positions.data(), cloud.positions.data(), 4 * cloud.positions.size()) == 0);
    REQUIRE(std::memcmp(r.model.normals.data(), cloud.normals.data(), 4 * cloud.normals.size()) == 0);
    REQUIRE(std::memcmp(r.model.radii.data(), cloud.radii.data(), 4 * cloud.radii.size()) == 0);
    REQUIRE(r.model.colors.size() == cloud.colors.size());
    for (size_t i = 0; i < cloud.colors.size(); ++i)
      REQUIRE(fas::linearToSrgbByte(r.model.colors[i]) == fas::linearToSrgbByte(cloud.colors[i]));
    REQUIRE(bytes.size() == r.report.file_bytes);
    REQUIRE(bytes.size() - 31 * cloud.size() == std::string(reinterpret_cast<const char*>(bytes.data()),
                                                           bytes.size()).find("end_header\n") + 11);
  }
  SECTION("clouds spanning several decode blocks read back exactly, errors name the right vertex") {
    fas::SurfelCloud big = fas::test::makeSphere(3001, 1.f);  // 1024-record blocks: 2 full + partial
    for (float& c : big.colors) c = rng.uniform();
    std::vector<uint8_t> bytes;
    fas::writePlyToMemory(big, bytes);
    Result r = readBytes(bytes);
    REQUIRE(r.ok);
    REQUIRE(r.model.positions == big.positions);
    REQUIRE(r.model.normals == big.normals);
    REQUIRE(r.model.radii == big.radii);
    big.normals[3 * 2999 + 1] = std::numeric_limits<float>::quiet_NaN();
    fas::writePlyToMemory(big, bytes);
    r = readBytes(bytes);
    REQUIRE(r.ok);
    REQUIRE(r.stats.normals_zeroed == 1);
    REQUIRE(r.model.normals[3 * 2999 + 1] == 0.f);
    big.radii[2500] = -1.f;
    fas::writePlyToMemory(big, bytes);
    r = readBytes(bytes);
    REQUIRE(r.error == "t.ply: vertex 2500: radius must be finite and > 0 (got -1)");
    big.positions[3 * 2050 + 2] = std::numeric_limits<float>::infinity();
    fas::writePlyToMemory(big, bytes);
    r = readBytes(bytes);
    REQUIRE(r.error == "t.ply: vertex 2050: non-finite coordinate");
  }
  SECTION("every sRGB byte survives byte -> linear -> write -> read -> byte") {
    fas::SurfelCloud all = fas::test::makePlaneGrid(16, 16, 1.f, 0.75f);
    for (size_t i = 0; i < 256; ++i)
      for (int c = 0; c < 3; ++c) all.colors[3 * i + size_t(c)] = fas::srgbByteToLinear(uint8_t((i + 85 * size_t(c)) & 0xff));
    std::vector<uint8_t> bytes;
    fas::writePlyToMemory(all, bytes);
    const Result r = readBytes(bytes);
    REQUIRE(r.ok);
    for (size_t i = 0; i < 256; ++i)
      for (int c = 0; c < 3; ++c)
        REQUIRE(fas::linearToSrgbByte(r.model.colors[3 * i + size_t(c)]) == uint8_t((i + 85 * size_t(c)) & 0xff));
  }
  SECTION("a geometry-only cloud is written without color properties") {
    cloud.has_color = false;
    std::vector<uint8_t> bytes;
    fas::writePlyToMemory(cloud, bytes);
    const Result r = readBytes(bytes);
    REQUIRE(r.ok);
    REQUIRE(r.model.colors.empty());
    REQUIRE(r.model.radii == cloud.radii);
  }
  SECTION("writePly writes the same bytes to a file, and readPly reads them") {
    const fas::test::ScratchDir dir("fas_test_ply");
    const std::string path = dir.file("out.ply");
    std::string error;
    REQUIRE(fas::writePly(path, cloud, error));
    fas::InputModel model;
    fas::ReadReport report;
    REQUIRE(fas::readPly(path, model, report, error));
    REQUIRE(model.positions == cloud.positions);
    REQUIRE_FALSE(fas::writePly(dir.file("missing/out.ply"), cloud, error));
    REQUIRE(startsWith(error, dir.file("missing/out.ply") + ": cannot write output"));
  }
}

TEST_CASE("readPlyFromMemory never reads out of bounds on damaged files") {
  // Under ASan/UBSan these would catch any read past the buffer; in any build every outcome must
  // be a clean true/false with a one-line message on false.
  const Surfels s = makeSurfels(6, 3);
  for (PlyEncoding enc : kEncodings) {
    INFO(encodingName(enc));
    const std::vector<uint8_t> good = emitPly(
        {unknownElement("camera", 2), vertexElement(s, 5), faceElement({{0, 1, 2}, {2, 3, 4, 5}}),
         PlyElement{"tristrips", {{"int", "vertex_indices", true, "int"}}, {{{0, 1, 2, 3, -1, 4, 5, 0}}}}},
        enc);
    REQUIRE(readBytes(good).ok);
    DYNAMIC_SECTION("a file cut at every length (" << encodingName(enc) << ")") {
      for (size_t len = 0; len < good.size(); ++len) {
        // An exact-size copy, so a read past `len` is a read past the allocation.
        const std::vector<uint8_t> cut(good.begin(), good.begin() + std::ptrdiff_t(len));
        const Result r = readBytes(cut);
        if (!r.ok) {
          REQUIRE(startsWith(r.error, "t.ply: "));
          REQUIRE(r.error.find('\n') == std::string::npos);
        }
      }
    }
    DYNAMIC_SECTION("a file with seeded random bytes overwritten (" << encodingName(enc) << ")") {
      fas::test::Rng rng(99);
      for (int trial = 0; trial < 2000; ++trial) {
        std::vector<uint8_t> bad = good;
        const int flips = 1 + int(rng.next() % 4);
        for (int f = 0; f < flips; ++f) bad[size_t(rng.next() % bad.size())] = uint8_t(rng.next());
        const Result r = readBytes(bad);
        if (!r.ok) {
          REQUIRE(startsWith(r.error, "t.ply: "));
          REQUIRE(r.error.find('\n') == std::string::npos);
        } else {
          for (uint32_t idx : r.model.triangles) REQUIRE(idx < r.model.vertexCount());
        }
      }
    }
  }
}
