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

CostTerms costTerms(const MemberView& b, float color_normalizer) {
  CostTerms t;
  t.a = sizeTerm(b);
  t.e = radiusRegularity(b);
  t.f = normalVariation(b);
  t.g = colorVariation(b, color_normalizer);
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

// Exact diameter of a 3D point set.
// 1. A lower bound D from the extreme points along 13 directions (axes, face and body
//    diagonals): the largest distance among those 26 points, which are real input points.
// 2. Bucket the points into a 16^3 grid over their bounding box. For every pair of non-empty
//    cells, the largest distance between the two cell boxes bounds every point pair across
//    them. Pairs are visited in decreasing bound order and all their point pairs are measured,
//    until the bound drops to D or below: no unvisited pair can beat D, so D is exact.
// Colors cluster, so in practice few cell pairs survive step 2; cost O(n + cells^2 log).
float pointSetDiameter(const float* points, size_t count) {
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

  double bmin[3] = {INFINITY, INFINITY, INFINITY}, bmax[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < count; ++i)
    for (int k = 0; k < 3; ++k) {
      bmin[k] = std::min(bmin[k], double(points[3 * i + k]));
      bmax[k] = std::max(bmax[k], double(points[3 * i + k]));
    }
  constexpr int G = 16;
  double cell[3];
  for (int k = 0; k < 3; ++k) cell[k] = std::max((bmax[k] - bmin[k]) / G, 1e-30);
  auto cellOf = [&](size_t i) {
    int c[3];
    for (int k = 0; k < 3; ++k)
      c[k] = std::min(G - 1, std::max(0, int((double(points[3 * i + k]) - bmin[k]) / cell[k])));
    return (c[2] * G + c[1]) * G + c[0];
  };
  // Counting sort of the points by cell.
  std::vector<uint32_t> start(G * G * G + 1, 0), order(count);
  for (size_t i = 0; i < count; ++i) ++start[cellOf(i) + 1];
  for (int c = 0; c < G * G * G; ++c) start[c + 1] += start[c];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < count; ++i) order[fill[cellOf(i)]++] = static_cast<uint32_t>(i);
  }
  std::vector<int> occupied;
  for (int c = 0; c < G * G * G; ++c)
    if (start[c + 1] > start[c]) occupied.push_back(c);
  struct CellPair {
    double bound2;
    int a, b;
  };
  std::vector<CellPair> pairs;
  for (size_t x = 0; x < occupied.size(); ++x)
    for (size_t y = x; y < occupied.size(); ++y) {
      const int a = occupied[x], b = occupied[y];
      const int ac[3] = {a % G, (a / G) % G, a / (G * G)}, bc[3] = {b % G, (b / G) % G, b / (G * G)};
      double s = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double lo = std::min(ac[k], bc[k]), hi = std::max(ac[k], bc[k]) + 1;
        const double d = (hi - lo) * cell[k];
        s += d * d;
      }
      // Inflate slightly: the cell boxes are computed in double and points were clamped.
      s *= 1.0 + 1e-9;
      if (s > best2) pairs.push_back({s, a, b});
    }
  std::sort(pairs.begin(), pairs.end(), [](const CellPair& p, const CellPair& q) {
    if (p.bound2 != q.bound2) return p.bound2 > q.bound2;
    return p.a != q.a ? p.a < q.a : p.b < q.b;
  });
  for (const CellPair& cp : pairs) {
    if (cp.bound2 <= best2) break;
    for (uint32_t u = start[cp.a]; u < start[cp.a + 1]; ++u)
      for (uint32_t v = (cp.a == cp.b ? u + 1 : start[cp.b]); v < start[cp.b + 1]; ++v)
        best2 = std::max(best2, dist2(order[u], order[v]));
  }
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
