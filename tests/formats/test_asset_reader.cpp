#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "common/scratch_dir.h"
#include "common/synthetic.h"
#include "fas/formats/asset_reader.h"
#include "fas/formats/asset_writer.h"
#include "formats/asset_fixture.h"

namespace {

// Rewrites the JSON chunk of a GLB (the BIN chunk stays as it is).
std::vector<uint8_t> editGlb(const std::vector<uint8_t>& glb, void (*edit)(nlohmann::ordered_json&)) {
  uint32_t len;
  std::memcpy(&len, glb.data() + 12, 4);
  auto j = nlohmann::ordered_json::parse(glb.begin() + 20, glb.begin() + 20 + len);
  edit(j);
  std::string s = j.dump();
  s.resize((s.size() + 3) & ~size_t(3), ' ');
  const size_t bin_at = 20 + size_t(len);
  std::vector<uint8_t> out(20 + s.size() + (glb.size() - bin_at));
  std::memcpy(out.data(), glb.data(), 12);
  const uint32_t n = uint32_t(s.size()), type = 0x4E4F534Au, total = uint32_t(out.size());
  std::memcpy(out.data() + 8, &total, 4);
  std::memcpy(out.data() + 12, &n, 4);
  std::memcpy(out.data() + 16, &type, 4);
  std::memcpy(out.data() + 20, s.data(), s.size());
  std::memcpy(out.data() + 20 + s.size(), glb.data() + bin_at, glb.size() - bin_at);
  return out;
}

bool readGlb(const std::vector<uint8_t>& bytes, fas::ReadAsset& out, std::string& error) {
  return fas::readAssetFromMemory(bytes.data(), bytes.size(), "t.glb", "", out, error);
}

}  // namespace

TEST_CASE("readAssetFromMemory") {
  const fas::BakedAsset a = fas::test::makeTestAsset();
  std::vector<uint8_t> glb;
  fas::writeGlbToMemory(glb, a, {});
  fas::ReadAsset r;
  std::string error;

  SECTION("an uncompressed GLB reads back exactly") {
    REQUIRE(readGlb(glb, r, error));
    REQUIRE_FALSE(r.compressed);
    REQUIRE(r.asset.parent == a.parent);
    REQUIRE(r.asset.first_child == a.first_child);
    REQUIRE(r.asset.child_count == a.child_count);
    REQUIRE(r.asset.step == a.step);
    REQUIRE(r.asset.error == a.error);
    REQUIRE(r.asset.bounds == a.bounds);
    REQUIRE(r.asset.pool.positions == a.pool.positions);
    REQUIRE(r.asset.pool.radii == a.pool.radii);
    REQUIRE(r.asset.pool.colors == a.pool.colors);
    REQUIRE(r.asset.root_count == a.root_count);
    REQUIRE(r.asset.leaf_count == a.leaf_count);
    REQUIRE(r.generator == "fas test");
    REQUIRE(r.asset.levels.size() == a.levels.size());
    for (size_t l = 0; l < a.levels.size(); ++l) {
      REQUIRE(r.asset.levels[l].nodes == a.levels[l].nodes);
      REQUIRE(r.asset.levels[l].geometric_error == a.levels[l].geometric_error);
      REQUIRE(r.asset.levels[l].screen_coverage == a.levels[l].screen_coverage);
      REQUIRE(r.asset.levels[l].ratio == a.levels[l].ratio);
      const auto& pts = r.level_points[l];
      REQUIRE(pts.size() == a.levels[l].nodes.size());
      for (size_t i = 0; i < pts.size(); ++i) {
        const uint32_t p = a.levels[l].nodes[i];
        for (int c = 0; c < 3; ++c) REQUIRE(pts.positions[3 * i + c] == a.pool.positions[3 * p + c]);
        REQUIRE(pts.radii[i] == a.pool.radii[p]);
      }
    }
    const auto v = r.view();
    REQUIRE(v.node_count == a.parent.size());
    REQUIRE(v.level_count == 4);
    REQUIRE(v.level_size[3] == a.levels[3].nodes.size());
  }
  SECTION("a compressed GLB reads back: hierarchy exactly, level points within the quantization step") {
    fas::AssetWriteOptions o;
    o.compress = true;
    std::vector<uint8_t> c;
    fas::writeGlbToMemory(c, a, o);
    REQUIRE(readGlb(c, r, error));
    REQUIRE(r.compressed);
    REQUIRE(r.quantized);
    REQUIRE(r.asset.parent == a.parent);
    REQUIRE(r.asset.bounds == a.bounds);
    REQUIRE(r.asset.pool.positions == a.pool.positions);
    // torus extent 2.6: step 2.6 / 65532
    const double step = 2.6 / 65532.0;
    for (size_t l = 0; l < a.levels.size(); ++l) {
      const auto& pts = r.level_points[l];
      REQUIRE(r.asset.levels[l].nodes == a.levels[l].nodes);
      for (size_t i = 0; i < pts.size(); ++i) {
        const uint32_t p = a.levels[l].nodes[i];
        for (int k = 0; k < 3; ++k) {
          REQUIRE(std::fabs(pts.positions[3 * i + k] - a.pool.positions[3 * p + k]) <= 0.51 * step + 1e-6);
          REQUIRE(std::fabs(pts.colors[3 * i + k] - a.pool.colors[3 * p + k]) <= 1.0 / 65535);
        }
        double dot = 0;
        for (int k = 0; k < 3; ++k) dot += double(pts.normals[3 * i + k]) * a.pool.normals[3 * p + k];
        REQUIRE(dot > 0.9999);  // 12-bit octahedral: measured under 0.3 degrees, bound 0.8
        REQUIRE(pts.radii[i] == a.pool.radii[p]);
      }
    }
  }
  SECTION("a .gltf with its .bin reads back from disk") {
    const fas::test::ScratchDir scratch("fas_test_asset_reader");
    const std::string& dir = scratch.path();
    REQUIRE(fas::writeAsset(dir + "/m.gltf", a, {}, error));
    REQUIRE(fas::readAsset(dir + "/m.gltf", r, error));
    REQUIRE(r.asset.parent == a.parent);
  }
  SECTION("a file name with spaces and '#' is percent-encoded in the uri and read back") {
    const fas::test::ScratchDir scratch("fas_test_asset_reader");
    const std::string& dir = scratch.path();
    REQUIRE(fas::writeAsset(dir + "/my model#1.gltf", a, {}, error));
    std::ifstream f(dir + "/my model#1.gltf");
    const auto j = nlohmann::json::parse(f);
    REQUIRE(j["buffers"][0]["uri"] == "my%20model%231.bin");
    REQUIRE(fas::readAsset(dir + "/my model#1.gltf", r, error));
    REQUIRE(r.asset.parent == a.parent);
  }
  SECTION("a truncated .bin is rejected as truncated") {
    const fas::test::ScratchDir scratch("fas_test_asset_reader");
    const std::string& dir = scratch.path();
    REQUIRE(fas::writeAsset(dir + "/m.gltf", a, {}, error));
    REQUIRE(truncate((dir + "/m.bin").c_str(), 1000) == 0);
    REQUIRE_FALSE(fas::readAsset(dir + "/m.gltf", r, error));
    REQUIRE(error == dir + "/m.gltf: m.bin is shorter than its byteLength (truncated)");
  }
  SECTION("a buffer uri leading out of the asset's directory is rejected") {
    const fas::test::ScratchDir scratch("fas_test_asset_reader");
    const std::string& dir = scratch.path();
    REQUIRE(fas::writeAsset(dir + "/m.gltf", a, {}, error));
    for (const char* uri : {"../m.bin", "%2E%2E%2Fm.bin", "/etc/passwd", "data:application/octet-stream;base64,AAAA", "m.bin%"}) {
      std::ifstream in(dir + "/m.gltf");
      auto j = nlohmann::ordered_json::parse(in);
      j["buffers"][0]["uri"] = uri;
      const std::string text = j.dump();
      REQUIRE_FALSE(fas::readAssetFromMemory(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "m.gltf", dir, r, error));
      REQUIRE(error.find("is not a plain file name") != std::string::npos);
    }
  }
  SECTION("a .gltf whose .bin is missing is an error naming the file") {
    const fas::test::ScratchDir scratch("fas_test_asset_reader");
    const std::string& dir = scratch.path();
    REQUIRE(fas::writeAsset(dir + "/m.gltf", a, {}, error));
    REQUIRE(unlink((dir + "/m.bin").c_str()) == 0);
    REQUIRE_FALSE(fas::readAsset(dir + "/m.gltf", r, error));
    REQUIRE(error.find(dir + "/m.gltf: ") == 0);
  }
  SECTION("an unknown hierarchy version is rejected with a clear message") {
    const auto bad = editGlb(glb, [](nlohmann::ordered_json& j) { j["extensions"]["FAS_surfel_hierarchy"]["version"] = 99; });
    REQUIRE_FALSE(readGlb(bad, r, error));
    REQUIRE(error == "t.glb: FAS_surfel_hierarchy version 99 is not supported (this reader reads version 1); "
                     "re-bake the model with a matching fas-bake");
  }
  SECTION("a glTF without the hierarchy is not a baked asset") {
    const auto bad = editGlb(glb, [](nlohmann::ordered_json& j) { j.erase("extensions"); });
    REQUIRE_FALSE(readGlb(bad, r, error));
    REQUIRE(error.find("no FAS_surfel_hierarchy") != std::string::npos);
  }
  SECTION("an accessor reaching past its bufferView is rejected") {
    const auto bad = editGlb(glb, [](nlohmann::ordered_json& j) { j["accessors"][0]["byteOffset"] = 64; });
    REQUIRE_FALSE(readGlb(bad, r, error));
    REQUIRE(error.find("outside its bufferView") != std::string::npos);
  }
  SECTION("a bufferView reaching past its buffer is rejected") {
    const auto bad = editGlb(glb, [](nlohmann::ordered_json& j) { j["bufferViews"][2]["byteLength"] = 1u << 30; });
    REQUIRE_FALSE(readGlb(bad, r, error));
    REQUIRE(error.find("outside its buffer") != std::string::npos);
  }
  SECTION("a broken parent link is caught by the hierarchy validation") {
    auto b = a;
    std::swap(b.parent[5], b.parent[9]);
    std::vector<uint8_t> g;
    fas::writeGlbToMemory(g, b, {});
    REQUIRE_FALSE(readGlb(g, r, error));
    REQUIRE(error.find("t.glb: FAS_surfel_hierarchy: ") == 0);
  }
  SECTION("a level node index out of range is rejected") {
    // level 1's node list replaced by the first entries of the parent array (roots: 0xffffffff)
    const auto bad = editGlb(glb, [](nlohmann::ordered_json& j) {
      auto& h = j["extensions"]["FAS_surfel_hierarchy"];
      auto acc = j["accessors"][h["parent"].get<size_t>()];
      acc["count"] = h["levels"][1]["count"];
      j["accessors"].push_back(acc);
      h["levels"][1]["nodes"] = j["accessors"].size() - 1;
    });
    REQUIRE_FALSE(readGlb(bad, r, error));
    REQUIRE(error == "t.glb: level 1: node index out of range");
  }
  SECTION("every truncation of a GLB is rejected without a crash") {
    for (size_t n = 0; n < glb.size(); n += 1 + n / 50) {
      std::vector<uint8_t> cut(glb.begin(), glb.begin() + n);
      REQUIRE_FALSE(readGlb(cut, r, error));
      REQUIRE(error.find("t.glb: ") == 0);
    }
  }
  SECTION("a GLB whose BIN chunk is cut short is rejected as truncated") {
    std::vector<uint8_t> cut(glb.begin(), glb.end() - 64);
    const uint32_t total = uint32_t(cut.size());
    std::memcpy(cut.data() + 8, &total, 4);
    REQUIRE_FALSE(readGlb(cut, r, error));
    REQUIRE(error.find("truncated") != std::string::npos);
  }
  SECTION("random byte corruption of compressed and uncompressed files never crashes") {
    fas::AssetWriteOptions o;
    o.compress = true;
    std::vector<uint8_t> c;
    fas::writeGlbToMemory(c, a, o);
    fas::test::Rng rng(7);
    for (const auto* src : {&glb, &c}) {
      for (int trial = 0; trial < 300; ++trial) {
        std::vector<uint8_t> bad = *src;
        const int flips = 1 + int(rng.next() % 8);
        for (int f = 0; f < flips; ++f) bad[rng.next() % bad.size()] ^= uint8_t(1 + rng.next() % 255);
        fas::ReadAsset any;
        std::string e;
        if (!readGlb(bad, any, e)) REQUIRE(e.find("t.glb: ") == 0);
      }
    }
  }
  SECTION("plain bytes are not a glTF file") {
    const std::vector<uint8_t> junk = {'h', 'e', 'l', 'l', 'o'};
    REQUIRE_FALSE(readGlb(junk, r, error));
    REQUIRE(error == "t.glb: not a glTF file (JSON does not parse)");
  }
}
