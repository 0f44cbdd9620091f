// The indexed cut (cut_index.cpp) sixteen inner nodes at a time with AVX-512 (F, VL, BW, DQ).
// The index keeps each field in an array of its own, so a chunk is five plain vector loads
// (no transpose); the links are loaded only for a chunk that selects or refines. The tests are
// the scalar loop's operations in its order (the runtime is built with -ffp-contract=off), so
// the decisions and `visited` are bit-identical. A level's selected inner nodes are written
// before its leaves, so the order differs from the scalar loop's (not the set).
// Two kernels: nodes only (cutIndexed512, consecutive ranges merged into runs), and with
// parents or morph factors (cutIndexedExtras512, one range at a time).

#include <utility>

#include "fas/runtime/cut_index.h"
#include "select_internal.h"


#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
#define FAS_RT_AVX512 1
#include <immintrin.h>
#endif

namespace fas {
namespace rt {
namespace detail {

#ifndef FAS_RT_AVX512

// Never called: avx512Available() is false.
void cutIndexedAvx512(CutOutput&, const HierarchyView&, const CutIndex&, const Prepared&, void*, uint32_t&, uint32_t&) {}

#else

#define FAS_RT_TARGET __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq,popcnt")))
#define FAS_RT_INLINE FAS_RT_TARGET inline __attribute__((always_inline))

// GCC 12 reports the "undefined" pass-through operand inside its own unmasked intrinsics as
// maybe uninitialized (a false positive of the headers).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace {

struct Walk512 {
  const HierarchyView& v;
  const Prepared& p;
  uint32_t* nodes;
  uint32_t capacity;
};

// A whole-vector store of the first `n` lanes at dst, masked where fewer than sixteen entries
// of room are left.
FAS_RT_INLINE void storeFirst(uint32_t* dst, uint32_t room, uint32_t n, __m512i v) {
  if (room >= 16) _mm512_storeu_si512(dst, v);
  else _mm512_mask_storeu_epi32(dst, __mmask16((1u << (n < 16 ? n : 16)) - 1u), v);
}

// Leaves [first, first + n): written as consecutive indices, sixteen a store, when they need
// no frustum test; otherwise each tested as frustumTest() does. `count` is the caller's local
// (a member of a struct in memory would be reloaded after every store into the output).
template <bool kCull>
FAS_RT_INLINE void emitLeaves512(const Walk512& w, uint32_t& count, uint32_t first, uint32_t n, bool inside) {
  uint32_t* const nodes = w.nodes;
  if (kCull && !inside) {
    for (uint32_t l = first; l < first + n; ++l)
      if (frustumTest(w.p, w.v.bounds + 4 * size_t(l)) != 0) nodes[count++] = l;
    return;
  }
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (uint32_t o = 0; o < n; o += 16)  // room >= n: a cut never holds more than leaf_count
    storeFirst(nodes + count + o, w.capacity - count - o, n - o,
               _mm512_add_epi32(_mm512_set1_epi32(int(first + o)), lane));
  count += n;
}

// The view's constants in registers.
struct Constants512 {
  __m512 ex, ey, ez, s_over_tau, min_distance, scale, zero, one, sign;
  __m512i flag, izero, lane, pairs_lo, pairs_hi;
  __m512 plane[24];
};

FAS_RT_INLINE void initConstants(Constants512& k, const Prepared& p) {
  k.ex = _mm512_set1_ps(p.eye[0]), k.ey = _mm512_set1_ps(p.eye[1]), k.ez = _mm512_set1_ps(p.eye[2]);
  k.s_over_tau = _mm512_set1_ps(p.s_over_tau), k.min_distance = _mm512_set1_ps(kMinDistance);
  k.scale = _mm512_set1_ps(p.scale), k.zero = _mm512_setzero_ps(), k.one = _mm512_set1_ps(1.f);
  k.sign = _mm512_set1_ps(-0.f);
  k.flag = _mm512_set1_epi32(int(kFlag)), k.izero = _mm512_setzero_si512();
  k.lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  k.pairs_lo = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
  k.pairs_hi = _mm512_setr_epi32(8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31);
  for (int j = 0; j < 24; ++j) k.plane[j] = _mm512_set1_ps(p.cull ? p.planes[j] : 0.f);
}

// Sixteen inner nodes from `base` (lanes past the run masked off by `valid`): needsRefine() and
// frustumTest() (select_internal.h) as masks.
struct Chunk {
  __m512 d2, e, r;
  __mmask16 refine, keep, inside;
};

template <bool kCull>
FAS_RT_INLINE Chunk evaluate16(const Constants512& k, const CutIndex& ix, uint32_t base, __mmask16 valid,
                               bool range_inside) {
  Chunk c;
  // Whole loads: the index's arrays have a vector of room past inner_count.
  const __m512 x = _mm512_loadu_ps(ix.x + base), y = _mm512_loadu_ps(ix.y + base), z = _mm512_loadu_ps(ix.z + base);
  c.r = _mm512_loadu_ps(ix.radius + base), c.e = _mm512_loadu_ps(ix.error + base);
  // needsRefine(): (e > 0) & (q > kMinDistance) & (|c - eye|^2 < (q + r)^2).
  const __m512 q = _mm512_mul_ps(c.e, k.s_over_tau);
  const __m512 dx = _mm512_sub_ps(x, k.ex), dy = _mm512_sub_ps(y, k.ey), dz = _mm512_sub_ps(z, k.ez);
  c.d2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), _mm512_mul_ps(dz, dz));
  const __m512 kr = _mm512_add_ps(q, c.r);
  const __mmask16 refine = _mm512_cmp_ps_mask(c.e, k.zero, _CMP_GT_OQ) &
                           _mm512_cmp_ps_mask(q, k.min_distance, _CMP_GT_OQ) &
                           _mm512_cmp_ps_mask(c.d2, _mm512_mul_ps(kr, kr), _CMP_LT_OQ);
  c.keep = valid;
  c.inside = range_inside ? 0xffffu : 0u;
  if (kCull && !range_inside) {  // frustumTest(): culled outside one plane, inside if no plane cuts
    const __m512 neg_r = _mm512_xor_ps(c.r, k.sign);
    __mmask16 culled = 0, partial = 0;
    for (int j = 0; j < 6; ++j) {
      const __m512* q4 = k.plane + 4 * j;
      const __m512 dist = _mm512_add_ps(
          _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(q4[0], x), _mm512_mul_ps(q4[1], y)), _mm512_mul_ps(q4[2], z)), q4[3]);
      culled |= _mm512_cmp_ps_mask(dist, neg_r, _CMP_LT_OQ);
      partial |= _mm512_cmp_ps_mask(dist, c.r, _CMP_LT_OQ);
    }
    c.keep = __mmask16(valid & ~culled);
    c.inside = __mmask16(~partial);
  }
  c.refine = __mmask16(refine & c.keep);
  return c;
}

// The (first, count) ranges of the lanes in `mask` appended to list at n: two whole stores of
// eight ranges each (the lists keep kListSlack ranges of room).
FAS_RT_INLINE void appendRanges16(const Constants512& k, Range* list, uint32_t& n, __mmask16 mask, const uint32_t* first,
                                  __m512i count) {
  if (!mask) return;
  const __m512i f = _mm512_maskz_compress_epi32(mask, _mm512_loadu_si512(first));
  const __m512i c = _mm512_maskz_compress_epi32(mask, count);
  uint32_t* dst = &list[n].first;
  _mm512_storeu_si512(dst, _mm512_permutex2var_epi32(f, k.pairs_lo, c));
  _mm512_storeu_si512(dst + 16, _mm512_permutex2var_epi32(f, k.pairs_hi, c));
  n += uint32_t(__builtin_popcount(mask));
}

// The lines of an inner node's fields that a chunk from it reads first.
FAS_RT_PREFETCH void prefetchInner(const CutIndex& ix, uint32_t i) {
  __builtin_prefetch(ix.x + i);
  __builtin_prefetch(ix.y + i);
  __builtin_prefetch(ix.z + i);
  __builtin_prefetch(ix.radius + i);
  __builtin_prefetch(ix.error + i);
  __builtin_prefetch(ix.node + i);
}

template <bool kCull>
FAS_RT_TARGET void cutIndexed512(const Walk512& w, const CutIndex& index, Range* cur, Range* next, Range* leaves,
                                 uint32_t& count_out, uint32_t& visited_out) {
  const Prepared& p = w.p;
  const CutIndex ix = index;  // its pointers in registers: the output's stores cannot alias a local
  uint32_t count = 0, visited = 0;
  uint32_t* const nodes = w.nodes;
  const uint32_t capacity = w.capacity;
  Constants512 k;
  initConstants(k, p);
  const __m512i flag = k.flag, izero = k.izero, lane = k.lane;

  visited += ix.root_count - ix.inner_roots;
  emitLeaves512<kCull>(w, count, ix.inner_roots, ix.root_count - ix.inner_roots, false);
  uint32_t cur_count = 0;
  if (ix.inner_roots) cur[cur_count++] = Range{0, ix.inner_roots};
  while (cur_count) {
    uint32_t next_count = 0, leaf_ranges = 0;
    for (uint32_t r = 0; r < cur_count; ++r) {
      // A run: consecutive ranges with the same inside flag (the inner children of consecutive
      // refined nodes are adjacent).
      const uint32_t first = cur[r].first, flag_bits = cur[r].count & kFlag;
      uint32_t end = first + (cur[r].count & kIndex);
      while (r + 1 < cur_count && cur[r + 1].first == end && (cur[r + 1].count & kFlag) == flag_bits)
        end += cur[++r].count & kIndex;
      // The first lines of the run kPrefetchDistance ranges ahead (on the baked 10M torus the
      // 10k and 100k cuts took 10-20% less time with it).
      if (r + kPrefetchDistance < cur_count) prefetchInner(ix, cur[r + kPrefetchDistance].first);
      visited += end - first;
      for (uint32_t base = first; base < end; base += 16) {
        const __mmask16 valid = __mmask16(end - base < 16 ? (1u << (end - base)) - 1u : 0xffffu);
        const Chunk chunk = evaluate16<kCull>(k, ix, base, valid, flag_bits != 0);
        const __mmask16 refine = chunk.refine, inside = chunk.inside;
        const __mmask16 selected = __mmask16(chunk.keep & ~refine);
        if (selected) {
          const __m512i chosen = _mm512_maskz_compress_epi32(selected, _mm512_loadu_si512(ix.node + base));
          if (count + 16 <= capacity) _mm512_storeu_si512(nodes + count, chosen);
          else _mm512_mask_storeu_epi32(nodes + count, __mmask16((1u << __builtin_popcount(selected)) - 1u), chosen);
          count += uint32_t(__builtin_popcount(selected));
        }
        if (!refine) continue;
        // The inner children as (first, count | inside) ranges, and the leaf children as ranges
        // of the level's leaf list, written out below.
        const __m512i inner_n = _mm512_loadu_si512(ix.inner_children + base);
        const __m512i leaf_n = _mm512_loadu_si512(ix.leaf_children + base);
        appendRanges16(k, next, next_count, __mmask16(refine & _mm512_cmpneq_epi32_mask(inner_n, izero)),
                       ix.first_inner + base, _mm512_mask_or_epi32(inner_n, inside, inner_n, flag));
        appendRanges16(k, leaves, leaf_ranges, __mmask16(refine & _mm512_cmpneq_epi32_mask(leaf_n, izero)),
                       ix.first_leaf + base, _mm512_mask_or_epi32(leaf_n, inside, leaf_n, flag));
      }
    }
    // The level's leaves: mostly one store of sixteen indices per range, of which the first n
    // count (the rest is overwritten by what follows).
    for (uint32_t j = 0; j < leaf_ranges; ++j) {
      const uint32_t first = leaves[j].first, n = leaves[j].count & kIndex;
      const bool inside = (leaves[j].count & kFlag) != 0;
      visited += n;
      if ((kCull && !inside) || n > 16 || count + 16 > capacity) {
        emitLeaves512<kCull>(w, count, first, n, inside);
        continue;
      }
      _mm512_storeu_si512(nodes + count, _mm512_add_epi32(_mm512_set1_epi32(int(first)), lane));
      count += n;
    }
    std::swap(cur, next);
    cur_count = next_count;
  }
  count_out = count;
  visited_out = visited;
}

// With parents or morph factors: the ranges are taken one at a time (not merged into runs), so
// a chunk's nodes share their parent and its projected error. Lists of (first, count | inside,
// parent proj) entries; a level's leaf ranges are (inner node | inside, its proj) entries at the
// other end of the next list's buffer (a level's next ranges and leaf ranges cover disjoint
// leaves, so at most leaf_count of both: 24 bytes per leaf for the two buffers, as selectCut's
// scratch has).
struct ProjRange {
  uint32_t first, count;
  float parent_proj;
};
struct LeafRef {
  uint32_t inner;  // top bit: inside the frustum
  float proj;      // the inner node's, its leaves' parent
};

// writeMorph's factor (select.cpp) of sixteen nodes of projected error pn under a parent of pp.
FAS_RT_INLINE __m512 morph16(const Constants512& k, __m512 pp, __m512 pn, __m512 tau) {
  __m512 t = _mm512_div_ps(_mm512_sub_ps(pp, tau), _mm512_sub_ps(pp, pn));
  t = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(t, k.zero, _CMP_GE_OQ), t);  // !(t >= 0): 0, NaN too
  t = _mm512_mask_mov_ps(t, _mm512_cmp_ps_mask(t, k.one, _CMP_GT_OQ), k.one);
  return _mm512_mask_mov_ps(k.one, _mm512_cmp_ps_mask(pp, pn, _CMP_GT_OQ), t);
}

struct Extras {
  uint32_t* parents;  // or null
  float* morph;       // or null
  float tau;
  bool leaf_errors_zero;
};

// Leaves [first, first + n) under `parent` (projected error pp; kNoNode for roots).
template <bool kCull>
FAS_RT_INLINE void emitLeavesExtras(const Walk512& w, const Extras& x, uint32_t& count, uint32_t first, uint32_t n,
                                    bool inside, uint32_t parent, float pp) {
  uint32_t* const nodes = w.nodes;
  if ((kCull && !inside) || !x.leaf_errors_zero) {
    for (uint32_t l = first; l < first + n; ++l) {
      if (kCull && !inside && frustumTest(w.p, w.v.bounds + 4 * size_t(l)) == 0) continue;
      nodes[count] = l;
      if (x.parents) x.parents[count] = parent;
      if (x.morph)
        x.morph[count] =
            parent == kNoNode ? 1.f : morphFactor(pp, x.leaf_errors_zero ? 0.f : projected(w.p, w.v, l), x.tau);
      ++count;
    }
    return;
  }
  // Every leaf's projected error is 0: one factor for the whole range.
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i parent_v = _mm512_set1_epi32(int(parent));
  const __m512 t = _mm512_set1_ps(parent == kNoNode ? 1.f : morphFactor(pp, 0.f, x.tau));
  for (uint32_t o = 0; o < n; o += 16) {
    const uint32_t room = w.capacity - count - o, left = n - o;
    storeFirst(nodes + count + o, room, left, _mm512_add_epi32(_mm512_set1_epi32(int(first + o)), lane));
    if (x.parents) storeFirst(x.parents + count + o, room, left, parent_v);
    if (x.morph) storeFirst(reinterpret_cast<uint32_t*>(x.morph + count + o), room, left, _mm512_castps_si512(t));
  }
  count += n;
}

template <bool kCull>
FAS_RT_TARGET void cutIndexedExtras512(const Walk512& w, const CutIndex& index, const Extras& x, void* scratch,
                                       uint32_t& count_out, uint32_t& visited_out) {
  const CutIndex ix = index;
  uint32_t count = 0, visited = 0;
  uint32_t* const nodes = w.nodes;
  const uint32_t capacity = w.capacity;
  Constants512 k;
  initConstants(k, w.p);
  const __m512 tau = _mm512_set1_ps(x.tau);
  const uint32_t entries = w.v.leaf_count + kListSlack;
  ProjRange* cur = static_cast<ProjRange*>(scratch);
  ProjRange* next = cur + entries;
  alignas(64) float proj_of[16];

  visited += ix.root_count - ix.inner_roots;
  emitLeavesExtras<kCull>(w, x, count, ix.inner_roots, ix.root_count - ix.inner_roots, false, kNoNode, 0.f);
  uint32_t cur_count = 0;
  if (ix.inner_roots) cur[cur_count++] = ProjRange{0, ix.inner_roots, 0.f};
  while (cur_count) {
    uint32_t next_count = 0, leaf_count = 0;
    LeafRef* const leaf_end = reinterpret_cast<LeafRef*>(next + entries);  // leaf refs grow down from here
    for (uint32_t r = 0; r < cur_count; ++r) {
      const uint32_t first = cur[r].first, end = first + (cur[r].count & kIndex);
      const bool range_inside = (cur[r].count & kFlag) != 0;
      const uint32_t parent = ix.parent[first];  // the range's nodes are siblings
      const __m512 pp = _mm512_set1_ps(cur[r].parent_proj);
      const __m512i parent_v = _mm512_set1_epi32(int(parent));
      visited += end - first;
      for (uint32_t base = first; base < end; base += 16) {
        const __mmask16 valid = __mmask16(end - base < 16 ? (1u << (end - base)) - 1u : 0xffffu);
        const Chunk c = evaluate16<kCull>(k, ix, base, valid, range_inside);
        const __mmask16 selected = __mmask16(c.keep & ~c.refine);
        if (!(selected | c.refine)) continue;
        // projected(): e * scale / max(sqrt(d2) - r, kMinDistance), max written so that a NaN
        // passes as std::max lets it.
        const __m512 pn = _mm512_div_ps(_mm512_mul_ps(c.e, k.scale),
                                        _mm512_max_ps(k.min_distance, _mm512_sub_ps(_mm512_sqrt_ps(c.d2), c.r)));
        if (selected) {
          const uint32_t n = uint32_t(__builtin_popcount(selected)), room = capacity - count;
          storeFirst(nodes + count, room, n, _mm512_maskz_compress_epi32(selected, _mm512_loadu_si512(ix.node + base)));
          if (x.parents) storeFirst(x.parents + count, room, n, parent_v);
          if (x.morph) {
            const __m512 t = parent == kNoNode ? k.one : morph16(k, pp, pn, tau);
            storeFirst(reinterpret_cast<uint32_t*>(x.morph + count), room, n,
                       _mm512_castps_si512(_mm512_maskz_compress_ps(selected, t)));
          }
          count += n;
        }
        if (!c.refine) continue;
        _mm512_store_ps(proj_of, pn);
        for (uint32_t bits = c.refine; bits; bits &= bits - 1) {
          const uint32_t j = uint32_t(__builtin_ctz(bits)), i = base + j;
          const uint32_t inside = (c.inside >> j) & 1u ? kFlag : 0u;
          if (ix.inner_children[i]) next[next_count++] = ProjRange{ix.first_inner[i], ix.inner_children[i] | inside, proj_of[j]};
          if (ix.leaf_children[i]) leaf_end[-int32_t(++leaf_count)] = LeafRef{i | inside, proj_of[j]};
        }
      }
    }
    for (uint32_t j = 1; j <= leaf_count; ++j) {
      const LeafRef ref = leaf_end[-int32_t(j)];
      const uint32_t i = ref.inner & kIndex;
      visited += ix.leaf_children[i];
      emitLeavesExtras<kCull>(w, x, count, ix.first_leaf[i], ix.leaf_children[i], (ref.inner & kFlag) != 0, ix.node[i],
                              ref.proj);
    }
    std::swap(cur, next);
    cur_count = next_count;
  }
  count_out = count;
  visited_out = visited;
}

}  // namespace

void cutIndexedAvx512(CutOutput& out, const HierarchyView& v, const CutIndex& ix, const Prepared& p, void* scratch,
                      uint32_t& count, uint32_t& visited) {
  const Walk512 w{v, p, out.nodes, out.capacity};
  if (out.parents || out.morph) {
    const Extras x{out.parents, out.morph, out.threshold, ix.leaf_errors_zero != 0};
    if (p.cull) cutIndexedExtras512<true>(w, ix, x, scratch, count, visited);
    else cutIndexedExtras512<false>(w, ix, x, scratch, count, visited);
    return;
  }
  // selectCut's scratch layout: two level lists, then the floats beside them (free without
  // morph output), which hold the level's leaf ranges.
  Range* const list_a = static_cast<Range*>(scratch);
  Range* const list_b = list_a + v.leaf_count + kListSlack;
  Range* const leaves = list_b + v.leaf_count + kListSlack;
  if (p.cull) cutIndexed512<true>(w, ix, list_a, list_b, leaves, count, visited);
  else cutIndexed512<false>(w, ix, list_a, list_b, leaves, count, visited);
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#endif

}  // namespace detail
}  // namespace rt
}  // namespace fas
