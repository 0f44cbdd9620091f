#pragma once
// surfelize(): any InputModel (triangle mesh or point set) -> a clean SurfelCloud, with every
// attribute the simplifier needs (position, unit normal, radius > 0, linear color).
//
// Meshes (paper Section 6, paper-notes 12): each non-degenerate triangle is split into four by
// its edge midpoints and one surfel is placed at each sub-triangle's centroid:
//   - normal: the triangle's face normal from its winding, normalize((b - a) x (c - a)); when the
//     model has vertex normals and the face normal points against their sum, it is flipped
//     (the vertex normals are the author's statement of "outside"; a flipped winding is the more
//     common error). Counted in SurfelizeReport::faces_flipped.
//   - radius: the largest distance from the sub-triangle's centroid to its three corners. A disk
//     in the triangle's plane centered at the centroid containing the three corners contains the
//     whole (convex) sub-triangle, so the four disks cover the triangle. All four sub-triangles
//     are congruent to the triangle scaled by 1/2, so r = 0.5 * max_i |g - v_i| with g the
//     triangle's centroid. Rounded up to the next float so rounding never opens a gap.
//   - color: per-vertex colors interpolated at the centroid (barycentric weights (4,1,1)/6,
//     (1,4,1)/6, (1,1,4)/6 and (1,1,1)/3), times the material's base color texture sampled at
//     the interpolated UV (texture.h: bilinear, REPEAT, linear RGB), times baseColorFactor.
//   - zero-area triangles (repeated indices, collinear corners) are skipped and counted; the
//     surfel count is 4 x the non-degenerate triangles, in triangle order, sub-triangles in the
//     order (a, mab, mca), (mab, b, mbc), (mca, mbc, c), (mab, mbc, mca).
//
// Point sets: given normals are renormalized; zero or non-finite ones are estimated (normals.h:
// PCA over the k nearest neighbors) and, when no normal was given at all, consistently oriented
// (Hoppe et al. 1992 MST propagation, outward per connected component, or towards a viewpoint).
// Missing or invalid (<= 0, non-finite) radii come from local spacing (radii.h). Colors as for
// meshes with each point's own attributes (material 0's factor and texture apply when present).
//
// No color anywhere (no vertex colors, no texture, white or no material): every surfel gets
// kNeutralLinearGray, SurfelCloud::has_color = false and report.geometry_only = true.
//
// Deterministic: the output is a pure function of (model, options), identical for any
// `threads` value.

#include <cstdint>
#include <string>
#include <vector>

#include "fas/baker/context.h"
#include "fas/data/model.h"
#include "fas/data/surfels.h"

namespace fas {

struct SurfelizeOptions {
  // [Limit: >= 3] [Units: points] Neighbors (excluding the point) for PCA normal estimation
  // and the orientation graph. 16 is robust to noise on scans and resolves sampled curvature.
  uint32_t normal_neighbors = 16;
  // [Limit: bool] When a quarter or more of the estimated normals come from neighborhoods that
  // are exactly flat (quantized depth: a depth camera's nearest points lie on one depth step,
  // whose normal is the sensor's axis), estimate them again from 3 x normal_neighbors, and
  // again from 3 x as many while a quarter stay flat (at most 256; the office scan: 48, then
  // 144). docs/surfelization.md "Quantized depth": the office scan's 20% level covers 97.6%
  // of its surface instead of 91.8% at 48. A point set that is really flat point for point (a
  // synthetic plane) gets the same normals, but wider bands where two planes meet.
  bool widen_flat_normals = true;
  // [Limit: >= 1] [Units: points] k for spacing-based radii: r = radius_scale * distance to the
  // k-th nearest neighbor.
  uint32_t radius_neighbors = 8;
  // [Limit: > 0] [Units: multiple of the k-th neighbor distance] Measured so that randomly
  // sampled surfaces are covered without holes (docs/surfelization.md, "Radii").
  float radius_scale = 1.4f;
  // [Limit: bool] Single-view scans (a depth frame): orient estimated normals towards
  // `viewpoint` instead of away from each component's interior.
  bool has_viewpoint = false;
  // [Units: model units] The sensor position for has_viewpoint.
  float viewpoint[3] = {0.f, 0.f, 0.f};
  // [Limit: bool] Without has_viewpoint, orient towards the viewpoint the file recorded
  // (InputModel::has_viewpoint: a PCD depth frame's sensor) when there is one.
  bool use_model_viewpoint = true;
  // [Limit: bool] Treat a mesh as its vertices only (a point set); its normals/radii are then
  // estimated from the points.
  bool ignore_triangles = false;
  // [Limit: 0 = hardware concurrency] [Units: threads] Worker threads for the neighbor queries;
  // the result does not depend on it.
  uint32_t threads = 0;
};

struct SurfelizeReport {
  uint64_t input_vertices = 0;
  uint64_t input_triangles = 0;
  uint64_t degenerate_triangles_skipped = 0;
  uint64_t faces_flipped = 0;  // mesh faces whose winding disagreed with their vertex normals
  uint64_t surfels = 0;
  bool from_mesh = false;
  bool normals_estimated = false;  // some normal came from PCA
  bool radii_estimated = false;    // some radius came from spacing
  bool geometry_only = false;      // no color source: neutral gray, has_color = false
  std::string color_source = "none";  // "texture", "vertex", "vertex+texture", "material", "none"
  uint64_t normals_reestimated = 0;   // given normals that were zero/non-finite and re-estimated
  uint64_t normals_degenerate = 0;    // estimated normals whose neighborhood had no plane (fallback)
  uint64_t normals_exactly_planar = 0;  // estimated normals whose k + 1 points lay in one plane
                                        // to float precision (see widen_flat_normals), at the k used
  uint32_t normal_neighbors = 0;        // the k of the estimated normals and of their orientation
                                        // (0: none estimated)
  uint32_t normal_neighbors_max = 0;    // the k the estimated normals finally came from
                                        // (widen_flat_normals: more than normal_neighbors)
  uint64_t radii_reestimated = 0;     // given radii that were <= 0 / non-finite and re-estimated
  uint64_t orientation_components = 0;  // connected components the orientation propagated over
  bool viewpoint_from_model = false;    // estimated normals faced the file's viewpoint (use_model_viewpoint)
  float bbox_min[3] = {0.f, 0.f, 0.f};
  float bbox_max[3] = {0.f, 0.f, 0.f};
  float radius_min = 0.f, radius_mean = 0.f, radius_max = 0.f;
  std::vector<std::string> notes;  // what was estimated or dropped, one line each
};

// Fills `out` (cleared first) and `report` from `model`. Positions must be finite (asserted;
// rejecting them is the readers' job). Progress goes to context->report("surfelize", f).
void surfelize(SurfelCloud& out, SurfelizeReport& report, const InputModel& model,
               const SurfelizeOptions& options, const Context* context = nullptr);

}  // namespace fas
