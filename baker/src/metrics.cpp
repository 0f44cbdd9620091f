// Surfel-set error metrics (docs/metrics.md): point-to-disk distances both ways (the paper's
// geometric error, Sec. 5, measured as a two-sided Hausdorff-style distance), normal deviation,
// color error of the nearest disk, and coverage of the original surface by sampling.
//
// Nearest-disk search: a bounding-volume hierarchy over the disks' exact axis-aligned boxes
// (a disk of radius r and normal n spans r * sqrt(1 - n_k^2) along axis k). The box distance is
// a lower bound of the point-to-disk distance, so branch-and-bound finds the exact minimum
// whatever the mix of radii; ties go to the lower disk index, so the answer does not depend on
// the tree's shape, the initial guess or the thread count.
//
//   for each query p (in input order, so consecutive queries are close):
//     best = d(p, disk found for the previous query)        // a tight first bound
//     walk the tree nearest box first, skip boxes farther than best
//
// Per-point results go to arrays; sums are taken afterwards in index order, so the doubles
// are the same for any thread count.

#include "fas/baker/metrics.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include "fas/data/color.h"

namespace fas {
namespace {

constexpr uint32_t kLeafSize = 4;
constexpr uint32_t kNone = 0xffffffffu;

// Runs fn(begin, end) over [0, count) in contiguous blocks on up to `threads` threads.
template <typename Fn>
void parallelFor(size_t count, uint32_t threads, Fn&& fn) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  const size_t min_block = 4096;
  size_t blocks = std::min<size_t>(threads, (count + min_block - 1) / min_block);
  if (blocks <= 1) {
    fn(size_t(0), count);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(blocks - 1);
  const size_t per = (count + blocks - 1) / blocks;
  for (size_t b = 1; b < blocks; ++b) {
    const size_t begin = std::min(count, b * per), end = std::min(count, (b + 1) * per);
    pool.emplace_back([&fn, begin, end] { fn(begin, end); });
  }
  fn(size_t(0), std::min(count, per));
  for (std::thread& t : pool) t.join();
}

struct Disk {
  float c[3];
  float n[3];
  float r;
  uint32_t id;
};

struct Node {
  float lo[3];
  float hi[3];
  float max_radius;  // largest radius below this node (coverage slab bound)
  uint32_t first;    // leaf: first disk; inner: first of the two adjacent children
  uint32_t count;    // leaf: disk count (> 0); inner: 0
};

inline float pointDiskDistance2(const float* p, const Disk& d) {
  const float vx = p[0] - d.c[0], vy = p[1] - d.c[1], vz = p[2] - d.c[2];
  const float h = vx * d.n[0] + vy * d.n[1] + vz * d.n[2];
  const float q2 = std::max(0.f, vx * vx + vy * vy + vz * vz - h * h);
  const float e = std::max(0.f, std::sqrt(q2) - d.r);
  return h * h + e * e;
}

inline float boxDistance2(const float* p, const Node& node) {
  float s = 0.f;
  for (int k = 0; k < 3; ++k) {
    const float below = node.lo[k] - p[k], above = p[k] - node.hi[k];
    const float e = std::max(0.f, std::max(below, above));
    s += e * e;
  }
  return s;
}

class DiskBvh {
 public:
  explicit DiskBvh(const SurfelCloud& cloud) {
    const size_t n = cloud.size();
    assert(n > 0 && n < kNone);
    std::vector<uint32_t> order(n);
    for (size_t i = 0; i < n; ++i) order[i] = uint32_t(i);
    nodes_.reserve(2 * (n / kLeafSize + 1));
    nodes_.push_back(Node{});
    struct Task {
      uint32_t node, begin, end;
    };
    std::vector<Task> stack{{0, 0, uint32_t(n)}};
    const float* pos = cloud.positions.data();
    while (!stack.empty()) {
      const Task t = stack.back();
      stack.pop_back();
      const uint32_t count = t.end - t.begin;
      if (count <= kLeafSize) {
        nodes_[t.node].first = t.begin;
        nodes_[t.node].count = count;
        continue;
      }
      float clo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                      std::numeric_limits<float>::max()};
      float chi[3] = {-clo[0], -clo[1], -clo[2]};
      for (uint32_t i = t.begin; i < t.end; ++i)
        for (int k = 0; k < 3; ++k) {
          clo[k] = std::min(clo[k], pos[3 * order[i] + k]);
          chi[k] = std::max(chi[k], pos[3 * order[i] + k]);
        }
      int axis = 0;
      for (int k = 1; k < 3; ++k)
        if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
      const uint32_t mid = t.begin + count / 2;
      // A strict total order (coordinate, then index) makes the partition independent of the
      // standard library's nth_element.
      std::nth_element(order.begin() + t.begin, order.begin() + mid, order.begin() + t.end,
                       [pos, axis](uint32_t a, uint32_t b) {
                         const float pa = pos[3 * a + axis], pb = pos[3 * b + axis];
                         return pa < pb || (pa == pb && a < b);
                       });
      const uint32_t left = uint32_t(nodes_.size());
      nodes_.push_back(Node{});
      nodes_.push_back(Node{});
      nodes_[t.node].first = left;
      nodes_[t.node].count = 0;
      stack.push_back({left + 1, mid, t.end});
      stack.push_back({left, t.begin, mid});
    }
    disks_.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const uint32_t s = order[i];
      Disk& d = disks_[i];
      for (int k = 0; k < 3; ++k) {
        d.c[k] = cloud.positions[3 * s + k];
        d.n[k] = cloud.normals[3 * s + k];
      }
      d.r = cloud.radii[s];
      d.id = s;
    }
    // Bounds bottom-up: children always come after their parent in nodes_.
    for (size_t ni = nodes_.size(); ni-- > 0;) {
      Node& node = nodes_[ni];
      for (int k = 0; k < 3; ++k) {
        node.lo[k] = std::numeric_limits<float>::max();
        node.hi[k] = -std::numeric_limits<float>::max();
      }
      node.max_radius = 0.f;
      if (node.count > 0) {
        for (uint32_t i = node.first; i < node.first + node.count; ++i) {
          const Disk& d = disks_[i];
          for (int k = 0; k < 3; ++k) {
            const float ext = d.r * std::sqrt(std::max(0.f, 1.f - d.n[k] * d.n[k]));
            // A hair of slack for the rounding of the extent; the bound must never exceed the truth.
            const float slack = 1e-6f * (std::fabs(d.c[k]) + d.r);
            node.lo[k] = std::min(node.lo[k], d.c[k] - ext - slack);
            node.hi[k] = std::max(node.hi[k], d.c[k] + ext + slack);
          }
          node.max_radius = std::max(node.max_radius, d.r);
        }
      } else {
        for (uint32_t c = node.first; c < node.first + 2; ++c) {
          for (int k = 0; k < 3; ++k) {
            node.lo[k] = std::min(node.lo[k], nodes_[c].lo[k]);
            node.hi[k] = std::max(node.hi[k], nodes_[c].hi[k]);
          }
          node.max_radius = std::max(node.max_radius, nodes_[c].max_radius);
        }
      }
    }
  }

  // Exact nearest disk; `hint` (a disk id or kNone) only speeds the search up.
  uint32_t nearest(float& out_d2, const float* p, uint32_t hint, std::vector<std::pair<float, uint32_t>>& stack) const {
    float best = std::numeric_limits<float>::infinity();
    uint32_t best_id = kNone;
    if (hint != kNone) {
      best = pointDiskDistance2(p, disks_[slot_of_hint(hint)]);
      best_id = hint;
    }
    stack.clear();
    stack.push_back({boxDistance2(p, nodes_[0]), 0});
    while (!stack.empty()) {
      const auto [bd, ni] = stack.back();
      stack.pop_back();
      if (bd > best) continue;
      const Node& node = nodes_[ni];
      if (node.count > 0) {
        for (uint32_t i = node.first; i < node.first + node.count; ++i) {
          const float d2 = pointDiskDistance2(p, disks_[i]);
          if (d2 < best || (d2 == best && disks_[i].id < best_id)) {
            best = d2;
            best_id = disks_[i].id;
          }
        }
        continue;
      }
      const float d0 = boxDistance2(p, nodes_[node.first]);
      const float d1 = boxDistance2(p, nodes_[node.first + 1]);
      // Push the farther child first so the nearer is explored first.
      if (d0 <= d1) {
        if (d1 <= best) stack.push_back({d1, node.first + 1});
        if (d0 <= best) stack.push_back({d0, node.first});
      } else {
        if (d0 <= best) stack.push_back({d0, node.first});
        if (d1 <= best) stack.push_back({d1, node.first + 1});
      }
    }
    out_d2 = best;
    return best_id;
  }

  // Whether some disk covers the point p with normal np (see MetricsOptions).
  bool covers(const float* p, const float* np, float tolerance, float cos_max,
              std::vector<std::pair<float, uint32_t>>& stack) const {
    stack.clear();
    stack.push_back({0.f, 0});
    while (!stack.empty()) {
      const uint32_t ni = stack.back().second;
      stack.pop_back();
      const Node& node = nodes_[ni];
      // The covering region of a disk (slab of half-height tolerance * r over the disk) lies
      // inside its box grown by tolerance * r.
      const float grow = tolerance * node.max_radius;
      bool inside = true;
      for (int k = 0; k < 3; ++k) inside = inside && p[k] >= node.lo[k] - grow && p[k] <= node.hi[k] + grow;
      if (!inside) continue;
      if (node.count > 0) {
        for (uint32_t i = node.first; i < node.first + node.count; ++i) {
          const Disk& d = disks_[i];
          if (np[0] * d.n[0] + np[1] * d.n[1] + np[2] * d.n[2] < cos_max) continue;
          const float vx = p[0] - d.c[0], vy = p[1] - d.c[1], vz = p[2] - d.c[2];
          const float h = vx * d.n[0] + vy * d.n[1] + vz * d.n[2];
          if (std::fabs(h) > tolerance * d.r) continue;
          if (vx * vx + vy * vy + vz * vz - h * h <= d.r * d.r) return true;
        }
        continue;
      }
      stack.push_back({0.f, node.first + 1});
      stack.push_back({0.f, node.first});
    }
    return false;
  }

  void buildSlots() {
    slot_.assign(disks_.size(), 0);
    for (size_t i = 0; i < disks_.size(); ++i) slot_[disks_[i].id] = uint32_t(i);
  }

 private:
  uint32_t slot_of_hint(uint32_t id) const { return slot_[id]; }

  std::vector<Node> nodes_;
  std::vector<Disk> disks_;
  std::vector<uint32_t> slot_;  // disk id -> position in disks_
};

// 30-bit Morton code of a point in the box [lo, lo + extent].
uint32_t morton3(const float* p, const float* lo, float inv_extent) {
  uint32_t code = 0;
  uint32_t q[3];
  for (int k = 0; k < 3; ++k)
    q[k] = uint32_t(std::clamp((p[k] - lo[k]) * inv_extent, 0.f, 1.f) * 1023.f);
  for (int b = 9; b >= 0; --b)
    for (int k = 0; k < 3; ++k) code = (code << 1) | ((q[k] >> b) & 1u);
  return code;
}

// Queries run in Morton order of the query points: consecutive queries are then close, so the
// previous answer is a tight first bound and the tree nodes they touch stay in cache. The
// answers are exact either way; the order only changes the speed.
void nearestAll(std::vector<uint32_t>& out_index, std::vector<float>& out_d, const float* points, size_t count,
                const DiskBvh& bvh, uint32_t threads) {
  out_index.resize(count);
  out_d.resize(count);
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                 std::numeric_limits<float>::max()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  for (size_t i = 0; i < count; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], points[3 * i + k]);
      hi[k] = std::max(hi[k], points[3 * i + k]);
    }
  const float extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-30f});
  std::vector<std::pair<uint32_t, uint32_t>> order(count);
  for (size_t i = 0; i < count; ++i) order[i] = {morton3(points + 3 * i, lo, 1.f / extent), uint32_t(i)};
  std::sort(order.begin(), order.end());
  parallelFor(count, threads, [&](size_t begin, size_t end) {
    std::vector<std::pair<float, uint32_t>> stack;
    stack.reserve(128);
    uint32_t hint = kNone;
    for (size_t o = begin; o < end; ++o) {
      const size_t i = order[o].second;
      float d2 = 0.f;
      hint = bvh.nearest(d2, points + 3 * i, hint, stack);
      out_index[i] = hint;
      out_d[i] = std::sqrt(d2);
    }
  });
}

struct SplitMix {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
};

// Orthonormal tangent frame of a unit normal (Duff et al. 2017, branchless).
inline void tangentFrame(float* t, float* b, const float* n) {
  const float sign = std::copysign(1.f, n[2]);
  const float a = -1.f / (sign + n[2]);
  const float bb = n[0] * n[1] * a;
  t[0] = 1.f + sign * n[0] * n[0] * a;
  t[1] = sign * bb;
  t[2] = -sign * n[0];
  b[0] = bb;
  b[1] = sign + n[1] * n[1] * a;
  b[2] = -n[1];
}

void reduceDistances(double& out_rms, double& out_max, const std::vector<float>& d, double scale) {
  double sum = 0.0, mx = 0.0;
  for (float v : d) {
    sum += double(v) * double(v);
    mx = std::max(mx, double(v));
  }
  out_rms = d.empty() ? 0.0 : std::sqrt(sum / double(d.size())) / scale;
  out_max = mx / scale;
}

DiskBvh makeBvh(const SurfelCloud& cloud) {
  DiskBvh bvh(cloud);
  bvh.buildSlots();
  return bvh;
}

}  // namespace

void nearestDisks(uint32_t* out_index, float* out_distance, const float* query_points, size_t query_count,
                  const SurfelCloud& disks, uint32_t threads) {
  if (query_count == 0) return;
  const DiskBvh bvh = makeBvh(disks);
  std::vector<uint32_t> index;
  std::vector<float> dist;
  nearestAll(index, dist, query_points, query_count, bvh, threads);
  std::copy(index.begin(), index.end(), out_index);
  std::copy(dist.begin(), dist.end(), out_distance);
}

void compareSurfelSets(SurfelSetError& out, const SurfelCloud& original, const SurfelCloud& level,
                       const MetricsOptions& options) {
  assert(original.size() > 0 && level.size() > 0);
  assert(options.coverage_samples_per_surfel >= 1);
  out = SurfelSetError{};
  const size_t n = original.size(), m = level.size();
  out.count = m;

  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(original.positions[3 * i + k]));
      hi[k] = std::max(hi[k], double(original.positions[3 * i + k]));
    }
  out.diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                           (hi[2] - lo[2]) * (hi[2] - lo[2]));
  // A single point has no extent: report absolute distances rather than divide by zero.
  const double scale = out.diagonal > 0.0 ? out.diagonal : 1.0;

  const DiskBvh level_bvh = makeBvh(level);
  const DiskBvh original_bvh = makeBvh(original);

  // Forward: original centers -> nearest level disk (geometry, normal, color).
  std::vector<uint32_t> nearest;
  std::vector<float> dist;
  nearestAll(nearest, dist, original.positions.data(), n, level_bvh, options.threads);
  reduceDistances(out.geo_rms, out.geo_max, dist, scale);

  double angle_sum = 0.0, color_sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t j = nearest[i];
    const float* a = &original.normals[3 * i];
    const float* b = &level.normals[3 * size_t(j)];
    // atan2(|a x b|, a . b): exact zero for equal normals even when they are not quite unit
    // length, and well conditioned near 0 and 180 degrees, unlike acos.
    const double cx = double(a[1]) * b[2] - double(a[2]) * b[1];
    const double cy = double(a[2]) * b[0] - double(a[0]) * b[2];
    const double cz = double(a[0]) * b[1] - double(a[1]) * b[0];
    const double dot = double(a[0]) * b[0] + double(a[1]) * b[1] + double(a[2]) * b[2];
    angle_sum += std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), dot);
    for (int k = 0; k < 3; ++k) {
      const double e = double(linearToSrgb(original.colors[3 * i + k])) - double(linearToSrgb(level.colors[3 * size_t(j) + k]));
      color_sum += e * e;
    }
  }
  out.normal_mean_deg = angle_sum / double(n) * (180.0 / 3.14159265358979323846);
  if (original.has_color) {
    out.color_rmse = std::sqrt(color_sum / double(3 * n));
    out.color_psnr = out.color_rmse > 0.0 ? 20.0 * std::log10(1.0 / out.color_rmse)
                                          : std::numeric_limits<double>::infinity();
  } else {
    out.color_rmse = std::numeric_limits<double>::quiet_NaN();
    out.color_psnr = std::numeric_limits<double>::quiet_NaN();
  }

  // Reverse: level centers -> nearest original disk.
  nearestAll(nearest, dist, level.positions.data(), m, original_bvh, options.threads);
  reduceDistances(out.rev_rms, out.rev_max, dist, scale);

  // Coverage: systematic sampling proportional to disk area. Sample k of the whole set sits at
  // cumulative area (u0 + k) * A / S; disk i owns [C_i, C_i + a_i).
  const uint64_t total = uint64_t(options.coverage_samples_per_surfel) * n;
  std::vector<uint64_t> first_sample(n + 1, 0);
  {
    double area_total = 0.0;
    for (size_t i = 0; i < n; ++i) area_total += double(original.radii[i]) * original.radii[i];
    SplitMix rng{options.seed ^ 0x5eed5eed5eed5eedull};
    const double u0 = rng.uniform();
    const double step = area_total / double(total);
    double cum = 0.0;
    for (size_t i = 0; i < n; ++i) {
      // Samples with (u0 + k) * step < cum: k < cum / step - u0.
      const double kf = std::ceil(cum / step - u0);
      first_sample[i] = std::min<uint64_t>(total, uint64_t(std::max(0.0, kf)));
      cum += double(original.radii[i]) * original.radii[i];
    }
    first_sample[n] = total;
  }
  const float cos_max = float(std::cos(double(options.coverage_max_normal_angle_deg) * 3.14159265358979323846 / 180.0));
  std::vector<uint32_t> covered_count(n, 0);
  parallelFor(n, options.threads, [&](size_t begin, size_t end) {
    std::vector<std::pair<float, uint32_t>> stack;
    stack.reserve(128);
    for (size_t i = begin; i < end; ++i) {
      const float* c = &original.positions[3 * i];
      const float* nr = &original.normals[3 * i];
      float t[3], b[3];
      tangentFrame(t, b, nr);
      SplitMix rng{options.seed * 0x9e3779b97f4a7c15ull + uint64_t(i) * 0xd1b54a32d192ed03ull};
      uint32_t hits = 0;
      for (uint64_t s = first_sample[i]; s < first_sample[i + 1]; ++s) {
        const double rad = double(original.radii[i]) * std::sqrt(rng.uniform());
        const double phi = 2.0 * 3.14159265358979323846 * rng.uniform();
        const float du = float(rad * std::cos(phi)), dv = float(rad * std::sin(phi));
        const float p[3] = {c[0] + du * t[0] + dv * b[0], c[1] + du * t[1] + dv * b[1], c[2] + du * t[2] + dv * b[2]};
        hits += level_bvh.covers(p, nr, options.coverage_normal_tolerance, cos_max, stack) ? 1u : 0u;
      }
      covered_count[i] = hits;
    }
  });
  uint64_t hit_total = 0;
  for (size_t i = 0; i < n; ++i) hit_total += covered_count[i];
  out.coverage = total > 0 ? double(hit_total) / double(total) : 0.0;
}

}  // namespace fas
