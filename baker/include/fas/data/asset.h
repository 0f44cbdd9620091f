#pragma once
// fas::BakedAsset: everything fas-bake writes, ready for formats/ to serialize. Plain data.
//
// The node pool is the hierarchy re-ordered breadth-first from the roots (see
// docs/format.md): nodes [0, root_count) are the roots, and the children of every node are
// contiguous (first_child, child_count). Surfel attributes of node i are pool.*[i].

#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/surfels.h"

namespace fas {

struct BakedLevel {
  double ratio = 1.0;              // target count / input count
  float geometric_error = 0.f;     // model units: max error bound over the level's nodes
  float screen_coverage = 0.f;     // MSFT_screencoverage threshold at which this level is used
  std::vector<uint32_t> nodes;     // pool indices of the level's surfels (a cut of the forest)
};

struct BakedAsset {
  uint32_t leaf_count = 0;         // input surfels
  uint32_t root_count = 0;
  SurfelCloud pool;                // one surfel per node, breadth-first order
  std::vector<uint32_t> parent;       // per node; 0xffffffff for roots
  std::vector<uint32_t> first_child;  // per node; children are [first_child, first_child + child_count)
  std::vector<uint32_t> child_count;  // per node; 0 for leaves
  std::vector<uint32_t> step;         // per node: collapse step that created it; 0 for leaves
  std::vector<float> error;           // per node, model units, monotone towards the roots
  std::vector<float> bounds;          // 4 per node: bounding sphere (center xyz, radius) of all descendant disks
  std::vector<BakedLevel> levels;     // finest first
  std::string generator = "fas";
};

}  // namespace fas
