// The from-roots cut sixteen nodes at a time with AVX-512 (F, VL, BW, DQ): the AVX2 kernel's
// method (cut_avx2.cpp) with mask registers; the selected nodes and the refined nodes' child
// ranges are packed with compress instead of a lookup table. Loads and stores are whole
// vectors except at the arrays' and the output's ends, where masked ones (which do not fault
// past the mask) take over: masked stores everywhere made the large cuts 2x slower.
// The same float operations in the same order as select.cpp's scalar loop (the runtime is
// built with -ffp-contract=off): decisions, order and `visited` are bit-identical.
// With MorphLists it writes the parents and morph factors too (writeMorph16); without, two
// short runs can share a chunk (cutLevel512, evaluatePair16).
// Also the budgeted cut's fast-start passes (BucketPass, select_internal.h), which share the
// chunk evaluation (evaluate16) and the child-range append with the cut kernel.
// And the coherent update's copy of kept entries (KeptCopy), and writeMorph()'s separate pass
// (writeMorphAvx512) for the outputs the kernel does not write morph factors into.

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
Status cutFromRootsAvx512(CutOutput&, const HierarchyView&, const Prepared&, Range*, Range*, uint32_t, bool&,
                          const MorphLists*, const FrontRequest*) {
  return Status::BadParams;
}
void bucketPassAvx512(BucketPass&, const HierarchyView&, const Prepared&, Range*, Range*, bool) {}
uint32_t copyKeptAvx512(const KeptCopy&, uint32_t i, uint32_t, uint32_t&, uint32_t&) { return i; }
uint32_t writeMorphAvx512(CutOutput&, const HierarchyView&, const Prepared&) { return 0; }

#else

#define FAS_RT_TARGET __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq,popcnt")))

// GCC 12 reports the "undefined" pass-through operand inside its own unmasked sqrt, max,
// min and shift intrinsics as maybe uninitialized (a false positive of the headers).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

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

#define FAS_RT_INLINE FAS_RT_TARGET inline __attribute__((always_inline))

// The view's constants in registers, for both kernels.
struct Constants512 {
  __m512 ex, ey, ez, s_over_tau, min_distance, scale, zero;
  __m512i lane, flag;
  // Record of each float of the four bounds vectors (four (x, y, z, r) records each).
  __m512i record;
  // Transpose: x and y of records 0-7 from two bounds vectors, z and r likewise; then the
  // halves of two such vectors into x, y, z, r of all sixteen.
  __m512i pick_xy, pick_zr, low_halves, high_halves;
  // (first, count) pairs from a vector of firsts and one of counts.
  __m512i pairs_lo, pairs_hi;
  __m512 plane[24];
};

FAS_RT_INLINE void initConstants(Constants512& k, const Prepared& p) {
  k.ex = _mm512_set1_ps(p.eye[0]), k.ey = _mm512_set1_ps(p.eye[1]), k.ez = _mm512_set1_ps(p.eye[2]);
  k.s_over_tau = _mm512_set1_ps(p.s_over_tau), k.min_distance = _mm512_set1_ps(kMinDistance);
  k.scale = _mm512_set1_ps(p.scale);
  k.zero = _mm512_setzero_ps();
  k.lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  k.flag = _mm512_set1_epi32(int(kFlag));
  k.record = _mm512_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3);
  k.pick_xy = _mm512_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28, 1, 5, 9, 13, 17, 21, 25, 29);
  k.pick_zr = _mm512_setr_epi32(2, 6, 10, 14, 18, 22, 26, 30, 3, 7, 11, 15, 19, 23, 27, 31);
  k.low_halves = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
  k.high_halves = _mm512_setr_epi32(8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
  k.pairs_lo = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
  k.pairs_hi = _mm512_setr_epi32(8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31);
  for (int j = 0; j < 24; ++j) k.plane[j] = _mm512_set1_ps(p.cull ? p.planes[j] : 0.f);
}

// Up to sixteen nodes [base, end) of a run: loaded and transposed, with needsRefine() and
// frustumTest() (select_internal.h) as masks.
struct Nodes16 {
  __m512 x, y, z;
  __m512 e, r, d2;
  __m512i cc, fc;
  __mmask16 refine;  // visible and needs refinement
  __mmask16 valid;   // lanes of the run
  __mmask16 keep;    // visible
  __mmask16 inside;  // fully inside the frustum
};

// The tests of a chunk whose error, child counts and first children are in n and whose bounds
// records are b0-b3 (records 0-3, 4-7, 8-11, 12-15): transposed, needsRefine() and
// frustumTest() as masks. `inside`: the lanes of a range inside the frustum, which skip the
// planes.
// Sixteen (x, y, z, r) records in four bounds vectors (records 0-3, 4-7, 8-11, 12-15) -> x, y,
// z and r of all sixteen, lane i from record i.
FAS_RT_INLINE void transpose16(const Constants512& k, __m512 b0, __m512 b1, __m512 b2, __m512 b3, __m512& x,
                               __m512& y, __m512& z, __m512& r) {
  const __m512 xy01 = _mm512_permutex2var_ps(b0, k.pick_xy, b1), zr01 = _mm512_permutex2var_ps(b0, k.pick_zr, b1);
  const __m512 xy23 = _mm512_permutex2var_ps(b2, k.pick_xy, b3), zr23 = _mm512_permutex2var_ps(b2, k.pick_zr, b3);
  x = _mm512_permutex2var_ps(xy01, k.low_halves, xy23);
  y = _mm512_permutex2var_ps(xy01, k.high_halves, xy23);
  z = _mm512_permutex2var_ps(zr01, k.low_halves, zr23);
  r = _mm512_permutex2var_ps(zr01, k.high_halves, zr23);
}

template <bool kCull>
FAS_RT_INLINE void testNodes16(const Constants512& k, Nodes16& n, __m512 b0, __m512 b1, __m512 b2, __m512 b3,
                               __mmask16 valid, __mmask16 inside) {
  transpose16(k, b0, b1, b2, b3, n.x, n.y, n.z, n.r);
  const __m512 x = n.x, y = n.y, z = n.z;

  // needsRefine(): (e > 0) & (q > kMinDistance) & (|c - eye|^2 < (q + r)^2) & (cc != 0).
  const __m512 q = _mm512_mul_ps(n.e, k.s_over_tau);
  const __m512 dx = _mm512_sub_ps(x, k.ex), dy = _mm512_sub_ps(y, k.ey), dz = _mm512_sub_ps(z, k.ez);
  n.d2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), _mm512_mul_ps(dz, dz));
  const __m512 kr = _mm512_add_ps(q, n.r);
  const __mmask16 refine = _mm512_cmp_ps_mask(n.e, k.zero, _CMP_GT_OQ) &
                           _mm512_cmp_ps_mask(q, k.min_distance, _CMP_GT_OQ) &
                           _mm512_cmp_ps_mask(n.d2, _mm512_mul_ps(kr, kr), _CMP_LT_OQ) & _mm512_test_epi32_mask(n.cc, n.cc);

  // frustumTest(): culled if outside one plane, inside if no plane cuts the sphere.
  n.valid = valid;
  n.keep = valid;
  n.inside = inside;
  if (kCull && inside != 0xffff) {
    const __m512 neg_r = _mm512_xor_ps(n.r, _mm512_set1_ps(-0.f));
    __mmask16 culled = 0, partial = 0;
    for (int j = 0; j < 6; ++j) {
      const __m512* q4 = k.plane + 4 * j;
      const __m512 dist = _mm512_add_ps(
          _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(q4[0], x), _mm512_mul_ps(q4[1], y)), _mm512_mul_ps(q4[2], z)), q4[3]);
      culled |= _mm512_cmp_ps_mask(dist, neg_r, _CMP_LT_OQ);
      partial |= _mm512_cmp_ps_mask(dist, n.r, _CMP_LT_OQ);
    }
    n.keep = __mmask16(valid & ~(culled & ~inside));
    n.inside = __mmask16(inside | ~partial);
  }
  n.refine = __mmask16(refine & n.keep);
}

template <bool kCull>
FAS_RT_INLINE Nodes16 evaluate16(const Constants512& k, const HierarchyView& v, uint32_t base, uint32_t end,
                                 bool range_inside) {
  Nodes16 n;
  const uint32_t lanes = end - base < 16 ? end - base : 16;
  const __mmask16 valid = __mmask16((1u << lanes) - 1u);
  const float* b = v.bounds + 4 * size_t(base);
  __m512 b0, b1, b2, b3;
  if (base + 16 <= v.node_count) {  // lanes past the run read other nodes, ignored below
    n.e = _mm512_loadu_ps(v.error + base);
    n.cc = _mm512_loadu_si512(v.child_count + base);
    n.fc = _mm512_loadu_si512(v.first_child + base);
    b0 = _mm512_loadu_ps(b), b1 = _mm512_loadu_ps(b + 16), b2 = _mm512_loadu_ps(b + 32), b3 = _mm512_loadu_ps(b + 48);
  } else {  // the arrays end inside this vector: masked loads read only the run
    const __m512i lanes_v = _mm512_set1_epi32(int(lanes));
    n.e = _mm512_maskz_loadu_ps(valid, v.error + base);
    n.cc = _mm512_maskz_loadu_epi32(valid, v.child_count + base);
    n.fc = _mm512_maskz_loadu_epi32(valid, v.first_child + base);
    b0 = _mm512_maskz_loadu_ps(_mm512_cmplt_epi32_mask(k.record, lanes_v), b);
    b1 = _mm512_maskz_loadu_ps(_mm512_cmplt_epi32_mask(_mm512_add_epi32(k.record, _mm512_set1_epi32(4)), lanes_v), b + 16);
    b2 = _mm512_maskz_loadu_ps(_mm512_cmplt_epi32_mask(_mm512_add_epi32(k.record, _mm512_set1_epi32(8)), lanes_v), b + 32);
    b3 = _mm512_maskz_loadu_ps(_mm512_cmplt_epi32_mask(_mm512_add_epi32(k.record, _mm512_set1_epi32(12)), lanes_v), b + 48);
  }
  testNodes16<kCull>(k, n, b0, b1, b2, b3, valid, range_inside ? __mmask16(0xffff) : __mmask16(0));
  return n;
}

// Two runs of at most eight nodes each as one chunk: lanes 0-7 from [a, a + la), lanes 8-15
// from [b, b + lb) (both at least eight nodes before the arrays' end), `inside` the lanes of a
// run inside the frustum. The tests are evaluate16's, lane by lane, so the chunk decides what
// the two runs would decide one after the other, and its lanes are in index order.
template <bool kCull>
FAS_RT_INLINE Nodes16 evaluatePair16(const Constants512& k, const HierarchyView& v, uint32_t a, uint32_t la,
                                     uint32_t b, uint32_t lb, __mmask16 inside) {
  Nodes16 n;
  const __mmask16 valid = __mmask16(((1u << la) - 1u) | (((1u << lb) - 1u) << 8));
  n.e = _mm512_insertf32x8(_mm512_castps256_ps512(_mm256_loadu_ps(v.error + a)), _mm256_loadu_ps(v.error + b), 1);
  n.cc = _mm512_inserti64x4(_mm512_castsi256_si512(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(v.child_count + a))),
                            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v.child_count + b)), 1);
  n.fc = _mm512_inserti64x4(_mm512_castsi256_si512(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(v.first_child + a))),
                            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v.first_child + b)), 1);
  const float* pa = v.bounds + 4 * size_t(a);
  const float* pb = v.bounds + 4 * size_t(b);
  testNodes16<kCull>(k, n, _mm512_loadu_ps(pa), _mm512_loadu_ps(pa + 16), _mm512_loadu_ps(pb), _mm512_loadu_ps(pb + 16),
                     valid, inside);
  return n;
}

// Child ranges of the `refined` nodes, in index order, with their inside flag. Whole vectors:
// the level lists keep kListSlack (16) ranges of room.
FAS_RT_INLINE void appendChildren16(const Constants512& k, const Nodes16& n, __mmask16 refined, Range* next,
                                    uint32_t& next_count) {
  const __m512i f = _mm512_maskz_compress_epi32(refined, n.fc);
  const __m512i c = _mm512_maskz_compress_epi32(refined, _mm512_or_si512(n.cc, _mm512_maskz_mov_epi32(n.inside, k.flag)));
  uint32_t* dst = &next[next_count].first;
  _mm512_storeu_si512(dst, _mm512_permutex2var_epi32(f, k.pairs_lo, c));
  _mm512_storeu_si512(dst + 16, _mm512_permutex2var_epi32(f, k.pairs_hi, c));
  next_count += uint32_t(__builtin_popcount(refined));
}

// Where the coherent update's front goes (kFront), and its slacks (kSlack); its length is a
// local of the level loop, like the output's count.
struct FrontOut {
  uint32_t* entries;
  uint32_t capacity;
  float* slack;  // beside the entries, or null
};

// decisionMargin() (select.cpp) of sixteen nodes: the same operations in the same order, lane
// by lane, and each min written so that a NaN candidate leaves the margin as std::min does.
template <bool kCull>
FAS_RT_INLINE __m512 margin16(const Constants512& k, const Nodes16& n) {
  const __m512 abs_mask = _mm512_castsi512_ps(_mm512_set1_epi32(0x7fffffff)), eps = _mm512_set1_ps(1e-5f);
  __m512 margin = _mm512_set1_ps(INFINITY);
  if (kCull) {
    for (int j = 0; j < 6; ++j) {
      const __m512* q4 = k.plane + 4 * j;
      const __m512 ax = _mm512_mul_ps(q4[0], n.x), ay = _mm512_mul_ps(q4[1], n.y), az = _mm512_mul_ps(q4[2], n.z);
      const __m512 dist = _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(ax, ay), az), q4[3]);
      const __m512 sum = _mm512_add_ps(
          _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(_mm512_and_ps(ax, abs_mask), _mm512_and_ps(ay, abs_mask)),
                                      _mm512_and_ps(az, abs_mask)),
                        _mm512_and_ps(q4[3], abs_mask)),
          n.r);
      margin = _mm512_min_ps(_mm512_sub_ps(_mm512_and_ps(_mm512_add_ps(dist, n.r), abs_mask), _mm512_mul_ps(eps, sum)),
                             margin);
    }
  }
  const __m512 q = _mm512_mul_ps(n.e, k.s_over_tau);
  const __mmask16 live = _mm512_cmp_ps_mask(n.e, k.zero, _CMP_GT_OQ) &
                         _mm512_cmp_ps_mask(q, k.min_distance, _CMP_GT_OQ) & _mm512_test_epi32_mask(n.cc, n.cc);
  const __m512 dc = _mm512_sqrt_ps(n.d2);
  const __m512 kr = _mm512_add_ps(q, n.r);
  const __m512 sum = _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(_mm512_add_ps(dc, kr), _mm512_and_ps(n.x, abs_mask)),
                                                 _mm512_and_ps(n.y, abs_mask)),
                                   _mm512_and_ps(n.z, abs_mask));
  const __m512 error_margin = _mm512_sub_ps(_mm512_and_ps(_mm512_sub_ps(dc, kr), abs_mask), _mm512_mul_ps(eps, sum));
  return _mm512_mask_min_ps(margin, live, error_margin, margin);
}

// A chunk's selected nodes (`index`: each lane's node) to the output in index order, near its
// end with a masked store (never past it), and its refined nodes' child ranges to the next list.
// With kFront every lane not refined goes to the front too, the culled ones with kFlag (the
// scalar loop's front, lane by lane), and with slacks its slack beside it.
template <bool kFront>
FAS_RT_INLINE void storeChunk(const Constants512& k, const Nodes16& n, __mmask16 selected, __m512i index,
                              uint32_t* nodes, uint32_t capacity, uint32_t& count, Range* next,
                              uint32_t& next_count, const FrontOut& front, uint32_t& fronts,
                              __m512 slack = __m512()) {
  const uint32_t chosen_count = uint32_t(__builtin_popcount(selected));
  const __m512i chosen = _mm512_maskz_compress_epi32(selected, index);
  if (count + 16 <= capacity) _mm512_storeu_si512(nodes + count, chosen);
  else _mm512_mask_storeu_epi32(nodes + count, __mmask16((1u << chosen_count) - 1u), chosen);
  count += chosen_count;
  if (kFront) {
    const __mmask16 lanes = __mmask16(n.valid & ~n.refine);
    const __m512i tagged = _mm512_or_si512(index, _mm512_maskz_mov_epi32(__mmask16(n.valid & ~n.keep), k.flag));
    const uint32_t lane_count = uint32_t(__builtin_popcount(lanes));
    const __m512i entries = _mm512_maskz_compress_epi32(lanes, tagged);
    const bool room = fronts + 16 <= front.capacity;
    const __mmask16 tail = __mmask16((1u << lane_count) - 1u);
    if (room) _mm512_storeu_si512(front.entries + fronts, entries);
    else _mm512_mask_storeu_epi32(front.entries + fronts, tail, entries);
    if (front.slack) {
      const __m512 slacks = _mm512_maskz_compress_ps(lanes, slack);
      if (room) _mm512_storeu_ps(front.slack + fronts, slacks);
      else _mm512_mask_storeu_ps(front.slack + fronts, tail, slacks);
    }
    fronts += lane_count;
  }
  appendChildren16(k, n, n.refine, next, next_count);
}

// Each lane's parent (in `parent`) and the value its parent left in m.proj_cur beside the
// lane's range (the return value). The lanes' ranges are consecutive entries of the level
// list from m.range on: a lane's entry is m.range plus the number of parent changes up to it
// (a prefix sum over the lanes). Advances m past the chunk.
FAS_RT_INLINE __m512 parentValues16(const HierarchyView& v, uint32_t base, uint32_t lanes, MorphChunk& m,
                                    __m512i& parent) {
  const __mmask16 valid = __mmask16((1u << lanes) - 1u);
  parent = base + 16 <= v.node_count ? _mm512_loadu_si512(v.parent + base)
                                     : _mm512_maskz_loadu_epi32(valid, v.parent + base);
  const __m512i zero_i = _mm512_setzero_si512(), one_i = _mm512_set1_epi32(1);
  // Lane l's entry: `range` + the parent changes in lanes 0..l. A change at lane 0 moves
  // `range` itself, so that the window of sixteen entries from it covers every lane.
  const __m512i before = _mm512_alignr_epi32(parent, _mm512_set1_epi32(int(m.last_parent)), 15);
  __mmask16 change = _mm512_mask_cmpneq_epi32_mask(valid, parent, before);
  m.range += change & 1u;
  change = __mmask16(change & ~1u);
  __m512i rank = _mm512_maskz_mov_epi32(change, one_i);
  rank = _mm512_add_epi32(rank, _mm512_alignr_epi32(rank, zero_i, 15));
  rank = _mm512_add_epi32(rank, _mm512_alignr_epi32(rank, zero_i, 14));
  rank = _mm512_add_epi32(rank, _mm512_alignr_epi32(rank, zero_i, 12));
  rank = _mm512_add_epi32(rank, _mm512_alignr_epi32(rank, zero_i, 8));
  const __m512 pp = _mm512_permutexvar_ps(rank, _mm512_loadu_ps(m.proj_cur + m.range));
  m.range += uint32_t(__builtin_popcount(change));
  m.last_parent = v.parent[base + lanes - 1];
  return pp;
}

// The morph factors of sixteen nodes from their own and their parents' proj, as writeMorph():
// t = (pp - tau) / (pp - pn), NaN or negative -> 0, above 1 -> 1; 1 when pp <= pn and for
// roots (the lanes of `root`).
FAS_RT_INLINE __m512 morphFactor16(const Constants512& k, __m512 pp, __m512 pn, __m512 tau, __mmask16 root) {
  const __m512 one = _mm512_set1_ps(1.f);
  __m512 t = _mm512_div_ps(_mm512_sub_ps(pp, tau), _mm512_sub_ps(pp, pn));
  t = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(t, k.zero, _CMP_GE_OQ), t);
  t = _mm512_mask_mov_ps(t, _mm512_cmp_ps_mask(t, one, _CMP_GT_OQ), one);
  t = _mm512_mask_mov_ps(one, _mm512_cmp_ps_mask(pp, pn, _CMP_GT_OQ), t);
  return _mm512_mask_mov_ps(t, root, one);
}

// Parents and morph factors of a chunk's selected nodes (kMorph, MorphLists in
// select_internal.h), stored at out.parents / out.morph + count like the nodes; each lane's
// parent's proj from parentValues16. Returns the chunk's own proj (projected()'s operations),
// which the refined lanes pass to their children (zero when only parents are asked for).
FAS_RT_INLINE __m512 writeMorph16(const Constants512& k, const HierarchyView& v, const Nodes16& n, uint32_t base,
                                  uint32_t lanes, __mmask16 selected, uint32_t count, uint32_t capacity, float tau,
                                  CutOutput& out, MorphChunk& m) {
  __m512i parent;
  const __m512 pp = parentValues16(v, base, lanes, m, parent);

  const uint32_t chosen_count = uint32_t(__builtin_popcount(selected));
  const bool room = count + 16 <= capacity;
  const __mmask16 tail = __mmask16((1u << chosen_count) - 1u);
  if (out.parents) {
    const __m512i chosen = _mm512_maskz_compress_epi32(selected, parent);
    if (room) _mm512_storeu_si512(out.parents + count, chosen);
    else _mm512_mask_storeu_epi32(out.parents + count, tail, chosen);
  }
  if (!out.morph) return k.zero;
  // projected(): e * s / max(sqrt(d2) - r, kMinDistance), max written so that NaN passes.
  const __m512 dist = _mm512_max_ps(k.min_distance, _mm512_sub_ps(_mm512_sqrt_ps(n.d2), n.r));
  const __m512 pn = _mm512_div_ps(_mm512_mul_ps(n.e, k.scale), dist);
  if (!selected) return pn;
  const __m512 t = morphFactor16(k, pp, pn, _mm512_set1_ps(tau), _mm512_cmpeq_epi32_mask(parent, _mm512_set1_epi32(-1)));
  const __m512 chosen = _mm512_maskz_compress_ps(selected, t);
  if (room) _mm512_storeu_ps(out.morph + count, chosen);
  else _mm512_mask_storeu_ps(out.morph + count, tail, chosen);
  return pn;
}

// The cut's state while it walks the levels (one level list in, the next one out).
struct CutWalk {
  Range* cur;
  Range* next;
  uint32_t cur_count, next_count;
  uint32_t count, visited;
  float* proj_cur;
  float* proj_next;
  FrontOut front;
  uint32_t fronts;
};

// A run's chunks: selected nodes to the output (index order), refined nodes' child ranges to
// the next level list, with kMorph the parents and morph factors, with kFront the front.
// With kSlack (instead of kMorph: the same lists) each front entry's slack: the smaller of its
// own decision margin and its parent's, which the refined lanes leave beside their child
// ranges as kMorph leaves proj.
template <bool kCull, bool kMorph, bool kSlack, bool kFront>
FAS_RT_INLINE void cutRun512(const Constants512& k, const HierarchyView& v, CutOutput& out, const CutWalk& w,
                             uint32_t& count, uint32_t& next_count, uint32_t& fronts, const Run& run, MorphChunk& m,
                             bool want_proj) {
  static_assert(!(kMorph && kSlack), "morph output and slacks share the lists beside the ranges");
  static_assert(kFront || !kSlack, "slacks go beside a front");
  uint32_t* const nodes = out.nodes;
  const uint32_t capacity = out.capacity;
  for (uint32_t base = run.first; base < run.end; base += 16) {
    const Nodes16 n = evaluate16<kCull>(k, v, base, run.end, run.inside);
    const __mmask16 selected = __mmask16(n.keep & ~n.refine);
    const uint32_t lanes = run.end - base < 16 ? run.end - base : 16;
    if (kMorph) {
      const __m512 pn = writeMorph16(k, v, n, base, lanes, selected, count, capacity, out.threshold, out, m);
      // The refined nodes' proj beside their child ranges (whole vectors: kListSlack).
      if (want_proj && n.refine) _mm512_storeu_ps(w.proj_next + next_count, _mm512_maskz_compress_ps(n.refine, pn));
    }
    __m512 slack = k.zero;
    if (kSlack) {
      __m512i parent;
      const __m512 parent_margin = parentValues16(v, base, lanes, m, parent);
      const __m512 own = margin16<kCull>(k, n);
      // std::min(own, parent_margin), as fillSlacks.
      slack = _mm512_min_ps(parent_margin, own);
      if (n.refine) _mm512_storeu_ps(w.proj_next + next_count, _mm512_maskz_compress_ps(n.refine, own));
    }
    storeChunk<kFront>(k, n, selected, _mm512_add_epi32(_mm512_set1_epi32(int(base)), k.lane), nodes, capacity, count,
                       w.next, next_count, w.front, fronts, slack);
  }
}

// One level. kPair (no morph output): a run of at most eight nodes followed by another one
// shares a chunk with it (evaluatePair16), where a binary tree's or a sparse cut's short runs
// would each leave most lanes empty. Lanes, output and the next list stay in index order.
template <bool kCull, bool kMorph, bool kSlack, bool kFront, bool kPair>
FAS_RT_INLINE void cutLevel512(const Constants512& k, const HierarchyView& v, CutOutput& out, CutWalk& w,
                               bool want_proj) {
  static_assert(!(kPair && (kMorph || kSlack)), "morph output and slacks keep one run per chunk (its parent slots)");
  uint32_t* const nodes = out.nodes;
  const uint32_t capacity = out.capacity;
  const Range* const cur = w.cur;
  const uint32_t cur_count = w.cur_count;
  // The counters as locals: stores into the output (uint32_t too) cannot alias them.
  uint32_t count = w.count, next_count = w.next_count, visited = w.visited, fronts = w.fronts;
  bool carried = false;  // kPair: a run taken as a partner that did not fit, processed next
  Run carry{0, 0, false};
  for (uint32_t i = 0; i < cur_count; ++i) {
    MorphChunk m{w.proj_cur, i, 0};
    if ((kMorph || kSlack) && i + kPrefetchDistance < cur_count) prefetch(v.parent + cur[i + kPrefetchDistance].first);
    const Run run = carried ? carry : takeRun(cur, cur_count, i, v.bounds, v.error, v.child_count, v.first_child);
    carried = false;
    visited += run.end - run.first;
    if (kPair && run.end - run.first <= 8 && i + 1 < cur_count && (cur[i + 1].count & kIndex) <= 8 &&
        run.first + 8 <= v.node_count) {
      ++i;
      const Run second = takeRun(cur, cur_count, i, v.bounds, v.error, v.child_count, v.first_child);
      if (second.end - second.first <= 8 && second.first + 8 <= v.node_count) {
        visited += second.end - second.first;
        const __mmask16 inside = __mmask16((run.inside ? 0x00ffu : 0u) | (second.inside ? 0xff00u : 0u));
        const Nodes16 n = evaluatePair16<kCull>(k, v, run.first, run.end - run.first, second.first,
                                                second.end - second.first, inside);
        const __m512i index = _mm512_mask_blend_epi32(
            __mmask16(0xff00), _mm512_add_epi32(_mm512_set1_epi32(int(run.first)), k.lane),
            _mm512_add_epi32(_mm512_set1_epi32(int(second.first) - 8), k.lane));
        storeChunk<kFront>(k, n, __mmask16(n.keep & ~n.refine), index, nodes, capacity, count, w.next, next_count,
                           w.front, fronts);
        continue;
      }
      carry = second;  // it goes after this run, in the next iteration
      carried = true;
      --i;  // that iteration's ++i lands on second's last range again
    }
    if (kMorph || kSlack) m.last_parent = v.parent[run.first];
    cutRun512<kCull, kMorph, kSlack, kFront>(k, v, out, w, count, next_count, fronts, run, m, want_proj);
  }
  w.count = count, w.next_count = next_count, w.visited = visited, w.fronts = fronts;
}

// Levels whose ranges average at most this many nodes are cut with paired short runs: where
// ranges are longer (Igea's 1M cut) the pairing's extra tests cost more than it saves.
constexpr uint32_t kPairMaxMeanRange = 5;

template <bool kCull, bool kMorph, bool kSlack, bool kFront>
FAS_RT_TARGET Status cutLevels512(CutOutput& out, const HierarchyView& v, const Prepared& p, Range* list_a,
                                  Range* list_b, uint32_t limit, bool& over_limit, const MorphLists* lists,
                                  const FrontRequest* front) {
  CutWalk w{list_a, list_b, 1, 0, 0, 0, kMorph || kSlack ? lists->proj_a : nullptr,
            kMorph || kSlack ? lists->proj_b : nullptr,
            FrontOut{front ? front->entries : nullptr, v.leaf_count, kSlack ? front->slack : nullptr}, 0};
  w.cur[0] = Range{0, v.root_count};
  Constants512 k;
  initConstants(k, p);
  if (kMorph) w.proj_cur[0] = 0.f;         // the roots' range: no parent (their factor is 1)
  if (kSlack) w.proj_cur[0] = INFINITY;    // ... and no parent's margin
  const bool want_proj = kMorph && out.morph;

  over_limit = false;
  while (w.cur_count) {
    if (overLimit(w.count, w.cur, w.cur_count, kCull, limit)) {
      over_limit = true;
      out.visited = w.visited;
      return Status::Ok;
    }
    w.next_count = 0;
    bool pair = false;
    if (!kMorph && !kSlack) {
      uint64_t level_nodes = 0;
      for (uint32_t i = 0; i < w.cur_count; ++i) level_nodes += w.cur[i].count & kIndex;
      pair = level_nodes <= uint64_t(kPairMaxMeanRange) * w.cur_count;
    }
    if (kMorph || kSlack) cutLevel512<kCull, kMorph, kSlack, kFront, false>(k, v, out, w, want_proj);
    else if (pair) cutLevel512<kCull, false, false, kFront, true>(k, v, out, w, want_proj);
    else cutLevel512<kCull, false, false, kFront, false>(k, v, out, w, want_proj);
    std::swap(w.cur, w.next);
    if (kMorph || kSlack) std::swap(w.proj_cur, w.proj_next);
    w.cur_count = w.next_count;
  }
  out.count = w.count;
  out.visited = w.visited;
  if (kFront) *front->count = w.fronts;
  return Status::Ok;
}

// BucketPass (select_internal.h): the cut kernel's evaluation, then for the nodes to refine
// proj = e * scale / max(sqrt(d2) - r, kMinDistance) with projected()'s operations in its
// order (max written so that a NaN passes through as std::max lets it), so that the buckets
// are the bucket loop's, bit for bit; the bucket from proj's float bits.
template <bool kCull, bool kCountPass>
FAS_RT_TARGET void bucketPass512(BucketPass& s, const HierarchyView& v, const Prepared& p, Range* cur, Range* next) {
  cur[0] = Range{0, v.root_count};
  uint32_t cur_count = 1;
  uint32_t cap = s.cap, count = s.count, top = s.top, visited = 0;
  uint32_t* const nodes = s.nodes;
  uint64_t grown = s.visible_roots, check_at = s.budget;
  Constants512 k;
  initConstants(k, p);
  const __m512i reversed = _mm512_setr_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i top_bits = _mm512_set1_epi32(int(s.top_bits));
  const __m512i last_bucket = _mm512_set1_epi32(int(s.bucket_count - 1));
  const __m512i one = _mm512_set1_epi32(1);
  alignas(64) uint32_t bucket_of[16], growth_of[16], lanes_out[16];
  alignas(64) float keys_out[16];
  float* const keys = s.keys;

  while (cur_count) {
    uint32_t next_count = 0;
    for (uint32_t i = 0; i < cur_count; ++i) {
      const Run run = takeRun(cur, cur_count, i, v.bounds, v.error, v.child_count, v.first_child);
      visited += run.end - run.first;
      for (uint32_t base = run.first; base < run.end; base += 16) {
        const Nodes16 n = evaluate16<kCull>(k, v, base, run.end, run.inside);
        const __mmask16 selected = __mmask16(n.keep & ~n.refine);

        // Buckets of the nodes to refine (projected() and bucketIndex()).
        __mmask16 refined = 0, pending = 0;
        __m512i bucket = _mm512_setzero_si512();
        __m512 proj = k.zero;
        if (n.refine) {
          const __m512 dist = _mm512_max_ps(k.min_distance, _mm512_sub_ps(_mm512_sqrt_ps(n.d2), n.r));
          proj = _mm512_div_ps(_mm512_mul_ps(n.e, k.scale), dist);
          const __m512i bits = _mm512_castps_si512(proj);
          bucket = _mm512_min_epu32(_mm512_srli_epi32(_mm512_sub_epi32(top_bits, bits), int(kBucketShift)), last_bucket);
          bucket = _mm512_mask_mov_epi32(bucket, _mm512_cmpge_epu32_mask(bits, top_bits), _mm512_setzero_si512());
          const __mmask16 below = _mm512_cmplt_epu32_mask(bucket, _mm512_set1_epi32(int(cap)));
          refined = __mmask16(n.refine & below);
          pending = __mmask16(n.refine & ~below);
        }
        const __m512i index = _mm512_add_epi32(_mm512_set1_epi32(int(base)), k.lane);
        if (kCountPass) {
          if (refined) {
            _mm512_store_si512(bucket_of, bucket);
            _mm512_store_si512(growth_of, _mm512_sub_epi32(n.cc, one));
            addGrowth(s, refined, bucket_of, growth_of, grown);
          }
        } else {
          // Selected nodes up from count, pending ones down from top (the first one met
          // highest), each as one store unless near the other end.
          const uint32_t chosen_count = uint32_t(__builtin_popcount(selected));
          const __m512i chosen = _mm512_maskz_compress_epi32(selected, index);
          if (count + 16 <= top) _mm512_storeu_si512(nodes + count, chosen);
          else _mm512_mask_storeu_epi32(nodes + count, __mmask16((1u << chosen_count) - 1u), chosen);
          count += chosen_count;
          if (pending) {
            const uint32_t pending_count = uint32_t(__builtin_popcount(pending));
            const __mmask16 at_cap = _mm512_cmpeq_epi32_mask(bucket, _mm512_set1_epi32(int(cap)));
            const __m512i tagged = _mm512_or_si512(index, _mm512_maskz_mov_epi32(at_cap, k.flag));
            const __m512i down = _mm512_permutexvar_epi32(reversed, _mm512_maskz_compress_epi32(pending, tagged));
            const __m512 keys_down = _mm512_permutexvar_ps(reversed, _mm512_maskz_compress_ps(pending, proj));
            // Lane 15 - j holds the j-th pending node: stored at top - 1 - j, its proj beside it.
            if (top >= count + 16) {
              _mm512_storeu_si512(nodes + top - 16, down);
              _mm512_storeu_ps(keys + top - 16, keys_down);
            } else {  // next to the selected nodes: only the pending lanes
              _mm512_store_si512(lanes_out, down);
              _mm512_store_ps(keys_out, keys_down);
              for (uint32_t j = 0; j < pending_count; ++j) {
                nodes[top - 1 - j] = lanes_out[15 - j];
                keys[top - 1 - j] = keys_out[15 - j];
              }
            }
            top -= pending_count;
          }
        }
        if (refined) appendChildren16(k, n, refined, next, next_count);
        if (kCountPass) lowerCap(s, cap, grown, check_at);
        if (!kCountPass && s.verify && refined) {
          grown += uint32_t(_mm512_mask_reduce_add_epi32(refined, _mm512_sub_epi32(n.cc, one)));
          if (verifyFails(s, grown, visited)) return;
        }
      }
    }
    Range* swap = cur;
    cur = next;
    next = swap;
    cur_count = next_count;
  }
  s.cap = cap;
  s.count = count;
  s.top = top;
  s.visited += visited;
}

}  // namespace

void bucketPassAvx512(BucketPass& s, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                      bool count_pass) {
  if (p.cull) return count_pass ? bucketPass512<true, true>(s, v, p, list_a, list_b)
                                : bucketPass512<true, false>(s, v, p, list_a, list_b);
  return count_pass ? bucketPass512<false, true>(s, v, p, list_a, list_b)
                    : bucketPass512<false, false>(s, v, p, list_a, list_b);
}

Status cutFromRootsAvx512(CutOutput& out, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                          uint32_t limit, bool& over_limit, const MorphLists* morph, const FrontRequest* front) {
  // Each output a template flag, so that the plain cut carries none of the others' work.
  if (front && front->slack)
    return p.cull ? cutLevels512<true, false, true, true>(out, v, p, list_a, list_b, limit, over_limit, front->lists, front)
                  : cutLevels512<false, false, true, true>(out, v, p, list_a, list_b, limit, over_limit, front->lists, front);
  if (front && morph)
    return p.cull ? cutLevels512<true, true, false, true>(out, v, p, list_a, list_b, limit, over_limit, morph, front)
                  : cutLevels512<false, true, false, true>(out, v, p, list_a, list_b, limit, over_limit, morph, front);
  if (front)
    return p.cull ? cutLevels512<true, false, false, true>(out, v, p, list_a, list_b, limit, over_limit, nullptr, front)
                  : cutLevels512<false, false, false, true>(out, v, p, list_a, list_b, limit, over_limit, nullptr, front);
  if (morph)
    return p.cull ? cutLevels512<true, true, false, false>(out, v, p, list_a, list_b, limit, over_limit, morph, nullptr)
                  : cutLevels512<false, true, false, false>(out, v, p, list_a, list_b, limit, over_limit, morph, nullptr);
  return p.cull ? cutLevels512<true, false, false, false>(out, v, p, list_a, list_b, limit, over_limit, nullptr, nullptr)
                : cutLevels512<false, false, false, false>(out, v, p, list_a, list_b, limit, over_limit, nullptr, nullptr);
}

// Four (x, y, z, r) records, of the nodes idx[0..3], as one vector (a bounds vector's layout).
FAS_RT_INLINE __m512 records4(const float* bounds, const uint32_t* idx) {
  __m512 b = _mm512_castps128_ps512(_mm_loadu_ps(bounds + 4 * size_t(idx[0])));
  b = _mm512_insertf32x4(b, _mm_loadu_ps(bounds + 4 * size_t(idx[1])), 1);
  b = _mm512_insertf32x4(b, _mm_loadu_ps(bounds + 4 * size_t(idx[2])), 2);
  return _mm512_insertf32x4(b, _mm_loadu_ps(bounds + 4 * size_t(idx[3])), 3);
}

// projected() (select_internal.h) of sixteen nodes whose bounds records are b0-b3 and errors e.
FAS_RT_INLINE __m512 projected16(const Constants512& k, __m512 b0, __m512 b1, __m512 b2, __m512 b3, __m512 e) {
  __m512 x, y, z, r;
  transpose16(k, b0, b1, b2, b3, x, y, z, r);
  const __m512 dx = _mm512_sub_ps(x, k.ex), dy = _mm512_sub_ps(y, k.ey), dz = _mm512_sub_ps(z, k.ez);
  const __m512 d2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), _mm512_mul_ps(dz, dz));
  // max written so that NaN passes, as std::max(x, kMinDistance) does.
  const __m512 dist = _mm512_max_ps(k.min_distance, _mm512_sub_ps(_mm512_sqrt_ps(d2), r));
  return _mm512_div_ps(_mm512_mul_ps(e, k.scale), dist);
}

// writeMorph() (select.cpp) sixteen entries at a time. The output of a coherent update is in
// front order, where node indices mostly ascend in runs of siblings and neighbouring subtrees
// (on Igea's 1M cut 82% of the groups of eight are consecutive nodes): such a chunk takes
// whole-vector loads; any other, one load per record. Each distinct parent of a chunk is
// projected once, in lane order (parents of consecutive entries repeat): the lanes take theirs
// by the rank of their parent among the chunk's changes of parent, as parentValues16 does.
FAS_RT_TARGET uint32_t writeMorphAvx512(CutOutput& out, const HierarchyView& v, const Prepared& p) {
  Constants512 k;
  initConstants(k, p);
  const uint32_t count = out.count - out.count % 16;
  const __m512 one = _mm512_set1_ps(1.f), tau = _mm512_set1_ps(out.threshold);
  const __m512i no_node = _mm512_set1_epi32(-1), zero_i = _mm512_setzero_si512(), one_i = _mm512_set1_epi32(1);
  alignas(64) uint32_t idx[16];
  uint32_t last_parent = kNoNode;  // the previous chunk's last lane's parent and its projection
  __m512 last_pp = one;
  const bool per_lane = v.node_count >= kMorphPerLaneNodes;
  for (uint32_t i = 0; i < count; i += 16) {
    if (i + kMorphAhead + 16 <= count) prefetchMorphEntries(v, out.nodes + i, 16, per_lane);
    const __m512i n = _mm512_loadu_si512(out.nodes + i);
    const uint32_t first = out.nodes[i];
    const bool run = _mm512_cmpeq_epi32_mask(n, _mm512_add_epi32(_mm512_set1_epi32(int(first)), k.lane)) == 0xffff;
    __m512i parent;
    __m512 e, b0, b1, b2, b3;
    if (run) {
      parent = _mm512_loadu_si512(v.parent + first);
      if (!out.morph) {
        _mm512_storeu_si512(out.parents + i, parent);
        continue;
      }
      const float* b = v.bounds + 4 * size_t(first);
      e = _mm512_loadu_ps(v.error + first);
      b0 = _mm512_loadu_ps(b), b1 = _mm512_loadu_ps(b + 16), b2 = _mm512_loadu_ps(b + 32), b3 = _mm512_loadu_ps(b + 48);
    } else {
      // One load per lane (gathers were no faster here, and are slow on CPUs with the gather
      // data sampling mitigation).
      alignas(64) uint32_t lane_parent[16];
      alignas(64) float lane_error[16];
      const uint32_t* const at = out.nodes + i;
      for (int l = 0; l < 16; ++l) lane_parent[l] = v.parent[at[l]];
      parent = _mm512_load_si512(lane_parent);
      if (!out.morph) {
        _mm512_storeu_si512(out.parents + i, parent);
        continue;
      }
      for (int l = 0; l < 16; ++l) lane_error[l] = v.error[at[l]];
      e = _mm512_load_ps(lane_error);
      _mm512_store_si512(idx, n);
      b0 = records4(v.bounds, idx), b1 = records4(v.bounds, idx + 4);
      b2 = records4(v.bounds, idx + 8), b3 = records4(v.bounds, idx + 12);
    }
    if (out.parents) _mm512_storeu_si512(out.parents + i, parent);
    const __m512 pn = projected16(k, b0, b1, b2, b3, e);

    // The chunk's distinct parents, in lane order: the lanes whose parent is not the previous
    // lane's (lane 0 against the previous chunk's last).
    const __mmask16 is_root = _mm512_cmpeq_epi32_mask(parent, no_node);
    const __m512i before = _mm512_alignr_epi32(parent, _mm512_set1_epi32(int(last_parent)), 15);
    const __mmask16 change = _mm512_cmpneq_epi32_mask(parent, before);
    const uint32_t changes = uint32_t(__builtin_popcount(change));
    __m512 pp = last_pp;
    if (changes) {
      // Lanes past the distinct parents are zero (node 0), and so are roots: their factor is
      // 1 whatever pp is.
      _mm512_store_si512(idx, _mm512_maskz_compress_epi32(change, _mm512_mask_mov_epi32(parent, is_root, zero_i)));
      __m512 q0, q1 = k.zero, q2 = k.zero, q3 = k.zero;
      __m512 pe;
      if (changes <= 4) {  // the common case: sixteen siblings or a few sibling groups
        q0 = records4(v.bounds, idx);
        pe = _mm512_castps128_ps512(_mm_setr_ps(v.error[idx[0]], v.error[idx[1]], v.error[idx[2]], v.error[idx[3]]));
      } else {
        q0 = records4(v.bounds, idx), q1 = records4(v.bounds, idx + 4);
        q2 = records4(v.bounds, idx + 8), q3 = records4(v.bounds, idx + 12);
        alignas(64) float parent_error[16];
        for (int l = 0; l < 16; ++l) parent_error[l] = v.error[idx[l]];
        pe = _mm512_load_ps(parent_error);
      }
      const __m512 proj = projected16(k, q0, q1, q2, q3, pe);
      // Lane l's parent is distinct parent number (changes in lanes 0..l) - 1, or the previous
      // chunk's when lane 0 did not change.
      __m512i rank = _mm512_maskz_mov_epi32(change, one_i);
      rank = _mm512_add_epi32(rank, _mm512_alignr_epi32(rank, zero_i, 15));
      rank = _mm512_add_epi32(rank, _mm512_alignr_epi32(rank, zero_i, 14));
      rank = _mm512_add_epi32(rank, _mm512_alignr_epi32(rank, zero_i, 12));
      rank = _mm512_add_epi32(rank, _mm512_alignr_epi32(rank, zero_i, 8));
      if (change & 1u) {
        pp = _mm512_permutexvar_ps(_mm512_sub_epi32(rank, one_i), proj);
      } else {  // lanes before the first change keep the previous chunk's value (rank 0)
        const __m512 shifted = _mm512_castsi512_ps(
            _mm512_alignr_epi32(_mm512_castps_si512(proj), _mm512_castps_si512(last_pp), 15));
        pp = _mm512_permutexvar_ps(rank, shifted);
      }
      last_parent = uint32_t(_mm_extract_epi32(_mm512_extracti32x4_epi32(parent, 3), 3));
      last_pp = _mm512_permutexvar_ps(_mm512_set1_epi32(15), pp);
    }
    _mm512_storeu_ps(out.morph + i, morphFactor16(k, pp, pn, tau, is_root));
  }
  return count;
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

// The coherent update's copy of kept entries (KeptCopy, select_internal.h): the scalar loop's
// test (slack - motion > 0 and index < node_count) on sixteen entries, the selected ones
// packed with compress.
FAS_RT_TARGET uint32_t copyKeptAvx512(const KeptCopy& c, uint32_t i, uint32_t end, uint32_t& fronts,
                                      uint32_t& selected) {
  const __m512 motion = _mm512_set1_ps(c.motion), zero = _mm512_setzero_ps();
  const __m512i index_mask = _mm512_set1_epi32(int(kIndex)), flag = _mm512_set1_epi32(int(kFlag));
  const __m512i node_count = _mm512_set1_epi32(int(c.view->node_count));
  uint32_t f = fronts, s = selected;
  while (i + 16 <= end) {
    const __m512 left = _mm512_sub_ps(_mm512_loadu_ps(c.in_slack + i), motion);
    const __m512i entry = _mm512_loadu_si512(c.in_front + i);
    const __mmask16 ok = _mm512_cmp_ps_mask(left, zero, _CMP_GT_OQ) &
                         _mm512_cmplt_epu32_mask(_mm512_and_si512(entry, index_mask), node_count);
    const __mmask16 take = ok == 0xffff ? ok : __mmask16((1u << __builtin_ctz(~uint32_t(ok))) - 1u);
    const __mmask16 chosen = _mm512_mask_testn_epi32_mask(take, entry, flag);
    // The front and the output have room for end - i >= 16 entries: whole vectors fit. Lanes
    // past a stop are stored too; the entries that follow overwrite them (or they lie past the
    // count).
    _mm512_storeu_si512(c.front_out + f, entry);
    _mm512_storeu_ps(c.slack_out + f, left);
    _mm512_storeu_si512(c.nodes_out + s, _mm512_maskz_compress_epi32(chosen, entry));
    f += uint32_t(__builtin_popcount(take));
    s += uint32_t(__builtin_popcount(chosen));
    if (take != 0xffff) {
      i += uint32_t(__builtin_popcount(take));
      break;
    }
    // The due entries ahead, fetched only after a whole vector was copied: where they are
    // dense the copy stops at each of them, and fetching here would repeat at every stop
    // (the scalar loop's prefetch covers them).
    if (i + kDueAhead + 16 <= c.in_count) {
      const __m512 ahead = _mm512_sub_ps(_mm512_loadu_ps(c.in_slack + i + kDueAhead), motion);
      prefetchDueEntries(c, i + kDueAhead, _mm512_cmp_ps_mask(ahead, zero, _CMP_NGT_UQ));
    }
    i += 16;
  }
  fronts = f;
  selected = s;
  return i;
}

#undef FAS_RT_INLINE
#undef FAS_RT_TARGET
#endif

}  // namespace detail
}  // namespace rt
}  // namespace fas
