#include <catch2/catch.hpp>

#include <tiny_gltf.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

#include "common/scratch_dir.h"
#include "fas/formats/asset_writer.h"
#include "fas/formats/ply.h"
#include "fas/runtime/hierarchy.h"
#include "formats/asset_fixture.h"

namespace {

nlohmann::json glbJson(const std::vector<uint8_t>& glb) {
  uint32_t len;
  std::memcpy(&len, glb.data() + 12, 4);
  return nlohmann::json::parse(glb.begin() + 20, glb.begin() + 20 + len);
}

}  // namespace

TEST_CASE("writeGlbToMemory") {
  const fas::BakedAsset a = fas::test::makeTestAsset();
  std::vector<uint8_t> glb;
  fas::writeGlbToMemory(glb, a, {});

  SECTION("the GLB header, chunk lengths and padding are consistent") {
    REQUIRE(glb.size() % 4 == 0);
    uint32_t magic, version, total, json_len, json_type, bin_len, bin_type;
    std::memcpy(&magic, glb.data(), 4);
    std::memcpy(&version, glb.data() + 4, 4);
    std::memcpy(&total, glb.data() + 8, 4);
    std::memcpy(&json_len, glb.data() + 12, 4);
    std::memcpy(&json_type, glb.data() + 16, 4);
    std::memcpy(&bin_len, glb.data() + 20 + json_len, 4);
    std::memcpy(&bin_type, glb.data() + 24 + json_len, 4);
    REQUIRE(magic == 0x46546C67u);
    REQUIRE(version == 2);
    REQUIRE(total == glb.size());
    REQUIRE(json_type == 0x4E4F534Au);
    REQUIRE(bin_type == 0x004E4942u);
    REQUIRE(json_len % 4 == 0);
    REQUIRE(20 + json_len + 8 + bin_len == total);
  }
  SECTION("one POINTS mesh per level, LOD0 alone in the scene with MSFT_lod naming the coarser nodes") {
    const auto j = glbJson(glb);
    REQUIRE(j["meshes"].size() == 4);
    REQUIRE(j["scenes"][0]["nodes"] == nlohmann::json::array({0}));
    for (int l = 0; l < 4; ++l) {
      REQUIRE(j["nodes"][l]["name"] == "LOD" + std::to_string(l));
      REQUIRE(j["meshes"][l]["primitives"][0]["mode"] == 0);
      const auto& attr = j["meshes"][l]["primitives"][0]["attributes"];
      for (const char* k : {"POSITION", "NORMAL", "COLOR_0", "_RADIUS"}) REQUIRE(attr.contains(k));
      REQUIRE(j["accessors"][attr["POSITION"].get<int>()].contains("min"));
      REQUIRE(j["nodes"][l]["extras"]["fas_count"] == a.levels[l].nodes.size());
      REQUIRE(j["nodes"][l]["extras"]["fas_geometric_error"].get<double>() == double(a.levels[l].geometric_error));
    }
    REQUIRE(j["nodes"][0]["extensions"]["MSFT_lod"]["ids"] == nlohmann::json::array({1, 2, 3}));
    const auto& cov = j["nodes"][0]["extras"]["MSFT_screencoverage"];
    REQUIRE(cov.size() == 4);
    for (int l = 0; l < 4; ++l) REQUIRE(cov[l].get<double>() == double(a.levels[l].screen_coverage));
    const auto used = j["extensionsUsed"];
    REQUIRE(std::find(used.begin(), used.end(), "MSFT_lod") != used.end());
    REQUIRE(std::find(used.begin(), used.end(), "FAS_surfel_hierarchy") != used.end());
    REQUIRE_FALSE(j.contains("extensionsRequired"));
    REQUIRE(j["extensions"]["FAS_surfel_hierarchy"]["version"] == fas::rt::kHierarchyVersion);
    REQUIRE(j["asset"]["generator"] == "fas test");
  }
  SECTION("the same asset gives the same bytes") {
    std::vector<uint8_t> again;
    fas::writeGlbToMemory(again, a, {});
    REQUIRE(again == glb);
  }
  SECTION("compression marks EXT_meshopt_compression and KHR_mesh_quantization required and shrinks the file") {
    fas::AssetWriteOptions o;
    o.compress = true;
    std::vector<uint8_t> small;
    fas::writeGlbToMemory(small, a, o);
    const auto j = glbJson(small);
    REQUIRE(j["extensionsRequired"] == nlohmann::json::array({"EXT_meshopt_compression", "KHR_mesh_quantization"}));
    REQUIRE(j["buffers"].size() == 2);
    REQUIRE(j["buffers"][1]["extensions"]["EXT_meshopt_compression"]["fallback"] == true);
    for (const auto& v : j["bufferViews"]) {
      REQUIRE(v["extensions"]["EXT_meshopt_compression"]["mode"] == "ATTRIBUTES");
      REQUIRE(v["byteStride"].get<int>() % 4 == 0);
    }
    REQUIRE(small.size() < glb.size());
    std::vector<uint8_t> again;
    fas::writeGlbToMemory(again, a, o);
    REQUIRE(again == small);
  }
  SECTION("a single level has no MSFT_lod extension") {
    const fas::BakedAsset one = fas::test::makeTestAsset(12, 6, 1);
    std::vector<uint8_t> g;
    fas::writeGlbToMemory(g, one, {});
    const auto j = glbJson(g);
    REQUIRE_FALSE(j["nodes"][0].contains("extensions"));
    REQUIRE(j["extensionsUsed"] == nlohmann::json::array({"FAS_surfel_hierarchy"}));
  }
  SECTION("tinygltf loads the GLB with every level's point count") {
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string err, warn;
    REQUIRE(loader.LoadBinaryFromMemory(&model, &err, &warn, glb.data(), unsigned(glb.size())));
    REQUIRE(model.meshes.size() == 4);
    for (size_t l = 0; l < 4; ++l) {
      const auto& prim = model.meshes[l].primitives[0];
      REQUIRE(prim.mode == TINYGLTF_MODE_POINTS);
      const auto& acc = model.accessors[prim.attributes.at("POSITION")];
      REQUIRE(acc.count == a.levels[l].nodes.size());
      const auto& nrm = model.accessors[prim.attributes.at("NORMAL")];
      const auto& view = model.bufferViews[nrm.bufferView];
      const float* p = reinterpret_cast<const float*>(model.buffers[view.buffer].data.data() + view.byteOffset + nrm.byteOffset);
      for (size_t i = 0; i < nrm.count; ++i)
        REQUIRE(std::sqrt(p[3 * i] * p[3 * i] + p[3 * i + 1] * p[3 * i + 1] + p[3 * i + 2] * p[3 * i + 2]) ==
                Approx(1.0).margin(1e-6));
    }
  }
}

TEST_CASE("buildAssetFiles") {
  const fas::BakedAsset a = fas::test::makeTestAsset();
  std::vector<fas::OutputFile> files;
  std::string error;
  SECTION("a .gltf output is a .bin and the JSON naming it by its buffer uri") {
    REQUIRE(fas::buildAssetFiles(files, a, "out/model.gltf", {}, error));
    REQUIRE(files.size() == 2);
    // the .bin first, so that the .gltf referencing it is renamed into place last
    REQUIRE(files[0].path == "out/model.bin");
    REQUIRE(files[1].path == "out/model.gltf");
    const auto j = nlohmann::json::parse(files[1].bytes.begin(), files[1].bytes.end());
    REQUIRE(j["buffers"][0]["uri"] == "model.bin");
    REQUIRE(j["buffers"][0]["byteLength"] == files[0].bytes.size());
  }
  SECTION("a .glb output is one file") {
    REQUIRE(fas::buildAssetFiles(files, a, "model.GLB", {}, error));
    REQUIRE(files.size() == 1);
    // Written as header + BIN payload (no copy of the buffer): together, the whole GLB.
    std::vector<uint8_t> glb, whole = files[0].bytes;
    whole.insert(whole.end(), files[0].tail.begin(), files[0].tail.end());
    fas::writeGlbToMemory(glb, a, {});
    REQUIRE(whole == glb);
    REQUIRE(files[0].size() == glb.size());
  }
  SECTION("a .ply output is one surfel PLY per level, finest first") {
    REQUIRE(fas::buildAssetFiles(files, a, "dir/model.ply", {}, error));
    REQUIRE(files.size() == a.levels.size());
    for (size_t l = 0; l < files.size(); ++l) {
      REQUIRE(files[l].path == "dir/model_lod" + std::to_string(l) + ".ply");
      fas::InputModel m;
      fas::ReadReport rr;
      std::string e;
      REQUIRE(fas::readPlyFromMemory(files[l].bytes.data(), files[l].bytes.size(), "x.ply", m, rr, e));
      REQUIRE(m.vertexCount() == a.levels[l].nodes.size());
      REQUIRE(m.radii.size() == a.levels[l].nodes.size());
      const uint32_t first = a.levels[l].nodes[0];
      REQUIRE(m.positions[0] == a.pool.positions[3 * first]);
      REQUIRE(m.radii[0] == a.pool.radii[first]);
    }
  }
  SECTION("an unknown extension is an error naming the file") {
    REQUIRE_FALSE(fas::buildAssetFiles(files, a, "model.obj", {}, error));
    REQUIRE(error.find("model.obj: ") == 0);
  }
}

TEST_CASE("buildAssetFilesStreamed") {
  // 96,000 surfels: the finest level's attributes span several of the stream's 1 MiB pieces.
  const fas::BakedAsset a = fas::test::makeTestAsset(320, 300, 3);
  const fas::test::ScratchDir scratch("fas_test_asset_writer");
  const std::string& dir = scratch.path();
  std::string error;
  auto written = [&](const std::string& name, bool streamed, bool compress) {
    fas::AssetWriteOptions options;
    options.compress = compress;
    std::vector<fas::OutputFile> files;
    const std::string path = dir + "/" + name;
    REQUIRE((streamed ? fas::buildAssetFilesStreamed(files, a, path, options, error)
                      : fas::buildAssetFiles(files, a, path, options, error)));
    if (streamed && !compress) {  // the buffer is produced while written, never held whole
      const fas::OutputFile& holder = files[0];
      REQUIRE(holder.stream);
      REQUIRE(holder.tail.empty());
      REQUIRE(holder.stream_size > 3 * (size_t(1) << 20));
      REQUIRE(holder.bytes.size() < size_t(1) << 16);
    }
    REQUIRE(fas::writeFilesAtomic(files, error));
    std::vector<std::vector<uint8_t>> bytes;
    for (const fas::OutputFile& f : files) {
      bytes.emplace_back();
      REQUIRE(fas::readFileBytes(f.path, bytes.back(), error));
      REQUIRE(bytes.back().size() == f.size());
      std::remove(f.path.c_str());
    }
    return bytes;
  };
  for (const bool compress : {false, true})
    for (const char* name : {"m.gltf", "m.glb"}) {
      INFO(name << (compress ? " compressed" : ""));
      const auto streamed = written(name, true, compress), in_memory = written(name, false, compress);
      REQUIRE(streamed.size() == in_memory.size());
      for (size_t f = 0; f < streamed.size(); ++f) {
        REQUIRE(streamed[f].size() == in_memory[f].size());
        // The first byte that differs (as an offset, not two dumps of megabytes).
        const auto diff = std::mismatch(streamed[f].begin(), streamed[f].end(), in_memory[f].begin());
        REQUIRE(size_t(diff.first - streamed[f].begin()) == streamed[f].size());
      }
    }
}

TEST_CASE("writeAsset") {
  const fas::BakedAsset a = fas::test::makeTestAsset();
  const fas::test::ScratchDir scratch("fas_test_asset_writer");
  const std::string& dir = scratch.path();
  std::string error;
  SECTION("a .gltf and its .bin appear together") {
    REQUIRE(fas::writeAsset(dir + "/m.gltf", a, {}, error));
    REQUIRE(access((dir + "/m.gltf").c_str(), F_OK) == 0);
    REQUIRE(access((dir + "/m.bin").c_str(), F_OK) == 0);
  }
  SECTION("an output in a missing directory fails and leaves nothing") {
    REQUIRE_FALSE(fas::writeAsset(dir + "/missing/m.gltf", a, {}, error));
    REQUIRE(error.find(dir + "/missing/") == 0);
    REQUIRE(access((dir + "/missing").c_str(), F_OK) != 0);
  }
}
