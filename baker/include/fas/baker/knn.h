#pragma once
// k-nearest-neighbor queries over a point set: a kd-tree on flat arrays (no per-point
// allocation), exact, deterministic.
//
// Exactness and ties: a query returns the k points with the smallest (squared distance, index)
// pairs in lexicographic order, sorted ascending. This set is unique, so the result does not
// depend on how the tree was split, on the standard library, or on the thread count.
//
// Build: O(n log n) (median splits on the widest axis, leaves of <= kLeafSize points, points
// copied into leaf order for cache locality). Query: O(log n + k) expected for surface samples.
// Memory: 16 bytes per point plus 28 bytes per node (about n / 8 nodes).
//
// Coincident points: a cell whose points all coincide is still split (by index), and every node
// knows its lowest index, so a query among thousands of duplicates stays O(k log n) instead of
// scanning them all (ties at distance 0 are resolved by index without visiting higher ones).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

namespace fas {

inline constexpr uint32_t kNoPoint = 0xffffffffu;

class KdTree {
 public:
  static constexpr uint32_t kLeafSize = 16;

  // Indexes `count` points (3 floats each, finite). The tree keeps a copy; `positions` may be
  // freed afterwards.
  void build(const float* positions, size_t count);

  size_t size() const { return order_.size(); }

  // Leaf-order access, for callers that query every point in a cache-friendly order.
  uint32_t originalIndex(size_t leaf_position) const { return order_[leaf_position]; }
  void pointAt(float out[3], size_t leaf_position) const {
    for (int c = 0; c < 3; ++c) out[c] = points_[3 * leaf_position + size_t(c)];
  }

  // The k nearest points to `query`, skipping the point with index `exclude` (kNoPoint: none).
  // Writes min(k, available) entries sorted by (squared distance, index) and returns how many.
  // out_dist2 may be null.
  // within2: a squared distance within which at least k points (other than `exclude`) are
  // known to lie, or infinity; it prunes the search and leaves its result unchanged.
  uint32_t nearest(uint32_t* out_indices, float* out_dist2, const float query[3], uint32_t k,
                   uint32_t exclude = kNoPoint, float within2 = std::numeric_limits<float>::infinity()) const;

 private:
  struct Node {
    float split;     // inner: split coordinate
    uint32_t axis;   // inner: 0..2; leaf: 3
    uint32_t begin;  // range of points in leaf order
    uint32_t end;
    uint32_t left;   // inner: children (node indices)
    uint32_t right;
    uint32_t min_index;  // lowest original index below: prunes ties among coincident points
  };
  uint32_t buildNode(uint32_t begin, uint32_t end);

  std::vector<float> points_;     // 3 per point, leaf order
  std::vector<uint32_t> order_;   // leaf order -> original index
  std::vector<Node> nodes_;
};

// For every point i, its k nearest *other* points (k_eff = min(k, count - 1)), row-major:
// out_neighbors[i * k_eff + j], sorted by (distance, index); out_dist2 (optional) likewise holds
// squared distances. Returns k_eff. Queries run on `threads` workers (0 = hardware concurrency);
// the output is identical for every thread count.
uint32_t knnAll(std::vector<uint32_t>& out_neighbors, std::vector<float>* out_dist2,
                const KdTree& tree, uint32_t k, uint32_t threads = 0);

// The same queries without a table: visit(i, neighbors, dist2) for every point i with
// select[i] != 0 (select null: all), with its k_eff = min(k, count - 1) nearest other points as
// knnAll's row i. Called from `threads` workers at once, for distinct i, in an order that
// depends on the thread count; what visit writes must depend on i and its row alone. Returns
// k_eff. Memory: k_eff indices and distances per worker.
uint32_t knnEach(const KdTree& tree, uint32_t k, const uint8_t* select, uint32_t threads,
                 const std::function<void(uint32_t, const uint32_t*, const float*)>& visit);

}  // namespace fas
