#pragma once
// Exact surfel neighbor relation of the paper's Section 3:
//   s_i and s_j are neighbors  <=>  |p_i - p_j| < r_i + r_j   (strict)
//
// The paper accelerates it with a fixed 32^3 grid searched 3x3x3, which misses neighbors as soon
// as r_i + r_j exceeds a cell (paper-notes 7). fas uses a multi-level hashed grid instead: a disk
// of radius r lives at the level whose cell size s_L = s_0 * 2^L satisfies r <= s_L / 2, and a
// query visits, on every non-empty level, all cells that can hold a center within r_q + s_L / 2.
// That is correct for any radius distribution (huge disks simply live on coarse levels) and
// equals brute force. The same structure is dynamic (insert / erase in O(1)), which the
// simplifier needs because representatives are larger than their members.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fas/data/surfels.h"

namespace fas {

// A dynamic multi-level hashed grid over disks identified by uint32 ids. The caller owns the
// positions/radii arrays (3 floats and 1 float per id) and keeps them stable while an id is
// inserted. Deterministic: query results are returned sorted by id.
class SpatialHash {
 public:
  // capacity_ids: ids are in [0, capacity_ids). base_cell: size of the finest cell [Units] model
  // units, > 0 (a good choice: twice the median radius). bucket_count_hint: expected number of
  // simultaneously inserted ids.
  void init(uint32_t capacity_ids, float base_cell, size_t bucket_count_hint);

  // Ids may exceed the initial capacity: the per-id arrays grow (amortized), or exactly to
  // reserveIds().
  void reserveIds(uint32_t capacity_ids);
  void insert(uint32_t id, const float* positions, const float* radii);
  void erase(uint32_t id, const float* positions);

  // Appends to `out` every inserted id j != exclude with |p - p_j| < r + r_j, sorted ascending.
  // Returns the number appended. No allocation once `out` has grown to its working size.
  size_t query(std::vector<uint32_t>& out, const float p[3], float r, uint32_t exclude, const float* positions,
               const float* radii) const;

  size_t memoryBytes() const;

 private:
  static constexpr int kMaxLevels = 32;
  uint64_t cellKey(int level, int64_t ix, int64_t iy, int64_t iz) const;
  uint32_t bucketOf(uint64_t key) const;
  uint32_t bucketOfId(uint32_t id, int level, const float* positions) const;
  int levelFor(float r) const;

  float base_cell_ = 1.f;
  uint32_t bucket_mask_ = 0;
  std::vector<uint32_t> head_;     // per bucket: first id or kNone
  std::vector<uint32_t> next_;     // per id: next id in the bucket chain
  std::vector<uint8_t> level_;     // per id; kNotInserted when absent
  size_t inserted_ = 0;
  uint32_t level_count_[kMaxLevels] = {};
  float max_radius_[kMaxLevels] = {};  // largest radius ever inserted per level (conservative reach)
};

// Neighbor lists of a whole cloud: the neighbors of i (without i itself) are
// list[begin[i] .. begin[i] + count[i]), ascending. Symmetric by construction.
struct NeighborLists {
  std::vector<uint64_t> begin;
  std::vector<uint32_t> count;
  std::vector<uint32_t> list;
  const uint32_t* of(size_t i) const { return list.data() + begin[i]; }
};

// Ids [0, n) sorted by the Morton code of their positions (ties by id).
void spatialOrder(std::vector<uint32_t>& out, const float* positions, size_t n);

// Suggested finest cell size for a set of radii: twice the median radius (so that most disks
// of a mesh-sampled or scanned input sit on level 0 and a query visits 8-27 cells).
float suggestedBaseCell(const float* radii, size_t count);

// Builds the exact neighbor lists of `cloud` with `threads` workers (0: hardware concurrency).
// Output is identical for any thread count.
void buildNeighborLists(NeighborLists& out, const SurfelCloud& cloud, uint32_t threads);

// The neighbor lists of the disks [0, count) among themselves, with `threads` workers; identical
// for any count. Uses a static column grid (sorted once) instead of a SpatialHash: the cloud does
// not change during the search, and contiguous runs are several times faster than hash chains.
// The lists are those of queryAllNeighborsPacked (packed_neighbors.h), which the simplifier uses,
// unpacked in owner order; this form holds 4 bytes per entry.
void queryAllNeighbors(NeighborLists& out, const float* positions, const float* radii, size_t count,
                       uint32_t threads);

// O(n^2) reference: the same relation by brute force (tests only).
void buildNeighborListsBruteForce(NeighborLists& out, const SurfelCloud& cloud);

// Resolves threads = 0 to the hardware concurrency (at least 1).
uint32_t resolveThreadCount(uint32_t threads);

}  // namespace fas
