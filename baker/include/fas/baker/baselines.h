#pragma once
// Baseline simplifiers that fas is compared against (docs/quality.md). Both keep the total
// disk area of the input, so coverage differences come from placement, not from shrinking.
//
// - voxelGridSimplify: PCL VoxelGrid-style clustering. Every occupied cell of a cubic grid
//   becomes one surfel: mean position, normalized sum of normals, mean color, and radius
//   sqrt(sum r_i^2) (the disks' total area). The cell size is found by bisection so that the
//   count is as close as possible to the target.
// - meshoptSimplifyPoints: meshoptimizer 0.18's meshopt_simplifyPoints on positions only;
//   normals and colors are those of the picked points, radii scaled by one factor so that
//   the picked disks' total area equals the input's.
//
// The third baseline of the paper, RAND, is fas::simplify with CollapseOrder::Random.

#include <cstddef>
#include <cstdint>

#include "fas/data/surfels.h"

namespace fas {

struct VoxelGridOptions {
  // Bisection stops when the count is within this fraction of the target. [Limit: > 0]
  double count_tolerance = 0.002;
  uint32_t max_iterations = 60;
};

// Fills `out` with the clustered set; returns its size. `out_cell_size` (may be null) gets the
// cell edge used [model units]. The grid is anchored at the bounding box minimum. Output order:
// cells in ascending (x, y, z) cell-key order. Deterministic.
size_t voxelGridSimplify(SurfelCloud& out, const SurfelCloud& in, size_t target_count,
                         const VoxelGridOptions& options = {}, double* out_cell_size = nullptr);

// Voxel-grid clustering with a given cell size (the step voxelGridSimplify bisects over).
size_t voxelGridCluster(SurfelCloud& out, const SurfelCloud& in, double cell_size);

// Fills `out` with the points meshopt_simplifyPoints keeps (ascending input order); returns
// the count: the closest to target_count that meshopt 0.18 produces for any request. Its grid
// makes counts jump, so at small targets the result can be several percent off (see .cpp).
size_t meshoptSimplifyPoints(SurfelCloud& out, const SurfelCloud& in, size_t target_count);

}  // namespace fas
