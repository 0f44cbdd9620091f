// The budgeted cut (select.h, "Surfel budget"): refine the largest projected error first,
// ties by smaller node index, and stop before the first refinement that would exceed the
// budget. Result: exactly the nodes, threshold and flags of a max-heap over all pending
// nodes (the plain statement of the rule), without paying a heap operation per node.
//
// Pending nodes (visible, needing refinement) wait in buckets of their projected error proj,
// 64 per octave, from the largest root's proj downwards. A child never has a larger proj than
// its parent (nested bounds, monotone errors); where rounding says otherwise it joins its
// parent's bucket, where the heap would also take it next. So the heap's order is: bucket by
// bucket, and only inside a bucket by proj. Bucket b is taken in two steps:
//
//   1. A trial walk over b's closure (its nodes and their descendants that fall in b) sums
//      the growth of the cut, counting only refinements that add nodes. If the cut plus that
//      sum stays within the budget, no order of these refinements can exceed it, so the heap
//      would refine all of them: commit them, in any order (the trial's record of selected
//      children and of children for later buckets is replayed).
//   2. Otherwise the budget may stop inside b: b's nodes go into a heap and are refined in
//      the exact order, children of b into the heap and children of later buckets to their
//      buckets, until a refinement does not fit (then the cut is: selected nodes, the heap,
//      all later buckets) or the heap empties (then on to the next bucket).
//
// Only the bucket where the budget stops (1/64 octave of proj, a few percent of the cut) pays
// for heap operations.
//
// Fast start (the SIMD kernels only). The buckets hold nodes in no memory order, so on a large
// hierarchy most of the loop above waits for memory (21 ns per visited node on the 10M-leaf
// grid). But the loop's state when it reaches a bucket B is simple: every pending node of an
// earlier bucket has been refined, so the selected nodes are those that need no refinement
// below a refined parent, and the pending ones are those whose bucket is B or later. Two
// SIMD passes over the nodes in memory order (BucketPass; cut_avx512.cpp, cut_avx2.cpp) build
// that state directly:
//   1. Counting: refine every node whose bucket is below a cap, adding child_count - 1 to a
//      histogram per bucket. Once the histogram's prefix exceeds the budget the cap drops to
//      that bucket (firstOver): the heap refines every bucket before it (their refinements fit
//      even counted high, culled children included), so it cannot stop earlier. At the end the
//      histogram is complete below the cap, and the start bucket S is firstOver's answer.
//   2. Output: refine the nodes of buckets below S; select those that need no refinement; the
//      pending ones go to the top of out.nodes (the later ones stay there, S's go to the heap).
// Then exact(S) as above. If the heap runs empty without stopping (children culled made room),
// the later pending nodes are filed into their buckets and the bucket loop goes on from S + 1.
// A child whose rounded proj is above its parent's takes its parent's bucket in the loop; the
// passes never refine it before its parent, and its own bucket only adds to the counts (an
// earlier start at most), so the result is the heap's either way.
//
// Any bucket B at or before firstOver's is a valid start: the heap refines every bucket before
// it. The output pass checks that itself (BucketPass::verify: the visible roots plus the
// refinements' child_count - 1 stay within the budget), so with a hint (the bucket where the
// previous frame's budget stopped, kept in CutState) the counting pass is skipped: the output
// pass runs from the hint, then from the bucket after it, while the check holds and the exact
// step does not stop; otherwise the two passes run from scratch. The output pass also keeps
// each pending node's proj beside it (pendingKeys), so that the start bucket's nodes enter the
// heap without reading their records again, and exact() prefetches along the heap's order.

#include <algorithm>
#include <cstring>

#include "select_internal.h"

namespace fas {
namespace rt {
namespace detail {
namespace {

constexpr uint32_t kEnd = 0xffffffffu;  // no chunk

inline uint32_t floatBits(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof(u));
  return u;
}

struct HeapEntry {
  float key;
  uint32_t node;
};

// Max-heap order: larger projected error first, ties by smaller node index.
inline bool before(const HeapEntry& a, const HeapEntry& b) {
  return a.key > b.key || (a.key == b.key && a.node < b.node);
}

// A 4-ary heap: half the depth of a binary one, and a node's children share a cache line.
constexpr uint32_t kHeapArity = 4;

void heapPush(HeapEntry* heap, uint32_t& size, HeapEntry e) {
  uint32_t i = size++;
  while (i > 0) {
    const uint32_t parent = (i - 1) / kHeapArity;
    if (!before(e, heap[parent])) break;
    heap[i] = heap[parent];
    i = parent;
  }
  heap[i] = e;
}

void heapPop(HeapEntry* heap, uint32_t& size) {
  const HeapEntry last = heap[--size];
  uint32_t i = 0;
  for (;;) {
    const uint32_t first = kHeapArity * i + 1;
    if (first >= size) break;
    const uint32_t end = std::min(first + kHeapArity, size);
    uint32_t best = first;
    for (uint32_t c = first + 1; c < end; ++c)
      if (before(heap[c], heap[best])) best = c;
    if (!before(heap[best], last)) break;
    heap[i] = heap[best];
    i = best;
  }
  if (size) heap[i] = last;
}

// Pending nodes, one list per bucket: chunks of 15 node indices (a cache line each) linked
// newest first, so that filing and walking a bucket reads memory in runs, not node by node.
// Chunks come from a pool with a free list. Pending nodes are disjoint subtrees (each holds a
// leaf), so the chunks in use never exceed leaf_count / 15 plus one partly filled chunk per
// bucket; the bucket count is capped so that the pool always suffices.
constexpr uint32_t kChunkNodes = 15;
struct alignas(64) Chunk {
  uint32_t next;
  uint32_t nodes[kChunkNodes];
};

struct Budgeted {
  const HierarchyView& v;
  const Prepared& p;
  CutOutput& out;
  const uint32_t budget;
  uint32_t hint = kNoBucket;         // a start bucket to try first (the previous frame's stop)
  uint32_t stop_bucket = kNoBucket;  // where the budget stopped (the fast start only)
  Chunk* pool = nullptr;
  uint32_t pool_capacity = 0;
  uint32_t* work;            // trial walk: closure from the front, record from the back;
  uint32_t work_capacity;    // or the heap of step 2 (leaf_count entries)
  HeapEntry* heap;
  uint32_t heap_size = 0;
  uint32_t bucket_count;     // <= kBucketCount: what the pool allows (1: a heap alone)
  uint32_t head[kBucketCount];  // newest chunk of each bucket, or kEnd
  uint8_t fill[kBucketCount];   // nodes in that newest chunk
  uint32_t top_bits = 0;     // float bits of the largest root proj: bucket 0 starts there
  uint32_t pool_used = 0, free_chunk = kEnd;
  uint32_t count = 0;        // selected nodes in out.nodes
  uint32_t pending = 0;      // nodes in the buckets and in the heap
  uint32_t visited = 0;
  uint32_t group_sum[kBucketCount / kBucketGroup];  // fast start: see BucketPass
  // Read once: both passes use the same kernel even if another thread changes the limit.
  const SelectKernel kernel = selectKernel();

  // scratch: see cutWithBudget in select_internal.h.
  Budgeted(CutOutput& o, const HierarchyView& view, const Prepared& prepared, uint32_t b, void* scratch)
      : v(view), p(prepared), out(o), budget(b) {
    const uint32_t leaves = v.leaf_count;
    work = static_cast<uint32_t*>(scratch);
    work_capacity = 2 * leaves;
    heap = reinterpret_cast<HeapEntry*>(work);
    const uintptr_t after = reinterpret_cast<uintptr_t>(work + work_capacity);
    pool = reinterpret_cast<Chunk*>((after + 63) & ~uintptr_t(63));
    pool_capacity = uint32_t(size_t(8) * leaves / sizeof(Chunk));
    const uint32_t needed = (leaves + kChunkNodes - 1) / kChunkNodes;
    bucket_count = pool_capacity > needed + 1 ? std::min(kBucketCount, pool_capacity - needed) : 1;
    std::fill(head, head + bucket_count, kEnd);
    std::fill(fill, fill + bucket_count, uint8_t(0));
  }

  bool visible(uint32_t n) const { return !p.cull || frustumTest(p, v.bounds + 4 * size_t(n)) != 0; }

  // Bucket of a pending node whose parent is in bucket `floor` (0 for a root).
  uint32_t bucketOf(float key, uint32_t floor) const {
    return std::max(bucketIndex(floatBits(key), top_bits, bucket_count), floor);
  }

  void push(uint32_t node, uint32_t bucket) {
    if (head[bucket] == kEnd || fill[bucket] == kChunkNodes) {
      uint32_t c = free_chunk;
      if (c != kEnd) {
        free_chunk = pool[c].next;
      } else {
        c = pool_used++;  // < pool_capacity: see Chunk
      }
      pool[c].next = head[bucket];
      head[bucket] = c;
      fill[bucket] = 0;
    }
    pool[head[bucket]].nodes[fill[bucket]++] = node;
    ++pending;
  }

  // Calls f(node) for every node of bucket b.
  template <class F>
  void forEach(uint32_t b, F&& f) const {
    uint32_t n = fill[b];
    for (uint32_t c = head[b]; c != kEnd; c = pool[c].next, n = kChunkNodes)
      for (uint32_t i = 0; i < n; ++i) f(pool[c].nodes[i]);
  }

  // Returns bucket b's chunks to the pool; its nodes are no longer pending.
  void release(uint32_t b) {
    uint32_t n = fill[b];
    for (uint32_t c = head[b]; c != kEnd; n = kChunkNodes) {
      const uint32_t next = pool[c].next;
      pool[c].next = free_chunk;
      free_chunk = c;
      c = next;
      pending -= n;
    }
    head[b] = kEnd;
  }

  bool select(uint32_t n) {
    if (count == out.capacity) return false;
    out.nodes[count++] = n;
    return true;
  }

  // A node that needs refinement waits: in the heap when there is one bucket, else in its bucket.
  void wait(uint32_t n, float key, uint32_t bucket) {
    if (bucket_count == 1) {
      heapPush(heap, heap_size, HeapEntry{key, n});
      ++pending;
    } else {
      push(n, bucket);
    }
  }

  Status roots() {
    float top = 0.f;
    for (uint32_t r = 0; r < v.root_count; ++r)
      if (visible(r) && needsRefine(p, v, r)) top = std::max(top, projected(p, v, r));
    top_bits = floatBits(top);
    for (uint32_t r = 0; r < v.root_count; ++r) {
      ++visited;
      if (!visible(r)) continue;
      if (!needsRefine(p, v, r)) {
        if (!select(r)) return Status::BufferTooSmall;
      } else {
        const float key = projected(p, v, r);
        wait(r, key, bucketOf(key, 0));
      }
    }
    return Status::Ok;
  }

  // Step 1. Returns true when bucket b was committed; false when step 2 must decide it.
  bool trial(uint32_t b, Status& status) {
    uint32_t closure = 0, record = work_capacity;
    forEach(b, [&](uint32_t n) { work[closure++] = n; });
    // Where the room left is smaller than the bucket, refining it will most likely not fit
    // (a node usually has two or more visible children): skip the trial.
    if (uint64_t(count) + pending + closure > budget) return false;
    uint64_t growth = 0;
    const float* bounds = v.bounds;
    const float* error = v.error;
    const uint32_t* first_child = v.first_child;
    const uint32_t* child_count = v.child_count;
    for (uint32_t i = 0; i < closure; ++i) {
      // The closure is in no memory order: fetch ahead, its links first, then the children.
      if (i + 2 * kPrefetchDistance < closure) {
        prefetch(first_child + work[i + 2 * kPrefetchDistance]);
        prefetch(child_count + work[i + 2 * kPrefetchDistance]);
      }
      if (i + kPrefetchDistance < closure)
        prefetchRange(bounds, error, child_count, first_child, first_child[work[i + kPrefetchDistance]]);
      const uint32_t n = work[i];
      const uint32_t first = first_child[n], end = first + child_count[n];
      uint32_t shown = 0;
      for (uint32_t c = first; c < end; ++c) {
        ++visited;
        if (!visible(c)) continue;
        ++shown;
        if (closure == record) return false;  // out of room: let the heap decide
        if (!needsRefine(p, v, c)) {
          work[--record] = c | kFlag;
        } else if (bucketOf(projected(p, v, c), b) == b) {
          work[closure++] = c;
        } else {
          work[--record] = c;
        }
      }
      if (shown > 1) growth += shown - 1;
      if (uint64_t(count) + pending + growth > budget) return false;
    }
    // Commit: the closure is refined; its selected children and later-bucket children, in
    // the order they were met.
    release(b);
    for (uint32_t i = work_capacity; i-- > record;) {
      const uint32_t c = work[i];
      if (c & kFlag) {
        if (!select(c & kIndex)) {
          status = Status::BufferTooSmall;
          return true;
        }
      } else {
        push(c, bucketOf(projected(p, v, c), b));
      }
    }
    return true;
  }

  // The order the heap will pop bucket b's nodes in, roughly (by 2,048 slices of the
  // bucket's range of proj, so one counting pass), for exact() to fetch their links and
  // children ahead: the nodes lie anywhere in the hierarchy, and on one larger than the cache
  // each pop otherwise waits for two memory reads in a row. Only a schedule of prefetches:
  // the heap decides. Kept in the pending nodes' key area (pendingKeys), free by then.
  // On the 10M-leaf grid's 1M budget this took the exact step from 6.4 to 2.4 ms.
  static constexpr uint32_t kSliceBits = 11;
  static constexpr uint32_t kSlices = 1u << kSliceBits;
  static constexpr uint32_t kScheduleAhead = 32;  // pops; the slices' disorder is about as wide
  uint32_t* schedule = nullptr;
  uint32_t schedule_size = 0;
  void planPrefetch(uint32_t b) {
    schedule = reinterpret_cast<uint32_t*>(pendingKeys());
    // A small bucket is popped before the counting pass would pay for itself.
    schedule_size = heap_size >= kSlices / 4 ? heap_size : 0;
    if (!schedule_size) return;
    // Slice of a key: its distance below the bucket's upper end, in float bits.
    const int64_t upper = int64_t(top_bits) - (int64_t(b) << kBucketShift);
    auto slice = [&](float key) {
      const int64_t d = (upper - int64_t(floatBits(key))) >> (kBucketShift - kSliceBits);
      return uint32_t(std::clamp<int64_t>(d, 0, kSlices - 1));
    };
    uint32_t slice_begin[kSlices + 1] = {};  // 8 KB of stack
    for (uint32_t i = 0; i < heap_size; ++i) ++slice_begin[slice(heap[i].key) + 1];
    for (uint32_t j = 1; j <= kSlices; ++j) slice_begin[j] += slice_begin[j - 1];
    for (uint32_t i = 0; i < heap_size; ++i) schedule[slice_begin[slice(heap[i].key)]++] = heap[i].node;
  }

  // Step 2 on bucket b, whose nodes are in the heap. Returns true when the budget stopped
  // (the cut is then complete but for the later buckets), false when the heap ran empty.
  bool exact(uint32_t b, Status& status) {
    uint32_t popped = 0;
    while (heap_size) {
      // Links 2 * kScheduleAhead pops ahead, children kScheduleAhead ahead (as trial()).
      if (popped + 2 * kScheduleAhead < schedule_size) {
        prefetch(v.first_child + schedule[popped + 2 * kScheduleAhead]);
        prefetch(v.child_count + schedule[popped + 2 * kScheduleAhead]);
      }
      if (popped + kScheduleAhead < schedule_size)
        prefetchRange(v.bounds, v.error, v.child_count, v.first_child, v.first_child[schedule[popped + kScheduleAhead]]);
      const HeapEntry top = heap[0];
      const uint32_t first = v.first_child[top.node], end = first + v.child_count[top.node];
      uint32_t shown = 0;
      for (uint32_t c = first; c < end; ++c) shown += visible(c) ? 1u : 0u;
      // Refining replaces the node by its visible children.
      if (uint64_t(count) + pending - 1 + shown > budget) {
        out.budget_limited = true;
        out.threshold = std::max(p.threshold, top.key);
        for (uint32_t i = 0; i < heap_size; ++i)
          if (!select(heap[i].node)) status = Status::BufferTooSmall;
        return true;
      }
      heapPop(heap, heap_size);
      --pending;
      ++popped;
      for (uint32_t c = first; c < end; ++c) {
        ++visited;
        if (!visible(c)) continue;
        if (!needsRefine(p, v, c)) {
          if (!select(c)) {
            status = Status::BufferTooSmall;
            return true;
          }
          continue;
        }
        const float key = projected(p, v, c);
        const uint32_t cb = bucketOf(key, b);
        if (cb == b) {
          heapPush(heap, heap_size, HeapEntry{key, c});
          ++pending;
        } else {
          push(c, cb);
        }
      }
    }
    return false;
  }

  // Moves bucket b's nodes into the (empty) heap.
  void heapFromBucket(uint32_t b) {
    forEach(b, [&](uint32_t n) { heapPush(heap, heap_size, HeapEntry{projected(p, v, n), n}); });
    pending += heap_size;  // they stay pending, now in the heap
    release(b);
  }

  // ---- Fast start: the state at the first bucket where the budget can stop, in two passes
  // over the nodes in memory order (see the file comment).

  // The passes keep pending nodes at the top of out.nodes (a full-size output), below the
  // budget (one that binds is below the leaf count: pendingKeys), the bucket loop must be
  // able to take over (more than one bucket), and they are SIMD only: one node at a time they
  // cost more than the bucket loop on a hierarchy that fits in cache.
  bool fastStartApplies() const {
    return bucket_count > 1 && budget < v.leaf_count && out.capacity >= v.leaf_count &&
           kernel != SelectKernel::Scalar;
  }

  // The two passes of the fast start (BucketPass, select_internal.h) fill the scratch with
  // their level lists.
  void bucketPass(BucketPass& s, bool count_pass) {
    Range* list_a = reinterpret_cast<Range*>(work);
    Range* list_b = list_a + v.leaf_count + kListSlack;
    s.keys = pendingKeys();
    if (kernel == SelectKernel::Avx512) bucketPassAvx512(s, v, p, list_a, list_b, count_pass);
    else bucketPassAvx2(s, v, p, list_a, list_b, count_pass);
  }

  // Fast start: instead of taking buckets 0, 1, ... one by one in no memory order, find the
  // bucket where the budget can first stop (pass 1: counting), build the state the bucket
  // loop would have there (pass 2: the nodes it selected and the pending ones), and go on
  // from there with the exact heap (and, should that bucket not stop it, the bucket loop).
  Status runFromStartBucket() {
    // Visible roots and the largest proj among those to refine: bucket 0 starts there.
    float top_key = 0.f;
    BucketPass s;
    for (uint32_t r = 0; r < v.root_count; ++r) {
      if (!visible(r)) continue;
      ++s.visible_roots;
      if (needsRefine(p, v, r)) top_key = std::max(top_key, projected(p, v, r));
    }
    top_bits = floatBits(top_key);
    if (s.visible_roots > budget) {  // the visible roots alone: they are the cut
      out.budget_exceeded = true;
      visited += v.root_count;
      for (uint32_t r = 0; r < v.root_count; ++r)
        if (visible(r)) out.nodes[count++] = r;
      out.count = count;
      out.visited = visited;
      return Status::Ok;
    }
    s.top_bits = top_bits;
    s.bucket_count = bucket_count;
    s.budget = budget;
    s.nodes = out.nodes;
    // The previous frame's stop bucket, then the one after it: the output pass alone checks
    // that every bucket before it fits (verify), so the counting pass is skipped. Where the
    // budget does not stop in that bucket, or the check fails, the state is reset.
    for (uint32_t start = hint; start < bucket_count && start - hint < kHintTries; ++start) {
      BucketPass t = s;
      t.cap = start;
      t.top = budget;
      t.verify = true;
      bucketPass(t, false);
      visited += t.visited;
      if (t.aborted) break;  // the budget stops before `start`; nothing was filed yet
      Status status = Status::Ok;
      if (finishFrom(start, t, status, false)) return status;
      resetBuckets();  // it did not stop in `start`: try the next one, or start over
    }

    s.cap = bucket_count;
    // The histogram borrows the bucket heads: no bucket is in use before the passes end.
    std::fill(head, head + bucket_count, 0u);
    std::fill(group_sum, group_sum + kBucketCount / kBucketGroup, 0u);
    s.hist = head;
    s.group_sum = group_sum;
    bucketPass(s, true);
    const uint32_t start = std::min(firstOver(s, s.cap), bucket_count - 1);
    std::fill(head, head + bucket_count, kEnd);
    s.cap = start;
    s.top = budget;
    bucketPass(s, false);
    visited += s.visited;
    Status status = Status::Ok;
    finishFrom(start, s, status, true);
    return status;
  }

  // The output pass's proj of each pending node, beside its index at the top of out.nodes
  // (indices below the budget, which is below leaf_count here): past the passes' level lists
  // in the scratch (20 bytes per leaf in all, within selectScratchBound's 24), which nothing
  // else uses.
  float* pendingKeys() const {
    return reinterpret_cast<float*>(reinterpret_cast<Range*>(work) + 2 * (size_t(v.leaf_count) + kListSlack));
  }

  // The hinted start tries this many buckets from the hint.
  static constexpr uint32_t kHintTries = 2;

  // Empty buckets, heap and output, as before the passes.
  void resetBuckets() {
    std::fill(head, head + bucket_count, kEnd);
    std::fill(fill, fill + bucket_count, uint8_t(0));
    pool_used = 0;
    free_chunk = kEnd;
    heap_size = 0;
    pending = 0;
    count = 0;
  }

  // After the output pass `s` with cap `start`: the exact step on the start bucket and, with
  // `go_on` where it does not stop the budget, the bucket loop from the next bucket. Returns
  // whether the cut is complete (status set); false (only without go_on) when `start` did
  // not stop the budget and nothing was selected into out.
  bool finishFrom(uint32_t start, const BucketPass& s, Status& status, bool go_on) {
    count = s.count;
    // Pending nodes of the start bucket into the heap, with the proj the pass computed (the
    // nodes lie anywhere in the hierarchy); the later ones stay at the top.
    const float* const keys = pendingKeys();
    uint32_t later = budget;
    for (uint32_t i = budget; i-- > s.top;) {
      const uint32_t n = out.nodes[i];
      if (n & kFlag) heapPush(heap, heap_size, HeapEntry{keys[i], n & kIndex});
      else out.nodes[--later] = n;
    }
    pending = heap_size + (budget - later);
    planPrefetch(start);
    const bool stopped = exact(start, status);
    if (status != Status::Ok) return true;
    uint32_t b = start + 1;
    if (stopped) {
      stop_bucket = start;
    } else {
      if (!go_on) return false;
      // The heap ran empty (culled children made room): the later pending nodes join their
      // buckets, and the bucket loop goes on.
      for (uint32_t i = later; i < budget; ++i) {
        const uint32_t n = out.nodes[i];
        push(n, bucketOf(projected(p, v, n), start));
      }
      pending -= budget - later;  // push() counted them again
      later = budget;
      if (bucketLoop(b, status)) stop_bucket = b - 1;
      if (status != Status::Ok) return true;
    }
    // The cut: what the passes and the heap selected, then the pending nodes the budget left
    // (those above count in out.nodes, then the buckets').
    for (uint32_t i = later; i < budget; ++i) out.nodes[count++] = out.nodes[i];
    status = selectRest(b);
    return true;
  }

  // Buckets from b on, each committed by its trial or decided by the heap. Returns whether the
  // budget stopped the refinement (b is then past the bucket where it did).
  bool bucketLoop(uint32_t& b, Status& status) {
    bool stopped = false;
    for (; b < bucket_count && !stopped && status == Status::Ok; ++b) {
      if (head[b] == kEnd || trial(b, status)) continue;
      heapFromBucket(b);
      planPrefetch(b);
      stopped = exact(b, status);
    }
    return stopped;
  }

  // Whatever is still in a bucket from b on belongs to the cut.
  Status selectRest(uint32_t b) {
    for (; b < bucket_count; ++b) {
      bool fits = true;
      forEach(b, [&](uint32_t n) { fits = fits && select(n); });
      if (!fits) return Status::BufferTooSmall;
    }
    out.count = count;
    out.visited = visited;
    return Status::Ok;
  }

  Status run() {
    if (fastStartApplies()) return runFromStartBucket();
    Status status = roots();
    if (status != Status::Ok) return status;
    uint32_t b = 0;
    if (uint64_t(count) + pending > budget) {
      out.budget_exceeded = true;  // the visible roots alone: they are the cut
      for (uint32_t i = 0; i < heap_size; ++i)
        if (!select(heap[i].node)) return Status::BufferTooSmall;
    } else if (bucket_count == 1) {
      exact(0, status);
    } else {
      bucketLoop(b, status);
    }
    if (status != Status::Ok) return status;
    return selectRest(b);
  }
};

}  // namespace

Status cutWithBudget(CutOutput& out, const HierarchyView& v, const Prepared& p, uint32_t budget, void* scratch,
                     uint32_t* start_hint) {
  Budgeted cut(out, v, p, budget, scratch);
  if (start_hint) cut.hint = *start_hint;
  const Status s = cut.run();
  if (start_hint) *start_hint = cut.stop_bucket;
  return s;
}

}  // namespace detail
}  // namespace rt
}  // namespace fas
