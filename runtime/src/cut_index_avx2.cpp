// The indexed cut (cut_index.cpp) eight inner nodes at a time with AVX2, for CPUs without
// AVX-512: cut_index_avx512.cpp's nodes-only kernel with movemasks for mask registers and a
// lookup-table permute for compress. The same float operations in the same order as the scalar
// loop (the runtime is built with -ffp-contract=off), so the decisions and `visited` are
// bit-identical. Parents and morph factors stay with the scalar loop.

#include <utility>

#include "fas/runtime/cut_index.h"
#include "select_internal.h"

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
#define FAS_RT_AVX2 1
#include <immintrin.h>
#endif

namespace fas {
namespace rt {
namespace detail {

#ifndef FAS_RT_AVX2

// Never called: avx2Available() is false.
void cutIndexedAvx2(CutOutput&, const HierarchyView&, const CutIndex&, const Prepared&, void*, uint32_t&, uint32_t&) {}

#else

#define FAS_RT_TARGET __attribute__((target("avx2,popcnt")))
#define FAS_RT_INLINE FAS_RT_TARGET inline __attribute__((always_inline))

namespace {

// The set bits of an 8-bit mask, lowest first, then zeros: a permutation that compresses.
struct CompressTable {
  uint8_t lanes[256][8];
  constexpr CompressTable() : lanes() {
    for (int m = 0; m < 256; ++m) {
      int k = 0;
      for (int i = 0; i < 8; ++i)
        if (m >> i & 1) lanes[m][k++] = uint8_t(i);
    }
  }
};
constexpr CompressTable kCompress;

FAS_RT_INLINE __m256i compress8(unsigned mask, __m256i v) {
  const __m256i perm = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kCompress.lanes[mask])));
  return _mm256_permutevar8x32_epi32(v, perm);
}
FAS_RT_INLINE __m256i load8(const uint32_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
FAS_RT_INLINE void store8(uint32_t* p, __m256i v) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v); }
FAS_RT_INLINE unsigned mask8(__m256 cmp) { return unsigned(_mm256_movemask_ps(cmp)); }

// Ranges (first, count | inside) of the lanes in `mask` appended to list at n: two whole stores
// of four ranges each (the lists keep kListSlack ranges of room).
FAS_RT_INLINE void appendRanges8(Range* list, uint32_t& n, unsigned mask, __m256i first, __m256i count) {
  const __m256i f = compress8(mask, first), c = compress8(mask, count);
  const __m256i lo = _mm256_unpacklo_epi32(f, c), hi = _mm256_unpackhi_epi32(f, c);
  uint32_t* dst = &list[n].first;
  store8(dst, _mm256_permute2x128_si256(lo, hi, 0x20));
  store8(dst + 8, _mm256_permute2x128_si256(lo, hi, 0x31));
  n += uint32_t(__builtin_popcount(mask));
}

struct Walk8 {
  const HierarchyView& v;
  const Prepared& p;
  uint32_t* nodes;
  uint32_t capacity;
};

// Leaves [first, first + n): consecutive indices, eight a store, when they need no frustum
// test; otherwise each tested as frustumTest() does.
template <bool kCull>
FAS_RT_INLINE void emitLeaves8(const Walk8& w, uint32_t& count, uint32_t first, uint32_t n, bool inside) {
  uint32_t* const nodes = w.nodes;
  if ((kCull && !inside) || w.capacity - count < n + 8) {
    for (uint32_t l = first; l < first + n; ++l)
      if (!kCull || inside || frustumTest(w.p, w.v.bounds + 4 * size_t(l)) != 0) nodes[count++] = l;
    return;
  }
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (uint32_t o = 0; o < n; o += 8)  // lanes past n are overwritten by what follows
    store8(nodes + count + o, _mm256_add_epi32(_mm256_set1_epi32(int(first + o)), lane));
  count += n;
}

template <bool kCull>
FAS_RT_TARGET void cutIndexed8(const Walk8& w, const CutIndex& index, Range* cur, Range* next, Range* leaves,
                               uint32_t& count_out, uint32_t& visited_out) {
  const Prepared& p = w.p;
  const CutIndex ix = index;  // its pointers in registers: the output's stores cannot alias a local
  uint32_t count = 0, visited = 0;
  uint32_t* const nodes = w.nodes;
  const uint32_t capacity = w.capacity;
  const __m256 ex = _mm256_set1_ps(p.eye[0]), ey = _mm256_set1_ps(p.eye[1]), ez = _mm256_set1_ps(p.eye[2]);
  const __m256 s_over_tau = _mm256_set1_ps(p.s_over_tau), min_distance = _mm256_set1_ps(kMinDistance);
  const __m256 zero = _mm256_setzero_ps(), sign = _mm256_set1_ps(-0.f);
  const __m256i flag = _mm256_set1_epi32(int(kFlag)), izero = _mm256_setzero_si256();
  __m256 plane[24];
  for (int j = 0; j < 24; ++j) plane[j] = _mm256_set1_ps(kCull ? p.planes[j] : 0.f);

  visited += ix.root_count - ix.inner_roots;
  emitLeaves8<kCull>(w, count, ix.inner_roots, ix.root_count - ix.inner_roots, false);
  uint32_t cur_count = 0;
  if (ix.inner_roots) cur[cur_count++] = Range{0, ix.inner_roots};
  while (cur_count) {
    uint32_t next_count = 0, leaf_ranges = 0;
    for (uint32_t r = 0; r < cur_count; ++r) {
      // A run: consecutive ranges with the same inside flag.
      const uint32_t first = cur[r].first, flag_bits = cur[r].count & kFlag;
      uint32_t end = first + (cur[r].count & kIndex);
      while (r + 1 < cur_count && cur[r + 1].first == end && (cur[r + 1].count & kFlag) == flag_bits)
        end += cur[++r].count & kIndex;
      visited += end - first;
      for (uint32_t base = first; base < end; base += 8) {
        const unsigned valid = end - base < 8 ? (1u << (end - base)) - 1u : 0xffu;
        // Whole loads: the index's arrays have a vector of room past inner_count.
        const __m256 x = _mm256_loadu_ps(ix.x + base), y = _mm256_loadu_ps(ix.y + base),
                     z = _mm256_loadu_ps(ix.z + base), rad = _mm256_loadu_ps(ix.radius + base),
                     e = _mm256_loadu_ps(ix.error + base);
        // needsRefine(): (e > 0) & (q > kMinDistance) & (|c - eye|^2 < (q + r)^2).
        const __m256 q = _mm256_mul_ps(e, s_over_tau);
        const __m256 dx = _mm256_sub_ps(x, ex), dy = _mm256_sub_ps(y, ey), dz = _mm256_sub_ps(z, ez);
        const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
        const __m256 kr = _mm256_add_ps(q, rad);
        unsigned refine = mask8(_mm256_cmp_ps(e, zero, _CMP_GT_OQ)) & mask8(_mm256_cmp_ps(q, min_distance, _CMP_GT_OQ)) &
                          mask8(_mm256_cmp_ps(d2, _mm256_mul_ps(kr, kr), _CMP_LT_OQ));
        unsigned keep = valid, inside = flag_bits ? 0xffu : 0u;
        if (kCull && !flag_bits) {  // frustumTest(): culled outside one plane, inside if no plane cuts
          const __m256 neg_r = _mm256_xor_ps(rad, sign);
          unsigned culled = 0, partial = 0;
          for (int j = 0; j < 6; ++j) {
            const __m256* q4 = plane + 4 * j;
            const __m256 dist = _mm256_add_ps(
                _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(q4[0], x), _mm256_mul_ps(q4[1], y)), _mm256_mul_ps(q4[2], z)),
                q4[3]);
            culled |= mask8(_mm256_cmp_ps(dist, neg_r, _CMP_LT_OQ));
            partial |= mask8(_mm256_cmp_ps(dist, rad, _CMP_LT_OQ));
          }
          keep = valid & ~culled;
          inside = ~partial & 0xffu;
        }
        refine &= keep;
        const unsigned selected = keep & ~refine;
        if (selected) {
          const __m256i chosen = compress8(selected, load8(ix.node + base));
          const uint32_t n = uint32_t(__builtin_popcount(selected));
          if (count + 8 <= capacity) {
            store8(nodes + count, chosen);
          } else {
            alignas(32) uint32_t lanes[8];
            store8(lanes, chosen);
            for (uint32_t j = 0; j < n; ++j) nodes[count + j] = lanes[j];
          }
          count += n;
        }
        if (!refine) continue;
        // Lanes inside the frustum as a vector, for the ranges' flags.
        const __m256i lane_bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        const __m256i inside_v = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(int(inside)), lane_bits), lane_bits);
        const __m256i inside_flag = _mm256_and_si256(inside_v, flag);
        const __m256i inner_n = load8(ix.inner_children + base);
        const unsigned with_inner =
            refine & ~unsigned(_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(inner_n, izero))));
        if (with_inner)
          appendRanges8(next, next_count, with_inner, load8(ix.first_inner + base), _mm256_or_si256(inner_n, inside_flag));
        const __m256i leaf_n = load8(ix.leaf_children + base);
        const unsigned with_leaves =
            refine & ~unsigned(_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(leaf_n, izero))));
        if (with_leaves)
          appendRanges8(leaves, leaf_ranges, with_leaves, load8(ix.first_leaf + base), _mm256_or_si256(leaf_n, inside_flag));
      }
    }
    for (uint32_t j = 0; j < leaf_ranges; ++j) {
      const uint32_t n = leaves[j].count & kIndex;
      visited += n;
      emitLeaves8<kCull>(w, count, leaves[j].first, n, (leaves[j].count & kFlag) != 0);
    }
    std::swap(cur, next);
    cur_count = next_count;
  }
  count_out = count;
  visited_out = visited;
}

}  // namespace

void cutIndexedAvx2(CutOutput& out, const HierarchyView& v, const CutIndex& ix, const Prepared& p, void* scratch,
                    uint32_t& count, uint32_t& visited) {
  const Walk8 w{v, p, out.nodes, out.capacity};
  // selectCut's scratch layout: two level lists, then the floats beside them (free without
  // morph output), which hold the level's leaf ranges.
  Range* const list_a = static_cast<Range*>(scratch);
  Range* const list_b = list_a + v.leaf_count + kListSlack;
  Range* const leaves = list_b + v.leaf_count + kListSlack;
  if (p.cull) cutIndexed8<true>(w, ix, list_a, list_b, leaves, count, visited);
  else cutIndexed8<false>(w, ix, list_a, list_b, leaves, count, visited);
}

#endif

}  // namespace detail
}  // namespace rt
}  // namespace fas
