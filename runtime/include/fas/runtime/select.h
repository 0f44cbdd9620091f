#pragma once
// fas runtime: per-view selection of surfels from a validated HierarchyView. C++17, std only,
// no allocation: every output and scratch buffer belongs to the caller and is sized by the
// ...Bound() functions below. Nothing here allocates, so there is no allocator hook.
//
// Projected error (3D Tiles' screen-space error) of node n for a camera at `eye`:
//
//   d(n)    = max(|center(n) - eye| - radius(n), kMinDistance)    distance to n's bounding sphere
//   proj(n) = error(n) * s / d(n)                                  pixels
//   s       = viewport_height / (2 tan(fov_y / 2))                 projection scale
//
// A camera inside a node's sphere gets d = kMinDistance, so any node with error > 0 refines.
//
// Selection rule (continuous cut). Node n "needs refinement" when it has children and
// proj(n) > threshold; it is "culled" when frustum planes are given and its bounding sphere
// lies entirely outside one of them. The cut is the set of nodes that are not culled, do not
// need refinement, and whose ancestors all need refinement (and are not culled). Leaves never
// need refinement. So the cut is a partition of the visible leaves: every leaf whose ancestors
// are all in the frustum is represented by exactly one selected node (its own or an
// ancestor), and a culled subtree contributes nothing. With nested bounds (each child's sphere
// inside its parent's, as the baker writes them) and monotone errors, proj never grows towards
// the leaves, so the rule is the same as "proj(n) <= threshold < proj(parent(n))".
//
// Surfel budget. When the cut would hold more than `surfel_budget` nodes, nodes are refined
// coarsest-first (largest proj first, ties by node index) from the roots, stopping before the
// first refinement that would exceed the budget (Potree's rule). This is the cut of a raised
// threshold: CutOutput::threshold reports it (the proj of the node left unrefined). The
// budget is only exceeded when the visible roots alone exceed it (CutOutput::budget_exceeded).
// A budget that does not bind gives the plain cut at about the plain cut's cost (it is
// computed first, and stopped as soon as it is certain to exceed the budget). One that binds
// gives exactly the cut of a max-heap over all pending nodes, computed with buckets of proj
// (64 per octave) and a heap only inside the bucket where the budget stops. With a SIMD
// kernel, two passes over the nodes in memory order first find that bucket and the state the
// heap has there (budget.cpp, "Fast start"), which makes a binding budget 1.3-3.5x faster.
//
// Morph factors (pop-free transitions). For each selected node n with parent p the renderer
// draws lerp(surfel(p), surfel(n), t) with
//
//   t = clamp((proj(p) - threshold) / (proj(p) - proj(n)), 0, 1)      (t = 1 if proj(p) <= proj(n))
//
// t is 0 at the moment n appears (proj(p) just crossed the threshold, so n is drawn exactly as
// its parent was), grows continuously as the camera approaches, and is 1 when n itself is
// about to split (proj(n) reaches the threshold), where its children appear at t = 0 drawn
// as n. Roots have parent kNoNode and t = 1. t depends continuously on the camera position.
//
// Costs (measured in bench/bench_runtime.cpp, numbers in docs/runtime.md): the from-roots cut
// evaluates each visited node once with a few multiply-adds and no sqrt or division (the test
// is |center - eye|^2 < (error * s / threshold + radius)^2), sixteen at a time with AVX-512 or
// eight with AVX2; nodes are visited level by level in increasing index order, so memory is
// read forwards.
// Morph output costs one sqrt and one division per selected node and its parent.

#include <cstddef>
#include <cstdint>

#include "fas/runtime/hierarchy.h"

namespace fas {
namespace rt {

// Smallest distance used in proj(n), model units.
inline constexpr float kMinDistance = 1e-6f;

// viewport_height / (2 tan(fov_y / 2)): pixels covered by one model unit at distance 1.
float projectionScale(float fov_y_radians, float viewport_height_pixels);

// The 6 frustum planes (left, right, bottom, top, near, far) of a view-projection matrix, in the
// form ViewParams::frustum_planes takes (Gribb-Hartmann). `m` is column-major (OpenGL/GLM
// layout, m[4 * column + row]) and maps to clip space with -w <= x, y, z <= w; for a
// [0, w] depth range (D3D/Vulkan) the near plane is looser than needed, which only culls less.
void frustumPlanesFromMatrix(float planes[24], const float view_projection[16]);

struct ViewParams {
  float camera_position[3] = {0.f, 0.f, 0.f};  // model units, the asset's frame
  // Pixels per model unit at distance 1. If 0, computed from fov_y and viewport_height.
  float projection_scale = 0.f;
  float fov_y = 0.f;             // radians, vertical field of view (used when projection_scale == 0)
  float viewport_height = 0.f;   // pixels (used when projection_scale == 0)
  float pixel_error = 1.f;       // threshold in pixels, >= 0; 1 is a safe default
  // Optional: 6 planes (a, b, c, d), 24 floats; a point p is inside when
  // a*px + b*py + c*pz + d >= 0. Need not be normalized. nullptr = no culling.
  const float* frustum_planes = nullptr;
  uint32_t surfel_budget = 0;    // most nodes to select; 0 = no budget
};

// Worst-case selection size: the leaf count (selected nodes are disjoint subtrees).
uint32_t selectCutBound(const HierarchyView& view);
// Bytes of scratch memory selectCut and selectCutCoherent need.
size_t selectScratchBound(const HierarchyView& view);

struct CutOutput {
  // Caller memory, `capacity` entries each (selectCutBound(view) is always enough).
  uint32_t* nodes = nullptr;    // required: selected node indices (into the asset's node pool)
  uint32_t* parents = nullptr;  // optional: parent of nodes[i], kNoNode for roots
  float* morph = nullptr;       // optional: morph factor t of nodes[i] in [0, 1]
  uint32_t capacity = 0;

  // Results.
  uint32_t count = 0;           // entries written
  float threshold = 0.f;        // threshold used, pixels: pixel_error, or higher when the budget bound
  bool budget_limited = false;  // the budget raised the threshold
  bool budget_exceeded = false; // the visible roots alone exceed the budget (count > budget)
  uint32_t visited = 0;         // nodes evaluated (a cost measure)
};

// The from-roots cut without a budget runs an AVX-512 kernel on x86-64 CPUs that have it
// (F, VL, BW, DQ), else an AVX2 one, which also writes the parents and morph factors (the
// separate pass for the other cuts is AVX2); scalar loops elsewhere (and for outputs shorter
// than selectCutBound). All give the same nodes in
// the same order and the same morph factors, bit for bit; a budget that binds gives the same
// nodes (each with the same parent and morph factor), threshold and flags with every kernel,
// but the SIMD kernels' fast start lists them in another order and visits more nodes
// (`visited`, which also differs between AVX-512 and AVX2). setSelectSimd(false) forces the
// scalar loops in this process, setSelectKernelLimit(SelectKernel::Avx2) keeps to AVX2 (for
// tests and A/B timing, or a CPU where 512-bit code lowers the clock; safe to call at any
// time); selectKernel() says which cut kernel runs, selectSimdActive() whether any SIMD does.
enum class SelectKernel : uint32_t { Scalar = 0, Avx2 = 1, Avx512 = 2 };
void setSelectSimd(bool enabled);  // true: setSelectKernelLimit(Avx512), false: (Scalar)
bool selectSimdActive();
void setSelectKernelLimit(SelectKernel widest);
SelectKernel selectKernel();

// The continuous cut for `params`, from the roots. `view` must have passed validateHierarchy.
// Output order: level by level from the roots, increasing node index within a level (a
// budget that binds: the nodes that needed no refinement in the order they were reached,
// then the ones the budget left unrefined). Returns Ok, BadParams, or BufferTooSmall (capacity or scratch too small;
// out.count is then 0).
Status selectCut(CutOutput& out, const HierarchyView& view, const ViewParams& params,
                 void* scratch, size_t scratch_bytes);

// Frame-coherent selection: the caller keeps a CutState between frames (one per view); each
// call starts from the previous frame's front (selected and culled nodes) and only refines or
// coarsens where the rule changed. The result is the same node set as selectCut for the same
// view when bounds are nested (see above; order may differ). Memory: cutStateBytes(view)
// bytes, caller-owned, passed to initCutState. With a surfel budget the front is not used
// (the budgeted cut is not a threshold cut of the previous frame; the state is reset), but
// the bucket of projected error where the budget stopped is kept: a budget that binds
// starts there next frame and skips the first of its two passes over the hierarchy when
// the stop has not moved (with the SIMD kernels; the cut is selectCut's either way).
// Only translation carries over: a frame whose orientation differs from the previous one's
// (scale, threshold, or the planes' normals: a camera turning with frustum culling, a zoom) is
// selectCut's cut at selectCut's cost, and drops the front. The first frame at the previous
// one's orientation builds the front again (from the roots, with its slacks: a few times
// a plain cut) and the frames after it are incremental. A state never used builds its front
// on the first call.
// With parents or morph factors asked for, every selected node's record is read each frame
// anyway: the coherent update then gains little over selectCut (whose SIMD kernels write them
// as they select), and on large cuts it is slower (docs/runtime.md).
// A state whose memory was overwritten gives BadParams (or BufferTooSmall) and is reset, never
// an out-of-bounds access.
// The fields are managed by initCutState and selectCutCoherent; set count = 0 to restart (e.g.
// after a camera cut or a new hierarchy).
struct CutState {
  uint32_t* front = nullptr;    // [count] previous front, top bit set = culled
  uint32_t* spare = nullptr;    // second buffer the next front is written to
  float* slack = nullptr;       // [count] camera motion (model units) each front entry tolerates
  float* spare_slack = nullptr;
  uint32_t capacity = 0;        // entries of each buffer (the leaf count)
  uint32_t count = 0;           // 0 = empty: the next call starts from the roots
  // The view of the last call; the slacks are valid for it. A change of threshold, scale or
  // plane normals makes the next call a cut from the roots without a front.
  uint32_t slack_valid = 0;
  float eye[3] = {0.f, 0.f, 0.f};
  float scale = 0.f, threshold = 0.f;
  uint32_t has_planes = 0;
  float planes[24] = {};
  // Where the last binding budget stopped (a bucket of projected error below the largest
  // root's), 0xffffffff for none: the next budgeted call tries it first.
  uint32_t budget_bucket = 0xffffffffu;
};
// Slack: the decisions of a front entry (its own and its parent's: refine sphere
// |c - eye| = e s / threshold + r and the frustum planes' signed distances) cannot change
// before the camera (or a plane, at fixed orientation) has moved that far, so an entry with
// slack left is copied without touching the hierarchy. Frames with small motion and a fixed
// view direction become a streaming copy of the front (sixteen entries at a time with
// AVX-512, eight with AVX2; the same output and state as the scalar loop, bit for bit).
size_t cutStateBytes(const HierarchyView& view);
Status initCutState(CutState& state, void* memory, size_t bytes, const HierarchyView& view);
Status selectCutCoherent(CutOutput& out, CutState& state, const HierarchyView& view,
                         const ViewParams& params, void* scratch, size_t scratch_bytes);

// Discrete levels. The caller keeps one LevelSelector per view. The level chosen is the
// coarsest one (highest index; levels are stored finest first) whose projected error
// level_error[l] * s / d is within the threshold, where d is the distance from the camera to
// `model_sphere` (x, y, z, radius; see modelBoundingSphere). If none is, level 0 (finest).
// Hysteresis: the current level is kept while its projected error stays within the threshold;
// switching to a coarser level requires its projected error <= threshold * (1 - hysteresis),
// so a camera hovering at a switching distance does not flicker.
struct LevelSelector {
  uint32_t level = kNoNode;     // current level; kNoNode = none yet (first call picks freely)
  float hysteresis = 0.1f;      // [0, 1)
};
// The bounding sphere of the roots' spheres (the whole model).
void modelBoundingSphere(float sphere[4], const HierarchyView& view);
// Writes the chosen level to *level (and updates `state`). Returns Ok, BadParams or
// BadCounts (the view has no levels).
Status selectLevel(uint32_t* level, LevelSelector& state, const HierarchyView& view,
                   const ViewParams& params, const float model_sphere[4]);

}  // namespace rt
}  // namespace fas
