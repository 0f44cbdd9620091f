// Per-view selection on the surfel hierarchy: continuous cut (3D Tiles screen-space error
// rule with bounding-sphere distance), a Potree-style budgeted refinement (its binding case in
// budget.cpp), morph factors for pop-free transitions, a frame-coherent update of the
// previous front, and discrete level choice with hysteresis. The rules are stated in
// select.h; this file only adds the why of the implementation.
//
// Core loop of the from-roots cut (no budget):
//
//   list = roots
//   while list not empty:
//     for n in list (increasing index):
//       if culled(n): skip                              (subtree contributes nothing)
//       elif refine(n): append children(n) to next list (children are contiguous)
//       else: select n
//     list = next list
//
// Because the pool is breadth-first and children are contiguous, each level's list is sorted
// and its reads of error/bounds move forwards through memory.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "fas/runtime/select.h"
#include "select_internal.h"

namespace fas {
namespace rt {
namespace {

using detail::kFlag;
using detail::kIndex;
using detail::kPrefetchDistance;
using detail::Prepared;
using detail::prefetchFrontNode;
using detail::prefetchLinks;
using detail::prefetchNode;
using detail::prefetchRange;
using detail::Range;
using detail::frustumTest;
using detail::needsRefine;
using detail::projected;

enum class Eval : uint8_t { Select, Refine, Culled };

bool finite3(const float* v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

Status prepare(Prepared& p, const ViewParams& params) {
  if (!finite3(params.camera_position)) return Status::BadParams;
  std::memcpy(p.eye, params.camera_position, sizeof(p.eye));
  float s = params.projection_scale;
  if (s == 0.f) s = projectionScale(params.fov_y, params.viewport_height);
  if (!(s > 0.f) || !std::isfinite(s)) return Status::BadParams;
  if (!(params.pixel_error >= 0.f) || !std::isfinite(params.pixel_error)) return Status::BadParams;
  p.scale = s;
  p.threshold = params.pixel_error;
  p.s_over_tau = p.threshold > 0.f ? s / p.threshold : INFINITY;
  p.cull = params.frustum_planes != nullptr;
  if (p.cull) {
    for (int i = 0; i < 6; ++i) {
      const float* q = params.frustum_planes + 4 * i;
      if (!finite3(q) || !std::isfinite(q[3])) return Status::BadParams;
      const float len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
      if (!(len > 0.f) || !std::isfinite(len)) return Status::BadParams;
      for (int k = 0; k < 4; ++k) p.planes[4 * i + k] = q[k] / len;
    }
    for (int i = 0; i < 8; ++i) {
      const float* q = p.planes + 4 * (i < 6 ? i : 0);
      p.plane_x[i] = q[0], p.plane_y[i] = q[1], p.plane_z[i] = q[2], p.plane_w[i] = q[3];
    }
  }
  return Status::Ok;
}

inline Eval evaluate(const Prepared& p, const HierarchyView& v, uint32_t n) {
  if (p.cull && frustumTest(p, v.bounds + 4 * size_t(n)) == 0) return Eval::Culled;
  return needsRefine(p, v, n) ? Eval::Refine : Eval::Select;
}

// Camera motion (model units) that cannot change evaluate(n): the distance to the nearest
// decision boundary (refine sphere, frustum planes), shrunk by a relative tolerance so float
// rounding in the decision itself stays covered.
inline float decisionMargin(const Prepared& p, const HierarchyView& v, uint32_t n) {
  const float* b = v.bounds + 4 * size_t(n);
  float margin = INFINITY;
  if (p.cull) {
#if defined(__SSE2__)
    // Four planes at a time (plane_x..w): lane by lane the operations of the loop below, in its
    // order, so the same floats; the min is exact in any order.
    const __m128 bx = _mm_set1_ps(b[0]), by = _mm_set1_ps(b[1]), bz = _mm_set1_ps(b[2]), br = _mm_set1_ps(b[3]);
    const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff)), eps = _mm_set1_ps(1e-5f);
    __m128 m = _mm_set1_ps(INFINITY);
    for (int i = 0; i < 8; i += 4) {
      const __m128 w = _mm_loadu_ps(p.plane_w + i);
      const __m128 ax = _mm_mul_ps(_mm_loadu_ps(p.plane_x + i), bx);
      const __m128 ay = _mm_mul_ps(_mm_loadu_ps(p.plane_y + i), by);
      const __m128 az = _mm_mul_ps(_mm_loadu_ps(p.plane_z + i), bz);
      const __m128 dist = _mm_add_ps(_mm_add_ps(_mm_add_ps(ax, ay), az), w);
      const __m128 abs_sum = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_and_ps(ax, abs_mask), _mm_and_ps(ay, abs_mask)),
                                                              _mm_and_ps(az, abs_mask)),
                                                   _mm_and_ps(w, abs_mask)),
                                        br);
      // min(candidate, m) keeps m where a candidate is NaN, as std::min(margin, candidate) does.
      m = _mm_min_ps(_mm_sub_ps(_mm_and_ps(_mm_add_ps(dist, br), abs_mask), _mm_mul_ps(eps, abs_sum)), m);
    }
    m = _mm_min_ps(m, _mm_movehl_ps(m, m));
    m = _mm_min_ss(m, _mm_shuffle_ps(m, m, 1));
    margin = _mm_cvtss_f32(m);
#else
    for (int i = 0; i < 6; ++i) {
      const float* q = p.planes + 4 * i;
      const float dist = q[0] * b[0] + q[1] * b[1] + q[2] * b[2] + q[3];
      const float tol = 1e-5f * (std::fabs(q[0] * b[0]) + std::fabs(q[1] * b[1]) + std::fabs(q[2] * b[2]) +
                                 std::fabs(q[3]) + b[3]);
      margin = std::min(margin, std::fabs(dist + b[3]) - tol);
    }
#endif
  }
  const float e = v.error[n];
  const float q = e * p.s_over_tau;
  if (e > 0.f && q > kMinDistance && v.child_count[n] != 0) {
    const float dx = b[0] - p.eye[0], dy = b[1] - p.eye[1], dz = b[2] - p.eye[2];
    const float dc = std::sqrt(dx * dx + dy * dy + dz * dz);
    const float k = q + b[3];
    margin = std::min(margin, std::fabs(dc - k) - 1e-5f * (dc + k + std::fabs(b[0]) + std::fabs(b[1]) + std::fabs(b[2])));
  }
  return margin;
}

void* alignUp(void* ptr, size_t align, size_t& bytes) {
  const uintptr_t a = reinterpret_cast<uintptr_t>(ptr);
  const uintptr_t aligned = (a + align - 1) & ~uintptr_t(align - 1);
  const size_t lost = size_t(aligned - a);
  if (lost > bytes) {
    bytes = 0;
    return nullptr;
  }
  bytes -= lost;
  return reinterpret_cast<void*>(aligned);
}

void resetOutput(CutOutput& out, const Prepared& p) {
  out.count = 0;
  out.threshold = p.threshold;
  out.budget_limited = false;
  out.budget_exceeded = false;
  out.visited = 0;
}

Status checkOutput(const CutOutput& out, void* scratch, size_t scratch_bytes, const HierarchyView& v) {
  if (!out.nodes) return Status::BufferTooSmall;
  if (!scratch || scratch_bytes < selectScratchBound(v)) return Status::BufferTooSmall;
  return Status::Ok;
}

// The from-roots cut without a budget. With kFront, `front` receives selected and culled nodes
// (culled with kFlag) in traversal order, for a CutState. The inner loop is branch-free for
// the refine/select decision: both outputs are written and the right counter advances (a
// node that refines appends its children as one range), since that decision is close to a
// coin flip along the cut and would mispredict.
// kCull: frustum planes given; kChecked: the output capacity may be smaller than the leaf
// count (else no per-node capacity test is needed).
template <bool kFront, bool kCull, bool kChecked>
Status cutFromRootsT(CutOutput& out, uint32_t* front, uint32_t* front_count, const HierarchyView& v,
                     const Prepared& p, Range* list_a, Range* list_b, uint32_t limit, bool& over_limit) {
  Range* cur = list_a;
  Range* next = list_b;
  cur[0] = Range{0, v.root_count};
  uint32_t cur_count = 1;
  uint32_t count = 0, fronts = 0, visited = 0;
  const uint32_t capacity = out.capacity;
  uint32_t* nodes = out.nodes;
  const float* bounds = v.bounds;
  const float* error = v.error;
  const uint32_t* first_child = v.first_child;
  const uint32_t* child_count = v.child_count;
  const float ex = p.eye[0], ey = p.eye[1], ez = p.eye[2], s_over_tau = p.s_over_tau;
  over_limit = false;
  while (cur_count) {
    if (detail::overLimit(count, cur, cur_count, kCull, limit)) {
      over_limit = true;
      out.visited = visited;
      return Status::Ok;
    }
    uint32_t next_count = 0;
    for (uint32_t i = 0; i < cur_count; ++i) {
      if (i + kPrefetchDistance < cur_count)
        prefetchRange(bounds, error, child_count, first_child, cur[i + kPrefetchDistance].first);
      const uint32_t first = cur[i].first, end = first + (cur[i].count & kIndex);
      const uint32_t inside_range = cur[i].count & kFlag;
      visited += end - first;
      for (uint32_t n = first; n < end; ++n) {
        uint32_t inside = inside_range;
        const float* b = bounds + 4 * size_t(n);
        if (kCull && !inside) {
          const int f = frustumTest(p, b);
          if (f == 0) {
            if (kFront) front[fronts++] = n | kFlag;
            continue;
          }
          if (f == 2) inside = kFlag;
        }
        // needsRefine(), without branches.
        const float e = error[n];
        const float q = e * s_over_tau;
        const float dx = b[0] - ex, dy = b[1] - ey, dz = b[2] - ez;
        const float k = q + b[3];
        const uint32_t cc = child_count[n];
        const bool refine = (e > 0.f) & (q > kMinDistance) & (dx * dx + dy * dy + dz * dz < k * k) & (cc != 0);
        if (kChecked && count == capacity) {
          if (!refine) return Status::BufferTooSmall;
        } else {
          nodes[count] = n;
          count += refine ? 0u : 1u;
        }
        if (kFront) {
          front[fronts] = n;
          fronts += refine ? 0u : 1u;
        }
        // At most leaf_count - 1 ranges precede a write here (each range and each later node
        // of this level is a disjoint subtree), so the unconditional write stays in bounds.
        next[next_count] = Range{first_child[n], cc | inside};
        next_count += refine ? 1u : 0u;
      }
    }
    std::swap(cur, next);
    cur_count = next_count;
  }
  out.count = count;
  out.visited = visited;
  if (front_count) *front_count = fronts;
  return Status::Ok;
}

std::atomic<uint32_t> g_kernel_limit{uint32_t(SelectKernel::Avx512)};

// limit and over_limit: see detail::overLimit (kNoLimit: the whole cut). With `morph`, a SIMD
// kernel writes the parents and morph factors as well and sets morph_written.
template <bool kFront>
Status cutFromRoots(CutOutput& out, uint32_t* front, uint32_t* front_count, const HierarchyView& v,
                    const Prepared& p, Range* list_a, Range* list_b, uint32_t limit, bool& over_limit,
                    const detail::MorphLists* morph, bool& morph_written) {
  morph_written = false;
  // With capacity >= leaf_count every write is in bounds (selected nodes are disjoint subtrees).
  const bool checked = out.capacity < v.leaf_count;
  // The common case (no front, full-size output) has a SIMD kernel; the rest stays scalar
  // (selectImpl asks the SIMD kernels for a front and its slacks itself).
  if (!kFront && !checked) {
    const SelectKernel kernel = selectKernel();
    if (kernel != SelectKernel::Scalar) morph_written = morph != nullptr;
    if (kernel == SelectKernel::Avx512)
      return detail::cutFromRootsAvx512(out, v, p, list_a, list_b, limit, over_limit, morph);
    if (kernel == SelectKernel::Avx2) return detail::cutFromRootsAvx2(out, v, p, list_a, list_b, limit, over_limit, morph);
  }
  if (p.cull)
    return checked ? cutFromRootsT<kFront, true, true>(out, front, front_count, v, p, list_a, list_b, limit, over_limit)
                   : cutFromRootsT<kFront, true, false>(out, front, front_count, v, p, list_a, list_b, limit, over_limit);
  return checked ? cutFromRootsT<kFront, false, true>(out, front, front_count, v, p, list_a, list_b, limit, over_limit)
                 : cutFromRootsT<kFront, false, false>(out, front, front_count, v, p, list_a, list_b, limit, over_limit);
}

// Parents and morph factors of the selected nodes (select.h gives the formula).
void writeMorph(CutOutput& out, const HierarchyView& v, const Prepared& p) {
  if (!out.parents && !out.morph) return;
  const float tau = out.threshold;
  // Sixteen at a time with AVX-512, eight with AVX2, where available; the rest (or all) here.
  uint32_t begin = 0;
  const SelectKernel kernel = selectKernel();
  if (kernel == SelectKernel::Avx512) begin = detail::writeMorphAvx512(out, v, p);
  else if (kernel == SelectKernel::Avx2) begin = detail::writeMorphAvx2(out, v, p);
  // Selected siblings are adjacent in the output (their range is processed in one go), so
  // the parent's projected error is usually the one just computed.
  uint32_t last_parent = kNoNode;
  float last_pp = 0.f;
  for (uint32_t i = begin; i < out.count; ++i) {
    const uint32_t n = out.nodes[i];
    const uint32_t parent = v.parent[n];
    if (out.parents) out.parents[i] = parent;
    if (!out.morph) continue;
    float t = 1.f;
    if (parent != kNoNode) {
      if (parent != last_parent) {
        last_parent = parent;
        last_pp = projected(p, v, parent);
      }
      t = detail::morphFactor(last_pp, projected(p, v, n), tau);
    }
    out.morph[i] = t;
  }
}

// The slacks of a front made from the roots: for each entry what the coherent update's
// emit() gives it, the smaller of its own and its parent's decision margin. The front is in
// the cut's level order, so the records (the entry's, and its parent's, shared by siblings)
// are read about in memory order; the next coherent call then starts incremental.
void fillSlacks(float* slack, const uint32_t* front, uint32_t count, const HierarchyView& v, const Prepared& p) {
  uint32_t parent_node = kNoNode;
  float parent_margin = INFINITY;
  for (uint32_t i = 0; i < count; ++i) {
    if (i + 2 * kPrefetchDistance < count) prefetchLinks(v, front[i + 2 * kPrefetchDistance] & kIndex);
    if (i + kPrefetchDistance < count) {
      // Its parent link arrived a distance ago: fetch the parent's record too.
      const uint32_t ahead = front[i + kPrefetchDistance] & kIndex;
      prefetchNode(v, ahead);
      const uint32_t ahead_parent = v.parent[ahead];
      if (ahead_parent != kNoNode) prefetchNode(v, ahead_parent);
    }
    const uint32_t n = front[i] & kIndex;
    const uint32_t parent = v.parent[n];
    if (parent != parent_node) {
      parent_node = parent;
      parent_margin = parent == kNoNode ? INFINITY : decisionMargin(p, v, parent);
    }
    slack[i] = std::min(decisionMargin(p, v, n), parent_margin);
  }
}

// The view a CutState's front was made for (selectCutCoherent compares the next one with it).
void rememberView(CutState& state, const Prepared& p) {
  std::memcpy(state.eye, p.eye, sizeof(state.eye));
  state.scale = p.scale;
  state.threshold = p.threshold;
  state.has_planes = p.cull ? 1u : 0u;
  if (p.cull) std::memcpy(state.planes, p.planes, sizeof(state.planes));
}

Status selectImpl(CutOutput& out, CutState* state, const HierarchyView& v, const ViewParams& params,
                  void* scratch, size_t scratch_bytes) {
  Prepared p;
  const Status ps = prepare(p, params);
  if (ps != Status::Ok) return ps;
  resetOutput(out, p);
  const Status os = checkOutput(out, scratch, scratch_bytes, v);
  if (os != Status::Ok) return os;
  void* aligned = alignUp(scratch, 8, scratch_bytes);
  const uint32_t leaves = v.leaf_count;
  // Scratch: two level lists of ranges, then the proj beside each list's ranges (MorphLists).
  Range* list_a = static_cast<Range*>(aligned);
  Range* list_b = list_a + leaves + detail::kListSlack;
  float* proj = reinterpret_cast<float*>(list_b + leaves + detail::kListSlack);
  const detail::MorphLists lists{proj, proj + leaves + detail::kListSlack};
  const detail::MorphLists* morph = out.parents || out.morph ? &lists : nullptr;
  bool morph_written = false;
  Status s;
  if (params.surfel_budget) {
    if (state) state->count = 0;
    // A budget that does not bind leaves the plain cut, so that is tried first (a fraction of
    // the heap's cost: a budget used as a cap costs little on the frames it does not bind);
    // only a cut over the budget is redone coarsest-first.
    // The plain cut stops as soon as it is certain to exceed the budget (a fine threshold with
    // a binding budget does not pay for its deep levels).
    bool over = false;
    s = cutFromRoots<false>(out, nullptr, nullptr, v, p, list_a, list_b, params.surfel_budget, over, morph,
                            morph_written);
    if (s != Status::Ok || over || out.count > params.surfel_budget) {
      const uint32_t plain_visited = s == Status::Ok ? out.visited : 0;
      resetOutput(out, p);
      morph_written = false;
      s = detail::cutWithBudget(out, v, p, params.surfel_budget, aligned, state ? &state->budget_bucket : nullptr);
      out.visited += plain_visited;
    }
  } else {
    uint32_t fronts = 0;
    bool over = false;  // never set without a limit
    bool slacks_written = false;
    const bool full_output = out.capacity >= v.leaf_count;
    const SelectKernel kernel = selectKernel();
    if (state && full_output && kernel != SelectKernel::Scalar) {
      // The SIMD kernel writes the front (the selected and the culled nodes) and its slacks.
      // The lists beside the ranges then carry the parents' margins, so parents and morph
      // factors, when asked for, come from writeMorph's own pass.
      const bool with_slacks = state->slack && state->spare_slack;
      const detail::FrontRequest request{state->spare, &fronts, with_slacks ? state->spare_slack : nullptr, &lists};
      const detail::MorphLists* kernel_morph = with_slacks ? nullptr : morph;
      s = kernel == SelectKernel::Avx512
              ? detail::cutFromRootsAvx512(out, v, p, list_a, list_b, detail::kNoLimit, over, kernel_morph, &request)
              : detail::cutFromRootsAvx2(out, v, p, list_a, list_b, detail::kNoLimit, over, kernel_morph, &request);
      morph_written = kernel_morph != nullptr;
      slacks_written = with_slacks;
    } else if (state) {
      s = cutFromRoots<true>(out, state->spare, &fronts, v, p, list_a, list_b, detail::kNoLimit, over, nullptr,
                             morph_written);
    } else {
      s = cutFromRoots<false>(out, nullptr, nullptr, v, p, list_a, list_b, detail::kNoLimit, over, morph,
                              morph_written);
    }
    if (state) {
      if (s == Status::Ok) {
        std::swap(state->front, state->spare);
        state->count = fronts;
        state->slack_valid = 0;
        if (state->slack && state->spare_slack) {
          if (!slacks_written) fillSlacks(state->spare_slack, state->front, fronts, v, p);
          std::swap(state->slack, state->spare_slack);
          state->slack_valid = 1;
        }
        rememberView(*state, p);
      } else {
        state->count = 0;
      }
    }
  }
  if (s != Status::Ok) {
    out.count = 0;
    return s;
  }
  if (!morph_written) writeMorph(out, v, p);
  return Status::Ok;
}

// One step of the coherent update: the subtree under a node that now needs refinement is
// traversed breadth-first (siblings stay adjacent in the new front, so the next frame can
// share their parent's evaluation). `ring` holds at most leaf_count live entries.
struct Coherent {
  const HierarchyView& v;
  const Prepared& p;
  CutOutput& out;
  uint32_t* front;
  uint32_t fronts = 0;
  uint32_t front_capacity;  // a front of a valid state never fills it; a corrupted one may
  uint32_t* ring;
  uint32_t ring_capacity;
  float* slack;             // the new front's slacks
  uint32_t visited = 0;
  uint32_t margin_node = kNoNode;  // one-entry cache of a parent's margin (siblings share it)
  float margin_value = 0.f;

  float parentMargin(uint32_t n) {
    const uint32_t parent = v.parent[n];
    if (parent == kNoNode) return INFINITY;
    if (parent != margin_node) {
      margin_node = parent;
      margin_value = decisionMargin(p, v, parent);
    }
    return margin_value;
  }

  bool put(uint32_t entry, bool selected, float entry_slack) {
    if (fronts == front_capacity) return false;
    if (selected) {
      if (out.count == out.capacity) return false;
      out.nodes[out.count++] = entry;
    }
    slack[fronts] = entry_slack;
    front[fronts++] = entry;
    return true;
  }

  bool emit(uint32_t n, Eval e) {
    const float s = std::min(decisionMargin(p, v, n), parentMargin(n));
    return e == Eval::Culled ? put(n | kFlag, false, s) : put(n, true, s);
  }

  bool descend(uint32_t n) {
    uint32_t head = 0, size = 0;
    auto push = [&](uint32_t x) {
      uint32_t at = head + size;
      if (at >= ring_capacity) at -= ring_capacity;
      ring[at] = x;
      ++size;
    };
    auto pushChildren = [&](uint32_t x) {
      const uint32_t first = v.first_child[x], cc = v.child_count[x];
      for (uint32_t c = first; c < first + cc; ++c) push(c);
    };
    pushChildren(n);
    while (size) {
      const uint32_t c = ring[head];
      if (++head == ring_capacity) head = 0;
      --size;
      ++visited;
      const Eval e = evaluate(p, v, c);
      if (e == Eval::Refine) {
        pushChildren(c);
      } else if (!emit(c, e)) {
        return false;
      }
    }
    return true;
  }
};

}  // namespace

namespace detail {
Status prepareSelection(Prepared& p, CutOutput& out, const HierarchyView& v, const ViewParams& params, void* scratch,
                        size_t scratch_bytes, void*& aligned) {
  const Status ps = prepare(p, params);
  if (ps != Status::Ok) return ps;
  resetOutput(out, p);
  const Status os = checkOutput(out, scratch, scratch_bytes, v);
  if (os != Status::Ok) return os;
  aligned = alignUp(scratch, 8, scratch_bytes);
  return Status::Ok;
}
}  // namespace detail

float projectionScale(float fov_y_radians, float viewport_height_pixels) {
  if (!(fov_y_radians > 0.f) || !(fov_y_radians < 3.14159f) || !(viewport_height_pixels > 0.f))
    return 0.f;
  return viewport_height_pixels / (2.f * std::tan(0.5f * fov_y_radians));
}

void frustumPlanesFromMatrix(float planes[24], const float m[16]) {
  // Row r of the matrix is (m[r], m[4 + r], m[8 + r], m[12 + r]); planes are row3 +- row0/1/2.
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const float sign = side == 0 ? 1.f : -1.f;
      float* q = planes + 4 * (2 * axis + side);
      for (int c = 0; c < 4; ++c) q[c] = m[4 * c + 3] + sign * m[4 * c + axis];
    }
}

uint32_t selectCutBound(const HierarchyView& view) { return view.leaf_count; }

size_t selectScratchBound(const HierarchyView& view) {
  // Two level lists of leaf_count + kListSlack 8-byte ranges and a float beside each range
  // (MorphLists), or, for a binding budget, the trial list or heap and the bucket chunks (16
  // bytes per leaf + 64), and during its passes their level lists and the pending nodes'
  // proj (20 bytes per leaf + 256); plus alignment slack.
  return (size_t(view.leaf_count) + detail::kListSlack) * 24 + 8;
}

void setSelectSimd(bool enabled) { setSelectKernelLimit(enabled ? SelectKernel::Avx512 : SelectKernel::Scalar); }

bool selectSimdActive() { return selectKernel() != SelectKernel::Scalar; }

void setSelectKernelLimit(SelectKernel widest) {
  g_kernel_limit.store(std::min(uint32_t(widest), uint32_t(SelectKernel::Avx512)), std::memory_order_relaxed);
}

SelectKernel selectKernel() {
  const uint32_t limit = g_kernel_limit.load(std::memory_order_relaxed);
  if (limit >= uint32_t(SelectKernel::Avx512) && detail::avx512Available()) return SelectKernel::Avx512;
  if (limit >= uint32_t(SelectKernel::Avx2) && detail::avx2Available()) return SelectKernel::Avx2;
  return SelectKernel::Scalar;
}

Status selectCut(CutOutput& out, const HierarchyView& view, const ViewParams& params,
                 void* scratch, size_t scratch_bytes) {
  return selectImpl(out, nullptr, view, params, scratch, scratch_bytes);
}

size_t cutStateBytes(const HierarchyView& view) {
  return size_t(view.leaf_count) * 2 * (sizeof(uint32_t) + sizeof(float));
}

Status initCutState(CutState& state, void* memory, size_t bytes, const HierarchyView& view) {
  state = CutState{};
  if (!memory || bytes < cutStateBytes(view) || reinterpret_cast<uintptr_t>(memory) % alignof(uint32_t))
    return Status::BufferTooSmall;
  state.front = static_cast<uint32_t*>(memory);
  state.spare = state.front + view.leaf_count;
  state.slack = reinterpret_cast<float*>(state.spare + view.leaf_count);
  state.spare_slack = state.slack + view.leaf_count;
  state.capacity = view.leaf_count;
  return Status::Ok;
}

Status selectCutCoherent(CutOutput& out, CutState& state, const HierarchyView& v,
                         const ViewParams& params, void* scratch, size_t scratch_bytes) {
  if (!state.front || !state.spare || state.capacity < v.leaf_count) return Status::BufferTooSmall;
  if (state.count > state.capacity || params.surfel_budget)
    return selectImpl(out, &state, v, params, scratch, scratch_bytes);

  Prepared p;
  const Status ps = prepare(p, params);
  if (ps != Status::Ok) return ps;
  resetOutput(out, p);
  const Status os = checkOutput(out, scratch, scratch_bytes, v);
  if (os != Status::Ok) return os;

  if (!state.slack || !state.spare_slack) return Status::BufferTooSmall;
  // Motion since the previous call: camera translation, and plane offsets at an unchanged
  // orientation (scale, threshold and plane normals). Slacks carry over only such motion.
  bool same_orientation = state.scale == p.scale && state.threshold == p.threshold &&
                          state.has_planes == uint32_t(p.cull);
  float motion = 0.f;
  if (same_orientation) {
    const float dx = p.eye[0] - state.eye[0], dy = p.eye[1] - state.eye[1], dz = p.eye[2] - state.eye[2];
    motion = std::sqrt(dx * dx + dy * dy + dz * dz);
    for (int i = 0; p.cull && i < 6; ++i) {
      const float* q = p.planes + 4 * i;
      const float* o = state.planes + 4 * i;
      if (q[0] != o[0] || q[1] != o[1] || q[2] != o[2]) {
        same_orientation = false;
        break;
      }
      motion = std::max(motion, std::fabs(q[3] - o[3]));
    }
    motion = motion * (1.f + 1e-5f);
  }
  // A changed orientation (a camera turning with frustum culling, a zoom, a new threshold)
  // keeps nothing of the front, and re-evaluating it entry by entry costs 10-30 times a cut
  // from the roots per node (scattered reads, the parents' records one after another). So
  // such a frame is selectCut's (with its SIMD kernels), and the front is dropped; the state
  // keeps the view. The first frame whose orientation is the previous one's builds a front
  // again, with its slacks, and the frames after it are incremental. A state never used
  // (scale 0) builds its front on the first call.
  if (!same_orientation && state.scale != 0.f) {
    state.count = 0;
    state.slack_valid = 0;
    const Status s = selectImpl(out, nullptr, v, params, scratch, scratch_bytes);
    rememberView(state, p);
    return s;
  }
  if (state.count == 0) return selectImpl(out, &state, v, params, scratch, scratch_bytes);
  // Every front this code builds has its slacks; a state whose slack_valid was cleared from
  // outside gets each entry re-evaluated (and its slack) instead of trusting them.
  const bool slack_ok = state.slack_valid != 0;
  if (!slack_ok) motion = INFINITY;
  void* aligned = alignUp(scratch, alignof(uint32_t), scratch_bytes);
  Coherent co{v, p, out, state.spare, 0, state.capacity, static_cast<uint32_t*>(aligned), v.leaf_count,
              state.spare_slack};
  // One-entry cache: consecutive front nodes are often siblings sharing a parent.
  uint32_t cached_node = kNoNode;
  Eval cached_eval = Eval::Select;
  auto evalCached = [&](uint32_t n) {
    if (n != cached_node) {
      cached_node = n;
      cached_eval = evaluate(p, v, n);
      ++co.visited;
    }
    return cached_eval;
  };
  const uint32_t in_count = state.count;
  const uint32_t* const in_front = state.front;
  const float* const in_slack = state.slack;
  const uint32_t node_count = v.node_count;
  // An entry re-evaluated later misses the cache (the front is scattered over the hierarchy):
  // fetch its node kPrefetchDistance entries ahead. Kept entries never touch the hierarchy.
  auto prefetchIfDue = [&](uint32_t i) FAS_RT_PREFETCH_LAMBDA {
    if (i + kPrefetchDistance >= in_count || (slack_ok && in_slack[i + kPrefetchDistance] - motion > 0.f)) return;
    const uint32_t ahead = in_front[i + kPrefetchDistance] & kIndex;
    if (ahead < node_count) prefetchFrontNode(v, ahead);
  };
  // The fast path a vector at a time where a SIMD kernel runs; the scalar loop below finishes
  // each run.
  const SelectKernel kernel = selectKernel();
  uint32_t (*const copy_kept)(const detail::KeptCopy&, uint32_t, uint32_t, uint32_t&, uint32_t&) =
      kernel == SelectKernel::Avx512 ? detail::copyKeptAvx512
      : kernel == SelectKernel::Avx2 ? detail::copyKeptAvx2
                                     : nullptr;
  bool ok = true, bad_state = false;
  for (uint32_t i = 0; i < in_count && ok; ++i) {
    if (slack_ok) {
      // Fast path: a run of entries nothing can have changed for is copied as it is (the bulk
      // of a frame with small motion). The counters are locals so that stores into the
      // output arrays, also uint32_t, cannot force them through memory; each kept entry
      // takes one front slot and at most one output slot, so `room` bounds the run.
      uint32_t fronts = co.fronts, selected = out.count;
      const uint32_t room = std::min(co.front_capacity - fronts, out.capacity - selected);
      const uint32_t end = in_count - i > room ? i + room : in_count;
      uint32_t* const front_out = co.front;
      float* const slack_out = co.slack;
      uint32_t* const nodes_out = out.nodes;
      if (copy_kept) {
        const detail::KeptCopy c{&v, in_front, in_slack, in_count, motion, front_out, slack_out, nodes_out};
        i = copy_kept(c, i, end, fronts, selected);
      }
      for (; i < end; ++i) {
        prefetchIfDue(i);
        const float left = in_slack[i] - motion;
        const uint32_t entry = in_front[i];
        if (!(left > 0.f) || (entry & kIndex) >= node_count) break;
        front_out[fronts] = entry;
        slack_out[fronts] = left;
        ++fronts;
        nodes_out[selected] = entry;         // culled entries are overwritten by the next
        selected += (entry >> 31) ^ 1u;      // kFlag clear: selected
      }
      co.fronts = fronts;
      out.count = selected;
      if (i == in_count) break;
    }
    // Slow path, one entry: it is evaluated (or kept with the capacity checks of put()).
    prefetchIfDue(i);
    const uint32_t entry = in_front[i];
    const uint32_t n = entry & kIndex;
    if (n >= node_count) {  // the caller's state memory was overwritten
      bad_state = true;
      ok = false;
      break;
    }
    const float left = slack_ok ? in_slack[i] - motion : -1.f;
    if (left > 0.f) {  // kept, but the fast path ran out of room: put() reports the overflow
      ok = co.put(entry, (entry & kFlag) == 0, left);
      continue;
    }
    ++co.visited;
    Eval e = evaluate(p, v, n);
    if (e == Eval::Refine) {
      ok = co.descend(n);
      continue;
    }
    // Coarsen while the parent stops too. Only the first child climbs, so a parent reached
    // from several front nodes is emitted once (its leftmost front descendant lies on the
    // first-child chain, and stopping is inherited downwards under nested bounds).
    uint32_t cur = n;
    bool dropped = false;
    for (;;) {
      const uint32_t parent = v.parent[cur];
      if (parent == kNoNode) break;
      const Eval pe = evalCached(parent);
      if (pe == Eval::Refine) break;
      if (v.first_child[parent] != cur) {
        dropped = true;
        break;
      }
      cur = parent;
      e = pe;
    }
    if (!dropped) ok = co.emit(cur, e);
  }
  out.visited = co.visited;
  if (!ok) {
    // The incremental update overflowed a buffer. With nested bounds (validateHierarchy
    // checks them; fuzzing once found a file without) and a front made by this code, that
    // cannot happen with buffers of selectCutBound entries; it can with an output buffer the
    // caller made shorter, or a front overwritten with duplicates or ancestors. Recompute from
    // the roots instead, which reports a short buffer, and restart the coherent state.
    state.count = 0;
    state.slack_valid = 0;
    if (bad_state) {
      out.count = 0;
      return Status::BadParams;
    }
    return selectImpl(out, &state, v, params, scratch, scratch_bytes);
  }
  std::swap(state.front, state.spare);
  std::swap(state.slack, state.spare_slack);
  state.count = co.fronts;
  state.slack_valid = 1;
  rememberView(state, p);
  writeMorph(out, v, p);
  return Status::Ok;
}

void modelBoundingSphere(float sphere[4], const HierarchyView& v) {
  if (!v.bounds || v.root_count == 0) {
    sphere[0] = sphere[1] = sphere[2] = sphere[3] = 0.f;
    return;
  }
  // Sphere-of-spheres merge in double, roots in index order (deterministic).
  double c[3] = {v.bounds[0], v.bounds[1], v.bounds[2]};
  double r = v.bounds[3];
  for (uint32_t i = 1; i < v.root_count; ++i) {
    const float* b = v.bounds + 4 * size_t(i);
    const double d[3] = {b[0] - c[0], b[1] - c[1], b[2] - c[2]};
    const double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (dist + b[3] <= r) continue;  // inside already
    if (dist + r <= b[3]) {          // contains the current sphere
      c[0] = b[0], c[1] = b[1], c[2] = b[2];
      r = b[3];
      continue;
    }
    const double nr = 0.5 * (dist + r + b[3]);
    const double shift = (nr - r) / dist;
    for (int k = 0; k < 3; ++k) c[k] += d[k] * shift;
    r = nr;
  }
  for (int k = 0; k < 3; ++k) sphere[k] = float(c[k]);
  // Round the radius up so float rounding of the center cannot leave a root outside.
  sphere[3] = std::nextafter(float(r * (1.0 + 1e-6)), INFINITY);
}

Status selectLevel(uint32_t* level, LevelSelector& state, const HierarchyView& v,
                   const ViewParams& params, const float model_sphere[4]) {
  Prepared p;
  const Status ps = prepare(p, params);
  if (ps != Status::Ok) return ps;
  if (!level || !model_sphere || !finite3(model_sphere) || !std::isfinite(model_sphere[3]))
    return Status::BadParams;
  if (!(state.hysteresis >= 0.f) || !(state.hysteresis < 1.f)) return Status::BadParams;
  if (v.level_count == 0 || !v.level_error) return Status::BadCounts;

  const float dx = model_sphere[0] - p.eye[0], dy = model_sphere[1] - p.eye[1],
              dz = model_sphere[2] - p.eye[2];
  const float d = std::max(std::sqrt(dx * dx + dy * dy + dz * dz) - model_sphere[3], kMinDistance);
  const float px_per_unit = p.scale / d;
  // Coarsest level whose projected error is within `tau`; level 0 when none is.
  auto coarsestWithin = [&](float tau) {
    uint32_t best = 0;
    bool found = false;
    for (uint32_t l = 0; l < v.level_count; ++l)
      if (v.level_error[l] * px_per_unit <= tau) best = l, found = true;
    return found ? best : kNoNode;
  };
  const uint32_t plain = coarsestWithin(p.threshold);
  uint32_t chosen;
  if (state.level >= v.level_count) {
    chosen = plain == kNoNode ? 0 : plain;
  } else if (v.level_error[state.level] * px_per_unit > p.threshold) {
    chosen = plain == kNoNode ? 0 : plain;  // must get finer: no hysteresis on the way in
  } else {
    const uint32_t coarser = coarsestWithin(p.threshold * (1.f - state.hysteresis));
    chosen = (coarser != kNoNode && coarser > state.level) ? coarser : state.level;
  }
  state.level = chosen;
  *level = chosen;
  return Status::Ok;
}

}  // namespace rt
}  // namespace fas
