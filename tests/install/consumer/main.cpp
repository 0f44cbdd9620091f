// Uses each installed library once: bakes a small colored plane (fas::baker), writes and reads
// it back as GLB (fas::formats), and selects a cut of the hierarchy from the file (fas::runtime).
#include <cstdio>
#include <string>
#include <vector>

#include "fas/baker/bake.h"
#include "fas/baker/simplify.h"
#include "fas/formats/asset_reader.h"
#include "fas/formats/asset_writer.h"
#include "fas/runtime/select.h"

int main() {
  fas::SurfelCloud cloud;
  const int side = 32;
  cloud.has_color = true;
  cloud.resize(side * side);
  for (int i = 0; i < side * side; ++i) {
    const float x = float(i % side), y = float(i / side);
    const float p[3] = {x, y, 0.f}, n[3] = {0.f, 0.f, 1.f}, c[3] = {x / side, y / side, 0.5f};
    for (int k = 0; k < 3; ++k) {
      cloud.positions[3 * i + k] = p[k];
      cloud.normals[3 * i + k] = n[k];
      cloud.colors[3 * i + k] = c[k];
    }
    cloud.radii[i] = 0.75f;
  }
  fas::SurfelHierarchy hierarchy;
  fas::simplify(hierarchy, cloud, fas::defaultSimplifyConfig());
  fas::BakedAsset asset;
  fas::buildBakedAsset(asset, hierarchy, std::vector<double>{1.0, 0.25});

  std::vector<uint8_t> glb;
  fas::writeGlbToMemory(glb, asset, fas::AssetWriteOptions{});
  fas::ReadAsset read;
  std::string error;
  if (!fas::readAssetFromMemory(glb.data(), glb.size(), "plane.glb", "", read, error)) {
    std::fprintf(stderr, "consumer: %s\n", error.c_str());
    return 1;
  }
  const fas::rt::HierarchyView view = read.view();
  std::vector<uint8_t> scratch(fas::rt::validateScratchBound(view.node_count));
  if (fas::rt::validateHierarchy(view, scratch.data(), scratch.size()) != fas::rt::Status::Ok) return 1;

  std::vector<uint32_t> nodes(fas::rt::selectCutBound(view));
  scratch.resize(fas::rt::selectScratchBound(view));
  fas::rt::CutOutput cut;
  cut.nodes = nodes.data();
  cut.capacity = uint32_t(nodes.size());
  fas::rt::ViewParams params;
  params.camera_position[0] = 16.f, params.camera_position[1] = 16.f, params.camera_position[2] = 40.f;
  params.fov_y = 1.f;
  params.viewport_height = 1080.f;
  if (fas::rt::selectCut(cut, view, params, scratch.data(), scratch.size()) != fas::rt::Status::Ok || cut.count == 0)
    return 1;
  std::printf("consumer: ok, %u nodes, %zu levels, cut of %u surfels\n", view.node_count, read.asset.levels.size(),
              cut.count);
  return 0;
}
