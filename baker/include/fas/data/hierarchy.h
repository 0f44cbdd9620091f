#pragma once
// fas::SurfelHierarchy: the full collapse sequence recorded as a forest. Plain data.
//
// Node numbering is creation order:
//   nodes [0, leaf_count)           the input surfels (leaves), in input order;
//   node  leaf_count + k - 1        the representative created by collapse step k (k = 1, 2, ...).
// So the live set after k collapses is every node n < leaf_count + k whose parent is kNoParent
// or >= leaf_count + k. A node's children are the live surfels its collapse actually replaced.
//
// error[n] is a conservative bound, in model units, on how far the surface represented by the
// descendants of n lies from the disk of n; it never decreases from child to parent. Leaves: 0.

#include <cstdint>
#include <vector>

#include "fas/data/surfels.h"

namespace fas {

inline constexpr uint32_t kNoParent = 0xffffffffu;

struct SurfelHierarchy {
  uint32_t leaf_count = 0;
  SurfelCloud surfels;                 // one surfel per node
  std::vector<uint32_t> parent;        // per node; kNoParent for roots
  std::vector<uint32_t> child_offset;  // node_count + 1 prefix sums into children
  std::vector<uint32_t> children;      // child node indices, grouped per node
  std::vector<float> error;            // per node, model units, monotone towards the roots

  uint32_t nodeCount() const { return static_cast<uint32_t>(parent.size()); }
  uint32_t collapseCount() const { return nodeCount() - leaf_count; }
  uint32_t childCount(uint32_t n) const { return child_offset[n + 1] - child_offset[n]; }
};

}  // namespace fas
