// .ply output of fas-bake: one binary surfel PLY per level (formats/ply.h's writer), named
// <stem>_lod0.ply (finest) ... <stem>_lod{N-1}.ply, each the level's points in the level's
// (spatially sorted) order. The hierarchy itself only travels in the glTF outputs.
#include <string>

#include "fas/formats/asset_writer.h"
#include "fas/formats/ply.h"

namespace fas {

void buildPlyLevelFiles(std::vector<OutputFile>& out, const BakedAsset& asset, const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  const std::string stem =
      dot == std::string::npos || (slash != std::string::npos && dot < slash) ? path : path.substr(0, dot);
  out.clear();
  SurfelCloud level;
  for (size_t l = 0; l < asset.levels.size(); ++l) {
    const std::vector<uint32_t>& nodes = asset.levels[l].nodes;
    level.resize(nodes.size());
    level.has_color = asset.pool.has_color;
    for (size_t i = 0; i < nodes.size(); ++i) {
      const size_t n = nodes[i];
      for (int a = 0; a < 3; ++a) {
        level.positions[3 * i + a] = asset.pool.positions[3 * n + a];
        level.normals[3 * i + a] = asset.pool.normals[3 * n + a];
        level.colors[3 * i + a] = asset.pool.colors[3 * n + a];
      }
      level.radii[i] = asset.pool.radii[n];
    }
    out.push_back({stem + "_lod" + std::to_string(l) + ".ply", {}});
    writePlyToMemory(level, out.back().bytes);
  }
}

}  // namespace fas
