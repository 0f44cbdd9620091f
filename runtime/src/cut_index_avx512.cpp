// The indexed cut (cut_index.cpp) sixteen inner nodes at a time with AVX-512 (F, VL, BW, DQ).
// The index keeps each field in an array of its own, so a chunk is five plain vector loads
// (no transpose); the links are loaded only for a chunk that selects or refines. The tests are
// the scalar loop's operations in its order (the runtime is built with -ffp-contract=off), so
// the decisions and `visited` are bit-identical. A chunk's selected nodes are written before
// the leaves of its refined ones, so the order differs from the scalar loop's (not the set).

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
void cutIndexedAvx512(CutOutput&, const HierarchyView&, const CutIndex&, const Prepared&, Range*, Range*, Range*,
                      uint32_t&, uint32_t&) {}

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
  uint32_t* const dst = nodes + count;
  const uint32_t room = w.capacity - count;  // >= n: a cut never holds more than leaf_count
  for (uint32_t o = 0; o < n; o += 16) {
    const __m512i idx = _mm512_add_epi32(_mm512_set1_epi32(int(first + o)), lane);
    if (o + 16 <= room) _mm512_storeu_si512(dst + o, idx);  // lanes past n are overwritten later
    else _mm512_mask_storeu_epi32(dst + o, __mmask16((1u << (n - o < 16 ? n - o : 16)) - 1u), idx);
  }
  count += n;
}

template <bool kCull>
FAS_RT_TARGET void cutIndexed512(const Walk512& w, const CutIndex& index, Range* cur, Range* next, Range* leaves,
                                 uint32_t& count_out, uint32_t& visited_out) {
  const Prepared& p = w.p;
  const CutIndex ix = index;  // its pointers in registers: the output's stores cannot alias a local
  uint32_t count = 0, visited = 0;
  uint32_t* const nodes = w.nodes;
  const uint32_t capacity = w.capacity;
  const __m512 ex = _mm512_set1_ps(p.eye[0]), ey = _mm512_set1_ps(p.eye[1]), ez = _mm512_set1_ps(p.eye[2]);
  const __m512 s_over_tau = _mm512_set1_ps(p.s_over_tau), min_distance = _mm512_set1_ps(kMinDistance);
  const __m512 zero = _mm512_setzero_ps(), sign = _mm512_set1_ps(-0.f);
  const __m512i flag = _mm512_set1_epi32(int(kFlag)), izero = _mm512_setzero_si512();
  const __m512i pairs_lo = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
  const __m512i pairs_hi = _mm512_setr_epi32(8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31);
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  __m512 plane[24];
  for (int j = 0; j < 24; ++j) plane[j] = _mm512_set1_ps(kCull ? p.planes[j] : 0.f);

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
      visited += end - first;
      for (uint32_t base = first; base < end; base += 16) {
        const __mmask16 valid = __mmask16(end - base < 16 ? (1u << (end - base)) - 1u : 0xffffu);
        // Whole loads: the index's arrays have a vector of room past inner_count.
        const __m512 x = _mm512_loadu_ps(ix.x + base), y = _mm512_loadu_ps(ix.y + base),
                     z = _mm512_loadu_ps(ix.z + base), rad = _mm512_loadu_ps(ix.radius + base),
                     e = _mm512_loadu_ps(ix.error + base);
        // needsRefine(): (e > 0) & (q > kMinDistance) & (|c - eye|^2 < (q + r)^2).
        const __m512 q = _mm512_mul_ps(e, s_over_tau);
        const __m512 dx = _mm512_sub_ps(x, ex), dy = _mm512_sub_ps(y, ey), dz = _mm512_sub_ps(z, ez);
        const __m512 d2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), _mm512_mul_ps(dz, dz));
        const __m512 kr = _mm512_add_ps(q, rad);
        __mmask16 refine = _mm512_cmp_ps_mask(e, zero, _CMP_GT_OQ) & _mm512_cmp_ps_mask(q, min_distance, _CMP_GT_OQ) &
                           _mm512_cmp_ps_mask(d2, _mm512_mul_ps(kr, kr), _CMP_LT_OQ);
        __mmask16 keep = valid, inside = flag_bits ? 0xffffu : 0u;
        if (kCull && !flag_bits) {  // frustumTest(): culled outside one plane, inside if no plane cuts
          const __m512 neg_r = _mm512_xor_ps(rad, sign);
          __mmask16 culled = 0, partial = 0;
          for (int j = 0; j < 6; ++j) {
            const __m512* q4 = plane + 4 * j;
            const __m512 dist = _mm512_add_ps(
                _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(q4[0], x), _mm512_mul_ps(q4[1], y)), _mm512_mul_ps(q4[2], z)),
                q4[3]);
            culled |= _mm512_cmp_ps_mask(dist, neg_r, _CMP_LT_OQ);
            partial |= _mm512_cmp_ps_mask(dist, rad, _CMP_LT_OQ);
          }
          keep = __mmask16(valid & ~culled);
          inside = __mmask16(~partial);
        }
        refine = __mmask16(refine & keep);
        const __mmask16 selected = __mmask16(keep & ~refine);
        if (selected) {
          const __m512i chosen = _mm512_maskz_compress_epi32(selected, _mm512_loadu_si512(ix.node + base));
          if (count + 16 <= capacity) _mm512_storeu_si512(nodes + count, chosen);
          else _mm512_mask_storeu_epi32(nodes + count, __mmask16((1u << __builtin_popcount(selected)) - 1u), chosen);
          count += uint32_t(__builtin_popcount(selected));
        }
        if (!refine) continue;
        // The inner children as (first, count | inside) ranges (whole stores: kListSlack).
        const __m512i inner_n = _mm512_loadu_si512(ix.inner_children + base);
        const __mmask16 with_inner = __mmask16(refine & _mm512_cmpneq_epi32_mask(inner_n, izero));
        if (with_inner) {
          const __m512i f = _mm512_maskz_compress_epi32(with_inner, _mm512_loadu_si512(ix.first_inner + base));
          const __m512i c = _mm512_maskz_compress_epi32(with_inner, _mm512_mask_or_epi32(inner_n, inside, inner_n, flag));
          uint32_t* dst = &next[next_count].first;
          _mm512_storeu_si512(dst, _mm512_permutex2var_epi32(f, pairs_lo, c));
          _mm512_storeu_si512(dst + 16, _mm512_permutex2var_epi32(f, pairs_hi, c));
          next_count += uint32_t(__builtin_popcount(with_inner));
        }
        // And their leaf children as ranges of the level's leaf list, written out below.
        const __m512i leaf_n = _mm512_loadu_si512(ix.leaf_children + base);
        const __mmask16 with_leaves = __mmask16(refine & _mm512_cmpneq_epi32_mask(leaf_n, izero));
        if (with_leaves) {
          const __m512i f = _mm512_maskz_compress_epi32(with_leaves, _mm512_loadu_si512(ix.first_leaf + base));
          const __m512i c = _mm512_maskz_compress_epi32(with_leaves, _mm512_mask_or_epi32(leaf_n, inside, leaf_n, flag));
          uint32_t* dst = &leaves[leaf_ranges].first;
          _mm512_storeu_si512(dst, _mm512_permutex2var_epi32(f, pairs_lo, c));
          _mm512_storeu_si512(dst + 16, _mm512_permutex2var_epi32(f, pairs_hi, c));
          leaf_ranges += uint32_t(__builtin_popcount(with_leaves));
        }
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

}  // namespace

void cutIndexedAvx512(CutOutput& out, const HierarchyView& v, const CutIndex& ix, const Prepared& p, Range* list_a,
                      Range* list_b, Range* leaves, uint32_t& count, uint32_t& visited) {
  const Walk512 w{v, p, out.nodes, out.capacity};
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
