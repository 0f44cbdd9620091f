// Collapse cost terms of Section 4: a_i (Eq. 3), e_i (Eq. 2), f_i (Eq. 4), g_i (Eq. 5), w_i
// (Eq. 6) and their combination (Eq. 1, or fas's Robust form; see cost.h and docs/algorithm.md).
// Also the exact color-set diameter used as the Eq. 5 normalizer, and linear RGB -> OKLab.
//
// All sums run in double in member order, so a cost depends only on its neighborhood.

#include "fas/baker/cost.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace fas {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

float sizeTerm(const MemberView& b) {
  if (b.count == 0) return 0.f;
  double sum = 0.0;
  for (size_t k = 0; k < b.count; ++k) sum += b.radii[b.members[k]];
  const double mean = sum / double(b.count);
  return static_cast<float>(double(b.count) * kPi * mean * mean);
}

float radiusRegularity(const MemberView& b) {
  if (b.count == 0) return 0.f;
  double sum = 0.0;
  for (size_t k = 0; k < b.count; ++k) sum += b.radii[b.members[k]];
  const double mean = sum / double(b.count);
  if (!(mean > 0.0)) return 0.f;
  double var = 0.0;
  for (size_t k = 0; k < b.count; ++k) {
    const double d = b.radii[b.members[k]] - mean;
    var += d * d;
  }
  return static_cast<float>(std::sqrt(var / double(b.count)) / mean);
}

// Area-weighted standard deviation of 3-vectors (the common core of Eq. 4 and Eq. 5).
static double weightedStdDev3(const MemberView& b, const float* v) {
  double wsum = 0.0, m[3] = {0.0, 0.0, 0.0};
  for (size_t k = 0; k < b.count; ++k) {
    const uint32_t j = b.members[k];
    const double w = double(b.radii[j]) * double(b.radii[j]);
    wsum += w;
    for (int a = 0; a < 3; ++a) m[a] += w * v[3 * size_t(j) + a];
  }
  if (!(wsum > 0.0)) return 0.0;
  for (double& x : m) x /= wsum;
  double var = 0.0;
  for (size_t k = 0; k < b.count; ++k) {
    const uint32_t j = b.members[k];
    const double w = double(b.radii[j]) * double(b.radii[j]);
    double d2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double d = v[3 * size_t(j) + a] - m[a];
      d2 += d * d;
    }
    var += w * d2;
  }
  return std::sqrt(std::max(0.0, var / wsum));
}

float normalVariation(const MemberView& b) { return static_cast<float>(0.5 * weightedStdDev3(b, b.normals)); }

float colorVariation(const MemberView& b, float color_normalizer) {
  if (b.colors == nullptr || !(color_normalizer > 0.f)) return 0.f;  // paper-notes 3: all colors equal
  return static_cast<float>(weightedStdDev3(b, b.colors) / double(color_normalizer));
}

float adaptiveWeight(float f, float g) {
  const float s = f + g;
  return s > 0.f ? f / s : 0.5f;  // paper-notes 2: 0/0 -> 1/2 (the bracket of Eq. 1 is 0 anyway)
}

// The four terms in two passes over the members instead of seven: the members are scattered
// over the arrays (a scan's neighborhoods hold about 60), so their reads are what costs. Each
// sum is the separate functions' own, in the same order: the terms are bit for bit theirs.
CostTerms costTerms(const MemberView& b, float color_normalizer) {
  CostTerms t;
  if (b.count == 0) return t;
  const bool colors = b.colors != nullptr && color_normalizer > 0.f;
  double rsum = 0.0, wsum = 0.0, mn[3] = {0.0, 0.0, 0.0}, mc[3] = {0.0, 0.0, 0.0};
  for (size_t k = 0; k < b.count; ++k) {
    const uint32_t j = b.members[k];
    const double r = b.radii[j];
    rsum += r;
    const double w = r * r;
    wsum += w;
    for (int a = 0; a < 3; ++a) mn[a] += w * b.normals[3 * size_t(j) + a];
    if (colors)
      for (int a = 0; a < 3; ++a) mc[a] += w * b.colors[3 * size_t(j) + a];
  }
  const double mean = rsum / double(b.count);
  t.a = static_cast<float>(double(b.count) * kPi * mean * mean);
  const bool weighted = wsum > 0.0;
  if (weighted)
    for (int a = 0; a < 3; ++a) mn[a] /= wsum, mc[a] /= wsum;
  double rvar = 0.0, nvar = 0.0, cvar = 0.0;
  for (size_t k = 0; k < b.count; ++k) {
    const uint32_t j = b.members[k];
    const double r = b.radii[j];
    const double dr = r - mean;
    rvar += dr * dr;
    if (!weighted) continue;
    const double w = r * r;
    double d2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double d = b.normals[3 * size_t(j) + a] - mn[a];
      d2 += d * d;
    }
    nvar += w * d2;
    if (colors) {
      double c2 = 0.0;
      for (int a = 0; a < 3; ++a) {
        const double d = b.colors[3 * size_t(j) + a] - mc[a];
        c2 += d * d;
      }
      cvar += w * c2;
    }
  }
  t.e = mean > 0.0 ? static_cast<float>(std::sqrt(rvar / double(b.count)) / mean) : 0.f;
  if (weighted) {
    t.f = static_cast<float>(0.5 * std::sqrt(std::max(0.0, nvar / wsum)));
    if (colors) t.g = static_cast<float>(std::sqrt(std::max(0.0, cvar / wsum)) / double(color_normalizer));
  }
  return t;
}

float combineCost(const CostTerms& t, float alpha, CostVariant variant, bool has_color) {
  const double g = has_color ? t.g : 0.0;
  if (variant == CostVariant::Literal) {
    const double w = adaptiveWeight(t.f, float(g));
    const double bracket = alpha * w * t.f + (1.0 - alpha) * (1.0 - w) * g;
    return static_cast<float>(double(t.a) * t.e * bracket);
  }
  // Robust: monotone convex combination plus floors (cost.h).
  const double mix = has_color ? alpha * t.f + (1.0 - alpha) * g : double(t.f);
  return static_cast<float>(double(t.a) * (t.e + kRadiusRegularityFloor) * (mix + kVariationFloor));
}

// Exact diameter of a 3D point set, by branch and bound over a lazily split kd tree:
// 1. A lower bound D from the extreme points along 13 directions (axes, face and body
//    diagonals): the largest distance among those 26 points, which are real input points.
// 2. Pairs of tree nodes are visited in decreasing order of the largest distance between their
//    boxes, which bounds every point pair across them. A pair whose bound is at most D is
//    dropped; otherwise its larger node is split in two at the middle of its longest side
//    (only then: the nodes far from the extremes are never split) and the child pairs are
//    queued, until both are leaves, whose point pairs are measured. When the largest bound
//    left is at most D, no unvisited pair can beat D, so D is exact.
// A node whose points are all equal is one point: 8-bit colors repeat (a 10M-point colored
// point set with a few hundred distinct colors). The previous method, a fixed 16^3 grid of
// cells measured pair by pair across the farthest cells, did not finish on that set (8.4e11
// pairs; now 0.66 s and one pair beyond the extremes' bound).
namespace {

struct DiameterNode {
  uint32_t begin = 0, end = 0;  // its points: order[begin, end)
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  int32_t child = -1;  // the first of its two children, once split
  bool one_point = false;  // all its points are equal
};

struct NodePair {
  double bound2;
  uint32_t a, b;
  bool operator<(const NodePair& o) const {  // the largest bound first, then the lowest nodes
    if (bound2 != o.bound2) return bound2 < o.bound2;
    return a != o.a ? a > o.a : b > o.b;
  }
};

constexpr uint32_t kDiameterLeaf = 8;

}  // namespace

float pointSetDiameter(const float* points, size_t count, uint64_t* measured_pairs) {
  if (measured_pairs) *measured_pairs = 0;
  if (count < 2) return 0.f;
  auto dist2 = [&](size_t a, size_t b) {
    double s = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double d = double(points[3 * a + k]) - double(points[3 * b + k]);
      s += d * d;
    }
    return s;
  };
  static const int kDirs[13][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1},  {1, 1, 0},  {1, -1, 0},
                                   {1, 0, 1}, {1, 0, -1}, {0, 1, 1}, {0, 1, -1}, {1, 1, 1},
                                   {1, 1, -1}, {1, -1, 1}, {-1, 1, 1}};
  size_t ext[26];
  for (int d = 0; d < 13; ++d) {
    double lo = INFINITY, hi = -INFINITY;
    size_t ilo = 0, ihi = 0;
    for (size_t i = 0; i < count; ++i) {
      const double v = kDirs[d][0] * double(points[3 * i]) + kDirs[d][1] * double(points[3 * i + 1]) +
                       kDirs[d][2] * double(points[3 * i + 2]);
      if (v < lo) lo = v, ilo = i;
      if (v > hi) hi = v, ihi = i;
    }
    ext[2 * d] = ilo;
    ext[2 * d + 1] = ihi;
  }
  double best2 = 0.0;
  for (int a = 0; a < 26; ++a)
    for (int b = a + 1; b < 26; ++b) best2 = std::max(best2, dist2(ext[a], ext[b]));

  uint64_t measured = 0;
  std::vector<uint32_t> order(count);
  for (size_t i = 0; i < count; ++i) order[i] = static_cast<uint32_t>(i);
  std::vector<DiameterNode> nodes;
  auto makeNode = [&](uint32_t begin, uint32_t end) {
    DiameterNode n;
    n.begin = begin, n.end = end;
    const float* p0 = points + 3 * size_t(order[begin]);
    for (int k = 0; k < 3; ++k) n.lo[k] = n.hi[k] = p0[k];
    for (uint32_t u = begin + 1; u < end; ++u) {
      const float* p = points + 3 * size_t(order[u]);
      for (int k = 0; k < 3; ++k) n.lo[k] = std::min(n.lo[k], p[k]), n.hi[k] = std::max(n.hi[k], p[k]);
    }
    n.one_point = n.lo[0] == n.hi[0] && n.lo[1] == n.hi[1] && n.lo[2] == n.hi[2];
    nodes.push_back(n);
  };
  auto splittable = [&](uint32_t i) { return !nodes[i].one_point && nodes[i].end - nodes[i].begin > kDiameterLeaf; };
  // Splits node i (not one point, so its longest side is positive) into two non-empty halves.
  auto split = [&](uint32_t i) {
    if (nodes[i].child >= 0) return;
    const DiameterNode n = nodes[i];
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (double(n.hi[k]) - n.lo[k] > double(n.hi[axis]) - n.lo[axis]) axis = k;
    const double mid = 0.5 * (double(n.lo[axis]) + double(n.hi[axis]));
    uint32_t* const first = order.data() + n.begin;
    uint32_t* const last = order.data() + n.end;
    uint32_t* cut = std::partition(first, last, [&](uint32_t j) { return double(points[3 * size_t(j) + axis]) < mid; });
    // mid rounded onto an end of the side: split off the points at the low end instead.
    if (cut == first || cut == last)
      cut = std::partition(first, last, [&](uint32_t j) { return points[3 * size_t(j) + axis] <= n.lo[axis]; });
    const uint32_t at = n.begin + static_cast<uint32_t>(cut - first);
    nodes[i].child = static_cast<int32_t>(nodes.size());
    makeNode(n.begin, at);
    makeNode(at, n.end);
  };
  auto bound2 = [&](uint32_t a, uint32_t b) {
    double s = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double d = std::max(double(nodes[a].hi[k]) - nodes[b].lo[k], double(nodes[b].hi[k]) - nodes[a].lo[k]);
      s += d * d;
    }
    return s * (1.0 + 1e-9);  // margin for the rounding of the points' own sums
  };

  makeNode(0, static_cast<uint32_t>(count));
  std::vector<NodePair> heap;
  auto push = [&](uint32_t a, uint32_t b) {
    const double s = bound2(a, b);
    if (s > best2) {
      heap.push_back({s, a, b});
      std::push_heap(heap.begin(), heap.end());
    }
  };
  push(0, 0);
  while (!heap.empty() && heap.front().bound2 > best2) {
    std::pop_heap(heap.begin(), heap.end());
    const NodePair top = heap.back();
    heap.pop_back();
    const uint32_t a = top.a, b = top.b;
    const bool sa = splittable(a), sb = splittable(b);
    if (!sa && !sb) {
      // Two leaves (or one leaf with itself): measure their pairs, one point per equal node.
      const uint32_t a_end = nodes[a].one_point ? nodes[a].begin + 1 : nodes[a].end;
      const uint32_t b_end = nodes[b].one_point ? nodes[b].begin + 1 : nodes[b].end;
      for (uint32_t u = nodes[a].begin; u < a_end; ++u)
        for (uint32_t v = (a == b ? u + 1 : nodes[b].begin); v < b_end; ++v) {
          best2 = std::max(best2, dist2(order[u], order[v]));
          ++measured;
        }
      continue;
    }
    if (a == b) {
      split(a);
      const uint32_t c = static_cast<uint32_t>(nodes[a].child);
      push(c, c), push(c, c + 1), push(c + 1, c + 1);
      continue;
    }
    // Split the node with the longer box diagonal (of those that can be split).
    auto diag2 = [&](uint32_t i) {
      double s = 0.0;
      for (int k = 0; k < 3; ++k) s += (double(nodes[i].hi[k]) - nodes[i].lo[k]) * (double(nodes[i].hi[k]) - nodes[i].lo[k]);
      return s;
    };
    const bool split_a = sa && (!sb || diag2(a) >= diag2(b));
    const uint32_t s_node = split_a ? a : b, other = split_a ? b : a;
    split(s_node);
    const uint32_t c = static_cast<uint32_t>(nodes[s_node].child);
    push(std::min(c, other), std::max(c, other));
    push(std::min(c + 1, other), std::max(c + 1, other));
  }
  if (measured_pairs) *measured_pairs = measured;
  return static_cast<float>(std::sqrt(best2));
}

void linearRgbToOklab(float out_lab[3], const float rgb[3]) {
  const double r = rgb[0], g = rgb[1], b = rgb[2];
  const double l = std::cbrt(0.4122214708 * r + 0.5363325363 * g + 0.0514459929 * b);
  const double m = std::cbrt(0.2119034982 * r + 0.6806995451 * g + 0.1073969566 * b);
  const double s = std::cbrt(0.0883024619 * r + 0.2817188376 * g + 0.6299787005 * b);
  out_lab[0] = static_cast<float>(0.2104542553 * l + 0.7936177850 * m - 0.0040720468 * s);
  out_lab[1] = static_cast<float>(1.9779984951 * l - 2.4285922050 * m + 0.4505937099 * s);
  out_lab[2] = static_cast<float>(0.0259040371 * l + 0.7827717662 * m - 0.8086757660 * s);
}

}  // namespace fas
