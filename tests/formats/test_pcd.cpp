// The PCD reader on small hand-made clouds (every encoding, the LZF decoder, the bad-input
// table of pcd_reader.cpp) and on the real office scan beside the checkout.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "common/data.h"
#include "common/scratch_dir.h"
#include "fas/data/color.h"
#include "fas/formats/io.h"
#include "fas/formats/model_reader.h"
#include "fas/formats/pcd.h"
#include "fas/formats/ply.h"

namespace {

const float kNan = std::numeric_limits<float>::quiet_NaN();

std::vector<uint8_t> bytesOf(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

template <typename T>
void append(std::vector<uint8_t>& out, T v) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.insert(out.end(), b, b + sizeof(T));
}

struct Read {
  bool ok = false;
  fas::InputModel model;
  fas::ReadReport report;
  fas::PcdReadStats stats;
  std::string error;
};

Read read(const std::vector<uint8_t>& bytes) {
  Read r;
  r.ok = fas::readPcdFromMemory(bytes.data(), bytes.size(), "c.pcd", r.model, r.report, r.error, &r.stats);
  return r;
}
Read read(const std::string& text) { return read(bytesOf(text)); }

// A literal-only LZF stream: valid, if not small.
std::vector<uint8_t> lzfLiterals(const std::vector<uint8_t>& raw) {
  std::vector<uint8_t> out;
  for (size_t i = 0; i < raw.size(); i += 32) {
    const size_t len = std::min<size_t>(32, raw.size() - i);
    out.push_back(uint8_t(len - 1));
    out.insert(out.end(), raw.begin() + long(i), raw.begin() + long(i + len));
  }
  return out;
}

uint32_t packRgb(uint8_t r, uint8_t g, uint8_t b) { return uint32_t(r) << 16 | uint32_t(g) << 8 | b; }
float bitsAsFloat(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

// Three points of x y z (float), normal (float), rgb (packed float), a padding byte and an int16
// field: one record layout for the binary and compressed tests.
const char* kHeader3 =
    "# .PCD v0.7 - Point Cloud Data file format\n"
    "VERSION 0.7\n"
    "FIELDS x y z normal_x normal_y normal_z rgb _ label\n"
    "SIZE 4 4 4 4 4 4 4 1 2\n"
    "TYPE F F F F F F F U I\n"
    "COUNT 1 1 1 1 1 1 1 1 1\n"
    "WIDTH 3\n"
    "HEIGHT 1\n"
    "VIEWPOINT 0 0 0 1 0 0 0\n"
    "POINTS 3\n";

const float kPos[3][3] = {{1.f, 2.f, 3.f}, {-0.5f, 0.25f, 7.f}, {kNan, 0.f, 0.f}};
const float kNrm[3][3] = {{0.f, 0.f, 1.f}, {kNan, 0.f, 0.f}, {1.f, 0.f, 0.f}};
const uint32_t kRgb[3] = {packRgb(255, 0, 10), packRgb(1, 2, 3), packRgb(9, 9, 9)};

void checkThree(const Read& r) {
  INFO(r.error);
  REQUIRE(r.ok);
  REQUIRE(r.model.vertexCount() == 2);  // the NaN point is dropped
  CHECK(r.stats.points_dropped == 1);
  CHECK(r.stats.normals_zeroed == 1);
  CHECK(r.report.vertices == 3);
  CHECK(r.report.attributes == std::vector<std::string>{"position", "normal", "color"});
  for (int c = 0; c < 3; ++c) {
    CHECK(r.model.positions[size_t(c)] == kPos[0][c]);
    CHECK(r.model.positions[size_t(3 + c)] == kPos[1][c]);
  }
  CHECK(r.model.normals == std::vector<float>{0.f, 0.f, 1.f, 0.f, 0.f, 0.f});
  CHECK(r.model.colors[0] == fas::srgbByteToLinear(255));
  CHECK(r.model.colors[1] == fas::srgbByteToLinear(0));
  CHECK(r.model.colors[2] == fas::srgbByteToLinear(10));
  CHECK(r.model.colors[3] == fas::srgbByteToLinear(1));
  CHECK(r.model.colors[5] == fas::srgbByteToLinear(3));
  CHECK_FALSE(r.model.has_viewpoint);  // unorganized, default pose
  REQUIRE(r.report.warnings.size() == 2);
  CHECK(r.report.warnings[0] == "1 of 3 points with a non-finite coordinate dropped");
  CHECK(r.report.warnings[1] == "1 zero-length or non-finite normals set to (0, 0, 0) for re-estimation");
}

std::vector<uint8_t> binaryThree() {
  std::vector<uint8_t> b = bytesOf(std::string(kHeader3) + "DATA binary\n");
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < 3; ++c) append(b, kPos[i][c]);
    for (int c = 0; c < 3; ++c) append(b, kNrm[i][c]);
    append(b, kRgb[i]);
    append(b, uint8_t(0));
    append(b, int16_t(-7));
  }
  return b;
}

// The same three points, fields one after another, LZF-packed.
std::vector<uint8_t> compressedThree(std::vector<uint8_t> (*pack)(const std::vector<uint8_t>&) = lzfLiterals) {
  std::vector<uint8_t> raw;
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 3; ++i) append(raw, kPos[i][c]);
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 3; ++i) append(raw, kNrm[i][c]);
  for (int i = 0; i < 3; ++i) append(raw, kRgb[i]);
  for (int i = 0; i < 3; ++i) append(raw, uint8_t(0));
  for (int i = 0; i < 3; ++i) append(raw, int16_t(-7));
  const std::vector<uint8_t> packed = pack(raw);
  std::vector<uint8_t> b = bytesOf(std::string(kHeader3) + "DATA binary_compressed\n");
  append(b, uint32_t(packed.size()));
  append(b, uint32_t(raw.size()));
  b.insert(b.end(), packed.begin(), packed.end());
  return b;
}

}  // namespace

TEST_CASE("lzfDecompress: literal runs and back references, and corrupt streams") {
  // "abc" as a literal, then a 9-byte reference 3 back (extended length: 7 + 0 + 2), then a
  // 3-byte reference 12 back.
  const std::vector<uint8_t> in = {2, 'a', 'b', 'c', 0xE0, 0x00, 0x02, 0x20, 0x0B};
  std::vector<uint8_t> out(15);
  REQUIRE(fas::lzfDecompress(in.data(), in.size(), out.data(), out.size()));
  CHECK(std::string(out.begin(), out.end()) == "abcabcabcabcabc");

  SECTION("the output size must match exactly") {
    std::vector<uint8_t> longer(16), shorter(14);
    CHECK_FALSE(fas::lzfDecompress(in.data(), in.size(), longer.data(), longer.size()));
    CHECK_FALSE(fas::lzfDecompress(in.data(), in.size(), shorter.data(), shorter.size()));
  }
  SECTION("a reference before the start of the output") {
    const std::vector<uint8_t> bad = {0, 'a', 0x20, 0x01};  // 2 back with 1 byte written
    std::vector<uint8_t> o(4);
    CHECK_FALSE(fas::lzfDecompress(bad.data(), bad.size(), o.data(), o.size()));
  }
  SECTION("a literal run or a reference cut short") {
    const std::vector<uint8_t> lit = {4, 'a', 'b'};
    const std::vector<uint8_t> ref = {0, 'a', 0xE0};
    std::vector<uint8_t> o(5);
    CHECK_FALSE(fas::lzfDecompress(lit.data(), lit.size(), o.data(), o.size()));
    CHECK_FALSE(fas::lzfDecompress(ref.data(), ref.size(), o.data(), o.size()));
  }
}

TEST_CASE("readPcdFromMemory reads every encoding alike") {
  SECTION("binary") {
    const Read r = read(binaryThree());
    checkThree(r);
    CHECK(r.report.format == "pcd-binary");
  }
  SECTION("binary_compressed, with the zero padding PCL leaves after the block") {
    std::vector<uint8_t> b = compressedThree();
    b.resize(b.size() + 100, 0);
    const Read r = read(b);
    checkThree(r);
    CHECK(r.report.format == "pcd-binary-compressed");
  }
  SECTION("ascii: rgb as the integer of its bits (newer PCL) or as the float (older)") {
    std::string t = std::string(kHeader3) + "DATA ascii\n";
    t += "1 2 3 0 0 1 " + std::to_string(kRgb[0]) + " 0 -7\n";
    char line[160];
    std::snprintf(line, sizeof line, "-0.5 0.25 7 nan 0 0 %.9g 0 -7\r\n\n", double(bitsAsFloat(kRgb[1])));
    t += line;
    t += "nan 0 0 1 0 0 " + std::to_string(kRgb[2]) + " 0 -7";  // no final line end
    const Read r = read(t);
    checkThree(r);
    CHECK(r.report.format == "pcd-ascii");
  }
}

TEST_CASE("readPcdFromMemory: types, field counts, versions and the viewpoint") {
  SECTION("double, integer and count > 1 fields; a 0.5 header without SIZE and TYPE") {
    std::vector<uint8_t> b = bytesOf(
        "FIELDS x y z fpfh\nSIZE 8 2 1 4\nTYPE F I U F\nCOUNT 1 1 1 3\nWIDTH 1\nPOINTS 1\nDATA binary\n");
    append(b, 0.125);
    append(b, int16_t(-300));
    append(b, uint8_t(200));
    for (int i = 0; i < 3; ++i) append(b, 9.f);
    Read r = read(b);
    INFO(r.error);
    REQUIRE(r.ok);
    CHECK(r.model.positions == std::vector<float>{0.125f, -300.f, 200.f});
    CHECK(r.model.normals.empty());
    CHECK(r.model.colors.empty());

    r = read(std::string("COLUMNS x y z\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n"));
    INFO(r.error);
    REQUIRE(r.ok);
    CHECK(r.model.positions == std::vector<float>{1, 2, 3, 4, 5, 6});
    CHECK(r.stats.width == 2);
    CHECK(r.stats.height == 1);
  }
  SECTION("an organized cloud is one sensor image: its viewpoint orients the normals") {
    const Read r = read(std::string("VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\n"
                                    "VIEWPOINT 0.5 -1 2 1 0 0 0\nPOINTS 4\nDATA ascii\n0 0 1\nnan nan nan\n1 0 1\n0 1 1\n"));
    INFO(r.error);
    REQUIRE(r.ok);
    CHECK(r.model.vertexCount() == 3);
    REQUIRE(r.model.has_viewpoint);
    CHECK(r.model.viewpoint[0] == 0.5f);
    CHECK(r.model.viewpoint[1] == -1.f);
    CHECK(r.model.viewpoint[2] == 2.f);
    REQUIRE(r.report.warnings.size() == 1);
    CHECK(r.report.warnings[0] ==
          "1 of 4 points with a non-finite coordinate dropped (pixels without depth in the organized 2 x 2 cloud)");
  }
  SECTION("an unorganized cloud with a pose other than the default keeps it too") {
    const Read r = read(std::string("FIELDS x y z\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 0.707 0 0.707 0\nPOINTS 1\n"
                                    "DATA ascii\n1 2 3\n"));
    REQUIRE(r.ok);
    CHECK(r.model.has_viewpoint);
    CHECK(r.model.viewpoint[0] == 0.f);
  }
  SECTION("bytes after the data, other than zero padding, are reported") {
    std::vector<uint8_t> b = binaryThree();
    b.push_back(1);
    const Read r = read(b);
    REQUIRE(r.ok);
    CHECK(r.report.warnings.back() == "1 bytes after the last point ignored");
  }
  SECTION("an rgb field of another size is ignored with a warning") {
    const Read r = read(std::string("FIELDS x y z rgb\nSIZE 4 4 4 1\nTYPE F F F U\nPOINTS 1\nDATA ascii\n1 2 3 4\n"));
    REQUIRE(r.ok);
    CHECK(r.model.colors.empty());
    CHECK(r.report.warnings == std::vector<std::string>{"color field 'rgb' is not 4 bytes: colors ignored"});
  }
}

TEST_CASE("readPcdFromMemory rejects bad input with one line naming the problem") {
  auto error = [](const std::string& text) {
    const Read r = read(text);
    CHECK_FALSE(r.ok);
    CHECK(r.model.vertexCount() == 0);
    return r.error;
  };
  const std::string xyz = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
  CHECK(error(xyz + "POINTS 1\n") == "c.pcd: header has no DATA line");
  CHECK(error(xyz + "POINTS 1\nSPEED 3\nDATA ascii\n") == "c.pcd: header line 5: unknown keyword 'SPEED'");
  CHECK(error("FIELDS x y z\nSIZE 4 4\nDATA ascii\n") == "c.pcd: header line 2: SIZE has 2 values for 3 fields");
  CHECK(error("SIZE 4 4 4\nDATA ascii\n") == "c.pcd: header line 1: SIZE before FIELDS");
  CHECK(error("FIELDS x y z\nTYPE F F D\nDATA ascii\n") == "c.pcd: header line 2: field 'z': TYPE 'D' is not I, U or F");
  CHECK(error("FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n") ==
        "c.pcd: field 'z': TYPE F with SIZE 2 is not a PCD type");
  CHECK(error("FIELDS x y z\nSIZE 4 4 0\nDATA ascii\n") == "c.pcd: header line 2: field 'z': invalid SIZE '0'");
  CHECK(error("FIELDS x y x\nDATA ascii\n") == "c.pcd: header line 1: duplicate field 'x'");
  CHECK(error(xyz + "WIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n") ==
        "c.pcd: WIDTH x HEIGHT (2 x 2) is not POINTS (3)");
  CHECK(error(xyz + "HEIGHT 2\nPOINTS 2\nDATA ascii\n") == "c.pcd: HEIGHT given but no WIDTH");
  CHECK(error(xyz + "POINTS 0\nDATA ascii\n") == "c.pcd: no points (POINTS 0)");
  CHECK(error(xyz + "POINTS 5000000000\nDATA binary\n") == "c.pcd: too many points (5000000000; at most 4294967295)");
  CHECK(error("FIELDS x z\nPOINTS 1\nDATA ascii\n1 2\n") == "c.pcd: no 'y' field");
  CHECK(error(xyz + "POINTS 1\nDATA zip\n") ==
        "c.pcd: header line 5: unknown DATA 'zip' (expected ascii, binary or binary_compressed)");
  CHECK(error(xyz + "VIEWPOINT 0 0 0 1\nPOINTS 1\nDATA ascii\n") ==
        "c.pcd: header line 4: VIEWPOINT needs 7 values (tx ty tz qw qx qy qz), got 4");
  CHECK(error(xyz + "POINTS 1\nDATA ascii\n1    2\n") ==
        "c.pcd: point 0 (data line 1): 2 values, the header declares 3");
  CHECK(error(xyz + "POINTS 1\nDATA ascii\n1 two 3\n") ==
        "c.pcd: point 0 (data line 1): invalid value 'two' for field 'y'");
  CHECK(error(xyz + "POINTS 3\nDATA ascii\n1.0 2.0 3.0\n4.0 5.0 6.0\n") ==
        "c.pcd: file ends early (2 of 3 points present)");
  CHECK(error(xyz + "POINTS 100\nDATA ascii\n1 2 3\n") ==
        "c.pcd: POINTS 100 with 3 values each, but only 6 bytes of data remain");
  CHECK(error(xyz + "POINTS 2\nDATA ascii\nnan 0 0\n0 inf 0\n") ==
        "c.pcd: no point with finite coordinates (all 2 are NaN or infinite)");
  CHECK(error(xyz + "POINTS 2\nDATA binary\n" + std::string(12, '\0')) ==
        "c.pcd: data ends early (1 of 2 points of 12 bytes present)");
  CHECK(error(std::string(fas::kPcdMaxHeaderBytes + 10, '#')) ==
        "c.pcd: header longer than 1048576 bytes (no DATA line within the limit)");

  SECTION("binary_compressed: sizes and stream checked before use") {
    const std::vector<uint8_t> good = compressedThree();
    const size_t at = std::strlen(kHeader3) + std::strlen("DATA binary_compressed\n");  // the two sizes
    uint32_t packed, raw;
    std::memcpy(&packed, good.data() + at, 4);
    std::memcpy(&raw, good.data() + at + 4, 4);
    REQUIRE(raw == 93);
    auto withSizes = [&](uint32_t p, uint32_t u) {
      std::vector<uint8_t> b = good;
      std::memcpy(b.data() + at, &p, 4);
      std::memcpy(b.data() + at + 4, &u, 4);
      return read(b);
    };
    CHECK(withSizes(packed + 1, raw).error == "c.pcd: compressed block of " + std::to_string(packed + 1) +
                                                  " bytes runs past the end of the file (" + std::to_string(packed) +
                                                  " bytes left)");
    CHECK(withSizes(packed, raw + 1).error ==
          "c.pcd: compressed block unpacks to 94 bytes, but 3 points of 31 bytes need 93");
    std::vector<uint8_t> corrupt = good;
    corrupt[at + 8] = 0xE0;  // the first control byte becomes a reference back into nothing
    CHECK(read(corrupt).error == "c.pcd: corrupt binary_compressed data (the LZF stream does not unpack to 93 bytes)");
    const std::vector<uint8_t> cut(good.begin(), good.begin() + long(at) + 4);
    CHECK(read(cut).error == "c.pcd: binary_compressed data ends before its sizes");
  }
  SECTION("a block of more than 4 GiB cannot be described, nor wrap around") {
    std::vector<uint8_t> b = bytesOf("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1431655766\nPOINTS 4294967295\n"
                                     "DATA binary_compressed\n");
    append(b, uint32_t(4));
    append(b, uint32_t(0));  // 4294967295 points x 5726623072 bytes overflows 64 bits
    append(b, uint32_t(0));
    CHECK(read(b).error ==
          "c.pcd: compressed block unpacks to 0 bytes, but 4294967295 points of 5726623072 bytes need more than 4 GiB");
  }
  SECTION("a huge unpacked size is refused before anything is allocated") {
    std::vector<uint8_t> b = bytesOf("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 100000000\nDATA binary_compressed\n");
    append(b, uint32_t(4));
    append(b, uint32_t(1200000000));
    append(b, uint32_t(0));
    const Read r = read(b);
    CHECK(r.error == "c.pcd: compressed block of 4 bytes cannot unpack to 1200000000");
  }
}

TEST_CASE("the real office scan reads from its PCD as from the PLY converted from it") {
  FAS_REQUIRE_DATA("pcl_office1/office1.pcd");
  FAS_REQUIRE_DATA("pcl_office1/office1.ply");
  fas::InputModel pcd, ply;
  fas::ReadReport pcd_report, ply_report;
  std::string error;
  REQUIRE(fas::readModel(fas::test::dataPath("pcl_office1/office1.pcd"), {}, pcd, pcd_report, error));
  REQUIRE(fas::readModel(fas::test::dataPath("pcl_office1/office1.ply"), {}, ply, ply_report, error));
  CHECK(pcd_report.format == "pcd-binary-compressed");
  CHECK(pcd_report.vertices == 640 * 480);
  CHECK(pcd_report.warnings ==
        std::vector<std::string>{"52744 of 307200 points with a non-finite coordinate dropped (pixels without depth "
                                 "in the organized 640 x 480 cloud)"});
  // SOURCES.md: the PLY is the PCD with its NaN points dropped and rgb unpacked.
  REQUIRE(pcd.vertexCount() == 254456);
  CHECK(pcd.positions == ply.positions);
  CHECK(pcd.colors == ply.colors);
  CHECK(pcd.has_viewpoint);  // organized, VIEWPOINT 0 0 0 1 0 0 0: the Kinect at the origin
  CHECK(pcd.viewpoint[2] == 0.f);
  CHECK_FALSE(ply.has_viewpoint);
}

TEST_CASE("readPcdFromMemory ends cleanly on every truncation and on random damage", "[fuzz]") {
  std::string ascii = std::string(kHeader3) + "DATA ascii\n";
  ascii += "1 2 3 0 0 1 " + std::to_string(kRgb[0]) + " 0 -7\n-0.5 0.25 7 nan 0 0 66051 0 -7\nnan 0 0 1 0 0 5 0 -7\n";
  const std::vector<std::vector<uint8_t>> files = {binaryThree(), compressedThree(), bytesOf(ascii)};
  auto check = [](const std::vector<uint8_t>& bytes) {
    const Read r = read(bytes);
    if (r.ok) {
      REQUIRE(r.error.empty());
      REQUIRE(r.model.vertexCount() + r.stats.points_dropped == r.report.vertices);
      for (float x : r.model.positions) REQUIRE(std::isfinite(x));
      for (float c : r.model.colors) REQUIRE((c >= 0.f && c <= 1.f));
    } else {
      REQUIRE(r.error.rfind("c.pcd: ", 0) == 0);
      REQUIRE(r.error.find('\n') == std::string::npos);
      REQUIRE(r.model.vertexCount() == 0);
    }
    return r.ok;
  };
  for (const auto& file : files) {
    size_t ok = 0;
    for (size_t n = 0; n < file.size(); ++n) ok += check(std::vector<uint8_t>(file.begin(), file.begin() + long(n)));
    CHECK(ok < file.size());  // most cuts fail; the point is that each ends cleanly
    uint64_t state = 12345;
    for (int k = 0; k < 2000; ++k) {
      std::vector<uint8_t> damaged = file;
      for (int j = 0; j < 3; ++j) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        damaged[size_t(state >> 33) % damaged.size()] = uint8_t(state >> 24);
      }
      check(damaged);
    }
  }
}

TEST_CASE("readPcd reads a file, and an empty or missing one is an error") {
  const fas::test::ScratchDir dir("fas_test_pcd");
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;
  const std::string empty = dir.file("empty.pcd");
  REQUIRE(fas::writeFileAtomic(empty, "", 0, error));
  REQUIRE_FALSE(fas::readPcd(empty, model, report, error));
  CHECK(error == empty + ": file is empty (0 bytes)");
  REQUIRE_FALSE(fas::readPcd(dir.file("none.pcd"), model, report, error));
  CHECK(error.rfind(dir.file("none.pcd") + ": cannot open file", 0) == 0);
  const std::string text = "FIELDS x y z\nPOINTS 1\nDATA ascii\n1 2 3\n";
  const std::string one = dir.file("one.pcd");
  REQUIRE(fas::writeFileAtomic(one, text.data(), text.size(), error));
  REQUIRE(fas::readPcd(one, model, report, error));
  CHECK(report.file_bytes == text.size());
  CHECK(model.positions == std::vector<float>{1, 2, 3});
}
