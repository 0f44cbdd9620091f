// The from-roots cut sixteen nodes at a time with AVX-512 (F, VL, BW, DQ): the AVX2 kernel's
// method (cut_avx2.cpp) with mask registers; the selected nodes and the refined nodes' child
// ranges are packed with compress instead of a lookup table. Loads and stores are whole
// vectors except at the arrays' and the output's ends, where masked ones (which do not fault
// past the mask) take over: masked stores everywhere made the large cuts 2x slower.
// The same float operations in the same order as select.cpp's scalar loop (the runtime is
// built with -ffp-contract=off): decisions, order and `visited` are bit-identical.

#include "select_internal.h"

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
#define FAS_RT_AVX512 1
#include <immintrin.h>
#endif

namespace fas {
namespace rt {
namespace detail {

#ifndef FAS_RT_AVX512

bool avx512Available() { return false; }
// Never called: avx512Available() is false.
Status cutFromRootsAvx512(CutOutput&, const HierarchyView&, const Prepared&, Range*, Range*, uint32_t, bool&) {
  return Status::BadParams;
}

#else

#define FAS_RT_TARGET __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq,popcnt")))

bool avx512Available() {
  // __builtin_cpu_supports checks the OS's AVX-512 state (XCR0) too.
  static const bool available = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
           __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("popcnt");
  }();
  return available;
}

namespace {

template <bool kCull>
FAS_RT_TARGET Status cutLevels512(CutOutput& out, const HierarchyView& v, const Prepared& p, Range* list_a,
                                  Range* list_b, uint32_t limit, bool& over_limit) {
  Range* cur = list_a;
  Range* next = list_b;
  cur[0] = Range{0, v.root_count};
  uint32_t cur_count = 1;
  uint32_t count = 0, visited = 0;
  uint32_t* const nodes = out.nodes;
  const uint32_t capacity = out.capacity;
  const uint32_t node_count = v.node_count;
  const float* const bounds = v.bounds;
  const float* const error = v.error;
  const uint32_t* const first_child = v.first_child;
  const uint32_t* const child_count = v.child_count;

  const __m512 ex = _mm512_set1_ps(p.eye[0]), ey = _mm512_set1_ps(p.eye[1]), ez = _mm512_set1_ps(p.eye[2]);
  const __m512 s_over_tau = _mm512_set1_ps(p.s_over_tau), min_distance = _mm512_set1_ps(kMinDistance);
  const __m512 zero = _mm512_setzero_ps();
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i flag = _mm512_set1_epi32(int(kFlag));
  // Record of each float of the four bounds vectors (four (x, y, z, r) records each).
  const __m512i record = _mm512_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3);
  // Transpose: x and y of records 0-7 from two bounds vectors, z and r likewise; then the
  // halves of two such vectors into x, y, z, r of all sixteen.
  const __m512i pick_xy = _mm512_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28, 1, 5, 9, 13, 17, 21, 25, 29);
  const __m512i pick_zr = _mm512_setr_epi32(2, 6, 10, 14, 18, 22, 26, 30, 3, 7, 11, 15, 19, 23, 27, 31);
  const __m512i low_halves = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
  const __m512i high_halves = _mm512_setr_epi32(8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
  // (first, count) pairs from a vector of firsts and one of counts.
  const __m512i pairs_lo = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
  const __m512i pairs_hi = _mm512_setr_epi32(8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31);
  __m512 plane[24];
  for (int j = 0; j < 24; ++j) plane[j] = _mm512_set1_ps(kCull ? p.planes[j] : 0.f);

  over_limit = false;
  while (cur_count) {
    if (overLimit(count, cur, cur_count, kCull, limit)) {
      over_limit = true;
      out.visited = visited;
      return Status::Ok;
    }
    uint32_t next_count = 0;
    for (uint32_t i = 0; i < cur_count; ++i) {
      const Run run = takeRun(cur, cur_count, i, bounds, error, child_count, first_child);
      const uint32_t end = run.end;
      const bool range_inside = run.inside;
      const bool test_planes = kCull && !range_inside;
      visited += end - run.first;
      for (uint32_t base = run.first; base < end; base += 16) {
        const uint32_t lanes = end - base < 16 ? end - base : 16;
        const __mmask16 valid = __mmask16((1u << lanes) - 1u);
        const float* b = bounds + 4 * size_t(base);
        __m512 e, b0, b1, b2, b3;
        __m512i cc, fc;
        if (base + 16 <= node_count) {  // lanes past the run read other nodes, ignored below
          e = _mm512_loadu_ps(error + base);
          cc = _mm512_loadu_si512(child_count + base);
          fc = _mm512_loadu_si512(first_child + base);
          b0 = _mm512_loadu_ps(b), b1 = _mm512_loadu_ps(b + 16), b2 = _mm512_loadu_ps(b + 32), b3 = _mm512_loadu_ps(b + 48);
        } else {  // the arrays end inside this vector: masked loads read only the run
          const __m512i lanes_v = _mm512_set1_epi32(int(lanes));
          e = _mm512_maskz_loadu_ps(valid, error + base);
          cc = _mm512_maskz_loadu_epi32(valid, child_count + base);
          fc = _mm512_maskz_loadu_epi32(valid, first_child + base);
          b0 = _mm512_maskz_loadu_ps(_mm512_cmplt_epi32_mask(record, lanes_v), b);
          b1 = _mm512_maskz_loadu_ps(_mm512_cmplt_epi32_mask(_mm512_add_epi32(record, _mm512_set1_epi32(4)), lanes_v), b + 16);
          b2 = _mm512_maskz_loadu_ps(_mm512_cmplt_epi32_mask(_mm512_add_epi32(record, _mm512_set1_epi32(8)), lanes_v), b + 32);
          b3 = _mm512_maskz_loadu_ps(_mm512_cmplt_epi32_mask(_mm512_add_epi32(record, _mm512_set1_epi32(12)), lanes_v), b + 48);
        }
        const __m512 xy01 = _mm512_permutex2var_ps(b0, pick_xy, b1), zr01 = _mm512_permutex2var_ps(b0, pick_zr, b1);
        const __m512 xy23 = _mm512_permutex2var_ps(b2, pick_xy, b3), zr23 = _mm512_permutex2var_ps(b2, pick_zr, b3);
        const __m512 x = _mm512_permutex2var_ps(xy01, low_halves, xy23);
        const __m512 y = _mm512_permutex2var_ps(xy01, high_halves, xy23);
        const __m512 z = _mm512_permutex2var_ps(zr01, low_halves, zr23);
        const __m512 r = _mm512_permutex2var_ps(zr01, high_halves, zr23);

        // needsRefine(): (e > 0) & (q > kMinDistance) & (|c - eye|^2 < (q + r)^2) & (cc != 0).
        const __m512 q = _mm512_mul_ps(e, s_over_tau);
        const __m512 dx = _mm512_sub_ps(x, ex), dy = _mm512_sub_ps(y, ey), dz = _mm512_sub_ps(z, ez);
        const __m512 d2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), _mm512_mul_ps(dz, dz));
        const __m512 k = _mm512_add_ps(q, r);
        __mmask16 refine = _mm512_cmp_ps_mask(e, zero, _CMP_GT_OQ) & _mm512_cmp_ps_mask(q, min_distance, _CMP_GT_OQ) &
                           _mm512_cmp_ps_mask(d2, _mm512_mul_ps(k, k), _CMP_LT_OQ) &
                           _mm512_test_epi32_mask(cc, cc);

        // frustumTest(): culled if outside one plane, inside if no plane cuts the sphere.
        __mmask16 keep = valid, inside = range_inside ? __mmask16(0xffff) : __mmask16(0);
        if (test_planes) {
          const __m512 neg_r = _mm512_xor_ps(r, _mm512_set1_ps(-0.f));
          __mmask16 culled = 0, partial = 0;
          for (int j = 0; j < 6; ++j) {
            const __m512* q4 = plane + 4 * j;
            const __m512 dist = _mm512_add_ps(
                _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(q4[0], x), _mm512_mul_ps(q4[1], y)), _mm512_mul_ps(q4[2], z)),
                q4[3]);
            culled |= _mm512_cmp_ps_mask(dist, neg_r, _CMP_LT_OQ);
            partial |= _mm512_cmp_ps_mask(dist, r, _CMP_LT_OQ);
          }
          keep = __mmask16(keep & ~culled);
          inside = __mmask16(~partial);
        }
        refine = __mmask16(refine & keep);
        const __mmask16 selected = __mmask16(keep & ~refine);

        // Selected nodes, in index order (near the output's end a masked store: never past it).
        const uint32_t chosen_count = uint32_t(__builtin_popcount(selected));
        const __m512i chosen = _mm512_maskz_compress_epi32(selected, _mm512_add_epi32(_mm512_set1_epi32(int(base)), lane));
        if (count + 16 <= capacity) _mm512_storeu_si512(nodes + count, chosen);
        else _mm512_mask_storeu_epi32(nodes + count, __mmask16((1u << chosen_count) - 1u), chosen);
        count += chosen_count;

        // Child ranges of the refined nodes, in index order, with their inside flag.
        const uint32_t refined_count = uint32_t(__builtin_popcount(refine));
        const __m512i f = _mm512_maskz_compress_epi32(refine, fc);
        const __m512i c =
            _mm512_maskz_compress_epi32(refine, _mm512_or_si512(cc, _mm512_maskz_mov_epi32(inside, flag)));
        // Whole vectors: the level lists keep kListSlack (16) ranges of room.
        uint32_t* dst = &next[next_count].first;
        _mm512_storeu_si512(dst, _mm512_permutex2var_epi32(f, pairs_lo, c));
        _mm512_storeu_si512(dst + 16, _mm512_permutex2var_epi32(f, pairs_hi, c));
        next_count += refined_count;
      }
    }
    Range* swap = cur;
    cur = next;
    next = swap;
    cur_count = next_count;
  }
  out.count = count;
  out.visited = visited;
  return Status::Ok;
}

}  // namespace

Status cutFromRootsAvx512(CutOutput& out, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                          uint32_t limit, bool& over_limit) {
  return p.cull ? cutLevels512<true>(out, v, p, list_a, list_b, limit, over_limit)
                : cutLevels512<false>(out, v, p, list_a, list_b, limit, over_limit);
}

#undef FAS_RT_TARGET
#endif

}  // namespace detail
}  // namespace rt
}  // namespace fas
