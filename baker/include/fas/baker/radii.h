#pragma once
// Radius estimation for point sets without radii (paper-notes 11): disks sized from the local
// sample spacing so that neighboring disks overlap and leave no holes.
//
//   r_i = scale * d_k(i),   d_k(i) = distance from p_i to its k-th nearest other point.
//
// The k-th neighbor distance adapts to the local density (large in sparse regions, where holes
// would otherwise open) and is insensitive to a single close pair. The default scale and k are
// measured in docs/surfelization.md ("Radii"). Points whose k-th neighbor coincides with them
// (duplicates) use the farthest neighbor found; if that is also 0, the mean of the other radii.

#include <cstddef>
#include <cstdint>

namespace fas {

// Writes radii[i] for every i with estimate[i] != 0 (estimate null: all). `dist2` holds `row`
// squared neighbor distances per point, ascending (knnAll layout); column k - 1 is used
// (k <= row; k clamps to row). Returns how many fell back to the mean (all-duplicate rows).
// A point set of one point (row == 0) gets radius 1 (no scale exists).
uint64_t estimateRadii(float* radii, const float* dist2, size_t count, uint32_t row, uint32_t k,
                       float scale, const uint8_t* estimate);

}  // namespace fas
