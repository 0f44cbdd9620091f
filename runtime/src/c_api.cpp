// C API over fas/runtime/select.h, cut_index.h and hierarchy.h: struct conversion only, no
// logic of its own.

#include "fas/runtime/fas_runtime.h"

#include "fas/runtime/cut_index.h"
#include "fas/runtime/hierarchy.h"
#include "fas/runtime/select.h"

namespace {

using namespace fas::rt;

static_assert(FAS_HIERARCHY_VERSION == kHierarchyVersion, "C and C++ versions differ");
static_assert(FAS_NO_NODE == kNoNode, "C and C++ sentinels differ");
static_assert(FAS_SELECT_AVX2 == int(SelectKernel::Avx2) && FAS_SELECT_AVX512 == int(SelectKernel::Avx512),
              "C and C++ kernel names differ");
static_assert(int(FAS_BAD_PARAMS) == int(Status::BadParams), "C and C++ status codes differ");
static_assert(int(FAS_NOT_NESTED) == int(Status::NotNested), "C and C++ status codes differ");
static_assert(int(FAS_TRUNCATED) == int(Status::Truncated), "C and C++ status codes differ");
static_assert(int(FAS_BUFFER_TOO_SMALL) == int(Status::BufferTooSmall), "C and C++ status codes differ");

HierarchyView toCpp(const fas_hierarchy_view& c) {
  HierarchyView v;
  v.version = c.version;
  v.node_count = c.node_count;
  v.leaf_count = c.leaf_count;
  v.root_count = c.root_count;
  v.parent = c.parent;
  v.first_child = c.first_child;
  v.child_count = c.child_count;
  v.step = c.step;
  v.error = c.error;
  v.bounds = c.bounds;
  v.level_count = c.level_count;
  v.level_error = c.level_error;
  v.level_size = c.level_size;
  return v;
}

ViewParams toCpp(const fas_view_params& c) {
  ViewParams p;
  for (int k = 0; k < 3; ++k) p.camera_position[k] = c.camera_position[k];
  p.projection_scale = c.projection_scale;
  p.fov_y = c.fov_y;
  p.viewport_height = c.viewport_height;
  p.pixel_error = c.pixel_error;
  p.frustum_planes = c.frustum_planes;
  p.surfel_budget = c.surfel_budget;
  return p;
}

CutOutput toCpp(const fas_cut_output& c) {
  CutOutput o;
  o.nodes = c.nodes;
  o.parents = c.parents;
  o.morph = c.morph;
  o.capacity = c.capacity;
  return o;
}

void fromCpp(fas_cut_output& c, const CutOutput& o) {
  c.count = o.count;
  c.threshold = o.threshold;
  c.budget_limited = o.budget_limited ? 1 : 0;
  c.budget_exceeded = o.budget_exceeded ? 1 : 0;
  c.visited = o.visited;
}

fas_status toC(Status s) { return static_cast<fas_status>(s); }

CutIndex toCpp(const fas_cut_index& c) {
  CutIndex i;
  i.node_count = c.node_count, i.leaf_count = c.leaf_count, i.inner_count = c.inner_count;
  i.inner_roots = c.inner_roots, i.root_count = c.root_count, i.leaf_errors_zero = c.leaf_errors_zero;
  i.x = c.x, i.y = c.y, i.z = c.z, i.radius = c.radius, i.error = c.error;
  i.node = c.node, i.parent = c.parent, i.first_inner = c.first_inner, i.inner_children = c.inner_children;
  i.first_leaf = c.first_leaf, i.leaf_children = c.leaf_children;
  return i;
}

void fromCpp(fas_cut_index& c, const CutIndex& i) {
  c.node_count = i.node_count, c.leaf_count = i.leaf_count, c.inner_count = i.inner_count;
  c.inner_roots = i.inner_roots, c.root_count = i.root_count, c.leaf_errors_zero = i.leaf_errors_zero;
  c.x = i.x, c.y = i.y, c.z = i.z, c.radius = i.radius, c.error = i.error;
  c.node = i.node, c.parent = i.parent, c.first_inner = i.first_inner, c.inner_children = i.inner_children;
  c.first_leaf = i.first_leaf, c.leaf_children = i.leaf_children;
}

CutState toCpp(const fas_cut_state& c) {
  CutState s;
  s.front = c.front;
  s.spare = c.spare;
  s.slack = c.slack;
  s.spare_slack = c.spare_slack;
  s.capacity = c.capacity;
  s.count = c.count;
  s.slack_valid = c.slack_valid;
  for (int k = 0; k < 3; ++k) s.eye[k] = c.eye[k];
  s.scale = c.scale;
  s.threshold = c.threshold;
  s.has_planes = c.has_planes;
  for (int k = 0; k < 24; ++k) s.planes[k] = c.planes[k];
  s.budget_bucket = c.budget_bucket;
  return s;
}

void fromCpp(fas_cut_state& c, const CutState& s) {
  c.front = s.front;
  c.spare = s.spare;
  c.slack = s.slack;
  c.spare_slack = s.spare_slack;
  c.capacity = s.capacity;
  c.count = s.count;
  c.slack_valid = s.slack_valid;
  for (int k = 0; k < 3; ++k) c.eye[k] = s.eye[k];
  c.scale = s.scale;
  c.threshold = s.threshold;
  c.has_planes = s.has_planes;
  for (int k = 0; k < 24; ++k) c.planes[k] = s.planes[k];
  c.budget_bucket = s.budget_bucket;
}

}  // namespace

extern "C" {

const char* fas_status_string(fas_status status) { return statusString(static_cast<Status>(status)); }

void fas_view_params_init(fas_view_params* params) {
  if (!params) return;
  const ViewParams d;
  for (int k = 0; k < 3; ++k) params->camera_position[k] = d.camera_position[k];
  params->projection_scale = d.projection_scale;
  params->fov_y = d.fov_y;
  params->viewport_height = d.viewport_height;
  params->pixel_error = d.pixel_error;
  params->frustum_planes = d.frustum_planes;
  params->surfel_budget = d.surfel_budget;
}

void fas_level_selector_init(fas_level_selector* selector) {
  if (!selector) return;
  const LevelSelector d;
  selector->level = d.level;
  selector->hysteresis = d.hysteresis;
}

float fas_projection_scale(float fov_y_radians, float viewport_height_pixels) {
  return projectionScale(fov_y_radians, viewport_height_pixels);
}

void fas_frustum_planes_from_matrix(float planes[24], const float view_projection[16]) {
  if (planes && view_projection) frustumPlanesFromMatrix(planes, view_projection);
}

size_t fas_validate_scratch_bound(uint32_t node_count) { return validateScratchBound(node_count); }

fas_status fas_validate(const fas_hierarchy_view* view, void* scratch, size_t scratch_bytes) {
  if (!view) return FAS_BAD_PARAMS;
  return toC(validateHierarchy(toCpp(*view), scratch, scratch_bytes));
}

fas_status fas_validate_sized(const fas_hierarchy_view* view, const fas_hierarchy_array_sizes* sizes,
                              void* scratch, size_t scratch_bytes) {
  if (!view || !sizes) return FAS_BAD_PARAMS;
  HierarchyArraySizes s;
  s.parent = sizes->parent;
  s.first_child = sizes->first_child;
  s.child_count = sizes->child_count;
  s.step = sizes->step;
  s.error = sizes->error;
  s.bounds = sizes->bounds;
  s.level_error = sizes->level_error;
  s.level_size = sizes->level_size;
  return toC(validateHierarchy(toCpp(*view), s, scratch, scratch_bytes));
}

uint32_t fas_select_cut_bound(const fas_hierarchy_view* view) {
  return view ? selectCutBound(toCpp(*view)) : 0;
}

void fas_set_select_simd(int enabled) { setSelectSimd(enabled != 0); }

int fas_select_simd_active(void) { return selectSimdActive() ? 1 : 0; }

void fas_set_select_kernel_limit(int widest) {
  setSelectKernelLimit(widest <= FAS_SELECT_SCALAR ? SelectKernel::Scalar
                       : widest == FAS_SELECT_AVX2 ? SelectKernel::Avx2
                                                   : SelectKernel::Avx512);
}

int fas_select_kernel(void) { return int(selectKernel()); }

size_t fas_select_scratch_bound(const fas_hierarchy_view* view) {
  return view ? selectScratchBound(toCpp(*view)) : 0;
}

fas_status fas_select_cut(fas_cut_output* out, const fas_hierarchy_view* view,
                          const fas_view_params* params, void* scratch, size_t scratch_bytes) {
  if (!out || !view || !params) return FAS_BAD_PARAMS;
  CutOutput o = toCpp(*out);
  const Status s = selectCut(o, toCpp(*view), toCpp(*params), scratch, scratch_bytes);
  fromCpp(*out, o);
  return toC(s);
}

size_t fas_cut_index_bytes(const fas_hierarchy_view* view) { return view ? cutIndexBytes(toCpp(*view)) : 0; }

fas_status fas_build_cut_index(fas_cut_index* index, void* memory, size_t bytes, const fas_hierarchy_view* view) {
  if (!index || !view) return FAS_BAD_PARAMS;
  CutIndex i;
  const Status s = buildCutIndex(i, memory, bytes, toCpp(*view));
  fromCpp(*index, i);
  return toC(s);
}

fas_status fas_select_cut_indexed(fas_cut_output* out, const fas_hierarchy_view* view, const fas_cut_index* index,
                                  const fas_view_params* params, void* scratch, size_t scratch_bytes) {
  if (!out || !view || !index || !params) return FAS_BAD_PARAMS;
  CutOutput o = toCpp(*out);
  const Status s = selectCutIndexed(o, toCpp(*view), toCpp(*index), toCpp(*params), scratch, scratch_bytes);
  fromCpp(*out, o);
  return toC(s);
}

size_t fas_cut_state_bytes(const fas_hierarchy_view* view) { return view ? cutStateBytes(toCpp(*view)) : 0; }

fas_status fas_init_cut_state(fas_cut_state* state, void* memory, size_t bytes,
                              const fas_hierarchy_view* view) {
  if (!state || !view) return FAS_BAD_PARAMS;
  CutState cs;
  const Status s = initCutState(cs, memory, bytes, toCpp(*view));
  fromCpp(*state, cs);
  return toC(s);
}

fas_status fas_select_cut_coherent(fas_cut_output* out, fas_cut_state* state,
                                   const fas_hierarchy_view* view, const fas_view_params* params,
                                   void* scratch, size_t scratch_bytes) {
  if (!out || !state || !view || !params) return FAS_BAD_PARAMS;
  CutOutput o = toCpp(*out);
  CutState cs = toCpp(*state);
  const Status s = selectCutCoherent(o, cs, toCpp(*view), toCpp(*params), scratch, scratch_bytes);
  fromCpp(*state, cs);
  fromCpp(*out, o);
  return toC(s);
}

void fas_model_bounding_sphere(float sphere[4], const fas_hierarchy_view* view) {
  if (!sphere || !view) return;
  modelBoundingSphere(sphere, toCpp(*view));
}

fas_status fas_select_level(uint32_t* level, fas_level_selector* selector,
                            const fas_hierarchy_view* view, const fas_view_params* params,
                            const float model_sphere[4]) {
  if (!level || !selector || !view || !params) return FAS_BAD_PARAMS;
  LevelSelector ls;
  ls.level = selector->level;
  ls.hysteresis = selector->hysteresis;
  const Status s = selectLevel(level, ls, toCpp(*view), toCpp(*params), model_sphere);
  selector->level = ls.level;
  return toC(s);
}

}  // extern "C"
