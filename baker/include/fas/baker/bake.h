#pragma once
// The last baker stage: turns the recorded collapse forest (fas::SurfelHierarchy) into the
// fas::BakedAsset that formats/ serializes (docs/format.md), plus the settings of a whole bake.
//
// buildBakedAsset:
//   1. node pool: the forest re-ordered breadth-first from the roots. Roots come first, ordered
//      by descending creation index (the last collapse's representative first, isolated input
//      surfels last, in descending input order); then, level by level, the children of each node
//      in pool order, each node's children contiguous and also by descending creation index.
//      The order depends on the forest only, so it is deterministic.
//   2. per node: the surfel, the error bound (copied), the collapse step that created it
//      (0 for leaves) and a bounding sphere of the node's own disk and all its descendants'
//      disks (a disk of radius r lies in the sphere of radius r around its center). Each
//      parent's sphere contains its children's spheres, so radii are monotone towards the roots.
//   3. levels: for each ratio, the cut of the forest whose live count is closest to
//      ratio * leaf_count (collapsesForCount, cut.h), its nodes spatially sorted
//      (meshopt_spatialSortRemap) for locality, its geometric error (the largest node error in
//      the cut, model units) and its MSFT_screencoverage threshold computed from the errors
//      (screenCoverageForError below).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fas/baker/context.h"
#include "fas/baker/reorder.h"
#include "fas/baker/simplify.h"
#include "fas/baker/surfelize.h"
#include "fas/data/asset.h"
#include "fas/data/hierarchy.h"
#include "fas/data/model.h"

namespace fas {

// Settings of the level stage of a bake (the CLI maps its flags onto these).
struct LevelConfig {
  // [Limit] 1..32 entries, each in (0, 1], strictly decreasing, the first usually 1.
  // [Units] fraction of the input surfel count. Finest level first.
  std::vector<double> ratios;
  // [Limit] > 0. [Units] pixels. Projected error at which a level is still accepted.
  double error_tolerance_px = 1.0;
  // [Limit] > 0. [Units] pixels. Viewport height the MSFT_screencoverage thresholds are made for.
  double reference_viewport_px = 1080.0;
};

// The ratios `--levels N` means: level i keeps 4^-i of the input surfels. Halving an object's
// size on screen quarters the pixels it covers, so each level is the next screen-size octave.
// [Limit] 1 <= level_count <= 32.
std::vector<double> defaultLevelRatios(uint32_t level_count);

// Default level settings: 5 levels (defaultLevelRatios(5)), 1 px tolerance, 1080 px viewport.
LevelConfig defaultLevelConfig();

// Checks ratios: 1..32 values, each finite and in (0, 1], strictly decreasing. Returns false
// and a one-line reason otherwise.
bool validateLevelRatios(const std::vector<double>& ratios, const char** reason);

// Size of an error on screen, in pixels: an error of `error` model units at `distance` model
// units from a pinhole camera whose viewport is `viewport_px` pixels high and whose vertical
// field of view is `fov_y` radians. Pure; the runtime's refinement rule uses the same quantity
// (projected error = error * projection_scale / distance, projection_scale =
// viewport_px / (2 tan(fov_y / 2))). Returns +inf for distance <= 0.
double projectedErrorPixels(double error, double distance, double viewport_px, double fov_y);

// The MSFT_screencoverage value at which a level of geometric error `error` becomes acceptable.
// Screen coverage is the fraction of the viewport height covered by the model's bounding sphere
// (diameter 2 * bounding_radius). At coverage c one model unit spans c * viewport_px /
// (2 * bounding_radius) pixels, so the level's error projects to
// error * c * viewport_px / (2 * bounding_radius) pixels, and it stays within tolerance_px for
//   c <= C(error) = tolerance_px * 2 * bounding_radius / (error * viewport_px).
// Returns +inf for error <= 0 (always acceptable). Pure.
double screenCoverageForError(double error, double bounding_radius, double tolerance_px,
                              double viewport_px);

// Builds the whole asset: node pool, per-node arrays and levels, as described at the top.
// Level l's screen_coverage is the MSFT_screencoverage entry of LOD l: the coverage below which
// the next coarser level is acceptable, min(1, C(error of level l + 1)), and 0 for the coarsest
// level (never culled). The values never increase from level to level.
// `h` must be a valid forest (asserted); `config.ratios` must pass validateLevelRatios.
// `threads`: workers for the copy into pool order and the levels (0 = hardware concurrency);
// the asset is the same for any count.
void buildBakedAsset(BakedAsset& out, const SurfelHierarchy& h, const LevelConfig& config, uint32_t threads = 0);

// The same with the default tolerance and reference viewport.
void buildBakedAsset(BakedAsset& out, const SurfelHierarchy& h, const std::vector<double>& ratios,
                     uint32_t threads = 0);

// Every setting of a whole bake (input model -> BakedAsset), in one plain struct. fas-bake maps
// its flags onto this; library users start from defaultBakeConfig().
struct BakeConfig {
  // Surfelization of the input (estimated normals and radii, texture sampling); see surfelize.h.
  SurfelizeOptions surfelize;
  // The simplifier (alpha, seed, collapse order, cost variant); see simplify.h.
  SimplifyConfig simplify;
  // Level ratios, error tolerance and reference viewport of the MSFT_screencoverage values.
  LevelConfig levels;
  // [Limit] bool. EXT_meshopt_compression + KHR_mesh_quantization in the written asset. Not used
  // by bake(); the writer's option (formats/asset_writer.h), kept here so that one struct holds
  // every setting of a pipeline step.
  bool compress = false;
  // [Limit] >= 0; 0 = hardware concurrency. [Units] threads. Overrides surfelize.threads and
  // simplify.threads in bake(). The output does not depend on it.
  uint32_t threads = 0;
  // Whether the surfels are put in Morton order before the simplifier (reorder.h): by default
  // only when the input's order is not spatially coherent (a shuffled file), which costs the
  // simplifier 1.4-1.8x the memory and twice the time (2M and 10M shuffled points). The data
  // folder's models are coherent and baked in their own order.
  SpatialReorder reorder = SpatialReorder::Auto;
};

// Defaults: defaultSimplifyConfig(), SurfelizeOptions{}, defaultLevelConfig(), no compression,
// all hardware threads.
BakeConfig defaultBakeConfig();

// What bake() did, for `fas-bake --report`.
struct BakeStats {
  SurfelizeReport surfelize;
  SimplifyStats simplify;
  double seconds_surfelize = 0.0;  // [Units] s
  double seconds_simplify = 0.0;   // [Units] s
  double seconds_levels = 0.0;     // [Units] s
  uint64_t hierarchy_nodes = 0;
  double order_coherence = 1.0;    // orderCoherence() of the surfelized input, in [0, 1]
  bool reordered = false;          // the surfels were put in Morton order (BakeConfig::reorder)
};

// The whole baker: surfelize(model) -> reorder (config.reorder) -> simplify ->
// buildBakedAsset(config.levels). The model must have at least one vertex with finite positions
// (the readers guarantee finiteness; the CLI rejects empty inputs). Progress stages:
// "surfelize", "neighbors", "costs", "simplify", "levels".
// Deterministic for any config.threads.
void bake(BakedAsset& out, BakeStats& stats, const InputModel& model, const BakeConfig& config,
          const Context* context = nullptr);
// The same, releasing the model once it is surfelized (it is not needed by the simplifier, whose
// peak it would otherwise add to: 40 B and more per point of a point cloud). `model` is left empty.
void bake(BakedAsset& out, BakeStats& stats, InputModel&& model, const BakeConfig& config,
          const Context* context = nullptr);

// Bounding sphere of all the disks of a surfel set (center: bounding-box center), as
// (x, y, z, radius). Used for the screen-coverage reference. Zero sphere for an empty set.
void boundingSphere(float out_sphere[4], const SurfelCloud& surfels);

}  // namespace fas
