// Exact k-nearest-neighbor queries with a kd-tree (Bentley 1975; Friedman, Bentley and Finkel
// 1977): median splits on the widest axis, a depth-first query visiting the near child first
// and the far child only while the splitting plane is closer than the current k-th candidate.
// Candidates are ordered by (squared distance, index), which makes the result unique and thus
// independent of the tree shape and of the thread count (see knn.h).

#include "fas/baker/knn.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <functional>
#include <thread>

namespace fas {
namespace {

// A candidate as one 64-bit key: the squared distance's float bits above the index. A squared
// distance is a sum of squares of finite numbers, so never negative or NaN, and for such floats
// the bits order as the values do: comparing keys compares (squared distance, index) in
// lexicographic order, one integer compare instead of two float compares and an index compare.
inline uint64_t candidateKey(float d2, uint32_t index) {
  uint32_t bits;
  std::memcpy(&bits, &d2, sizeof bits);
  return (uint64_t(bits) << 32) | index;
}
inline float keyDistance2(uint64_t key) {
  const uint32_t bits = uint32_t(key >> 32);
  float d2;
  std::memcpy(&d2, &bits, sizeof d2);
  return d2;
}
inline uint32_t keyIndex(uint64_t key) { return uint32_t(key); }

// A sorted array of the best k so far. Insertion beats a heap (and a binary search with one
// move, and a buffer cut by nth_element: measured slower at k = 16 and 48; a heap also at
// k = 144, and gathering every point within the bound for a counting sort on the distance
// took 1.6x as long at k = 16).
// `limit`: a squared distance known to hold k candidates, farther ones are not kept even while
// fewer than k are.
struct Best {
  uint64_t* items;
  uint32_t k;
  float limit = INFINITY;
  uint32_t size = 0;

  float bound() const { return size < k ? limit : keyDistance2(items[size - 1]); }

  void offer(float d2, uint32_t index) {
    const uint64_t key = candidateKey(d2, index);
    if (size < k ? d2 > limit : key >= items[k - 1]) return;
    uint32_t pos = size < k ? size++ : k - 1;
    while (pos > 0 && key < items[pos - 1]) {
      items[pos] = items[pos - 1];
      --pos;
    }
    items[pos] = key;
  }
};

}  // namespace

void KdTree::build(const float* positions, size_t count) {
  assert(count < size_t(kNoPoint));
  order_.resize(count);
  for (size_t i = 0; i < count; ++i) order_[i] = uint32_t(i);
  points_.assign(positions, positions + 3 * count);  // original order while building
  nodes_.clear();
  nodes_.reserve(count / (kLeafSize / 2) + 1);
  if (count > 0) buildNode(0, uint32_t(count));
  // Copy the points into leaf order for locality during queries.
  std::vector<float> ordered(3 * count);
  for (size_t i = 0; i < count; ++i)
    for (int c = 0; c < 3; ++c) ordered[3 * i + c] = positions[3 * size_t(order_[i]) + c];
  points_.swap(ordered);
}

uint32_t KdTree::buildNode(uint32_t begin, uint32_t end) {
  const uint32_t id = uint32_t(nodes_.size());
  uint32_t min_index = kNoPoint;
  for (uint32_t i = begin; i < end; ++i) min_index = std::min(min_index, order_[i]);
  nodes_.push_back({0.f, 3, begin, end, 0, 0, min_index});
  if (end - begin <= kLeafSize) return id;
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (uint32_t i = begin; i < end; ++i) {
    const float* p = &points_[3 * size_t(order_[i])];
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], p[c]);
      hi[c] = std::max(hi[c], p[c]);
    }
  }
  // Widest axis. When all points coincide (every extent 0) this is axis 0 and the comparator
  // below splits by index.
  uint32_t axis = 0;
  for (uint32_t c = 1; c < 3; ++c)
    if (hi[c] - lo[c] > hi[axis] - lo[axis]) axis = c;
  const uint32_t mid = begin + (end - begin) / 2;
  const float* pts = points_.data();
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [pts, axis](uint32_t a, uint32_t b) {
                     const float pa = pts[3 * size_t(a) + axis], pb = pts[3 * size_t(b) + axis];
                     return pa < pb || (pa == pb && a < b);
                   });
  // Points in [begin, mid) have coordinate <= split and those in [mid, end) >= split; the query
  // prunes with the plane distance, which is valid on both sides for either inequality.
  const float split = pts[3 * size_t(order_[mid]) + axis];
  const uint32_t left = buildNode(begin, mid);
  const uint32_t right = buildNode(mid, end);
  Node& node = nodes_[id];
  node.split = split;
  node.axis = axis;
  node.left = left;
  node.right = right;
  return id;
}

uint32_t KdTree::nearest(uint32_t* out_indices, float* out_dist2, const float query[3], uint32_t k,
                         uint32_t exclude, float within2) const {
  if (k == 0 || nodes_.empty()) return 0;
  constexpr uint32_t kStackDepth = 64;
  // Candidates live in a small local buffer for the common k; larger k use a heap vector.
  uint64_t local[64];
  std::vector<uint64_t> heap_items;
  uint64_t* items = local;
  if (k > 64) {
    heap_items.resize(k);
    items = heap_items.data();
  }
  Best best{items, k, within2};
  // Incremental distance (Arya and Mount 1993): each pending subtree carries the per-axis offsets
  // from the query to its cell and their squared sum, a lower bound of the distance to any of
  // its points. Crossing a split plane replaces that axis's offset.
  struct Pending {
    uint32_t node;
    float d2;
    float offset[3];
  };
  // The float bound may exceed the exact one by a few ulps; pruning only beyond this slack keeps
  // the result exact (a candidate at exactly the k-th distance with a lower index is still seen).
  constexpr float kSlack = 1.f + 1e-5f;
  Pending stack[kStackDepth * 2];
  uint32_t top = 0;
  stack[top++] = {0, 0.f, {0.f, 0.f, 0.f}};
  while (top > 0) {
    const Pending item = stack[--top];
    const float bound = best.bound() * kSlack;
    if (item.d2 > bound) continue;
    const Node& node = nodes_[item.node];
    // A subtree at the k-th distance can only contribute by index; skip it when all its indices
    // are higher than the current k-th candidate's.
    if (best.size == k && item.d2 >= bound && node.min_index > keyIndex(items[k - 1])) continue;
    if (node.axis == 3) {
      for (uint32_t i = node.begin; i < node.end; ++i) {
        const uint32_t index = order_[i];
        if (index == exclude) continue;
        const float* p = &points_[3 * size_t(i)];
        const float dx = p[0] - query[0], dy = p[1] - query[1], dz = p[2] - query[2];
        best.offer(dx * dx + dy * dy + dz * dz, index);
      }
      continue;
    }
    const uint32_t axis = node.axis;
    const float delta = query[axis] - node.split;
    // On the plane (delta == 0) both sides are equally near: take the left one, which holds the
    // lower indices among points on the plane, so that index ties resolve early.
    const uint32_t near_child = delta <= 0.f ? node.left : node.right;
    const uint32_t far_child = delta <= 0.f ? node.right : node.left;
    // Far child first on the stack so that the near child is visited first.
    assert(top + 2 <= kStackDepth * 2);
    Pending far_item = item;
    far_item.node = far_child;
    far_item.d2 = std::max(0.f, item.d2 - item.offset[axis] * item.offset[axis]) + delta * delta;
    far_item.offset[axis] = delta;
    stack[top++] = far_item;
    Pending near_item = item;
    near_item.node = near_child;
    stack[top++] = near_item;
  }
  for (uint32_t i = 0; i < best.size; ++i) {
    out_indices[i] = keyIndex(items[i]);
    if (out_dist2) out_dist2[i] = keyDistance2(items[i]);
  }
  return best.size;
}

uint32_t knnEach(const KdTree& tree, uint32_t k, const uint8_t* select, uint32_t threads,
                 const std::function<void(uint32_t, const uint32_t*, const float*)>& visit) {
  const size_t n = tree.size();
  const uint32_t row = n == 0 ? 0 : uint32_t(std::min<size_t>(k, n - 1));
  if (row == 0) return 0;
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = uint32_t(std::min<size_t>(threads, (n + 1023) / 1024));
  threads = std::max(1u, threads);
  // Each worker takes a contiguous slice of the tree's leaf order (spatially coherent queries).
  // Consecutive queries in leaf order are close: the previous query point's k neighbors and that
  // point itself, all within its k-th distance plus the step between the two, are k points
  // other than this one within that radius of it (the triangle inequality). So that radius
  // bounds the search from the start; it only prunes, the result is the same.
  auto work = [&](size_t begin, size_t end) {
    float query[3], previous[3] = {0.f, 0.f, 0.f};
    float previous_kth = INFINITY;  // distance, not squared
    std::vector<uint32_t> nbr(row);
    std::vector<float> d2(row);
    for (size_t pos = begin; pos < end; ++pos) {
      const uint32_t i = tree.originalIndex(pos);
      if (select && !select[i]) continue;
      tree.pointAt(query, pos);
      float within2 = INFINITY;
      if (previous_kth < INFINITY) {
        const double dx = double(query[0]) - previous[0], dy = double(query[1]) - previous[1],
                     dz = double(query[2]) - previous[2];
        // Rounded up generously: a radius a little too large only prunes a little less.
        const double radius = (double(previous_kth) + std::sqrt(dx * dx + dy * dy + dz * dz)) * (1.0 + 1e-5);
        within2 = float(radius * radius * (1.0 + 1e-5));
      }
      uint32_t found = tree.nearest(nbr.data(), d2.data(), query, row, i, within2);
      if (found < row) found = tree.nearest(nbr.data(), d2.data(), query, row, i);  // not expected: the bound holds
      assert(found == row);
      (void)found;
      visit(i, nbr.data(), d2.data());
      previous_kth = std::sqrt(d2[row - 1]);
      for (int c = 0; c < 3; ++c) previous[c] = query[c];
    }
  };
  if (threads == 1) {
    work(0, n);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (uint32_t t = 0; t < threads; ++t)
      pool.emplace_back(work, n * t / threads, n * (t + 1) / threads);
    for (std::thread& th : pool) th.join();
  }
  return row;
}

uint32_t knnAll(std::vector<uint32_t>& out_neighbors, std::vector<float>* out_dist2,
                const KdTree& tree, uint32_t k, uint32_t threads) {
  const size_t n = tree.size();
  const uint32_t row = n == 0 ? 0 : uint32_t(std::min<size_t>(k, n - 1));
  out_neighbors.assign(n * row, kNoPoint);
  if (out_dist2) out_dist2->assign(n * row, 0.f);
  // Rows are disjoint, so the workers write them without synchronization.
  return knnEach(tree, k, nullptr, threads, [&](uint32_t i, const uint32_t* nbr, const float* d2) {
    std::copy(nbr, nbr + row, &out_neighbors[size_t(i) * row]);
    if (out_dist2) std::copy(d2, d2 + row, &(*out_dist2)[size_t(i) * row]);
  });
}

}  // namespace fas
