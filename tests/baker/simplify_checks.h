#pragma once
// Small brute-force quality checks for the simplifier tests (O(n * m), small synthetic inputs
// only). Not a metrics library: fas/baker/metrics.h is the product's; these only have to be
// obviously right.

#include <algorithm>
#include <cmath>
#include <vector>

#include "fas/baker/cut.h"
#include "fas/data/hierarchy.h"
#include "fas/data/surfels.h"

namespace fas::test {

struct Disk {
  float p[3], n[3], r, c[3];
};

inline std::vector<Disk> disksOfCut(const SurfelHierarchy& h, const std::vector<uint32_t>& cut) {
  std::vector<Disk> d(cut.size());
  for (size_t k = 0; k < cut.size(); ++k) {
    const uint32_t n = cut[k];
    for (int a = 0; a < 3; ++a) {
      d[k].p[a] = h.surfels.positions[3 * n + a];
      d[k].n[a] = h.surfels.normals[3 * n + a];
      d[k].c[a] = h.surfels.colors[3 * n + a];
    }
    d[k].r = h.surfels.radii[n];
  }
  return d;
}

inline std::vector<Disk> levelDisks(const SurfelHierarchy& h, double ratio) {
  const uint32_t k = collapsesForCount(h, size_t(std::lround(ratio * h.leaf_count)));
  std::vector<uint32_t> cut;
  cutAfterCollapses(cut, h, k);
  return disksOfCut(h, cut);
}

// Distance from point x to disk d; *inside: the projection falls inside the disk.
inline double pointDiskDistance(const float x[3], const Disk& d, bool* inside = nullptr) {
  double v[3] = {x[0] - d.p[0], x[1] - d.p[1], x[2] - d.p[2]};
  const double h = v[0] * d.n[0] + v[1] * d.n[1] + v[2] * d.n[2];
  double t2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double t = v[a] - h * d.n[a];
    t2 += t * t;
  }
  const double out = std::max(0.0, std::sqrt(t2) - d.r);
  if (inside) *inside = out == 0.0;
  return std::sqrt(h * h + out * out);
}

inline size_t nearestDisk(const float x[3], const std::vector<Disk>& disks) {
  size_t best = 0;
  double bd = INFINITY;
  for (size_t k = 0; k < disks.size(); ++k) {
    const double d = pointDiskDistance(x, disks[k]);
    if (d < bd) bd = d, best = k;
  }
  return best;
}

// Fraction of the original surfel centers whose orthogonal projection lies inside some disk of
// `disks` no farther than `tolerance` away: 1 means no holes at the original samples.
inline double coverage(const SurfelCloud& original, const std::vector<Disk>& disks, double tolerance) {
  size_t covered = 0;
  for (size_t i = 0; i < original.size(); ++i) {
    const float* x = original.positions.data() + 3 * i;
    for (const Disk& d : disks) {
      bool inside = false;
      const double dist = pointDiskDistance(x, d, &inside);
      if (inside && dist <= tolerance) {
        ++covered;
        break;
      }
    }
  }
  return double(covered) / double(original.size());
}

struct Errors {
  double geometric = 0.0;  // mean point-to-disk distance, original centers -> nearest disk
  double normal = 0.0;     // mean angle [rad] between original normal and nearest disk's normal
  double color = 0.0;      // RMSE (linear RGB) between original color and nearest disk's color
};

// Errors over the original surfels i with select(i) true.
template <class Select>
Errors errorsAgainst(const SurfelCloud& original, const std::vector<Disk>& disks, Select select) {
  Errors e;
  size_t count = 0;
  for (size_t i = 0; i < original.size(); ++i) {
    if (!select(i)) continue;
    const float* x = original.positions.data() + 3 * i;
    const size_t k = nearestDisk(x, disks);
    e.geometric += pointDiskDistance(x, disks[k]);
    double dotn = 0.0, c2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      dotn += double(original.normals[3 * i + a]) * disks[k].n[a];
      const double dc = double(original.colors[3 * i + a]) - disks[k].c[a];
      c2 += dc * dc;
    }
    e.normal += std::acos(std::clamp(dotn, -1.0, 1.0));
    e.color += c2 / 3.0;
    ++count;
  }
  if (count) {
    e.geometric /= double(count);
    e.normal /= double(count);
    e.color = std::sqrt(e.color / double(count));
  }
  return e;
}

inline Errors errorsAgainst(const SurfelCloud& original, const std::vector<Disk>& disks) {
  return errorsAgainst(original, disks, [](size_t) { return true; });
}

}  // namespace fas::test
