#pragma once
// Reader of baked assets (.gltf + .bin, or .glb, written by asset_writer.h; docs/format.md):
// the level meshes as point sets, and the FAS_surfel_hierarchy extension as owning arrays with
// a fas::rt::HierarchyView over them. Reads compressed files too (EXT_meshopt_compression,
// KHR_mesh_quantization). Everything is validated before use: JSON structure and types, every
// buffer, bufferView and accessor range, the meshopt streams, the extension's version, the
// hierarchy's topology (fas::rt::validateHierarchy) and each level's node list. Hostile bytes
// give false and a one-line "<name>: <problem>", never a crash.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/asset.h"
#include "fas/data/surfels.h"
#include "fas/runtime/hierarchy.h"

namespace fas {

struct ReadAsset {
  // The hierarchy (node pool, links, errors, bounds) and the levels' metadata and node lists,
  // exactly as stored. asset.levels[l].nodes[i] is the pool node of level l's i-th point.
  BakedAsset asset;
  // Each level's mesh as stored, decoded (and dequantized by its node's transform when
  // quantized): level_points[l] has asset.levels[l].nodes.size() points.
  std::vector<SurfelCloud> level_points;
  std::vector<float> level_error;     // per level, for the view
  std::vector<uint32_t> level_size;   // per level, for the view
  std::string generator;
  bool compressed = false;            // EXT_meshopt_compression was used
  bool quantized = false;             // KHR_mesh_quantization was used

  // A view over the arrays above (valid while this object lives and is not modified).
  rt::HierarchyView view() const;
};

// `name` is used in messages; `base_dir` is where external buffer uris ("name.bin") are looked
// up for a .gltf ("" = current directory). GLB or glTF JSON, told apart by the magic bytes.
bool readAssetFromMemory(const uint8_t* data, size_t size, const std::string& name,
                         const std::string& base_dir, ReadAsset& out, std::string& error);
bool readAsset(const std::string& path, ReadAsset& out, std::string& error);

}  // namespace fas
