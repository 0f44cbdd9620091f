// The from-roots cut and the parents / morph factors, eight nodes at a time with AVX2.
// x86-64 with GCC or Clang only: the kernels are compiled for AVX2 by a function attribute
// and chosen at run time (select.cpp), so the library still runs on any x86-64 CPU, and
// elsewhere the scalar loops do the work.
//
// Cut: a level's consecutive sibling ranges are merged into runs, and each run is taken in
// chunks of eight: contiguous loads of error, child count and first child, the bounds
// transposed from (x, y, z, r) records into four vectors, the refine and frustum tests as in
// select.cpp (the same float operations in the same order; the runtime is built with
// -ffp-contract=off, so neither side fuses them into FMA and decisions are bit-identical),
// then the selected nodes and the refined nodes' child ranges are packed with a lookup-table
// permute and stored as whole vectors (the output keeps a scalar tail near its end; level
// lists have kListSlack ranges of room).
// The cut also writes the parents and morph factors beside the nodes (MorphLists,
// select_internal.h). Morph pass (for the other cuts): the projected errors of eight selected
// nodes and of their parents (records gathered by index and transposed), with the clamps of
// writeMorph as blends.
// Budget: the fast-start passes (BucketPass, select_internal.h), with the cut's chunk
// evaluation (evaluate8) and child-range append.
// Coherent update: the copy of the front's kept entries (KeptCopy, select_internal.h).

#include "select_internal.h"

#include <cstring>

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
#define FAS_RT_AVX2 1
#include <immintrin.h>
#endif

namespace fas {
namespace rt {
namespace detail {

#ifndef FAS_RT_AVX2

bool avx2Available() { return false; }
// Never called: avx2Available() is false.
Status cutFromRootsAvx2(CutOutput&, const HierarchyView&, const Prepared&, Range*, Range*, uint32_t, bool&,
                        const MorphLists*, const FrontRequest*) {
  return Status::BadParams;
}
uint32_t writeMorphAvx2(CutOutput&, const HierarchyView&, const Prepared&) { return 0; }
uint32_t copyKeptAvx2(const KeptCopy&, uint32_t i, uint32_t, uint32_t&, uint32_t&) { return i; }
void bucketPassAvx2(BucketPass&, const HierarchyView&, const Prepared&, Range*, Range*, bool) {}

#else

namespace {

// After the transpose of the bounds, lane i of the vectors holds node kLaneNode[i] of the chunk.
constexpr int kLaneNode[8] = {0, 2, 4, 6, 1, 3, 5, 7};

struct Tables {
  uint8_t by_node[256];      // movemask over transposed lanes -> the same bits by node
  uint8_t compress[256][8];  // the set bits of a mask, lowest first, then zeros
  uint8_t rank[256][8];      // the set bits of a mask at or below each lane
  constexpr Tables() : by_node(), compress(), rank() {
    for (int m = 0; m < 256; ++m) {
      int nodes = 0, k = 0;
      for (int i = 0; i < 8; ++i) {
        if (m >> i & 1) {
          nodes |= 1 << kLaneNode[i];
          compress[m][k++] = uint8_t(i);
        }
        rank[m][i] = uint8_t(k);
      }
      by_node[m] = uint8_t(nodes);
    }
  }
};
constexpr Tables kTables;

#define FAS_RT_TARGET __attribute__((target("avx2,popcnt")))

FAS_RT_TARGET inline __m256i compressPermutation(unsigned mask) {
  return _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kTables.compress[mask])));
}

FAS_RT_TARGET inline __m256i loadu(const uint32_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
FAS_RT_TARGET inline __m256i maskload(const uint32_t* p, __m256i mask) {
  return _mm256_maskload_epi32(reinterpret_cast<const int*>(p), mask);
}

// Eight (x, y, z, r) records -> x, y, z, r vectors, lane i from record idx[i].
FAS_RT_TARGET inline void loadSpheres(const float* bounds, const uint32_t* idx, __m256& x, __m256& y, __m256& z,
                                      __m256& r) {
  auto record = [&](int i) { return _mm_loadu_ps(bounds + 4 * size_t(idx[i])); };
  const __m256 b0 = _mm256_insertf128_ps(_mm256_castps128_ps256(record(0)), record(4), 1);
  const __m256 b1 = _mm256_insertf128_ps(_mm256_castps128_ps256(record(1)), record(5), 1);
  const __m256 b2 = _mm256_insertf128_ps(_mm256_castps128_ps256(record(2)), record(6), 1);
  const __m256 b3 = _mm256_insertf128_ps(_mm256_castps128_ps256(record(3)), record(7), 1);
  const __m256 t0 = _mm256_unpacklo_ps(b0, b1), t1 = _mm256_unpackhi_ps(b0, b1);
  const __m256 t2 = _mm256_unpacklo_ps(b2, b3), t3 = _mm256_unpackhi_ps(b2, b3);
  x = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
  y = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  z = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
  r = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
}

// projected() (select_internal.h) of the nodes idx[0..7] with errors e: e * s / max(|c - eye| - r,
// kMinDistance), the max written so that NaN passes, as std::max does.
FAS_RT_TARGET inline __m256 projected8(const float* bounds, const uint32_t* idx, __m256 e, const Prepared& p) {
  __m256 x, y, z, r;
  loadSpheres(bounds, idx, x, y, z, r);
  const __m256 dx = _mm256_sub_ps(x, _mm256_set1_ps(p.eye[0])), dy = _mm256_sub_ps(y, _mm256_set1_ps(p.eye[1])),
               dz = _mm256_sub_ps(z, _mm256_set1_ps(p.eye[2]));
  const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
  const __m256 d = _mm256_max_ps(_mm256_set1_ps(kMinDistance), _mm256_sub_ps(_mm256_sqrt_ps(d2), r));
  return _mm256_div_ps(_mm256_mul_ps(e, _mm256_set1_ps(p.scale)), d);
}

// The morph factors of eight nodes from their own and their parents' proj, as writeMorph():
// t = (pp - tau) / (pp - pn), NaN or negative -> 0, above 1 -> 1; 1 when pp <= pn and for
// roots (the lanes set in `root`).
FAS_RT_TARGET inline __m256 morphFactor8(__m256 pp, __m256 pn, __m256 tau, __m256i root) {
  const __m256 one = _mm256_set1_ps(1.f);
  __m256 t = _mm256_div_ps(_mm256_sub_ps(pp, tau), _mm256_sub_ps(pp, pn));
  t = _mm256_and_ps(t, _mm256_cmp_ps(t, _mm256_setzero_ps(), _CMP_GE_OQ));
  t = _mm256_blendv_ps(t, one, _mm256_cmp_ps(t, one, _CMP_GT_OQ));
  t = _mm256_blendv_ps(one, t, _mm256_cmp_ps(pp, pn, _CMP_GT_OQ));
  return _mm256_blendv_ps(t, one, _mm256_castsi256_ps(root));
}

}  // namespace

bool avx2Available() {
  // Checks the OS's AVX state too; __builtin_cpu_init makes it safe before static constructors.
  static const bool available = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
  }();
  return available;
}

namespace {

#define FAS_RT_INLINE FAS_RT_TARGET inline __attribute__((always_inline))

// The view's constants in registers, for both kernels.
struct Constants256 {
  __m256 ex, ey, ez, s_over_tau, min_distance, scale, zero, sign;
  __m256i lane, to_lanes, bit, flag, zero_i, ones;
  // Node of each float of a bounds vector (two records of four floats).
  __m256i record_node[4];
  __m256 plane[24];
};

FAS_RT_INLINE void initConstants(Constants256& k, const Prepared& p) {
  k.ex = _mm256_set1_ps(p.eye[0]), k.ey = _mm256_set1_ps(p.eye[1]), k.ez = _mm256_set1_ps(p.eye[2]);
  k.s_over_tau = _mm256_set1_ps(p.s_over_tau), k.min_distance = _mm256_set1_ps(kMinDistance);
  k.scale = _mm256_set1_ps(p.scale);
  k.zero = _mm256_setzero_ps(), k.sign = _mm256_set1_ps(-0.f);
  k.lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  k.to_lanes = _mm256_setr_epi32(kLaneNode[0], kLaneNode[1], kLaneNode[2], kLaneNode[3], kLaneNode[4], kLaneNode[5],
                                 kLaneNode[6], kLaneNode[7]);
  k.bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  k.flag = _mm256_set1_epi32(int(kFlag));
  k.zero_i = _mm256_setzero_si256(), k.ones = _mm256_set1_epi32(-1);
  k.record_node[0] = _mm256_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1);
  k.record_node[1] = _mm256_setr_epi32(2, 2, 2, 2, 3, 3, 3, 3);
  k.record_node[2] = _mm256_setr_epi32(4, 4, 4, 4, 5, 5, 5, 5);
  k.record_node[3] = _mm256_setr_epi32(6, 6, 6, 6, 7, 7, 7, 7);
  for (int j = 0; j < 24; ++j) k.plane[j] = _mm256_set1_ps(p.cull ? p.planes[j] : 0.f);
}

// Up to eight nodes [base, end) of a run: loaded and transposed, with needsRefine() and
// frustumTest() (select_internal.h). Vectors el, r, d2 and inside are in kLaneNode order, cc
// and fc and the masks in node order.
struct Nodes8 {
  __m256 x, y, z, el, r, d2;
  __m256i cc, ccl, fc, inside;
  unsigned refine;    // visible and needs refinement
  unsigned selected;  // visible and needs none
  unsigned valid;     // lanes of the run
  unsigned kept;      // visible
  bool range_inside, test_planes;
};

FAS_RT_INLINE Nodes8 evaluate8(const Constants256& k, const HierarchyView& v, uint32_t base, uint32_t end,
                               bool range_inside, bool cull) {
  Nodes8 n;
  n.range_inside = range_inside;
  n.test_planes = cull && !range_inside;
  const uint32_t lanes = end - base < 8 ? end - base : 8;
  const __m256i valid = _mm256_cmpgt_epi32(_mm256_set1_epi32(int(lanes)), k.lane);
  const float* b = v.bounds + 4 * size_t(base);
  __m256 e, b0, b1, b2, b3;
  if (base + 8 <= v.node_count) {  // lanes past the range read other nodes, ignored below
    e = _mm256_loadu_ps(v.error + base);
    n.cc = loadu(v.child_count + base);
    n.fc = loadu(v.first_child + base);
    b0 = _mm256_loadu_ps(b), b1 = _mm256_loadu_ps(b + 8), b2 = _mm256_loadu_ps(b + 16), b3 = _mm256_loadu_ps(b + 24);
  } else {  // the arrays end inside this vector: read only the range
    const __m256i count_v = _mm256_set1_epi32(int(lanes));
    e = _mm256_maskload_ps(v.error + base, valid);
    n.cc = maskload(v.child_count + base, valid);
    n.fc = maskload(v.first_child + base, valid);
    b0 = _mm256_maskload_ps(b, _mm256_cmpgt_epi32(count_v, k.record_node[0]));
    b1 = _mm256_maskload_ps(b + 8, _mm256_cmpgt_epi32(count_v, k.record_node[1]));
    b2 = _mm256_maskload_ps(b + 16, _mm256_cmpgt_epi32(count_v, k.record_node[2]));
    b3 = _mm256_maskload_ps(b + 24, _mm256_cmpgt_epi32(count_v, k.record_node[3]));
  }
  // (x, y, z, r) records -> x, y, z, r vectors in kLaneNode order.
  const __m256 t0 = _mm256_unpacklo_ps(b0, b1), t1 = _mm256_unpackhi_ps(b0, b1);
  const __m256 t2 = _mm256_unpacklo_ps(b2, b3), t3 = _mm256_unpackhi_ps(b2, b3);
  const __m256 x = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 y = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 z = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
  n.r = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
  n.x = x, n.y = y, n.z = z;
  n.el = _mm256_permutevar8x32_ps(e, k.to_lanes);
  const __m256i ccl = _mm256_permutevar8x32_epi32(n.cc, k.to_lanes);
  n.ccl = ccl;
  __m256i keep = _mm256_permutevar8x32_epi32(valid, k.to_lanes);

  // needsRefine(): (e > 0) & (q > kMinDistance) & (|c - eye|^2 < (q + r)^2) & (cc != 0).
  const __m256 q = _mm256_mul_ps(n.el, k.s_over_tau);
  const __m256 dx = _mm256_sub_ps(x, k.ex), dy = _mm256_sub_ps(y, k.ey), dz = _mm256_sub_ps(z, k.ez);
  n.d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
  const __m256 kr = _mm256_add_ps(q, n.r);
  __m256 refine = _mm256_and_ps(_mm256_cmp_ps(n.el, k.zero, _CMP_GT_OQ), _mm256_cmp_ps(q, k.min_distance, _CMP_GT_OQ));
  refine = _mm256_and_ps(refine, _mm256_cmp_ps(n.d2, _mm256_mul_ps(kr, kr), _CMP_LT_OQ));

  // frustumTest(): culled if outside one plane, inside if no plane cuts the sphere.
  n.inside = range_inside ? k.ones : k.zero_i;
  if (n.test_planes) {
    const __m256 neg_r = _mm256_xor_ps(n.r, k.sign);
    __m256 culled = k.zero, partial = k.zero;
    for (int j = 0; j < 6; ++j) {
      const __m256* q4 = k.plane + 4 * j;
      const __m256 dist = _mm256_add_ps(
          _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(q4[0], x), _mm256_mul_ps(q4[1], y)), _mm256_mul_ps(q4[2], z)), q4[3]);
      culled = _mm256_or_ps(culled, _mm256_cmp_ps(dist, neg_r, _CMP_LT_OQ));
      partial = _mm256_or_ps(partial, _mm256_cmp_ps(dist, n.r, _CMP_LT_OQ));
    }
    keep = _mm256_andnot_si256(_mm256_castps_si256(culled), keep);
    n.inside = _mm256_andnot_si256(_mm256_castps_si256(partial), k.ones);
  }
  const __m256i refine_i =
      _mm256_and_si256(_mm256_castps_si256(refine), _mm256_andnot_si256(_mm256_cmpeq_epi32(ccl, k.zero_i), keep));
  const __m256i select_i = _mm256_andnot_si256(refine_i, keep);
  n.refine = kTables.by_node[_mm256_movemask_ps(_mm256_castsi256_ps(refine_i))];
  n.selected = kTables.by_node[_mm256_movemask_ps(_mm256_castsi256_ps(select_i))];
  n.valid = (1u << lanes) - 1u;
  n.kept = kTables.by_node[_mm256_movemask_ps(_mm256_castsi256_ps(keep))];
  return n;
}

// decisionMargin() (select.cpp) of eight nodes, in node order: the same operations in the
// same order, lane by lane, each min written so that a NaN candidate leaves the margin as
// std::min does.
FAS_RT_INLINE __m256 margin8(const Constants256& k, const Nodes8& n, bool cull) {
  const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff)), eps = _mm256_set1_ps(1e-5f);
  __m256 margin = _mm256_set1_ps(INFINITY);
  if (cull) {
    for (int j = 0; j < 6; ++j) {
      const __m256* q4 = k.plane + 4 * j;
      const __m256 ax = _mm256_mul_ps(q4[0], n.x), ay = _mm256_mul_ps(q4[1], n.y), az = _mm256_mul_ps(q4[2], n.z);
      const __m256 dist = _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(ax, ay), az), q4[3]);
      const __m256 sum = _mm256_add_ps(
          _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_and_ps(ax, abs_mask), _mm256_and_ps(ay, abs_mask)),
                                      _mm256_and_ps(az, abs_mask)),
                        _mm256_and_ps(q4[3], abs_mask)),
          n.r);
      margin = _mm256_min_ps(_mm256_sub_ps(_mm256_and_ps(_mm256_add_ps(dist, n.r), abs_mask), _mm256_mul_ps(eps, sum)),
                             margin);
    }
  }
  const __m256 q = _mm256_mul_ps(n.el, k.s_over_tau);
  const __m256 live = _mm256_and_ps(
      _mm256_and_ps(_mm256_cmp_ps(n.el, k.zero, _CMP_GT_OQ), _mm256_cmp_ps(q, k.min_distance, _CMP_GT_OQ)),
      _mm256_castsi256_ps(_mm256_andnot_si256(_mm256_cmpeq_epi32(n.ccl, k.zero_i), k.ones)));
  const __m256 dc = _mm256_sqrt_ps(n.d2);
  const __m256 kr = _mm256_add_ps(q, n.r);
  const __m256 sum = _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_add_ps(dc, kr), _mm256_and_ps(n.x, abs_mask)),
                                                 _mm256_and_ps(n.y, abs_mask)),
                                   _mm256_and_ps(n.z, abs_mask));
  const __m256 error_margin = _mm256_sub_ps(_mm256_and_ps(_mm256_sub_ps(dc, kr), abs_mask), _mm256_mul_ps(eps, sum));
  margin = _mm256_blendv_ps(margin, _mm256_min_ps(error_margin, margin), live);
  const __m256i to_nodes = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);  // inverse of to_lanes
  return _mm256_permutevar8x32_ps(margin, to_nodes);
}

// Child ranges of the `refined` nodes (node-order bits), in index order, with their inside
// flag. Whole vectors: the level lists keep kListSlack ranges of room.
FAS_RT_INLINE void appendChildren8(const Constants256& k, const Nodes8& n, unsigned refined, Range* next,
                                   uint32_t& next_count) {
  __m256i flags = n.range_inside ? k.flag : k.zero_i;
  if (n.test_planes) {
    const unsigned inside_nodes = kTables.by_node[_mm256_movemask_ps(_mm256_castsi256_ps(n.inside))];
    const __m256i has = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(int(inside_nodes)), k.bit), k.bit);
    flags = _mm256_and_si256(has, k.flag);
  }
  const __m256i perm = compressPermutation(refined);
  const __m256i f = _mm256_permutevar8x32_epi32(n.fc, perm);
  const __m256i c = _mm256_permutevar8x32_epi32(_mm256_or_si256(n.cc, flags), perm);
  const __m256i lo = _mm256_unpacklo_epi32(f, c), hi = _mm256_unpackhi_epi32(f, c);
  __m256i* dst = reinterpret_cast<__m256i*>(next + next_count);
  _mm256_storeu_si256(dst, _mm256_permute2x128_si256(lo, hi, 0x20));
  _mm256_storeu_si256(dst + 1, _mm256_permute2x128_si256(lo, hi, 0x31));
  next_count += uint32_t(__builtin_popcount(refined));
}

// BucketPass (select_internal.h): the cut kernel's evaluation, then for the nodes to refine
// proj = e * scale / max(sqrt(d2) - r, kMinDistance) with projected()'s operations in its
// order (max written so that a NaN passes through as std::max lets it), so that the buckets
// are the bucket loop's, bit for bit; the bucket from proj's float bits.
template <bool kCountPass>
FAS_RT_TARGET void bucketPass256(BucketPass& s, const HierarchyView& v, const Prepared& p, Range* cur, Range* next) {
  cur[0] = Range{0, v.root_count};
  uint32_t cur_count = 1;
  uint32_t cap = s.cap, count = s.count, top = s.top, visited = 0;
  uint32_t* const nodes = s.nodes;
  uint64_t grown = s.visible_roots, check_at = s.budget;
  Constants256 k;
  initConstants(k, p);
  const __m256i to_nodes = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);  // inverse of to_lanes
  const __m256i reversed = _mm256_setr_epi32(7, 6, 5, 4, 3, 2, 1, 0);
  const __m256i one = _mm256_set1_epi32(1);
  const __m256i top_bits = _mm256_set1_epi32(int(s.top_bits));
  const __m256i last_bucket = _mm256_set1_epi32(int(s.bucket_count - 1));
  alignas(32) uint32_t bucket_of[8], growth_of[8], lanes_out[8];
  alignas(32) float keys_out[8];
  float* const keys = s.keys;

  while (cur_count) {
    uint32_t next_count = 0;
    for (uint32_t i = 0; i < cur_count; ++i) {
      const Run run = takeRun(cur, cur_count, i, v.bounds, v.error, v.child_count, v.first_child);
      visited += run.end - run.first;
      for (uint32_t base = run.first; base < run.end; base += 8) {
        const Nodes8 n = evaluate8(k, v, base, run.end, run.inside, p.cull);

        // Buckets of the nodes to refine (projected() and bucketIndex()), in node order.
        unsigned refined = 0, pending = 0;
        __m256i bucket = k.zero_i;
        __m256 proj = _mm256_setzero_ps();  // in the lanes' order, as n.el
        if (n.refine) {
          const __m256 dist = _mm256_max_ps(k.min_distance, _mm256_sub_ps(_mm256_sqrt_ps(n.d2), n.r));
          proj = _mm256_div_ps(_mm256_mul_ps(n.el, k.scale), dist);
          const __m256i bits = _mm256_castps_si256(proj);
          __m256i lb = _mm256_min_epu32(_mm256_srli_epi32(_mm256_sub_epi32(top_bits, bits), int(kBucketShift)), last_bucket);
          const __m256i at_top = _mm256_cmpeq_epi32(_mm256_max_epu32(bits, top_bits), bits);  // bits >= top_bits
          lb = _mm256_andnot_si256(at_top, lb);
          bucket = _mm256_permutevar8x32_epi32(lb, to_nodes);
          // Buckets are below 2^31: a signed compare is exact.
          const unsigned below =
              unsigned(_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(int(cap)), bucket))));
          refined = n.refine & below;
          pending = n.refine & ~below;
        }
        const __m256i index = _mm256_add_epi32(_mm256_set1_epi32(int(base)), k.lane);
        if (kCountPass) {
          if (refined) {
            _mm256_store_si256(reinterpret_cast<__m256i*>(bucket_of), bucket);
            _mm256_store_si256(reinterpret_cast<__m256i*>(growth_of), _mm256_sub_epi32(n.cc, one));
            addGrowth(s, refined, bucket_of, growth_of, grown);
          }
        } else {
          // Selected nodes up from count, pending ones down from top (the first one met
          // highest), each as one store unless near the other end.
          const __m256i chosen = _mm256_permutevar8x32_epi32(index, compressPermutation(n.selected));
          const uint32_t chosen_count = uint32_t(__builtin_popcount(n.selected));
          if (count + 8 <= top) {
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(nodes + count), chosen);
          } else {
            _mm256_store_si256(reinterpret_cast<__m256i*>(lanes_out), chosen);
            for (uint32_t c = 0; c < chosen_count; ++c) nodes[count + c] = lanes_out[c];
          }
          count += chosen_count;
          if (pending) {
            const uint32_t pending_count = uint32_t(__builtin_popcount(pending));
            const __m256i at_cap = _mm256_cmpeq_epi32(bucket, _mm256_set1_epi32(int(cap)));
            const __m256i tagged = _mm256_or_si256(index, _mm256_and_si256(at_cap, k.flag));
            const __m256i packed = _mm256_permutevar8x32_epi32(tagged, compressPermutation(pending));
            // Their proj beside them (in node order first, as the bucket).
            const __m256 packed_keys = _mm256_permutevar8x32_ps(_mm256_permutevar8x32_ps(proj, to_nodes),
                                                                compressPermutation(pending));
            if (top >= count + 8) {  // lane 7 - j holds the j-th pending node: stored at top - 1 - j
              _mm256_storeu_si256(reinterpret_cast<__m256i*>(nodes + top - 8),
                                  _mm256_permutevar8x32_epi32(packed, reversed));
              _mm256_storeu_ps(keys + top - 8, _mm256_permutevar8x32_ps(packed_keys, reversed));
            } else {
              _mm256_store_si256(reinterpret_cast<__m256i*>(lanes_out), packed);
              _mm256_store_ps(keys_out, packed_keys);
              for (uint32_t j = 0; j < pending_count; ++j) {
                nodes[top - 1 - j] = lanes_out[j];
                keys[top - 1 - j] = keys_out[j];
              }
            }
            top -= pending_count;
          }
        }
        if (refined) appendChildren8(k, n, refined, next, next_count);
        if (kCountPass) lowerCap(s, cap, grown, check_at);
        if (!kCountPass && s.verify && refined) {
          _mm256_store_si256(reinterpret_cast<__m256i*>(growth_of), _mm256_sub_epi32(n.cc, one));
          for (unsigned m = refined; m; m &= m - 1) grown += growth_of[__builtin_ctz(m)];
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

namespace {

// Each lane's parent (in `parent`) and the value its parent left in m.proj_cur beside the
// lane's range, in node order (parentValues16 of cut_avx512.cpp). Advances m past the chunk.
FAS_RT_INLINE __m256 parentValues8(const Constants256& k, const HierarchyView& v, uint32_t base, uint32_t lanes,
                                   MorphChunk& m, __m256i& parent) {
  const __m256i valid = _mm256_cmpgt_epi32(_mm256_set1_epi32(int(lanes)), k.lane);
  parent = base + 8 <= v.node_count ? loadu(v.parent + base) : maskload(v.parent + base, valid);
  // Lane l's entry: `range` + the parent changes in lanes 0..l (a prefix sum in three steps).
  // A change at lane 0 moves `range` itself, so that the window of eight entries from it
  // covers every lane.
  const __m256i up1 = _mm256_setr_epi32(0, 0, 1, 2, 3, 4, 5, 6), up2 = _mm256_setr_epi32(0, 0, 0, 1, 2, 3, 4, 5),
                up4 = _mm256_setr_epi32(0, 0, 0, 0, 0, 1, 2, 3);
  const __m256i one = _mm256_set1_epi32(1);
  const __m256i before = _mm256_blend_epi32(_mm256_permutevar8x32_epi32(parent, up1), _mm256_set1_epi32(int(m.last_parent)), 1);
  const __m256i changed = _mm256_andnot_si256(_mm256_cmpeq_epi32(parent, before), valid);
  m.range += unsigned(_mm256_movemask_ps(_mm256_castsi256_ps(changed))) & 1u;
  const __m256i change = _mm256_blend_epi32(changed, k.zero_i, 1);
  __m256i rank = _mm256_and_si256(change, one);
  rank = _mm256_add_epi32(rank, _mm256_and_si256(_mm256_permutevar8x32_epi32(rank, up1), _mm256_cmpgt_epi32(k.lane, k.zero_i)));
  rank = _mm256_add_epi32(rank, _mm256_and_si256(_mm256_permutevar8x32_epi32(rank, up2), _mm256_cmpgt_epi32(k.lane, one)));
  rank = _mm256_add_epi32(rank, _mm256_and_si256(_mm256_permutevar8x32_epi32(rank, up4),
                                                 _mm256_cmpgt_epi32(k.lane, _mm256_set1_epi32(3))));
  const __m256 pp = _mm256_permutevar8x32_ps(_mm256_loadu_ps(m.proj_cur + m.range), rank);
  m.range += uint32_t(__builtin_popcount(unsigned(_mm256_movemask_ps(_mm256_castsi256_ps(change)))));
  m.last_parent = v.parent[base + lanes - 1];
  return pp;
}

// Parents and morph factors of a chunk's selected nodes (MorphLists in select_internal.h), as
// writeMorph16 of cut_avx512.cpp: each lane's parent's proj from parentValues8. Returns the
// chunk's own proj in node order (zero when only parents are asked for).
FAS_RT_INLINE __m256 writeMorph8(const Constants256& k, const HierarchyView& v, const Nodes8& n, uint32_t base,
                                 uint32_t lanes, uint32_t count, uint32_t capacity, float tau, CutOutput& out,
                                 MorphChunk& m) {
  __m256i parent;
  const __m256 pp = parentValues8(k, v, base, lanes, m, parent);

  const __m256i perm = compressPermutation(n.selected);
  const uint32_t chosen_count = uint32_t(__builtin_popcount(n.selected));
  const bool room = count + 8 <= capacity;
  alignas(32) uint32_t tail[8];
  if (out.parents) {
    const __m256i chosen = _mm256_permutevar8x32_epi32(parent, perm);
    if (room) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.parents + count), chosen);
    } else {
      _mm256_store_si256(reinterpret_cast<__m256i*>(tail), chosen);
      for (uint32_t c = 0; c < chosen_count; ++c) out.parents[count + c] = tail[c];
    }
  }
  if (!out.morph) return k.zero;
  // projected(): e * s / max(sqrt(d2) - r, kMinDistance), max written so that NaN passes;
  // computed in kLaneNode order, then put in node order.
  const __m256i to_nodes = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);  // inverse of to_lanes
  const __m256 dist = _mm256_max_ps(k.min_distance, _mm256_sub_ps(_mm256_sqrt_ps(n.d2), n.r));
  const __m256 pn = _mm256_permutevar8x32_ps(_mm256_div_ps(_mm256_mul_ps(n.el, k.scale), dist), to_nodes);
  if (!n.selected) return pn;
  const __m256 t = morphFactor8(pp, pn, _mm256_set1_ps(tau), _mm256_cmpeq_epi32(parent, k.ones));
  const __m256 chosen = _mm256_permutevar8x32_ps(t, perm);
  if (room) {
    _mm256_storeu_ps(out.morph + count, chosen);
  } else {
    _mm256_store_si256(reinterpret_cast<__m256i*>(tail), _mm256_castps_si256(chosen));
    for (uint32_t c = 0; c < chosen_count; ++c) std::memcpy(out.morph + count + c, tail + c, 4);
  }
  return pn;
}

// kMorph: parents and morph factors; kFront: the coherent update's front (FrontRequest), with
// kSlack its slacks, whose parents' margins take the morph lists' place beside the ranges.
template <bool kMorph, bool kSlack, bool kFront>
FAS_RT_TARGET Status cutLevels256(CutOutput& out, const HierarchyView& v, const Prepared& p, Range* list_a,
                                  Range* list_b, uint32_t limit, bool& over_limit, const MorphLists* morph,
                                  const FrontRequest* front) {
  static_assert(!(kMorph && kSlack), "morph output and slacks share the lists beside the ranges");
  static_assert(kFront || !kSlack, "slacks go beside a front");
  Range* cur = list_a;
  Range* next = list_b;
  cur[0] = Range{0, v.root_count};
  uint32_t cur_count = 1;
  uint32_t count = 0, visited = 0;
  const uint32_t capacity = out.capacity;
  uint32_t* const nodes = out.nodes;
  Constants256 k;
  initConstants(k, p);
  float* proj_cur = kMorph || kSlack ? morph->proj_a : nullptr;
  float* proj_next = kMorph || kSlack ? morph->proj_b : nullptr;
  if (kMorph) proj_cur[0] = 0.f;       // the roots' range: no parent (their factor is 1)
  if (kSlack) proj_cur[0] = INFINITY;  // ... and no parent's margin
  const bool want_proj = kMorph && out.morph;
  uint32_t* const front_entries = kFront ? front->entries : nullptr;
  float* const front_slack = kSlack ? front->slack : nullptr;
  const uint32_t front_capacity = v.leaf_count;
  uint32_t fronts = 0;

  over_limit = false;
  while (cur_count) {
    if (overLimit(count, cur, cur_count, p.cull, limit)) {
      over_limit = true;
      out.visited = visited;
      return Status::Ok;
    }
    uint32_t next_count = 0;
    for (uint32_t i = 0; i < cur_count; ++i) {
      MorphChunk m{proj_cur, i, 0};
      if ((kMorph || kSlack) && i + kPrefetchDistance < cur_count) prefetch(v.parent + cur[i + kPrefetchDistance].first);
      const Run run = takeRun(cur, cur_count, i, v.bounds, v.error, v.child_count, v.first_child);
      visited += run.end - run.first;
      if (kMorph || kSlack) m.last_parent = v.parent[run.first];
      for (uint32_t base = run.first; base < run.end; base += 8) {
        const Nodes8 n = evaluate8(k, v, base, run.end, run.inside, p.cull);
        const uint32_t lanes = run.end - base < 8 ? run.end - base : 8;
        if (kMorph) {
          const __m256 pn = writeMorph8(k, v, n, base, lanes, count, capacity, out.threshold, out, m);
          // The refined nodes' proj beside their child ranges (whole vectors: kListSlack).
          if (want_proj && n.refine)
            _mm256_storeu_ps(proj_next + next_count, _mm256_permutevar8x32_ps(pn, compressPermutation(n.refine)));
        }
        const __m256i index = _mm256_add_epi32(_mm256_set1_epi32(int(base)), k.lane);
        if (kFront) {
          // Every lane not refined, the culled ones with kFlag: the scalar loop's front.
          const unsigned lanes_out = n.valid & ~n.refine;
          const __m256i culled = _mm256_cmpeq_epi32(
              _mm256_and_si256(_mm256_set1_epi32(int(n.valid & ~n.kept)), k.bit), k.bit);
          const __m256i perm = compressPermutation(lanes_out);
          const __m256i entries = _mm256_permutevar8x32_epi32(_mm256_or_si256(index, _mm256_and_si256(culled, k.flag)), perm);
          const uint32_t entry_count = uint32_t(__builtin_popcount(lanes_out));
          __m256 slacks = k.zero;
          if (kSlack) {
            __m256i parent;
            const __m256 parent_margin = parentValues8(k, v, base, lanes, m, parent);
            const __m256 own = margin8(k, n, p.cull);
            // std::min(own, parent_margin), as fillSlacks.
            slacks = _mm256_permutevar8x32_ps(_mm256_min_ps(parent_margin, own), perm);
            if (n.refine)
              _mm256_storeu_ps(proj_next + next_count, _mm256_permutevar8x32_ps(own, compressPermutation(n.refine)));
          }
          if (fronts + 8 <= front_capacity) {
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(front_entries + fronts), entries);
            if (kSlack) _mm256_storeu_ps(front_slack + fronts, slacks);
          } else {
            alignas(32) uint32_t tail[8];
            alignas(32) float tail_slack[8];
            _mm256_store_si256(reinterpret_cast<__m256i*>(tail), entries);
            _mm256_store_ps(tail_slack, slacks);
            for (uint32_t c = 0; c < entry_count; ++c) {
              front_entries[fronts + c] = tail[c];
              if (kSlack) front_slack[fronts + c] = tail_slack[c];
            }
          }
          fronts += entry_count;
        }
        // Selected nodes, in index order.
        const __m256i chosen = _mm256_permutevar8x32_epi32(index, compressPermutation(n.selected));
        const uint32_t chosen_count = uint32_t(__builtin_popcount(n.selected));
        if (count + 8 <= capacity) {
          _mm256_storeu_si256(reinterpret_cast<__m256i*>(nodes + count), chosen);
        } else {
          alignas(32) uint32_t tail[8];
          _mm256_store_si256(reinterpret_cast<__m256i*>(tail), chosen);
          for (uint32_t c = 0; c < chosen_count; ++c) nodes[count + c] = tail[c];
        }
        count += chosen_count;
        if (n.refine) appendChildren8(k, n, n.refine, next, next_count);
      }
    }
    Range* swap = cur;
    cur = next;
    next = swap;
    if (kMorph || kSlack) std::swap(proj_cur, proj_next);
    cur_count = next_count;
  }
  out.count = count;
  out.visited = visited;
  if (kFront) *front->count = fronts;
  return Status::Ok;
}

}  // namespace

Status cutFromRootsAvx2(CutOutput& out, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                        uint32_t limit, bool& over_limit, const MorphLists* morph, const FrontRequest* front) {
  // Each output a template flag, so that the plain cut carries none of the others' work.
  if (front && front->slack)
    return cutLevels256<false, true, true>(out, v, p, list_a, list_b, limit, over_limit, front->lists, front);
  if (front && morph) return cutLevels256<true, false, true>(out, v, p, list_a, list_b, limit, over_limit, morph, front);
  if (front) return cutLevels256<false, false, true>(out, v, p, list_a, list_b, limit, over_limit, nullptr, front);
  if (morph) return cutLevels256<true, false, false>(out, v, p, list_a, list_b, limit, over_limit, morph, nullptr);
  return cutLevels256<false, false, false>(out, v, p, list_a, list_b, limit, over_limit, nullptr, nullptr);
}

// writeMorph() (select.cpp) eight entries at a time, the method of writeMorphAvx512: a chunk of
// consecutive nodes loads their parents and errors as vectors, and each distinct parent of a
// chunk is projected once; each lane takes its parent's value by its rank among the chunk's
// changes of parent (kTables.rank).
FAS_RT_TARGET uint32_t writeMorphAvx2(CutOutput& out, const HierarchyView& v, const Prepared& p) {
  const uint32_t count = out.count - out.count % 8;
  const __m256 tau = _mm256_set1_ps(out.threshold), one = _mm256_set1_ps(1.f);
  const __m256i no_node = _mm256_set1_epi32(-1), lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i rotate_up = _mm256_setr_epi32(7, 0, 1, 2, 3, 4, 5, 6);
  uint32_t last_parent = kNoNode;  // the previous chunk's last lane's parent and its projection
  __m256 last_pp = one;
  const bool per_lane = v.node_count >= kMorphPerLaneNodes;
  for (uint32_t i = 0; i < count; i += 8) {
    if (i + kMorphAhead + 8 <= count) prefetchMorphEntries(v, out.nodes + i, 8, per_lane);
    const uint32_t* const at = out.nodes + i;
    const __m256i n = loadu(at);
    const uint32_t first = at[0];
    const bool run = _mm256_movemask_epi8(_mm256_cmpeq_epi32(n, _mm256_add_epi32(_mm256_set1_epi32(int(first)), lane))) == -1;
    __m256i parent;
    __m256 e;
    if (run) {
      parent = loadu(v.parent + first);
      e = _mm256_loadu_ps(v.error + first);
    } else {  // one load per lane, as writeMorphAvx512
      alignas(32) uint32_t lane_parent[8];
      alignas(32) float lane_error[8];
      for (int l = 0; l < 8; ++l) lane_parent[l] = v.parent[at[l]], lane_error[l] = v.error[at[l]];
      parent = _mm256_load_si256(reinterpret_cast<const __m256i*>(lane_parent));
      e = _mm256_load_ps(lane_error);
    }
    if (out.parents) _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.parents + i), parent);
    if (!out.morph) continue;
    const __m256 pn = projected8(v.bounds, at, e, p);

    // The chunk's distinct parents, in lane order (lane 0 against the previous chunk's last).
    const __m256i is_root = _mm256_cmpeq_epi32(parent, no_node);
    const __m256i before = _mm256_blend_epi32(_mm256_permutevar8x32_epi32(parent, rotate_up),
                                              _mm256_set1_epi32(int(last_parent)), 1);
    const unsigned change = unsigned(_mm256_movemask_ps(_mm256_castsi256_ps(
                                _mm256_xor_si256(_mm256_cmpeq_epi32(parent, before), _mm256_set1_epi32(-1)))));
    __m256 pp = last_pp;
    if (change) {
      // Lanes past the distinct parents repeat the first, and roots read node 0: their factor
      // is 1 whatever pp is.
      alignas(32) uint32_t distinct[8];
      alignas(32) float distinct_error[8];
      _mm256_store_si256(reinterpret_cast<__m256i*>(distinct),
                         _mm256_permutevar8x32_epi32(_mm256_andnot_si256(is_root, parent), compressPermutation(change)));
      for (int l = 0; l < 8; ++l) distinct_error[l] = v.error[distinct[l]];
      const __m256 proj = projected8(v.bounds, distinct, _mm256_load_ps(distinct_error), p);
      // Lane l's parent is distinct parent number rank[l] - 1, or the previous chunk's
      // (rank 0) when lane 0 did not change.
      const __m256i rank = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kTables.rank[change])));
      if (change & 1u)
        pp = _mm256_permutevar8x32_ps(proj, _mm256_sub_epi32(rank, _mm256_set1_epi32(1)));
      else
        pp = _mm256_permutevar8x32_ps(_mm256_blend_ps(_mm256_permutevar8x32_ps(proj, rotate_up), last_pp, 1), rank);
      last_parent = uint32_t(_mm256_extract_epi32(parent, 7));
      last_pp = _mm256_permutevar8x32_ps(pp, _mm256_set1_epi32(7));
    }
    _mm256_storeu_ps(out.morph + i, morphFactor8(pp, pn, tau, is_root));
  }
  return count;
}

void bucketPassAvx2(BucketPass& s, const HierarchyView& v, const Prepared& p, Range* list_a, Range* list_b,
                    bool count_pass) {
  if (count_pass) bucketPass256<true>(s, v, p, list_a, list_b);
  else bucketPass256<false>(s, v, p, list_a, list_b);
}

// The coherent update's copy of kept entries (KeptCopy, select_internal.h), eight at a time.
FAS_RT_TARGET uint32_t copyKeptAvx2(const KeptCopy& c, uint32_t i, uint32_t end, uint32_t& fronts,
                                    uint32_t& selected) {
  const __m256 motion = _mm256_set1_ps(c.motion), zero = _mm256_setzero_ps();
  const __m256i index_mask = _mm256_set1_epi32(int(kIndex)), flag = _mm256_set1_epi32(int(kFlag));
  // n < node_count as a signed compare: n <= node_count - 1 (both below 2^31; node_count >= 1).
  const __m256i last_node = _mm256_set1_epi32(int(c.view->node_count - 1));
  uint32_t f = fronts, s = selected;
  while (i + 8 <= end) {
    const __m256 left = _mm256_sub_ps(_mm256_loadu_ps(c.in_slack + i), motion);
    const __m256i entry = loadu(c.in_front + i);
    const __m256i in_range = _mm256_andnot_si256(
        _mm256_cmpgt_epi32(_mm256_and_si256(entry, index_mask), last_node), _mm256_set1_epi32(-1));
    const uint32_t ok = uint32_t(
        _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(left, zero, _CMP_GT_OQ), _mm256_castsi256_ps(in_range))));
    const uint32_t take = ok == 0xffu ? ok : (1u << __builtin_ctz(~ok)) - 1u;
    const uint32_t chosen =
        take & ~uint32_t(_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_and_si256(entry, flag))));
    // The front and the output have room for end - i >= 8 entries: whole vectors fit. Lanes
    // past a stop are stored too; the entries that follow overwrite them (or they lie past the
    // count).
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(c.front_out + f), entry);
    _mm256_storeu_ps(c.slack_out + f, left);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(c.nodes_out + s),
                        _mm256_permutevar8x32_epi32(entry, compressPermutation(chosen)));
    f += uint32_t(__builtin_popcount(take));
    s += uint32_t(__builtin_popcount(chosen));
    if (take != 0xffu) {
      i += uint32_t(__builtin_popcount(take));
      break;
    }
    // The due entries ahead, fetched only after a whole vector was copied: where they are
    // dense the copy stops at each of them, and fetching here would repeat at every stop
    // (the scalar loop's prefetch covers them).
    if (i + kDueAhead + 8 <= c.in_count) {
      const __m256 ahead = _mm256_sub_ps(_mm256_loadu_ps(c.in_slack + i + kDueAhead), motion);
      prefetchDueEntries(c, i + kDueAhead, uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(ahead, zero, _CMP_NGT_UQ))));
    }
    i += 8;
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
