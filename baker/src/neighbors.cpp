// Exact neighbor relation of Section 3 (|p_i - p_j| < r_i + r_j, strict) with a multi-level
// hashed grid (see neighbors.h for why the paper's 32^3 grid is not used, paper-notes 7).
//
// Level L has cells of size s_L = s_0 * 2^L; a disk lives on the first level with r <= s_L / 2.
// Query(p, r): for each non-empty level L, visit the cells overlapping the cube of half-size
// r + maxr_L around p (maxr_L: largest radius ever inserted there), walk their bucket chains and
// test the exact relation. Hash collisions only add candidates that the exact test rejects, and
// duplicates (two visited cells sharing a bucket) are removed by sort + unique, so the result
// equals brute force.

#include "fas/baker/neighbors.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <thread>

#include "overlap.h"

namespace fas {

namespace {
constexpr uint32_t kNone = 0xffffffffu;

}  // namespace

uint32_t resolveThreadCount(uint32_t threads) {
  if (threads != 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1u : hw;
}

namespace {
constexpr uint8_t kNotInserted = 0xff;
}

void SpatialHash::init(uint32_t capacity_ids, float base_cell, size_t bucket_count_hint) {
  assert(base_cell > 0.f);
  base_cell_ = base_cell;
  size_t buckets = 64;
  while (buckets < bucket_count_hint + bucket_count_hint / 2) buckets *= 2;
  bucket_mask_ = static_cast<uint32_t>(buckets - 1);
  head_.assign(buckets, kNone);
  next_.assign(capacity_ids, kNone);
  prev_.assign(capacity_ids, kNone);
  level_.assign(capacity_ids, kNotInserted);
  inserted_ = 0;
  for (int l = 0; l < kMaxLevels; ++l) {
    level_count_[l] = 0;
    max_radius_[l] = 0.f;
  }
}

int SpatialHash::levelFor(float r) const {
  int level = 0;
  float half_cell = 0.5f * base_cell_;
  while (r > half_cell && level < kMaxLevels - 1) {
    half_cell *= 2.f;
    ++level;
  }
  return level;
}

uint64_t SpatialHash::cellKey(int level, int64_t ix, int64_t iy, int64_t iz) const {
  // Cells adjacent in x map to adjacent buckets (a query's row of cells is one or two cache
  // lines); y, z and the level are spread by large odd multipliers. Collisions only add
  // candidates that the exact test rejects.
  return static_cast<uint64_t>(ix) + static_cast<uint64_t>(iy) * 0x9e3779b97f4a7c15ull +
         static_cast<uint64_t>(iz) * 0xc2b2ae3d27d4eb4full + static_cast<uint64_t>(level) * 0x165667b19e3779f9ull;
}

uint32_t SpatialHash::bucketOf(uint64_t key) const { return static_cast<uint32_t>(key) & bucket_mask_; }

static inline int64_t cellCoord(float x, float cell) {
  return static_cast<int64_t>(std::floor(static_cast<double>(x) / static_cast<double>(cell)));
}

uint32_t SpatialHash::bucketOfId(uint32_t id, int level, const float* positions) const {
  const float cell = base_cell_ * std::ldexp(1.f, level);
  const float* p = positions + 3 * size_t(id);
  return bucketOf(cellKey(level, cellCoord(p[0], cell), cellCoord(p[1], cell), cellCoord(p[2], cell)));
}

void SpatialHash::insert(uint32_t id, const float* positions, const float* radii) {
  if (id >= level_.size()) {
    const size_t grown = std::max<size_t>(size_t(id) + 1, level_.size() + level_.size() / 2);
    next_.resize(grown, kNone);
    prev_.resize(grown, kNone);
    level_.resize(grown, kNotInserted);
  }
  assert(level_[id] == kNotInserted);
  const float r = radii[id];
  const int level = levelFor(r);
  const uint32_t b = bucketOfId(id, level, positions);
  level_[id] = static_cast<uint8_t>(level);
  prev_[id] = kNone;
  next_[id] = head_[b];
  if (head_[b] != kNone) prev_[head_[b]] = id;
  head_[b] = id;
  ++level_count_[level];
  ++inserted_;
  max_radius_[level] = std::max(max_radius_[level], r);
}

void SpatialHash::erase(uint32_t id, const float* positions) {
  assert(id < level_.size() && level_[id] != kNotInserted);
  if (prev_[id] != kNone)
    next_[prev_[id]] = next_[id];
  else
    head_[bucketOfId(id, level_[id], positions)] = next_[id];
  if (next_[id] != kNone) prev_[next_[id]] = prev_[id];
  --level_count_[level_[id]];
  --inserted_;
  level_[id] = kNotInserted;
}

size_t SpatialHash::query(std::vector<uint32_t>& out, const float p[3], float r, uint32_t exclude,
                          const float* positions, const float* radii) const {
  const size_t base = out.size();
  for (int level = 0; level < kMaxLevels; ++level) {
    if (level_count_[level] == 0) continue;
    const float cell = base_cell_ * std::ldexp(1.f, level);
    const float reach = r + max_radius_[level];
    int64_t lo[3], hi[3];
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) {
      lo[a] = cellCoord(p[a] - reach, cell);
      hi[a] = cellCoord(p[a] + reach, cell);
      cells *= static_cast<double>(hi[a] - lo[a] + 1);
    }
    // A disk much larger than this level's cells would visit more cells than there are ids: scan
    // the ids instead (same exact test, so the same result).
    if (cells > static_cast<double>(level_.size())) {
      for (uint32_t j = 0; j < level_.size(); ++j)
        if (level_[j] == level && j != exclude && disksOverlap(p, r, positions + 3 * size_t(j), radii[j]))
          out.push_back(j);
      continue;
    }
    for (int64_t iz = lo[2]; iz <= hi[2]; ++iz)
      for (int64_t iy = lo[1]; iy <= hi[1]; ++iy) {
        const uint64_t row = cellKey(level, 0, iy, iz);
        for (int64_t ix = lo[0]; ix <= hi[0]; ++ix) {
          const uint32_t b = bucketOf(row + static_cast<uint64_t>(ix));
          for (uint32_t j = head_[b]; j != kNone; j = next_[j])
            if (j != exclude && disksOverlap(p, r, positions + 3 * size_t(j), radii[j])) out.push_back(j);
        }
      }
  }
  // Two visited cells can share a bucket: sort and drop the duplicates.
  std::sort(out.begin() + base, out.end());
  out.erase(std::unique(out.begin() + base, out.end()), out.end());
  return out.size() - base;
}

size_t SpatialHash::memoryBytes() const {
  return head_.capacity() * 4 + next_.capacity() * 4 + prev_.capacity() * 4 + level_.capacity();
}

float suggestedBaseCell(const float* radii, size_t count) {
  if (count == 0) return 1.f;
  std::vector<float> tmp(radii, radii + count);
  std::nth_element(tmp.begin(), tmp.begin() + count / 2, tmp.end());
  float median = tmp[count / 2];
  if (!(median > 0.f)) {
    median = *std::max_element(radii, radii + count);
    if (!(median > 0.f)) median = 1.f;
  }
  return 2.f * median;
}

void spatialOrder(std::vector<uint32_t>& out, const float* positions, size_t n) {
  out.resize(n);
  if (n == 0) return;
  float lo[3] = {positions[0], positions[1], positions[2]}, hi[3] = {lo[0], lo[1], lo[2]};
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], positions[3 * i + a]), hi[a] = std::max(hi[a], positions[3 * i + a]);
  const double extent = std::max({double(hi[0]) - lo[0], double(hi[1]) - lo[1], double(hi[2]) - lo[2], 1e-30});
  auto spread = [](uint64_t v) {  // 21 bits -> every third bit
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffull;
    v = (v | v << 16) & 0x1f0000ff0000ffull;
    v = (v | v << 8) & 0x100f00f00f00f00full;
    v = (v | v << 4) & 0x10c30c30c30c30c3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
  };
  std::vector<uint64_t> key(n);
  for (size_t i = 0; i < n; ++i) {
    uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const double t = (double(positions[3 * i + a]) - lo[a]) / extent;
      code |= spread(static_cast<uint64_t>(std::min(t, 1.0) * 2097151.0)) << a;
    }
    // Morton code in the high bits would collide with the index; sort pairs instead.
    key[i] = code;
  }
  for (size_t i = 0; i < n; ++i) out[i] = static_cast<uint32_t>(i);
  std::sort(out.begin(), out.end(), [&](uint32_t x, uint32_t y) { return key[x] != key[y] ? key[x] < key[y] : x < y; });
}

void queryAllNeighbors(NeighborLists& out, const SpatialHash& grid, const float* positions, const float* radii,
                       size_t n, uint32_t threads) {
  out.begin.assign(n, 0);
  out.count.assign(n, 0);
  out.list.clear();
  if (n == 0) return;
  // Queries run in Morton order, so consecutive queries touch the same cells and neighbor
  // records (the search is memory-bound); lists are stored in that order too.
  std::vector<uint32_t> order;
  spatialOrder(order, positions, n);
  const uint32_t workers =
      std::max<uint32_t>(1, std::min<uint32_t>(resolveThreadCount(threads), uint32_t((n + 4095) / 4096)));
  if (workers == 1) {
    out.list.reserve(n * 12);
    for (const uint32_t i : order) {
      out.begin[i] = out.list.size();
      out.count[i] = static_cast<uint32_t>(grid.query(out.list, positions + 3 * size_t(i), radii[i], i, positions, radii));
    }
    out.list.shrink_to_fit();
    return;
  }
  // Several workers: a counting pass, then each worker fills its contiguous range of the order
  // in place (no second copy of the lists; identical result for any worker count).
  auto parallel = [&](auto&& body) {
    std::vector<std::thread> pool;
    for (uint32_t w = 0; w < workers; ++w)
      pool.emplace_back([&, w] {
        std::vector<uint32_t> tmp;
        body(size_t(n) * w / workers, size_t(n) * (w + 1) / workers, tmp);
      });
    for (auto& t : pool) t.join();
  };
  parallel([&](size_t b, size_t e, std::vector<uint32_t>& tmp) {
    for (size_t k = b; k < e; ++k) {
      const uint32_t i = order[k];
      tmp.clear();
      out.count[i] = static_cast<uint32_t>(grid.query(tmp, positions + 3 * size_t(i), radii[i], i, positions, radii));
    }
  });
  uint64_t total = 0;
  for (const uint32_t i : order) {
    out.begin[i] = total;
    total += out.count[i];
  }
  out.list.resize(total);
  parallel([&](size_t b, size_t e, std::vector<uint32_t>& tmp) {
    for (size_t k = b; k < e; ++k) {
      const uint32_t i = order[k];
      tmp.clear();
      grid.query(tmp, positions + 3 * size_t(i), radii[i], i, positions, radii);
      std::copy(tmp.begin(), tmp.end(), out.list.begin() + out.begin[i]);
    }
  });
}

void buildNeighborLists(NeighborLists& out, const SurfelCloud& cloud, uint32_t threads) {
  const size_t n = cloud.size();
  SpatialHash grid;
  grid.init(static_cast<uint32_t>(n), suggestedBaseCell(cloud.radii.data(), n), n);
  for (uint32_t i = 0; i < n; ++i) grid.insert(i, cloud.positions.data(), cloud.radii.data());
  queryAllNeighbors(out, grid, cloud.positions.data(), cloud.radii.data(), n, threads);
}

void buildNeighborListsBruteForce(NeighborLists& out, const SurfelCloud& cloud) {
  const size_t n = cloud.size();
  out.begin.assign(n, 0);
  out.count.assign(n, 0);
  out.list.clear();
  for (size_t i = 0; i < n; ++i) {
    out.begin[i] = out.list.size();
    for (size_t j = 0; j < n; ++j)
      if (j != i && disksOverlap(cloud.positions.data() + 3 * i, cloud.radii[i], cloud.positions.data() + 3 * j,
                                 cloud.radii[j]))
        out.list.push_back(static_cast<uint32_t>(j));
    out.count[i] = static_cast<uint32_t>(out.list.size() - out.begin[i]);
  }
}

}  // namespace fas
