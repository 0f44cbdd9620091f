// The inner-node index of cut_index.h and the from-roots cut through it.
//
// The cut is selectCut's level-by-level walk (select.cpp) over inner nodes only: a level list
// holds ranges of inner nodes (in index order), and a refined node appends its inner children
// as one range and writes its leaf children straight into the output. The decisions are
// needsRefine's and frustumTest's operations on the same floats, so the cut is selectCut's,
// node for node.

#include <algorithm>
#include <cmath>
#include <cstring>

#include "fas/runtime/cut_index.h"
#include "select_internal.h"

namespace fas {
namespace rt {
namespace {

using detail::kFlag;
using detail::kIndex;
using detail::kListSlack;
using detail::morphFactor;
using detail::Prepared;
using detail::Range;

// Each array holds inner_count entries and room for one whole 16-lane vector past them, and
// starts on a 64-byte line: a SIMD kernel may read a vector from any inner node.
constexpr size_t kArrays = 11;
size_t arrayStride(uint32_t inner) { return (size_t(inner) + 16 + 15) & ~size_t(15); }
uint32_t innerCount(const HierarchyView& v) { return v.node_count > v.leaf_count ? v.node_count - v.leaf_count : 0; }

// projected() (select_internal.h) on an inner node's copied record: the same operations.
inline float projectedInner(const Prepared& p, const CutIndex& ix, uint32_t i) {
  const float dx = ix.x[i] - p.eye[0], dy = ix.y[i] - p.eye[1], dz = ix.z[i] - p.eye[2];
  const float d = std::max(std::sqrt(dx * dx + dy * dy + dz * dz) - ix.radius[i], kMinDistance);
  return ix.error[i] * p.scale / d;
}

struct IndexedWalk {
  CutOutput& out;
  const HierarchyView& v;
  const CutIndex& ix;
  const Prepared& p;
  uint32_t count = 0;
  uint32_t visited = 0;
};

// Leaves [first, first + n) under `parent` (kNoNode: roots) of projected error pp; `inside`:
// the parent's sphere is inside the frustum, so they need no test.
template <bool kCull, bool kExtras>
void emitLeaves(IndexedWalk& w, uint32_t first, uint32_t n, uint32_t inside, uint32_t parent, float pp) {
  w.visited += n;
  uint32_t count = w.count;
  uint32_t* const nodes = w.out.nodes;
  for (uint32_t l = first; l < first + n; ++l) {
    if (kCull && !inside && detail::frustumTest(w.p, w.v.bounds + 4 * size_t(l)) == 0) continue;
    nodes[count] = l;
    if (kExtras) {
      if (w.out.parents) w.out.parents[count] = parent;
      if (w.out.morph) {
        const float pn = w.ix.leaf_errors_zero ? 0.f : detail::projected(w.p, w.v, l);
        w.out.morph[count] = parent == kNoNode ? 1.f : morphFactor(pp, pn, w.out.threshold);
      }
    }
    ++count;
  }
  w.count = count;
}

// The scalar walk; with kExtras, parents and morph factors beside the nodes (the lists carry
// each range's parent proj, as the SIMD kernels' MorphLists do).
template <bool kCull, bool kExtras>
void cutIndexedScalar(IndexedWalk& w, Range* cur, Range* next, float* cur_proj, float* next_proj) {
  const CutIndex& ix = w.ix;
  const Prepared& p = w.p;
  emitLeaves<kCull, kExtras>(w, ix.inner_roots, ix.root_count - ix.inner_roots, 0, kNoNode, 0.f);
  uint32_t cur_count = 0;
  if (ix.inner_roots) cur[cur_count++] = Range{0, ix.inner_roots}, cur_proj[0] = 0.f;
  const float ex = p.eye[0], ey = p.eye[1], ez = p.eye[2], s_over_tau = p.s_over_tau;
  while (cur_count) {
    uint32_t next_count = 0;
    for (uint32_t r = 0; r < cur_count; ++r) {
      const uint32_t first = cur[r].first, end = first + (cur[r].count & kIndex);
      const uint32_t inside_range = cur[r].count & kFlag;
      w.visited += end - first;
      for (uint32_t i = first; i < end; ++i) {
        uint32_t inside = inside_range;
        if (kCull && !inside) {
          const float b[4] = {ix.x[i], ix.y[i], ix.z[i], ix.radius[i]};
          const int f = detail::frustumTest(p, b);
          if (f == 0) continue;
          if (f == 2) inside = kFlag;
        }
        // needsRefine(); an inner node has children.
        const float e = ix.error[i];
        const float q = e * s_over_tau;
        const float dx = ix.x[i] - ex, dy = ix.y[i] - ey, dz = ix.z[i] - ez;
        const float k = q + ix.radius[i];
        const bool refine = (e > 0.f) & (q > kMinDistance) & (dx * dx + dy * dy + dz * dz < k * k);
        const uint32_t n = ix.node[i];
        if (!refine) {
          w.out.nodes[w.count] = n;
          if (kExtras) {
            const uint32_t parent = ix.parent[i];
            if (w.out.parents) w.out.parents[w.count] = parent;
            if (w.out.morph)
              w.out.morph[w.count] =
                  parent == kNoNode ? 1.f : morphFactor(cur_proj[r], projectedInner(p, ix, i), w.out.threshold);
          }
          ++w.count;
          continue;
        }
        const float pn = kExtras && w.out.morph ? projectedInner(p, ix, i) : 0.f;
        if (ix.inner_children[i]) {
          next[next_count] = Range{ix.first_inner[i], ix.inner_children[i] | inside};
          if (kExtras) next_proj[next_count] = pn;
          ++next_count;
        }
        emitLeaves<kCull, kExtras>(w, ix.first_leaf[i], ix.leaf_children[i], inside, n, pn);
      }
    }
    std::swap(cur, next);
    std::swap(cur_proj, next_proj);
    cur_count = next_count;
  }
}

}  // namespace

size_t cutIndexBytes(const HierarchyView& view) { return kArrays * arrayStride(innerCount(view)) * 4 + 64; }

Status buildCutIndex(CutIndex& index, void* memory, size_t bytes, const HierarchyView& v) {
  index = CutIndex{};
  if (!memory || bytes < cutIndexBytes(v)) return Status::BufferTooSmall;
  if (v.leaf_count > v.node_count || v.root_count > v.node_count || (v.node_count && !v.child_count))
    return Status::BadCounts;
  const uint32_t inner = innerCount(v);
  const size_t stride = arrayStride(inner);
  const uintptr_t at = (reinterpret_cast<uintptr_t>(memory) + 63) & ~uintptr_t(63);
  float* const f = reinterpret_cast<float*>(at);
  uint32_t* const u = reinterpret_cast<uint32_t*>(f + 5 * stride);
  std::memset(f, 0, kArrays * stride * 4);  // the padding too: vector reads past the end see zeros
  float *x = f, *y = f + stride, *z = f + 2 * stride, *radius = f + 3 * stride, *error = f + 4 * stride;
  uint32_t *node = u, *first_inner = u + stride, *inner_children = u + 2 * stride, *first_leaf = u + 3 * stride,
           *leaf_children = u + 4 * stride, *parent = u + 5 * stride;

  uint32_t inner_roots = 0;
  while (inner_roots < v.root_count && v.child_count[inner_roots]) ++inner_roots;
  for (uint32_t r = inner_roots; r < v.root_count; ++r)
    if (v.child_count[r]) return Status::BadTopology;  // a leaf root before an inner one
  uint32_t i = 0;                        // inner nodes so far
  uint32_t rank_at = 0, rank = 0;        // rank: inner nodes in [0, rank_at)
  uint32_t leaf_errors_zero = 1;
  for (uint32_t n = 0; n < v.node_count; ++n) {
    const uint32_t c = v.child_count[n];
    if (!c) {
      if (v.error[n] != 0.f) leaf_errors_zero = 0;
      continue;
    }
    const uint32_t first = v.first_child[n];
    if (i >= inner || first < rank_at) return Status::BadTopology;  // breadth-first: first_child increases
    uint32_t k = 0;
    while (k < c && v.child_count[first + k]) ++k;
    for (uint32_t j = k; j < c; ++j)
      if (v.child_count[first + j]) return Status::BadTopology;  // a leaf before an inner sibling
    while (rank_at < first) rank += v.child_count[rank_at++] != 0;
    const float* b = v.bounds + 4 * size_t(n);
    x[i] = b[0], y[i] = b[1], z[i] = b[2], radius[i] = b[3], error[i] = v.error[n];
    node[i] = n, parent[i] = v.parent[n];
    first_inner[i] = rank, inner_children[i] = k, first_leaf[i] = first + k, leaf_children[i] = c - k;
    ++i;
  }
  if (i != inner) return Status::BadCounts;
  index.node_count = v.node_count;
  index.leaf_count = v.leaf_count;
  index.inner_count = inner;
  index.inner_roots = inner_roots;
  index.root_count = v.root_count;
  index.leaf_errors_zero = leaf_errors_zero;
  index.x = x, index.y = y, index.z = z, index.radius = radius, index.error = error;
  index.node = node, index.parent = parent, index.first_inner = first_inner, index.inner_children = inner_children;
  index.first_leaf = first_leaf, index.leaf_children = leaf_children;
  return Status::Ok;
}

Status selectCutIndexed(CutOutput& out, const HierarchyView& view, const CutIndex& index, const ViewParams& params,
                        void* scratch, size_t scratch_bytes) {
  if (index.node_count != view.node_count || index.leaf_count != view.leaf_count ||
      index.root_count != view.root_count ||
      (index.inner_count && (!index.x || !index.y || !index.z || !index.radius || !index.error || !index.node ||
                             !index.parent || !index.first_inner || !index.inner_children || !index.first_leaf ||
                             !index.leaf_children)))
    return Status::BadParams;
  // A budget and a short output are selectCut's cases; so are parents and morph factors on a
  // CPU with AVX2 but not AVX-512, where selectCut's AVX2 kernel writes them beside the nodes
  // and the scalar indexed loop was 1.5-3x slower than it (Igea and the 10M torus, 10k-300k).
  if (params.surfel_budget || out.capacity < selectCutBound(view) ||
      ((out.parents || out.morph) && selectKernel() == SelectKernel::Avx2))
    return selectCut(out, view, params, scratch, scratch_bytes);
  Prepared p;
  void* aligned = nullptr;
  const Status s = detail::prepareSelection(p, out, view, params, scratch, scratch_bytes, aligned);
  if (s != Status::Ok) return s;
  // Scratch as selectCut lays it out: two level lists, a float beside each range. A level holds
  // at most leaf_count ranges (each range's nodes have disjoint leaves below them).
  Range* const list_a = static_cast<Range*>(aligned);
  Range* const list_b = list_a + view.leaf_count + kListSlack;
  float* const proj_a = reinterpret_cast<float*>(list_b + view.leaf_count + kListSlack);
  float* const proj_b = proj_a + view.leaf_count + kListSlack;
  IndexedWalk w{out, view, index, p};
  const SelectKernel kernel = selectKernel();
  if (kernel == SelectKernel::Avx512) {
    detail::cutIndexedAvx512(out, view, index, p, aligned, w.count, w.visited);
  } else if (kernel == SelectKernel::Avx2) {
    detail::cutIndexedAvx2(out, view, index, p, aligned, w.count, w.visited);
  } else if (out.parents || out.morph) {
    p.cull ? cutIndexedScalar<true, true>(w, list_a, list_b, proj_a, proj_b)
           : cutIndexedScalar<false, true>(w, list_a, list_b, proj_a, proj_b);
  } else {
    p.cull ? cutIndexedScalar<true, false>(w, list_a, list_b, proj_a, proj_b)
           : cutIndexedScalar<false, false>(w, list_a, list_b, proj_a, proj_b);
  }
  out.count = w.count;
  out.visited = w.visited;
  return Status::Ok;
}

}  // namespace rt
}  // namespace fas
