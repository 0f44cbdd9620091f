// Baselines for the quality comparison (docs/quality.md): voxel-grid clustering (as PCL's
// VoxelGrid filter, extended to surfels) and meshoptimizer's point simplifier. Neither is part of
// the paper's method; the paper compares against RAND (random collapse order), which is
// fas::simplify with CollapseOrder::Random.

#include "fas/baker/baselines.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

#include <meshoptimizer.h>

namespace fas {
namespace {

struct Bounds {
  double lo[3], hi[3];
};

Bounds boundsOf(const SurfelCloud& in) {
  Bounds b{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
  for (size_t i = 0; i < in.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = std::min(b.lo[k], double(in.positions[3 * i + k]));
      b.hi[k] = std::max(b.hi[k], double(in.positions[3 * i + k]));
    }
  return b;
}

// Cell key per surfel (21 bits per axis); the caller guarantees the grid has < 2^21 cells per axis.
void cellKeys(std::vector<uint64_t>& keys, const SurfelCloud& in, const Bounds& b, double cell) {
  keys.resize(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    uint64_t key = 0;
    for (int k = 0; k < 3; ++k) {
      const double c = std::floor((double(in.positions[3 * i + k]) - b.lo[k]) / cell);
      key = (key << 21) | uint64_t(std::clamp(c, 0.0, double((1 << 21) - 1)));
    }
    keys[i] = key;
  }
}

double minCellSize(const Bounds& b) {
  double extent = 0.0;
  for (int k = 0; k < 3; ++k) extent = std::max(extent, b.hi[k] - b.lo[k]);
  // 2^21 cells per axis at most; a zero extent (one point) still gets a positive cell.
  return std::max(extent / double((1 << 21) - 2), 1e-30);
}

size_t countCells(const SurfelCloud& in, const Bounds& b, double cell, std::vector<uint64_t>& keys) {
  cellKeys(keys, in, b, cell);
  std::sort(keys.begin(), keys.end());
  return size_t(std::unique(keys.begin(), keys.end()) - keys.begin());
}

double totalArea(const SurfelCloud& s) {
  double a = 0.0;
  for (float r : s.radii) a += double(r) * r;
  return a;
}

}  // namespace

size_t voxelGridCluster(SurfelCloud& out, const SurfelCloud& in, double cell_size) {
  out = SurfelCloud{};
  out.has_color = in.has_color;
  if (in.size() == 0) return 0;
  const Bounds b = boundsOf(in);
  cell_size = std::max(cell_size, minCellSize(b));
  std::vector<uint64_t> keys;
  cellKeys(keys, in, b, cell_size);
  std::vector<uint32_t> order(in.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = uint32_t(i);
  std::stable_sort(order.begin(), order.end(), [&keys](uint32_t x, uint32_t y) { return keys[x] < keys[y]; });
  for (size_t g = 0; g < order.size();) {
    size_t e = g;
    double p[3] = {0, 0, 0}, n[3] = {0, 0, 0}, c[3] = {0, 0, 0}, area = 0.0;
    while (e < order.size() && keys[order[e]] == keys[order[g]]) {
      const uint32_t i = order[e];
      for (int k = 0; k < 3; ++k) {
        p[k] += in.positions[3 * i + k];
        n[k] += in.normals[3 * i + k];
        c[k] += in.colors[3 * i + k];
      }
      area += double(in.radii[i]) * in.radii[i];
      ++e;
    }
    const double count = double(e - g);
    double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 1e-12)) {
      // Opposite normals cancel (a thin sheet in one cell): keep the first member's.
      for (int k = 0; k < 3; ++k) n[k] = in.normals[3 * order[g] + k];
      len = 1.0;
    }
    for (int k = 0; k < 3; ++k) {
      out.positions.push_back(float(p[k] / count));
      out.normals.push_back(float(n[k] / len));
      out.colors.push_back(float(c[k] / count));
    }
    out.radii.push_back(float(std::sqrt(area)));
    g = e;
  }
  return out.size();
}

size_t voxelGridSimplify(SurfelCloud& out, const SurfelCloud& in, size_t target_count,
                         const VoxelGridOptions& options, double* out_cell_size) {
  assert(target_count >= 1);
  if (in.size() == 0) {
    out = SurfelCloud{};
    return 0;
  }
  const Bounds b = boundsOf(in);
  double diag = 0.0;
  for (int k = 0; k < 3; ++k) diag += (b.hi[k] - b.lo[k]) * (b.hi[k] - b.lo[k]);
  diag = std::sqrt(diag);
  std::vector<uint64_t> keys;
  // Bisection in log(cell): the count falls (not strictly: grid alignment makes steps) from n
  // at the smallest cell to 1 at a cell larger than the model. Keep the best cell seen.
  double lo = minCellSize(b), hi = std::max(2.0 * diag, 2.0 * lo);
  double best_cell = hi;
  size_t best_count = 1;
  auto consider = [&](double cell, size_t count) {
    const auto dist = [target_count](size_t c) { return c > target_count ? c - target_count : target_count - c; };
    if (dist(count) < dist(best_count) || (dist(count) == dist(best_count) && cell < best_cell)) {
      best_cell = cell;
      best_count = count;
    }
  };
  consider(lo, countCells(in, b, lo, keys));
  for (uint32_t it = 0; it < options.max_iterations; ++it) {
    const double mid = std::sqrt(lo * hi);
    const size_t count = countCells(in, b, mid, keys);
    consider(mid, count);
    if (std::fabs(double(count) - double(target_count)) <= options.count_tolerance * double(target_count)) break;
    if (count > target_count)
      lo = mid;
    else
      hi = mid;
    if (hi / lo < 1.0 + 1e-9) break;
  }
  if (out_cell_size) *out_cell_size = best_cell;
  return voxelGridCluster(out, in, best_cell);
}

size_t meshoptSimplifyPoints(SurfelCloud& out, const SurfelCloud& in, size_t target_count) {
  out = SurfelCloud{};
  out.has_color = in.has_color;
  if (in.size() == 0 || target_count == 0) return 0;
  target_count = std::min(target_count, in.size());
  std::vector<unsigned int> picked(in.size());
  auto run = [&](size_t request) {
    return meshopt_simplifyPoints(picked.data(), in.positions.data(), in.size(), 3 * sizeof(float), request);
  };
  // meshopt 0.18 keeps one point per cell of a grid of integer resolution and returns at most
  // the request, so its counts jump (on a 20k-point sphere: 427, 548, 671, ...). Bisect the
  // request for the smallest one that reaches the target, then keep whichever of it and the
  // request below gives the count closest to the target (ties: the smaller count).
  size_t count = run(target_count);
  if (count < target_count) {
    size_t lo = target_count, hi = in.size();  // run(lo) < target <= run(hi) (run(n) == n)
    while (hi - lo > 1) {
      const size_t mid = lo + (hi - lo) / 2;
      (run(mid) >= target_count ? hi : lo) = mid;
    }
    const size_t below = run(lo);
    const size_t above = run(hi);
    count = (above - target_count < target_count - below) ? above : run(lo);
  }
  picked.resize(count);
  std::sort(picked.begin(), picked.end());
  out.resize(count);
  for (size_t j = 0; j < count; ++j) {
    const size_t i = picked[j];
    for (int k = 0; k < 3; ++k) {
      out.positions[3 * j + k] = in.positions[3 * i + k];
      out.normals[3 * j + k] = in.normals[3 * i + k];
      out.colors[3 * j + k] = in.colors[3 * i + k];
    }
    out.radii[j] = in.radii[i];
  }
  const double kept = totalArea(out);
  if (kept > 0.0) {
    const float scale = float(std::sqrt(totalArea(in) / kept));
    for (float& r : out.radii) r *= scale;
  }
  return count;
}

}  // namespace fas
