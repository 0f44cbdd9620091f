/* fas runtime, C API: the same selection as fas/runtime/select.h and hierarchy.h, for engines
 * written in C or binding from other languages. Pure C99 header; every function is a thin
 * wrapper over the C++ one of the same name, with the same rules (see select.h for the
 * selection rule, the budget, and the morph formula). Nothing allocates: outputs and scratch
 * are caller memory sized by the *_bound functions. A null pointer argument gives
 * FAS_BAD_PARAMS (or FAS_BUFFER_TOO_SMALL for a missing buffer), never a crash. */
#ifndef FAS_RUNTIME_H
#define FAS_RUNTIME_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FAS_HIERARCHY_VERSION 1u
#define FAS_NO_NODE 0xffffffffu

typedef enum fas_status {
  FAS_OK = 0,
  FAS_WRONG_VERSION,
  FAS_MISSING_ARRAY,
  FAS_BAD_COUNTS,
  FAS_INDEX_OUT_OF_RANGE,
  FAS_BAD_TOPOLOGY,
  FAS_NOT_MONOTONE,
  FAS_NON_FINITE,
  FAS_BUFFER_TOO_SMALL,
  FAS_TRUNCATED,
  FAS_BAD_PARAMS,
  FAS_NOT_NESTED
} fas_status;

/* Mirrors fas::rt::HierarchyView (fields and meanings identical). */
typedef struct fas_hierarchy_view {
  uint32_t version;
  uint32_t node_count;
  uint32_t leaf_count;
  uint32_t root_count;
  const uint32_t* parent;
  const uint32_t* first_child;
  const uint32_t* child_count;
  const uint32_t* step;
  const float* error;
  const float* bounds;
  uint32_t level_count;
  const float* level_error;
  const uint32_t* level_size;
} fas_hierarchy_view;

/* Element counts of the arrays behind a view (mirrors fas::rt::HierarchyArraySizes). */
typedef struct fas_hierarchy_array_sizes {
  size_t parent, first_child, child_count, step, error, bounds, level_error, level_size;
} fas_hierarchy_array_sizes;

/* Mirrors fas::rt::ViewParams; fill with fas_view_params_init first. */
typedef struct fas_view_params {
  float camera_position[3];
  float projection_scale; /* pixels per unit at distance 1; 0 = from fov_y and viewport_height */
  float fov_y;            /* radians */
  float viewport_height;  /* pixels */
  float pixel_error;      /* threshold, pixels */
  const float* frustum_planes; /* optional, 24 floats (a, b, c, d) x 6, inside: ax+by+cz+d >= 0 */
  uint32_t surfel_budget; /* 0 = none */
} fas_view_params;

/* Mirrors fas::rt::CutOutput. */
typedef struct fas_cut_output {
  uint32_t* nodes;   /* required */
  uint32_t* parents; /* optional */
  float* morph;      /* optional */
  uint32_t capacity;
  uint32_t count;
  float threshold;
  int budget_limited;
  int budget_exceeded;
  uint32_t visited;
} fas_cut_output;

/* Mirrors fas::rt::CutState; set up by fas_init_cut_state, then left to the library. */
typedef struct fas_cut_state {
  uint32_t* front;
  uint32_t* spare;
  float* slack;
  float* spare_slack;
  uint32_t capacity;
  uint32_t count;
  uint32_t slack_valid;
  float eye[3];
  float scale, threshold;
  uint32_t has_planes;
  float planes[24];
  uint32_t budget_bucket; /* where the last binding budget stopped, FAS_NO_NODE for none */
} fas_cut_state;

/* Mirrors fas::rt::CutIndex (cut_index.h): the inner-node index, set by fas_build_cut_index
 * into caller memory and then only read. */
typedef struct fas_cut_index {
  uint32_t node_count, leaf_count, inner_count, inner_roots, root_count, leaf_errors_zero;
  const float *x, *y, *z, *radius, *error;
  const uint32_t *node, *parent, *first_inner, *inner_children, *first_leaf, *leaf_children;
} fas_cut_index;

typedef struct fas_level_selector {
  uint32_t level;   /* FAS_NO_NODE before the first call */
  float hysteresis; /* e.g. 0.1 */
} fas_level_selector;

const char* fas_status_string(fas_status status);
void fas_view_params_init(fas_view_params* params);
void fas_level_selector_init(fas_level_selector* selector);
float fas_projection_scale(float fov_y_radians, float viewport_height_pixels);
void fas_frustum_planes_from_matrix(float planes[24], const float view_projection[16]);

size_t fas_validate_scratch_bound(uint32_t node_count);
fas_status fas_validate(const fas_hierarchy_view* view, void* scratch, size_t scratch_bytes);
fas_status fas_validate_sized(const fas_hierarchy_view* view, const fas_hierarchy_array_sizes* sizes,
                              void* scratch, size_t scratch_bytes);

/* The from-roots cut uses an AVX-512 kernel where the CPU has it, else AVX2, and the morph
 * factors AVX2; results are bit-identical to the scalar loops. fas_set_select_simd(0) forces
 * the scalar loops in this process; fas_set_select_kernel_limit(FAS_SELECT_AVX2) keeps to AVX2
 * (e.g. on a CPU where 512-bit code lowers the clock); fas_select_kernel says which cut kernel
 * runs. */
enum { FAS_SELECT_SCALAR = 0, FAS_SELECT_AVX2 = 1, FAS_SELECT_AVX512 = 2 };
void fas_set_select_simd(int enabled);
int fas_select_simd_active(void);
void fas_set_select_kernel_limit(int widest);
int fas_select_kernel(void);

uint32_t fas_select_cut_bound(const fas_hierarchy_view* view);
size_t fas_select_scratch_bound(const fas_hierarchy_view* view);
fas_status fas_select_cut(fas_cut_output* out, const fas_hierarchy_view* view,
                          const fas_view_params* params, void* scratch, size_t scratch_bytes);

/* The inner-node index of cut_index.h: built once at load time (fas_cut_index_bytes bytes, for a
 * validated view whose inner nodes precede the leaves in every sibling group, as fas-bake
 * writes them; FAS_BAD_TOPOLOGY otherwise), then fas_select_cut_indexed gives fas_select_cut's
 * cut, reading only the inner nodes. */
size_t fas_cut_index_bytes(const fas_hierarchy_view* view);
fas_status fas_build_cut_index(fas_cut_index* index, void* memory, size_t bytes, const fas_hierarchy_view* view);
fas_status fas_select_cut_indexed(fas_cut_output* out, const fas_hierarchy_view* view, const fas_cut_index* index,
                                  const fas_view_params* params, void* scratch, size_t scratch_bytes);
size_t fas_cut_state_bytes(const fas_hierarchy_view* view);
fas_status fas_init_cut_state(fas_cut_state* state, void* memory, size_t bytes,
                              const fas_hierarchy_view* view);
fas_status fas_select_cut_coherent(fas_cut_output* out, fas_cut_state* state,
                                   const fas_hierarchy_view* view, const fas_view_params* params,
                                   void* scratch, size_t scratch_bytes);

void fas_model_bounding_sphere(float sphere[4], const fas_hierarchy_view* view);
fas_status fas_select_level(uint32_t* level, fas_level_selector* selector,
                            const fas_hierarchy_view* view, const fas_view_params* params,
                            const float model_sphere[4]);

#ifdef __cplusplus
}
#endif

#endif /* FAS_RUNTIME_H */
