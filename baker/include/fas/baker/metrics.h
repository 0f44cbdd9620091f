#pragma once
// Surfel-set error metrics: how far a simplified level is from the original surfel set, in
// geometry, normals, color and surface coverage. Plain arrays in, numbers out; no IO.
// Definitions with formulas and units: docs/metrics.md.
//
// Distances are point-to-disk distances. For a point p and a closed disk (center c, unit
// normal n, radius r), with v = p - c:
//   h   = dot(v, n)                     (normal offset)
//   rho = |v - h n|                     (in-plane distance from the center)
//   d(p, disk) = sqrt(h^2 + max(0, rho - r)^2)
// "The nearest disk" of p is the disk minimizing d; ties go to the lower disk index. The search
// is exact for any mix of radii (a bounding-box hierarchy over the disks' exact boxes).

#include <cstddef>
#include <cstdint>

#include "fas/data/surfels.h"

namespace fas {

struct MetricsOptions {
  // Coverage samples drawn on the original disks, on average per original surfel; each disk
  // gets a share proportional to its area (systematic sampling over the cumulative area).
  // [Limit: >= 1] [Units: samples per surfel]
  uint32_t coverage_samples_per_surfel = 4;
  // A sample is covered by a level disk when |h| <= coverage_normal_tolerance * r_level and
  // rho <= r_level (the slab half-height is relative to the covering disk's radius, which
  // absorbs the sagitta of a flat disk on a curved surface: r^2 / 2R <= r / 4 while r <= R / 2).
  // [Limit: > 0] [Units: fraction of the level disk's radius]
  float coverage_normal_tolerance = 0.25f;
  // ... and when the angle between the sample's normal and the level disk's normal is at most
  // this (so a disk on the front of a thin sheet does not cover its back).
  // [Limit: 0..180] [Units: degrees]
  float coverage_max_normal_angle_deg = 60.f;
  // Seed of the coverage sampling. [Units: any]
  uint64_t seed = 1;
  // Worker threads; 0 = std::thread::hardware_concurrency(). Results do not depend on it.
  uint32_t threads = 0;
};

struct SurfelSetError {
  double diagonal = 0.0;         // bounding-box diagonal of the original [model units]
  double geo_rms = 0.0;          // original centers -> nearest level disk, RMS of d / diagonal
  double geo_max = 0.0;          // ... max of d / diagonal
  double rev_rms = 0.0;          // level centers -> nearest original disk, RMS of d / diagonal
  double rev_max = 0.0;          // ... max of d / diagonal
  double normal_mean_deg = 0.0;  // mean angle between an original normal and its nearest level disk's normal [deg]
  // Color of the nearest level disk vs the original surfel's color, both sRGB-encoded in [0, 1]
  // (what an 8-bit image would store, divided by 255), RMSE over the 3 channels of every
  // original surfel; PSNR = 20 log10(1 / rmse) [dB], +inf when equal. NaN when the original
  // has no color (has_color false).
  double color_rmse = 0.0;
  double color_psnr = 0.0;
  double coverage = 0.0;         // fraction of the coverage samples on the original covered by a level disk [0, 1]
  size_t count = 0;              // level surfels
};

// Compares `level` against `original` (both non-empty). Deterministic for a given options.seed,
// whatever options.threads.
void compareSurfelSets(SurfelSetError& out, const SurfelCloud& original, const SurfelCloud& level,
                       const MetricsOptions& options = {});

// For every query point (3 floats each), the index of the nearest disk of `disks` (as defined
// above) and its distance d. `out_index` and `out_distance` get `query_count` entries each.
// Exposed for tools and tests that need an exact nearest-disk lookup.
void nearestDisks(uint32_t* out_index, float* out_distance, const float* query_points, size_t query_count,
                  const SurfelCloud& disks, uint32_t threads = 0);

}  // namespace fas
