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

uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
}  // namespace

uint32_t resolveThreadCount(uint32_t threads) {
  if (threads != 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1u : hw;
}

void SpatialHash::init(uint32_t capacity_ids, float base_cell, size_t bucket_count_hint) {
  assert(base_cell > 0.f);
  base_cell_ = base_cell;
  size_t buckets = 64;
  while (buckets < 2 * bucket_count_hint) buckets *= 2;
  bucket_mask_ = static_cast<uint32_t>(buckets - 1);
  head_.assign(buckets, kNone);
  next_.assign(capacity_ids, kNone);
  prev_.assign(capacity_ids, kNone);
  bucket_.assign(capacity_ids, kNone);
  level_.assign(capacity_ids, 0);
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
  uint64_t h = mix64(static_cast<uint64_t>(ix) * 0x9e3779b97f4a7c15ull + static_cast<uint64_t>(level));
  h = mix64(h ^ (static_cast<uint64_t>(iy) * 0xc2b2ae3d27d4eb4full));
  h = mix64(h ^ (static_cast<uint64_t>(iz) * 0x165667b19e3779f9ull));
  return h;
}

uint32_t SpatialHash::bucketOf(uint64_t key) const { return static_cast<uint32_t>(key) & bucket_mask_; }

static inline int64_t cellCoord(float x, float cell) {
  return static_cast<int64_t>(std::floor(static_cast<double>(x) / static_cast<double>(cell)));
}

void SpatialHash::insert(uint32_t id, const float* positions, const float* radii) {
  assert(id < bucket_.size() && bucket_[id] == kNone);
  const float r = radii[id];
  const int level = levelFor(r);
  const float cell = base_cell_ * std::ldexp(1.f, level);
  const float* p = positions + 3 * size_t(id);
  const uint32_t b = bucketOf(cellKey(level, cellCoord(p[0], cell), cellCoord(p[1], cell), cellCoord(p[2], cell)));
  bucket_[id] = b;
  level_[id] = static_cast<uint8_t>(level);
  prev_[id] = kNone;
  next_[id] = head_[b];
  if (head_[b] != kNone) prev_[head_[b]] = id;
  head_[b] = id;
  ++level_count_[level];
  max_radius_[level] = std::max(max_radius_[level], r);
}

void SpatialHash::erase(uint32_t id) {
  assert(id < bucket_.size() && bucket_[id] != kNone);
  const uint32_t b = bucket_[id];
  if (prev_[id] != kNone)
    next_[prev_[id]] = next_[id];
  else
    head_[b] = next_[id];
  if (next_[id] != kNone) prev_[next_[id]] = prev_[id];
  bucket_[id] = kNone;
  --level_count_[level_[id]];
}

size_t SpatialHash::query(std::vector<uint32_t>& out, std::vector<uint32_t>& scratch, const float p[3], float r,
                          uint32_t exclude, const float* positions, const float* radii) const {
  scratch.clear();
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
    if (cells > static_cast<double>(bucket_.size())) {
      for (uint32_t j = 0; j < bucket_.size(); ++j)
        if (bucket_[j] != kNone && level_[j] == level && j != exclude &&
            disksOverlap(p, r, positions + 3 * size_t(j), radii[j]))
          scratch.push_back(j);
      continue;
    }
    for (int64_t iz = lo[2]; iz <= hi[2]; ++iz)
      for (int64_t iy = lo[1]; iy <= hi[1]; ++iy)
        for (int64_t ix = lo[0]; ix <= hi[0]; ++ix) {
          const uint32_t b = bucketOf(cellKey(level, ix, iy, iz));
          for (uint32_t j = head_[b]; j != kNone; j = next_[j])
            if (j != exclude && disksOverlap(p, r, positions + 3 * size_t(j), radii[j])) scratch.push_back(j);
        }
  }
  std::sort(scratch.begin(), scratch.end());
  scratch.erase(std::unique(scratch.begin(), scratch.end()), scratch.end());
  out.insert(out.end(), scratch.begin(), scratch.end());
  return scratch.size();
}

size_t SpatialHash::memoryBytes() const {
  return head_.capacity() * 4 + next_.capacity() * 4 + prev_.capacity() * 4 + bucket_.capacity() * 4 +
         level_.capacity();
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

void queryAllNeighbors(NeighborLists& out, const SpatialHash& grid, const float* positions, const float* radii,
                       size_t n, uint32_t threads) {
  out.offset.assign(n + 1, 0);
  out.list.clear();
  if (n == 0) return;
  // Contiguous chunks, each worker writes its own buffer; concatenated in chunk order, so the
  // result does not depend on the number of workers.
  const uint32_t workers =
      std::max<uint32_t>(1, std::min<uint32_t>(resolveThreadCount(threads), uint32_t((n + 4095) / 4096)));
  std::vector<std::vector<uint32_t>> parts(workers);
  auto work = [&](uint32_t w) {
    const size_t begin = n * w / workers, end = n * (w + 1) / workers;
    std::vector<uint32_t> scratch;
    std::vector<uint32_t>& part = parts[w];
    for (size_t i = begin; i < end; ++i)
      out.offset[i + 1] = grid.query(part, scratch, positions + 3 * i, radii[i], static_cast<uint32_t>(i), positions, radii);
  };
  if (workers == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (uint32_t w = 0; w < workers; ++w) pool.emplace_back(work, w);
    for (auto& t : pool) t.join();
  }
  for (size_t i = 0; i < n; ++i) out.offset[i + 1] += out.offset[i];
  out.list.reserve(out.offset[n]);
  for (auto& part : parts) {
    out.list.insert(out.list.end(), part.begin(), part.end());
    std::vector<uint32_t>().swap(part);
  }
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
  out.offset.assign(n + 1, 0);
  out.list.clear();
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j)
      if (j != i && disksOverlap(cloud.positions.data() + 3 * i, cloud.radii[i], cloud.positions.data() + 3 * j,
                                 cloud.radii[j]))
        out.list.push_back(static_cast<uint32_t>(j));
    out.offset[i + 1] = out.list.size();
  }
}

}  // namespace fas
