#include "fas/baker/cut.h"

#include <cassert>

namespace fas {

size_t liveCountAfter(const SurfelHierarchy& h, uint32_t collapses) {
  assert(collapses <= h.collapseCount());
  // Each step removes its children and adds one representative.
  size_t live = h.leaf_count;
  for (uint32_t k = 0; k < collapses; ++k) live = live + 1 - h.childCount(h.leaf_count + k);
  return live;
}

size_t cutAfterCollapses(std::vector<uint32_t>& out_nodes, const SurfelHierarchy& h, uint32_t collapses) {
  assert(collapses <= h.collapseCount());
  const uint32_t end = h.leaf_count + collapses;  // nodes created so far
  out_nodes.clear();
  for (uint32_t n = 0; n < end; ++n)
    if (h.parent[n] == kNoParent || h.parent[n] >= end) out_nodes.push_back(n);
  return out_nodes.size();
}

uint32_t collapsesForCount(const SurfelHierarchy& h, size_t target) {
  size_t live = h.leaf_count;
  uint32_t best = 0;
  size_t best_diff = live > target ? live - target : target - live;
  for (uint32_t k = 0; k < h.collapseCount() && live > target; ++k) {
    live = live + 1 - h.childCount(h.leaf_count + k);
    const size_t diff = live > target ? live - target : target - live;
    if (diff < best_diff) {
      best_diff = diff;
      best = k + 1;
    }
  }
  return best;
}

}  // namespace fas
