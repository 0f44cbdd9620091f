#pragma once
// Shared by the selection's translation units (select.cpp and the SIMD kernel): the prepared
// view, level-list ranges and prefetch helpers. Internal: not installed.

#include <cstddef>
#include <cstdint>

#include "fas/runtime/select.h"

namespace fas {
namespace rt {
namespace detail {

constexpr uint32_t kFlag = 0x80000000u;   // in level lists: subtree fully inside the frustum;
constexpr uint32_t kIndex = 0x7fffffffu;  // in a CutState front: node culled

// ViewParams checked and turned into what the tests use.
struct Prepared {
  float eye[3];
  float scale;         // s
  float threshold;     // pixels
  float s_over_tau;    // s / threshold, +inf for threshold 0
  bool cull;
  float planes[24];    // normalized
};

// A run of sibling nodes [first, first + count); the top bit of count: all inside the frustum.
struct Range {
  uint32_t first;
  uint32_t count;
};

// Room past leaf_count ranges that each level list keeps, so that a SIMD kernel can store a
// full vector of ranges without a bounds check.
constexpr uint32_t kListSlack = 8;

// Level lists are sorted but sparse at depth: fetch a few entries ahead so the loads of
// error and bounds overlap instead of waiting one by one.
constexpr uint32_t kPrefetchDistance = 16;
inline void prefetchNode(const HierarchyView& v, uint32_t n) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(v.bounds + 4 * size_t(n));
  __builtin_prefetch(v.error + n);
#else
  (void)v, (void)n;
#endif
}
// A range of siblings is read in full: bounds (often two lines), error, child count and first
// child. Takes the arrays, not the view, so that a caller's loop can keep them in registers.
inline void prefetchRange(const float* bounds, const float* error, const uint32_t* child_count,
                          const uint32_t* first_child, uint32_t first) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(bounds + 4 * size_t(first));
  __builtin_prefetch(bounds + 4 * size_t(first) + 16);
  __builtin_prefetch(error + first);
  __builtin_prefetch(child_count + first);
  __builtin_prefetch(first_child + first);
#else
  (void)bounds, (void)error, (void)child_count, (void)first_child, (void)first;
#endif
}

constexpr uint32_t kNoLimit = 0xffffffffu;

// Whether a cut that has selected `count` nodes and has the level list `list` still to
// process is certain to end with more than `limit` nodes: each node of a range flagged inside
// the frustum (every range, without culling) will be represented by at least one selected
// node, its own or a descendant. Checked once per level, so a budget that binds is detected
// as soon as the pending nodes alone exceed it, long before the leaves of a fine threshold.
inline bool overLimit(uint32_t count, const Range* list, uint32_t list_count, bool cull, uint32_t limit) {
  if (limit == kNoLimit) return false;
  uint64_t lower = count;
  for (uint32_t i = 0; i < list_count; ++i)
    if (!cull || (list[i].count & kFlag)) lower += list[i].count & kIndex;
  return lower > limit;
}

// The from-roots threshold cut without a front (plain, or a budget's first attempt), with
// out.capacity >= leaf_count, evaluated eight nodes at a time with AVX2 (cut_avx2.cpp). Same node set, order and `visited` as the
// scalar loop: the same float operations in the same order (no contraction into FMA), so
// the decisions are bit-identical. Lists hold leaf_count + kListSlack ranges.
// Only call when avx2Available().
bool avx2Available();
// With limit < kNoLimit the cut stops as soon as it is certain to hold more than `limit`
// nodes (sets over_limit, returns Ok with an unusable output): see overLimit().
Status cutFromRootsAvx2(CutOutput& out, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                        uint32_t limit, bool& over_limit);
// writeMorph() of select.cpp (parents and/or morph factors) for the first out.count rounded
// down to a multiple of 8 entries, bit-identical; returns how many it wrote.
uint32_t writeMorphAvx2(CutOutput& out, const HierarchyView& v, const Prepared& p);

}  // namespace detail
}  // namespace rt
}  // namespace fas
