#pragma once
// Shared by the selection's translation units (select.cpp and the SIMD kernel): the prepared
// view, level-list ranges and prefetch helpers. Internal: not installed.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fas/runtime/select.h"

namespace fas {
namespace rt {
struct CutIndex;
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
  // The same planes by component, padded to 8 with copies of plane 0 (a min over the copies
  // is unchanged), for decisionMargin's four planes at a time.
  float plane_x[8], plane_y[8], plane_z[8], plane_w[8];
};

// The decision rules of select.h, shared by the cut loops and the budgeted cut.
// refine(n) <=> proj(n) > threshold <=> max(|c - eye| - r, kMinDistance) < q, q = e s / threshold.
// For q > kMinDistance that is |c - eye| < q + r, compared squared: no sqrt, no division.
inline bool needsRefine(const Prepared& p, const HierarchyView& v, uint32_t n) {
  // Error and bounds decide; child_count is read only for a node that would refine, so a
  // node that stops touches two arrays, not three.
  const float e = v.error[n];
  if (!(e > 0.f)) return false;
  const float q = e * p.s_over_tau;
  if (!(q > kMinDistance)) return false;
  const float* b = v.bounds + 4 * size_t(n);
  const float dx = b[0] - p.eye[0], dy = b[1] - p.eye[1], dz = b[2] - p.eye[2];
  const float k = q + b[3];
  return dx * dx + dy * dy + dz * dz < k * k && v.child_count[n] != 0;
}

// 0: outside a plane (culled), 1: intersects, 2: fully inside all planes.
inline int frustumTest(const Prepared& p, const float* b) {
  int result = 2;
  for (int i = 0; i < 6; ++i) {
    const float* q = p.planes + 4 * i;
    const float dist = q[0] * b[0] + q[1] * b[1] + q[2] * b[2] + q[3];
    if (dist < -b[3]) return 0;
    if (dist < b[3]) result = 1;
  }
  return result;
}

// proj(n) in pixels (used for morph factors and the budget's priorities).
inline float projected(const Prepared& p, const HierarchyView& v, uint32_t n) {
  const float* b = v.bounds + 4 * size_t(n);
  const float dx = b[0] - p.eye[0], dy = b[1] - p.eye[1], dz = b[2] - p.eye[2];
  const float d = std::max(std::sqrt(dx * dx + dy * dy + dz * dz) - b[3], kMinDistance);
  return v.error[n] * p.scale / d;
}

// writeMorph's factor (select.h gives the formula) of a node of projected error pn under a
// parent of pp, at threshold tau.
inline float morphFactor(float pp, float pn, float tau) {
  float t = 1.f;
  if (pp > pn) {
    t = (pp - tau) / (pp - pn);
    if (!(t >= 0.f)) t = 0.f;  // also catches NaN from inf - inf
    if (t > 1.f) t = 1.f;
  }
  return t;
}

// For the indexed cut (cut_index.cpp): prepare() (the parameters checked and turned into a
// Prepared), the output reset and the output and scratch checks every selectCut starts with,
// and the scratch aligned to 8 bytes.
Status prepareSelection(Prepared& p, CutOutput& out, const HierarchyView& v, const ViewParams& params, void* scratch,
                        size_t scratch_bytes, void*& aligned);

// A run of sibling nodes [first, first + count); the top bit of count: all inside the frustum.
struct Range {
  uint32_t first;
  uint32_t count;
};

// Room past leaf_count ranges that each level list keeps, so that a SIMD kernel can store a
// full vector of ranges without a bounds check (16: the AVX-512 kernel's).
constexpr uint32_t kListSlack = 16;

// Level lists are sorted but sparse at depth: fetch a few entries ahead so the loads of
// error and bounds overlap instead of waiting one by one.
constexpr uint32_t kPrefetchDistance = 16;
// The prefetch helpers are always inlined: GCC 12 takes a function whose only effects are
// prefetches for one without side effects and deletes the calls to it that it did not
// inline (prefetchFrontNode and prefetchDueEntries were gone from the built library).
// Lambdas that only prefetch take FAS_RT_PREFETCH_LAMBDA after their parameters.
#if defined(__GNUC__) || defined(__clang__)
#define FAS_RT_PREFETCH inline __attribute__((always_inline))
#define FAS_RT_PREFETCH_LAMBDA __attribute__((always_inline))
#else
#define FAS_RT_PREFETCH inline
#define FAS_RT_PREFETCH_LAMBDA
#endif
FAS_RT_PREFETCH void prefetch(const void* address) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(address);
#else
  (void)address;
#endif
}
FAS_RT_PREFETCH void prefetchNode(const HierarchyView& v, uint32_t n) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(v.bounds + 4 * size_t(n));
  __builtin_prefetch(v.error + n);
#else
  (void)v, (void)n;
#endif
}
// The node's parent link and child count, which its decision margin reads beside its record.
FAS_RT_PREFETCH void prefetchLinks(const HierarchyView& v, uint32_t n) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(v.parent + n);
  __builtin_prefetch(v.child_count + n);
#else
  (void)v, (void)n;
#endif
}
// A range of siblings is read in full: bounds (often two lines), error, child count and first
// child. Takes the arrays, not the view, so that a caller's loop can keep them in registers.
FAS_RT_PREFETCH void prefetchRange(const float* bounds, const float* error, const uint32_t* child_count,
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

// The SIMD kernels' walk over a level list: takes the run starting at list[i] (consecutive
// ranges with the same inside flag; children of consecutive refined nodes are adjacent in
// breadth-first order, so narrow sibling groups, a binary tree's pairs, fill the lanes),
// leaves i on its last range and returns [first, end) and the flag. One prefetch per run:
// inside a run the reads are sequential.
struct Run {
  uint32_t first, end;
  bool inside;  // all of it inside the frustum
};
inline Run takeRun(const Range* list, uint32_t count, uint32_t& i, const float* bounds, const float* error,
                   const uint32_t* child_count, const uint32_t* first_child) {
  if (i + kPrefetchDistance < count) prefetchRange(bounds, error, child_count, first_child, list[i + kPrefetchDistance].first);
  const uint32_t first = list[i].first, flag_bits = list[i].count & kFlag;
  uint32_t end = first + (list[i].count & kIndex);
  while (i + 1 < count && list[i + 1].first == end && (list[i + 1].count & kFlag) == flag_bits) {
    ++i;
    end += list[i].count & kIndex;
  }
  return Run{first, end, flag_bits != 0};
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

// Parents and morph factors written by a SIMD cut kernel beside the selected nodes, instead of
// writeMorph()'s separate pass, which reads each selected node's and parent's record again in
// no memory order. Each refined node's proj is kept beside its child range (proj_a[i] for
// list_a[i], proj_b likewise; leaf_count + kListSlack floats each), and a lane finds its
// parent's entry by counting the changes of parent index along the run. Bit-identical to
// writeMorph(): proj is projected()'s operations on the kernel's own d2.
struct MorphLists {
  float* proj_a = nullptr;
  float* proj_b = nullptr;
};
// A kernel's place in the current level list while it writes morph output: the lanes of a
// chunk take the entries from `range` on, one more at each change of parent.
struct MorphChunk {
  const float* proj_cur;
  uint32_t range;        // level-list entry of the chunk's first lane
  uint32_t last_parent;  // parent of the lane before it (the run's first parent at a run's start)
};

// The coherent update's front from a cut (room for leaf_count entries each): the selected
// nodes and the culled ones (kFlag set) in the cut's order, as the scalar loop's kFront
// writes them, their number in *count; with `slack`, each entry's slack as fillSlacks gives
// it (the smaller of its own and its parent's decision margin), using `lists` (a
// MorphLists' room, then not available for morph output) for the parents' margins.
struct FrontRequest {
  uint32_t* entries = nullptr;
  uint32_t* count = nullptr;
  float* slack = nullptr;
  const MorphLists* lists = nullptr;
};

// The from-roots threshold cut (plain, or a budget's first attempt; with a front and no
// limit, the front too), with out.capacity >= leaf_count, evaluated eight nodes at a time
// with AVX2 (cut_avx2.cpp). Same node set, order and `visited` as the scalar loop: the same
// float operations in the same order (no contraction into FMA), so the decisions are
// bit-identical. Lists hold leaf_count + kListSlack ranges.
// Only call when avx2Available().
bool avx2Available();
// With limit < kNoLimit the cut stops as soon as it is certain to hold more than `limit`
// nodes (sets over_limit, returns Ok with an unusable output): see overLimit().
// With `morph` (only when out.parents or out.morph is set), those not null are written too
// (MorphLists).
Status cutFromRootsAvx2(CutOutput& out, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                        uint32_t limit, bool& over_limit, const MorphLists* morph,
                        const FrontRequest* front = nullptr);
// The budgeted cut of select.h (budget.cpp): `scratch` holds at least 20 * leaf_count + 256
// bytes, 8-byte aligned. Returns Ok or BufferTooSmall (out.capacity).
// `start_hint` (may be null; CutState::budget_bucket): in, a bucket to start the fast start
// from, skipping its counting pass (the previous frame's stop: any value gives the same
// cut); out, the bucket where this budget stopped, kNoBucket when it did not stop or the
// fast start did not apply.
constexpr uint32_t kNoBucket = 0xffffffffu;
Status cutWithBudget(CutOutput& out, const HierarchyView& v, const Prepared& p, uint32_t budget, void* scratch,
                     uint32_t* start_hint);

// The same cut sixteen nodes at a time with AVX-512 (cut_avx512.cpp), bit-identical too.
// Only call when avx512Available(). With a front (no limit) it writes that too; with slacks,
// no morph output.
bool avx512Available();
// The indexed cut (cut_index.cpp), with the parents and morph factors the output asks for; an
// output of at least leaf_count entries and selectScratchBound's scratch, aligned to 8 bytes.
// Only call when avx512Available().
void cutIndexedAvx512(CutOutput& out, const HierarchyView& v, const CutIndex& ix, const Prepared& p, void* scratch,
                      uint32_t& count, uint32_t& visited);
// The same without parents or morph factors, eight nodes at a time (cut_index_avx2.cpp). Only
// call when avx2Available().
void cutIndexedAvx2(CutOutput& out, const HierarchyView& v, const CutIndex& ix, const Prepared& p, void* scratch,
                    uint32_t& count, uint32_t& visited);
Status cutFromRootsAvx512(CutOutput& out, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                          uint32_t limit, bool& over_limit, const MorphLists* morph,
                          const FrontRequest* front = nullptr);

// The budgeted cut's fast start (budget.cpp): one level-synchronous pass from the roots in
// memory order, sixteen nodes at a time with AVX-512 (cut_avx512.cpp) or eight with AVX2
// (cut_avx2.cpp), that refines a node when it is visible, needs refinement and its bucket of
// proj is below `cap`.
//  - count_pass: adds child_count - 1 of each refined node to hist and group_sum and, after
//    each chunk of nodes, lowers cap once the growth could exceed the budget (firstOver);
//  - else: selects the nodes that need no refinement (nodes[count++]) and puts the ones left
//    pending at the top of the output (nodes[--top], in the order met), with kFlag when
//    their bucket is cap itself, and each one's proj at the same index of `keys`. With
//    `verify` it also sums child_count - 1 over the refined nodes and stops (sets `aborted`)
//    after the chunk where the visible roots plus that sum exceed the budget: then the heap
//    would not refine every bucket below cap, and cap is no start bucket (firstOver(cap) <
//    cap). Until then count + (budget - top) stays within the budget, so the two ends never
//    meet.
constexpr uint32_t kBucketShift = 17;    // of the float bits: 2^(23 - 17) = 64 buckets per octave
constexpr uint32_t kBucketCount = 2048;  // 32 octaves; smaller proj share the last bucket
constexpr uint32_t kBucketGroup = 64;    // buckets per group_sum entry (an octave)
struct BucketPass {
  uint32_t top_bits = 0;      // float bits of the largest root proj to refine: bucket 0 starts there
  uint32_t bucket_count = 0;  // <= kBucketCount
  uint32_t budget = 0;
  uint32_t visible_roots = 0;
  uint32_t cap = 0;
  uint32_t* hist = nullptr;       // count pass: growth per bucket
  uint32_t* group_sum = nullptr;  // count pass: hist per group of kBucketGroup buckets
  uint32_t* nodes = nullptr;      // output pass
  uint32_t count = 0, top = 0;    // output pass
  float* keys = nullptr;          // output pass: proj of the pending nodes, keys[i] for nodes[i]
  bool verify = false;            // output pass: check that cap is a start bucket
  bool aborted = false;           // output pass with verify: it is not (the output is unusable)
  uint32_t visited = 0;
};

// Bucket of a proj (its float bits) below the largest root's: 64 per octave downwards
// (positive floats order like their bits).
inline uint32_t bucketIndex(uint32_t bits, uint32_t top_bits, uint32_t bucket_count) {
  const uint32_t b = bits >= top_bits ? 0u : (top_bits - bits) >> kBucketShift;
  return std::min(b, bucket_count - 1);
}

// The first bucket b < cap after which the cut, with every node of buckets 0..b refined and
// each refinement counted as child_count - 1 (at least its true growth), exceeds the budget;
// cap when there is none. The heap refines every bucket before b, so it cannot stop before b.
inline uint32_t firstOver(const BucketPass& s, uint32_t cap) {
  uint64_t cut = s.visible_roots;
  uint32_t b = 0;
  for (uint32_t g = 0; (g + 1) * kBucketGroup <= cap && cut + s.group_sum[g] <= s.budget; ++g, b += kBucketGroup)
    cut += s.group_sum[g];
  for (; b < cap; ++b) {
    cut += s.hist[b];
    if (cut > s.budget) return b;
  }
  return cap;
}

#if defined(__GNUC__) || defined(__clang__)  // as the SIMD kernels that call it
// The count pass's bookkeeping for a chunk: each refined node's growth (child_count - 1) to
// its bucket, its bucket's group and the running total. bucket_of and growth_of by lane,
// refined a mask of lanes.
inline void addGrowth(BucketPass& s, uint32_t refined, const uint32_t* bucket_of, const uint32_t* growth_of,
                      uint64_t& grown) {
  for (uint32_t m = refined; m; m &= m - 1) {
    const int j = __builtin_ctz(m);
    s.hist[bucket_of[j]] += growth_of[j];
    s.group_sum[bucket_of[j] / kBucketGroup] += growth_of[j];
    grown += growth_of[j];
  }
}
#endif

// The count pass's check after each chunk: lower the cap once the refinements so far could
// exceed the budget, then again after every 1/32 of the budget of further growth.
inline void lowerCap(const BucketPass& s, uint32_t& cap, uint64_t grown, uint64_t& check_at) {
  if (grown <= check_at) return;
  cap = firstOver(s, cap);
  check_at = grown + s.budget / 32;
}

// The output pass's check with verify, after each chunk that refined nodes: true (with
// `aborted` set and the pass's visits counted) once the visible roots plus the growth so far
// exceed the budget, so cap is no start bucket and the pass stops.
inline bool verifyFails(BucketPass& s, uint64_t grown, uint32_t visited) {
  if (grown <= s.budget) return false;
  s.aborted = true;
  s.visited += visited;
  return true;
}

void bucketPassAvx512(BucketPass& s, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                      bool count_pass);
void bucketPassAvx2(BucketPass& s, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                    bool count_pass);

// A front entry that is re-evaluated reads its record, child count and parent index.
FAS_RT_PREFETCH void prefetchFrontNode(const HierarchyView& v, uint32_t n) {
  prefetchNode(v, n);
  prefetch(v.child_count + n);
  prefetch(v.parent + n);
}

// The coherent update's fast path (selectCutCoherent): entries of the previous front are
// copied as long as each has slack left (slack - motion > 0, the new slack) and a node index
// below node_count; the selected ones (kFlag clear) also go to the output. A SIMD kernel
// copies whole vectors of such entries and stops at the first vector with one that is not
// (it copies that vector's entries before it) or when fewer than a vector are left; the
// scalar loop goes on from there. After each whole vector it also prefetches the due entries
// kDueAhead entries ahead, the ones the slow path will read the hierarchy for.
struct KeptCopy {
  const HierarchyView* view;
  const uint32_t* in_front;
  const float* in_slack;
  uint32_t in_count;
  float motion;
  uint32_t* front_out;  // from `fronts` on
  float* slack_out;
  uint32_t* nodes_out;  // from `selected` on
};
constexpr uint32_t kDueAhead = 64;
#if defined(__GNUC__) || defined(__clang__)  // as the SIMD kernels that call it
// prefetchFrontNode for the entries first + j of the set bits j of `due`.
FAS_RT_PREFETCH void prefetchDueEntries(const KeptCopy& c, uint32_t first, uint32_t due) {
  for (; due; due &= due - 1) {
    const uint32_t n = c.in_front[first + uint32_t(__builtin_ctz(due))] & kIndex;
    if (n < c.view->node_count) prefetchFrontNode(*c.view, n);
  }
}
#endif
// Copies from entry i, at most end - i entries (which the front and the output have room
// for from fronts and selected on); returns the first entry not copied.
uint32_t copyKeptAvx512(const KeptCopy& c, uint32_t i, uint32_t end, uint32_t& fronts, uint32_t& selected);
uint32_t copyKeptAvx2(const KeptCopy& c, uint32_t i, uint32_t end, uint32_t& fronts, uint32_t& selected);

// writeMorph() of select.cpp (parents and/or morph factors) for the first out.count rounded
// down to a multiple of 8 entries, bit-identical; returns how many it wrote.
// Both fetch the records, errors and parent indices of the `lanes` (8 or 16) entries
// at[kMorphAhead..], and the records and errors of the parents of those at[kMorphAhead / 2..]
// (their indices have arrived). A chunk of consecutive nodes takes its record lines; any
// other, in a hierarchy of kMorphPerLaneNodes nodes or more, a line per lane (`per_lane`).
// Timed on the AVX-512 pass: on the 10M grid (20M nodes, 720 MB of arrays) the 1M cut's
// entries are spread out, and lane by lane its coherent frame took 8.1-8.8 ms against
// 10.5-11.5; on Igea (2.1M nodes) it gained nothing at 1M and cost 15-27% on the 100k and
// 300k cuts, whose records the cache mostly holds from frame to frame.
constexpr uint32_t kMorphAhead = 128;
constexpr uint32_t kMorphPerLaneNodes = 1u << 23;
FAS_RT_PREFETCH void prefetchMorphEntries(const HierarchyView& v, const uint32_t* at, uint32_t lanes, bool per_lane) {
  const uint32_t* const ahead = at + kMorphAhead;
  const uint32_t a = ahead[0], last = lanes - 1;
  if (!per_lane || ahead[last] - a == last) {
    for (uint32_t line = 0; line < lanes / 4; ++line) prefetch(v.bounds + 4 * size_t(a) + 16 * line);
    prefetch(v.error + a);
    prefetch(v.parent + a);
  } else {
    for (uint32_t l = 0; l < lanes; ++l) {
      const uint32_t n = ahead[l];
      prefetch(v.bounds + 4 * size_t(n));
      prefetch(v.error + n);
      prefetch(v.parent + n);
    }
  }
  // A root (no parent) fetches node 0's lines instead.
  const uint32_t* const half = at + kMorphAhead / 2;
  auto parentOf = [&](uint32_t l) {
    const uint32_t q = v.parent[half[l]];
    return q == kNoNode ? 0u : q;
  };
  const uint32_t first_parent = parentOf(0);
  prefetch(v.bounds + 4 * size_t(first_parent));
  prefetch(v.error + first_parent);
  if (per_lane && parentOf(last) - first_parent > 3)
    for (uint32_t l = 1; l < lanes; ++l) {
      const uint32_t q = parentOf(l);
      prefetch(v.bounds + 4 * size_t(q));
      prefetch(v.error + q);
    }
}
uint32_t writeMorphAvx2(CutOutput& out, const HierarchyView& v, const Prepared& p);
// The same sixteen entries at a time (a multiple of 16).
uint32_t writeMorphAvx512(CutOutput& out, const HierarchyView& v, const Prepared& p);

}  // namespace detail
}  // namespace rt
}  // namespace fas
