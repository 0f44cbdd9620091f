#pragma once
// A collapse forest built by hand, with known structure, for tests of buildBakedAsset and the
// asset writer/reader while they do not depend on the simplifier:
//
//   leaves 0 .. n-2 are merged in rounds: each round groups the live nodes, in creation order,
//   in pairs (the last group takes three when the count is odd), one collapse per group, until
//   one root is left. Leaf n-1 is never merged (an isolated surfel), so the forest has 2 roots.
//
// Each representative sits at its children's mean, with the mean normal (renormalized), mean
// color, a radius covering the children's disks and an error bound of
// max(child error) + max(child distance): conservative and monotone by construction.

#include <algorithm>
#include <cmath>
#include <vector>

#include "fas/data/hierarchy.h"

namespace fas::test {

inline SurfelHierarchy makeRoundsForest(const SurfelCloud& leaves) {
  SurfelHierarchy h;
  const uint32_t n = uint32_t(leaves.size());
  h.leaf_count = n;
  h.surfels = leaves;
  h.surfels.has_color = leaves.has_color;
  h.parent.assign(n, kNoParent);
  h.error.assign(n, 0.f);
  std::vector<std::vector<uint32_t>> kids(n);
  std::vector<uint32_t> live;
  for (uint32_t i = 0; i + 1 < n; ++i) live.push_back(i);
  while (live.size() > 1) {
    std::vector<uint32_t> next;
    size_t i = 0;
    while (i < live.size()) {
      size_t take = (live.size() - i == 3) ? 3 : 2;
      if (live.size() - i < 2) take = live.size() - i;
      const uint32_t id = h.nodeCount();
      std::vector<uint32_t> group(live.begin() + i, live.begin() + i + take);
      i += take;
      double p[3] = {0, 0, 0}, nr[3] = {0, 0, 0}, c[3] = {0, 0, 0};
      for (uint32_t g : group)
        for (int a = 0; a < 3; ++a) {
          p[a] += h.surfels.positions[3 * g + a] / group.size();
          nr[a] += h.surfels.normals[3 * g + a];
          c[a] += h.surfels.colors[3 * g + a] / group.size();
        }
      const double len = std::sqrt(nr[0] * nr[0] + nr[1] * nr[1] + nr[2] * nr[2]);
      double r = 0, e = 0;
      for (uint32_t g : group) {
        double d2 = 0;
        for (int a = 0; a < 3; ++a) d2 += std::pow(h.surfels.positions[3 * g + a] - p[a], 2);
        r = std::max(r, std::sqrt(d2) + h.surfels.radii[g]);
        e = std::max(e, double(h.error[g]) + std::sqrt(d2));
        h.parent[g] = id;
      }
      for (int a = 0; a < 3; ++a) {
        h.surfels.positions.push_back(float(p[a]));
        h.surfels.normals.push_back(len > 0 ? float(nr[a] / len) : (a == 2 ? 1.f : 0.f));
        h.surfels.colors.push_back(float(c[a]));
      }
      h.surfels.radii.push_back(float(r));
      h.parent.push_back(kNoParent);
      h.error.push_back(float(e) * 1.0001f + 1e-7f);
      kids.push_back(group);
      next.push_back(id);
    }
    live = next;
  }
  h.child_offset.assign(1, 0);
  for (const auto& k : kids) {
    h.children.insert(h.children.end(), k.begin(), k.end());
    h.child_offset.push_back(uint32_t(h.children.size()));
  }
  return h;
}

}  // namespace fas::test
