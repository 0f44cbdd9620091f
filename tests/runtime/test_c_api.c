/* The runtime's C API used from C (compiled as C, called from test_c_api.cpp). Returns 0 on
 * success, else the line of the first failed check. */
#include "fas/runtime/fas_runtime.h"

#include <string.h>

#define CHECK(cond) \
  do {              \
    if (!(cond)) return __LINE__; \
  } while (0)

/* A root (0) with two children (1, 2); node 1 has two leaf children (3, 4). Leaves: 2, 3, 4.
 * Spheres on the x axis, errors 2, 1, 0. */
int fasCApiCheck(void) {
  static const uint32_t parent[5] = {FAS_NO_NODE, 0, 0, 1, 1};
  static const uint32_t first_child[5] = {1, 3, 0, 0, 0};
  static const uint32_t child_count[5] = {2, 2, 0, 0, 0};
  static const uint32_t step[5] = {2, 1, 0, 0, 0};
  static const float error[5] = {2.f, 1.f, 0.f, 0.f, 0.f};
  static const float bounds[20] = {0, 0, 0, 3,  -1, 0, 0, 2,  2, 0, 0, 1,  -2, 0, 0, 1,  0, 0, 0, 1};
  static const float level_error[2] = {0.f, 2.f};
  static const uint32_t level_size[2] = {3, 1};
  unsigned char scratch[512];
  static unsigned char index_memory[2048];
  fas_cut_index index;
  uint32_t nodes[3], parents[3], state_memory[12];
  int best_kernel;
  float morph[3], sphere[4];
  fas_hierarchy_view view;
  fas_hierarchy_array_sizes sizes;
  fas_view_params params;
  fas_cut_output out;
  fas_cut_state state;
  fas_level_selector selector;
  uint32_t level = 99, i;

  memset(&view, 0, sizeof(view));
  view.version = FAS_HIERARCHY_VERSION;
  view.node_count = 5;
  view.leaf_count = 3;
  view.root_count = 1;
  view.parent = parent;
  view.first_child = first_child;
  view.child_count = child_count;
  view.step = step;
  view.error = error;
  view.bounds = bounds;
  view.level_count = 2;
  view.level_error = level_error;
  view.level_size = level_size;

  CHECK(fas_validate_scratch_bound(5) <= sizeof(scratch));
  CHECK(fas_validate(&view, scratch, sizeof(scratch)) == FAS_OK);
  sizes.parent = sizes.first_child = sizes.child_count = sizes.step = sizes.error = 5;
  sizes.bounds = 20;
  sizes.level_error = sizes.level_size = 2;
  CHECK(fas_validate_sized(&view, &sizes, scratch, sizeof(scratch)) == FAS_OK);
  sizes.bounds = 19;
  CHECK(fas_validate_sized(&view, &sizes, scratch, sizeof(scratch)) == FAS_TRUNCATED);
  CHECK(fas_validate(NULL, scratch, sizeof(scratch)) == FAS_BAD_PARAMS);
  CHECK(strlen(fas_status_string(FAS_TRUNCATED)) > 0);

  CHECK(fas_select_cut_bound(&view) == 3);
  CHECK(fas_select_scratch_bound(&view) <= sizeof(scratch));
  fas_view_params_init(&params);
  params.camera_position[2] = 100.f;
  params.fov_y = 1.f;
  params.viewport_height = 1000.f;
  params.pixel_error = 1e6f;
  memset(&out, 0, sizeof(out));
  out.nodes = nodes;
  out.parents = parents;
  out.morph = morph;
  out.capacity = 3;
  CHECK(fas_select_cut(&out, &view, &params, scratch, sizeof(scratch)) == FAS_OK);
  CHECK(out.count == 1 && nodes[0] == 0 && parents[0] == FAS_NO_NODE && morph[0] == 1.f);

  params.pixel_error = 1e-3f;
  CHECK(fas_select_cut(&out, &view, &params, scratch, sizeof(scratch)) == FAS_OK);
  CHECK(out.count == 3);
  for (i = 0; i < out.count; ++i) CHECK(child_count[nodes[i]] == 0 && parents[i] == parent[nodes[i]]);

  /* The scalar loops give the same cut. */
  fas_set_select_simd(0);
  CHECK(fas_select_simd_active() == 0);
  CHECK(fas_select_cut(&out, &view, &params, scratch, sizeof(scratch)) == FAS_OK);
  CHECK(out.count == 3);
  for (i = 0; i < out.count; ++i) CHECK(child_count[nodes[i]] == 0 && parents[i] == parent[nodes[i]]);
  fas_set_select_simd(1);
  /* A kernel limit never selects a wider kernel than asked, and lifting it restores the best. */
  best_kernel = fas_select_kernel();
  fas_set_select_kernel_limit(FAS_SELECT_AVX2);
  CHECK(fas_select_kernel() <= FAS_SELECT_AVX2);
  CHECK(fas_select_cut(&out, &view, &params, scratch, sizeof(scratch)) == FAS_OK);
  CHECK(out.count == 3);
  fas_set_select_kernel_limit(FAS_SELECT_SCALAR);
  CHECK(fas_select_kernel() == FAS_SELECT_SCALAR && fas_select_simd_active() == 0);
  fas_set_select_kernel_limit(FAS_SELECT_AVX512);
  CHECK(fas_select_kernel() == best_kernel);

  params.surfel_budget = 2;
  CHECK(fas_select_cut(&out, &view, &params, scratch, sizeof(scratch)) == FAS_OK);
  CHECK(out.count == 2 && out.budget_limited);
  params.surfel_budget = 0;

  /* The inner-node index: the same cut (leaves 2, 3, 4 at a fine threshold, in its own order). */
  CHECK(fas_cut_index_bytes(&view) <= sizeof(index_memory));
  CHECK(fas_build_cut_index(&index, index_memory, sizeof(index_memory), &view) == FAS_OK);
  CHECK(index.inner_count == 2 && index.inner_roots == 1);
  CHECK(fas_build_cut_index(&index, index_memory, 16, &view) == FAS_BUFFER_TOO_SMALL);
  CHECK(fas_build_cut_index(&index, index_memory, sizeof(index_memory), &view) == FAS_OK);
  CHECK(fas_select_cut_indexed(&out, &view, &index, &params, scratch, sizeof(scratch)) == FAS_OK);
  CHECK(out.count == 3);
  for (i = 0; i < out.count; ++i) CHECK(child_count[nodes[i]] == 0 && parents[i] == parent[nodes[i]]);
  CHECK(fas_select_cut_indexed(&out, &view, NULL, &params, scratch, sizeof(scratch)) == FAS_BAD_PARAMS);

  CHECK(fas_cut_state_bytes(&view) <= sizeof(state_memory));
  CHECK(fas_init_cut_state(&state, state_memory, sizeof(state_memory), &view) == FAS_OK);
  CHECK(fas_select_cut_coherent(&out, &state, &view, &params, scratch, sizeof(scratch)) == FAS_OK);
  CHECK(out.count == 3 && state.count == 3);
  params.pixel_error = 1e6f;
  CHECK(fas_select_cut_coherent(&out, &state, &view, &params, scratch, sizeof(scratch)) == FAS_OK);
  CHECK(out.count == 1 && nodes[0] == 0);
  /* A budget keeps no front, only where it stopped (none here: three leaves take the plain heap). */
  CHECK(state.budget_bucket == FAS_NO_NODE);
  params.pixel_error = 1.f;
  params.surfel_budget = 2;
  CHECK(fas_select_cut_coherent(&out, &state, &view, &params, scratch, sizeof(scratch)) == FAS_OK);
  CHECK(out.count == 2 && out.budget_limited && state.count == 0 && state.budget_bucket == FAS_NO_NODE);
  params.surfel_budget = 0;

  fas_model_bounding_sphere(sphere, &view);
  CHECK(sphere[3] >= 3.f);
  fas_level_selector_init(&selector);
  params.pixel_error = 1.f;
  params.camera_position[2] = 1e4f;
  CHECK(fas_select_level(&level, &selector, &view, &params, sphere) == FAS_OK);
  CHECK(level == 1); /* far away: the coarse level */
  params.camera_position[2] = 4.f;
  CHECK(fas_select_level(&level, &selector, &view, &params, sphere) == FAS_OK);
  CHECK(level == 0);

  params.camera_position[0] = 0.f / 0.f * 0.f;
  CHECK(fas_select_cut(&out, &view, &params, scratch, sizeof(scratch)) == FAS_BAD_PARAMS);
  CHECK(fas_select_cut(NULL, &view, &params, scratch, sizeof(scratch)) == FAS_BAD_PARAMS);
  return 0;
}
