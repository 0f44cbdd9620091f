#pragma once
// Checks shared by the runtime tests: partition of the leaves, frustum helpers.

#include <cmath>
#include <cstdint>
#include <vector>

#include "fas/runtime/hierarchy.h"

namespace fas {
namespace test {

// Six planes of an axis-aligned box [lo, hi] (inside: a*x + b*y + c*z + d >= 0).
inline std::vector<float> boxPlanes(const float lo[3], const float hi[3]) {
  std::vector<float> p;
  for (int k = 0; k < 3; ++k) {
    float a[4] = {0, 0, 0, 0}, b[4] = {0, 0, 0, 0};
    a[k] = 1.f, a[3] = -lo[k];   // x >= lo
    b[k] = -1.f, b[3] = hi[k];   // x <= hi
    p.insert(p.end(), a, a + 4);
    p.insert(p.end(), b, b + 4);
  }
  return p;
}

inline bool sphereVisible(const float* planes, const float* b) {
  if (!planes) return true;
  for (int i = 0; i < 6; ++i) {
    const float* q = planes + 4 * i;
    const float len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    if ((q[0] * b[0] + q[1] * b[1] + q[2] * b[2] + q[3]) / len < -b[3]) return false;
  }
  return true;
}

struct PartitionReport {
  bool ok = true;
  uint32_t visible_leaves_covered = 0;
  const char* problem = "";
};

// Every leaf whose sphere is visible is covered by exactly one selected node (itself or an
// ancestor); no leaf is covered twice; every selected node is visible.
inline PartitionReport checkPartition(const rt::HierarchyView& v, const uint32_t* nodes,
                                      uint32_t count, const float* planes) {
  PartitionReport r;
  std::vector<uint8_t> selected(v.node_count, 0);
  for (uint32_t i = 0; i < count; ++i) {
    if (nodes[i] >= v.node_count) return {false, 0, "index out of range"};
    if (selected[nodes[i]]) return {false, 0, "node selected twice"};
    selected[nodes[i]] = 1;
    if (!sphereVisible(planes, v.bounds + 4 * size_t(nodes[i]))) return {false, 0, "culled node selected"};
  }
  for (uint32_t n = 0; n < v.node_count; ++n) {
    if (v.child_count[n]) continue;
    uint32_t covers = 0;
    for (uint32_t a = n; a != rt::kNoNode; a = v.parent[a]) covers += selected[a];
    if (covers > 1) return {false, 0, "leaf covered twice"};
    const bool visible = sphereVisible(planes, v.bounds + 4 * size_t(n));
    if (visible && covers != 1) return {false, 0, "visible leaf not covered"};
    r.visible_leaves_covered += visible ? 1 : 0;
  }
  return r;
}

}  // namespace test
}  // namespace fas
