// Writes seed inputs for fuzz_asset: a small hand-built baked asset (10 nodes, 6 leaves, 3
// levels) through the asset writer, as GLB and as glTF JSON with its buffer appended after the
// fuzz_asset marker, each plain and compressed (EXT_meshopt_compression + quantization).
//   fuzz_asset_seeds OUT_DIR
#include <cstdio>
#include <string>
#include <vector>

#include "fas/formats/asset_writer.h"

namespace {

fas::BakedAsset makeAsset() {
  fas::BakedAsset a;
  // Breadth first: roots 0, 1; 0 -> 2, 3; 1 -> 4, 5; 2 -> 6, 7; 3 -> 8, 9.
  a.parent = {0xffffffffu, 0xffffffffu, 0, 0, 1, 1, 2, 2, 3, 3};
  a.first_child = {2, 4, 6, 8, 0, 0, 0, 0, 0, 0};
  a.child_count = {2, 2, 2, 2, 0, 0, 0, 0, 0, 0};
  a.step = {4, 3, 1, 2, 0, 0, 0, 0, 0, 0};
  a.error = {1.f, 0.8f, 0.4f, 0.3f, 0, 0, 0, 0, 0, 0};
  a.leaf_count = 6;
  a.root_count = 2;
  a.pool.resize(10);
  for (size_t i = 0; i < 10; ++i) {
    const float x = float(i % 4) * 0.25f, y = float(i / 4) * 0.25f;
    a.pool.positions[3 * i] = x;
    a.pool.positions[3 * i + 1] = y;
    a.pool.positions[3 * i + 2] = 0.f;
    a.pool.normals[3 * i + 2] = 1.f;
    a.pool.radii[i] = 0.1f + 0.05f * float(i < 4);
    a.pool.colors[3 * i] = float(i) / 9.f;
    a.pool.colors[3 * i + 1] = 0.5f;
    a.pool.colors[3 * i + 2] = 0.25f;
    a.bounds.insert(a.bounds.end(), {x, y, 0.f, i < 4 ? 1.5f : 0.1f});
  }
  a.levels.resize(3);
  a.levels[0] = {1.0, 0.f, 0.f, {4, 5, 6, 7, 8, 9}};
  a.levels[1] = {4.0 / 6.0, 0.4f, 0.5f, {2, 3, 4, 5}};
  a.levels[2] = {2.0 / 6.0, 1.f, 0.1f, {0, 1}};
  a.generator = "fas fuzz seed";
  return a;
}

bool save(const std::string& path, const std::vector<uint8_t>& bytes) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_asset_seeds OUT_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const fas::BakedAsset asset = makeAsset();
  for (const bool compress : {false, true}) {
    fas::AssetWriteOptions options;
    options.compress = compress;
    const std::string tag = compress ? "compressed" : "plain";
    std::vector<uint8_t> glb;
    fas::writeGlbToMemory(glb, asset, options);
    std::string json;
    std::vector<uint8_t> bin;
    fas::buildGltf(json, bin, asset, options, "asset.bin");
    std::vector<uint8_t> joined(json.begin(), json.end());
    const std::string marker = "\n#FAS-FUZZ-BIN#\n";
    joined.insert(joined.end(), marker.begin(), marker.end());
    joined.insert(joined.end(), bin.begin(), bin.end());
    if (!save(dir + "/asset_" + tag + ".glb", glb) || !save(dir + "/asset_" + tag + ".gltf+bin", joined)) {
      std::perror("fuzz_asset_seeds: cannot write");
      return 1;
    }
  }
  return 0;
}
