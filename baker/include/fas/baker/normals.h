#pragma once
// Normal estimation for point sets (paper-notes 11): PCA over k nearest neighbors, then a
// consistent orientation.
//
// PCA (Hoppe et al. 1992, "Surface reconstruction from unorganized points", Sec. 3.2): for point
// i with neighbors N(i), the covariance C = sum_{j in N(i) + i} (p_j - m)(p_j - m)^T about their
// mean m; the normal is the eigenvector of C's smallest eigenvalue (cyclic Jacobi on a 3x3 in
// double precision: robust when two eigenvalues are close, e.g. on planes).
//
// Orientation (Hoppe et al. 1992, Sec. 3.3): the symmetric k-NN graph weighted by
// 1 - |n_i . n_j|, its minimum spanning forest (Kruskal, edges ordered by (weight, edge id)),
// and a breadth-first walk of each tree that flips n_j when n_i . n_j < 0. Per tree the seed is
//  - every point whose normal is fixed (given by the input), when the tree has any; otherwise
//  - the point farthest from the tree's centroid (ties: lowest index), oriented away from the
//    centroid: the farthest point of a closed surface from any interior point has its outward
//    normal pointing away from that point.
// With a viewpoint (single-view scans) each free normal is instead flipped to face the viewpoint:
// n . (viewpoint - p) >= 0. O(n k log(n k)) time, O(n k) 8-byte scratch.

#include <cstddef>
#include <cstdint>

namespace fas {

class KdTree;

// PCA normals for the points with estimate[i] != 0 (estimate null: all). `neighbors` holds
// `row` indices per point (knnAll layout), of which the first k (<= row) are used. Unit normals; a point whose neighborhood spans no
// plane direction (all coincident) gets (0, 0, 1) and is counted in the return value.
// `exactly_planar` (optional) counts the neighborhoods that lie in one plane to float precision
// (smallest covariance eigenvalue <= kExactlyPlanar times the trace). A measured surface is never
// that flat over k + 1 points unless its coordinates are quantized: a depth camera's depth
// steps make the nearest points one flat step, whose normal is the sensor's axis.
inline constexpr double kExactlyPlanar = 1e-10;
// Identical for any `threads` (0 = hardware concurrency).
uint64_t estimateNormals(float* normals, const float* positions, size_t count,
                         const uint32_t* neighbors, uint32_t row, uint32_t k,
                         const uint8_t* estimate, uint64_t* exactly_planar = nullptr, uint32_t threads = 0);

// Estimates again, from their k nearest neighbors in `tree` (built on `positions`), the normals
// of the points with redo[i] != 0, one point at a time (knnEach: no neighbor table). Afterwards
// redo[i] is 1 where the new neighborhood is exactly planar too; returns how many are. A
// neighborhood without a plane keeps the normal it had. The normals are left unoriented.
// Identical for any `threads` (0 = hardware concurrency).
uint64_t reestimateNormals(float* normals, const float* positions, size_t count, const KdTree& tree, uint32_t k,
                           uint8_t* redo, uint32_t threads = 0);

// Flips the free normals (fixed[i] == 0; fixed null: all free) for a consistent orientation,
// as described above, over the graph of the first k of `row` neighbors per point. `viewpoint` null: propagation. Returns the number of spanning trees
// (connected components of the k-NN graph), 0 with a viewpoint.
// Identical for any `threads` (0 = hardware concurrency).
uint64_t orientNormals(float* normals, const float* positions, size_t count,
                       const uint32_t* neighbors, uint32_t row, uint32_t k,
                       const uint8_t* fixed, const float* viewpoint, uint32_t threads = 0);

}  // namespace fas
