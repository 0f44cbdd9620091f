// Point-set normals: PCA over k nearest neighbors and MST orientation propagation
// (Hoppe, DeRose, Duchamp, McDonald, Stuetzle 1992, "Surface reconstruction from unorganized
// points", Sections 3.2-3.3). Details and the seed rule are in normals.h.
//
// orientNormals, as pseudocode:
//   edges  = {(i, nbr[i][j])}, key = (bits(1 - |n_i . n_j|), i * row + j), sorted   // Kruskal
//   forest = edges joining different union-find sets
//   for each tree: seeds = fixed points, or the farthest point from the tree centroid
//                  oriented away from it; BFS from the seeds, n_child *= sign(n_parent . n_child)

#include "fas/baker/normals.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "fas/baker/knn.h"
#include "fas/baker/neighbors.h"
#include "parallel.h"
#include "prefetch.h"
#include "sort_ids.h"

namespace fas {
namespace {

// Eigenvector of the smallest eigenvalue of the symmetric 3x3 `a` (cyclic Jacobi rotations),
// and that eigenvalue over the trace in `out_ratio`. Returns false when `a` is zero (no
// direction at all).
bool smallestEigenvector(double out[3], double& out_ratio, double a[3][3]) {
  double v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const double scale = std::fabs(a[0][0]) + std::fabs(a[1][1]) + std::fabs(a[2][2]);
  if (!(scale > 0.0)) return false;
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = std::fabs(a[0][1]) + std::fabs(a[0][2]) + std::fabs(a[1][2]);
    if (off <= 1e-15 * scale) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0.0) continue;
        // Rotation that zeroes a[p][q] (Numerical Recipes' stable form).
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int r = 0; r < 3; ++r) {  // a = a * J
          const double arp = a[r][p], arq = a[r][q];
          a[r][p] = c * arp - s * arq;
          a[r][q] = s * arp + c * arq;
        }
        for (int r = 0; r < 3; ++r) {  // a = J^T * a
          const double apr = a[p][r], aqr = a[q][r];
          a[p][r] = c * apr - s * aqr;
          a[q][r] = s * apr + c * aqr;
        }
        for (int r = 0; r < 3; ++r) {  // v = v * J
          const double vrp = v[r][p], vrq = v[r][q];
          v[r][p] = c * vrp - s * vrq;
          v[r][q] = s * vrp + c * vrq;
        }
      }
  }
  int m = 0;
  for (int i = 1; i < 3; ++i)
    if (a[i][i] < a[m][m]) m = i;
  const double len = std::sqrt(v[0][m] * v[0][m] + v[1][m] * v[1][m] + v[2][m] * v[2][m]);
  for (int r = 0; r < 3; ++r) out[r] = v[r][m] / len;
  out_ratio = a[m][m] / (a[0][0] + a[1][1] + a[2][2]);
  return true;
}

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];  // path halving
    x = parent[x];
  }
  return x;
}

// Sorts distinct keys on up to `threads` threads: split at a sampled median, the two sides
// sorted concurrently. Distinct keys have one sorted order, so the result is the same for any
// thread count; no memory beyond the keys.
void sortDistinctKeys(uint64_t* first, uint64_t* last, uint32_t threads) {
  const size_t n = size_t(last - first);
  if (threads < 2 || n < (size_t(1) << 16)) {
    sortKeys(first, last);
    return;
  }
  uint64_t sample[255];
  for (size_t s = 0; s < 255; ++s) sample[s] = first[n * (2 * s + 1) / 510];
  std::nth_element(sample, sample + 127, sample + 255);
  const uint64_t pivot = sample[127];
  uint64_t* middle = std::partition(first, last, [pivot](uint64_t key) { return key < pivot; });
  const uint32_t left = threads / 2;
  forEachChunk(2, 1, 2, [&](uint32_t, size_t side, size_t, size_t) {
    if (side == 0) sortDistinctKeys(first, middle, left);
    else sortDistinctKeys(middle, last, threads - left);
  });
}

float dot3(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void flip(float* n) {
  n[0] = -n[0];
  n[1] = -n[1];
  n[2] = -n[2];
}

enum class Pca { kPlane, kExactlyPlanar, kDegenerate };

// The PCA normal of point i and its k neighbors `nbr` into out[3]; (0, 0, 1) when they span no
// plane direction (all coincident).
Pca pcaNormal(float out[3], const float* positions, size_t i, const uint32_t* nbr, uint32_t k) {
  // Mean and covariance relative to p_i (subtracting it first keeps precision far from the origin).
  const float* pi = positions + 3 * i;
  double mean[3] = {0, 0, 0};
  double cov[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  for (uint32_t j = 0; j < k; ++j) {
    const float* pj = positions + 3 * size_t(nbr[j]);
    const double d[3] = {double(pj[0]) - pi[0], double(pj[1]) - pi[1], double(pj[2]) - pi[2]};
    for (int r = 0; r < 3; ++r) {
      mean[r] += d[r];
      for (int c = r; c < 3; ++c) cov[r][c] += d[r] * d[c];
    }
  }
  const double m = double(k) + 1.0;  // the point itself contributes d = 0
  for (int r = 0; r < 3; ++r) mean[r] /= m;
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c) {
      cov[r][c] = cov[r][c] / m - mean[r] * mean[c];
      cov[c][r] = cov[r][c];
    }
  double n[3], ratio = 0.0;
  if (k < 2 || !smallestEigenvector(n, ratio, cov)) {
    out[0] = 0.f;
    out[1] = 0.f;
    out[2] = 1.f;
    return Pca::kDegenerate;
  }
  for (int r = 0; r < 3; ++r) out[r] = float(n[r]);
  return ratio <= kExactlyPlanar ? Pca::kExactlyPlanar : Pca::kPlane;
}

}  // namespace

uint64_t estimateNormals(float* normals, const float* positions, size_t count,
                         const uint32_t* neighbors, uint32_t row, uint32_t k,
                         const uint8_t* estimate, uint64_t* exactly_planar, uint32_t threads) {
  assert(k <= row);
  threads = resolveThreadCount(threads);
  // Each point's normal depends on its own row alone; the counts are sums, so any split and
  // any thread count give the same result.
  std::atomic<uint64_t> degenerate{0}, flat{0};
  forEachChunk(count, 16384, threads, [&](uint32_t, size_t, size_t begin, size_t end) {
    uint64_t chunk_degenerate = 0, chunk_flat = 0;
    for (size_t i = begin; i < end; ++i) {
      if (estimate && !estimate[i]) continue;
      const Pca r = pcaNormal(normals + 3 * i, positions, i, neighbors + i * row, k);
      chunk_degenerate += r == Pca::kDegenerate;
      chunk_flat += r == Pca::kExactlyPlanar;
    }
    degenerate += chunk_degenerate;
    flat += chunk_flat;
  });
  if (exactly_planar) *exactly_planar = flat;
  return degenerate;
}

uint64_t reestimateNormals(float* normals, const float* positions, size_t count, const KdTree& tree, uint32_t k,
                           uint8_t* redo, uint32_t threads) {
  knnEach(tree, k, redo, threads, [&](uint32_t i, const uint32_t* nbr, const float*) {
    float n[3];
    const Pca r = pcaNormal(n, positions, i, nbr, std::min<uint32_t>(k, uint32_t(count - 1)));
    if (r != Pca::kDegenerate) std::copy(n, n + 3, normals + 3 * size_t(i));  // else: keep the one it had
    redo[i] = r == Pca::kExactlyPlanar;
  });
  uint64_t planar = 0;
  for (size_t i = 0; i < count; ++i) planar += redo[i];
  return planar;
}

uint64_t orientNormals(float* normals, const float* positions, size_t count,
                       const uint32_t* neighbors, uint32_t row, uint32_t k,
                       const uint8_t* fixed, const float* viewpoint, uint32_t threads) {
  assert(k <= row);
  threads = resolveThreadCount(threads);
  if (viewpoint) {
    for (size_t i = 0; i < count; ++i) {
      if (fixed && fixed[i]) continue;
      float to_view[3];
      for (int c = 0; c < 3; ++c) to_view[c] = viewpoint[c] - positions[3 * i + c];
      if (dot3(normals + 3 * i, to_view) < 0.f) flip(normals + 3 * i);
    }
    return 0;
  }
  if (count == 0) return 0;
  assert(count * size_t(row) < (size_t(1) << 32));
  // Kruskal on 64-bit keys: high half the weight's float bits (non-negative floats order like
  // their bit patterns), low half the directed edge id; unique keys make the sort deterministic.
  // Each undirected edge once: from its lower endpoint, or from the higher one when the lower
  // does not list it (asymmetric k-NN). The edges are marked (a bit per k-NN entry) and counted
  // first, so that the keys take 8 bytes per edge (about 0.6 k per point) rather than per k-NN
  // entry: they are the estimation's memory peak.
  // Chunks of points start on a word of `is_edge` (kChunk is a multiple of 64), and each
  // writes its keys at its own offset: the keys come out in the same order for any thread count.
  constexpr size_t kChunk = 16384;
  const size_t chunks = (count + kChunk - 1) / kChunk;
  std::vector<uint64_t> is_edge((count * k + 63) / 64, 0);
  std::vector<size_t> chunk_start(chunks + 1, 0);
  forEachChunk(count, kChunk, threads, [&](uint32_t, size_t c, size_t begin, size_t end) {
    size_t found = 0;
    for (size_t i = begin; i < end; ++i)
      for (uint32_t j = 0; j < k; ++j) {
        const uint32_t other = neighbors[i * row + j];
        if (other == kNoPoint || other == i) continue;
        if (other < i) {
          const uint32_t* back = neighbors + size_t(other) * row;
          if (std::find(back, back + k, uint32_t(i)) != back + k) continue;
        }
        const size_t entry = i * k + j;
        is_edge[entry / 64] |= uint64_t(1) << (entry % 64);
        ++found;
      }
    chunk_start[c + 1] = found;
  });
  for (size_t c = 0; c < chunks; ++c) chunk_start[c + 1] += chunk_start[c];
  const size_t edges = chunk_start[chunks];
  std::unique_ptr<uint64_t[]> keys(new uint64_t[edges]);  // every key written below
  forEachChunk(count, kChunk, threads, [&](uint32_t, size_t c, size_t begin, size_t end) {
    size_t out = chunk_start[c];
    for (size_t i = begin; i < end; ++i)
      for (uint32_t j = 0; j < k; ++j) {
        const size_t entry = i * k + j;
        if (!((is_edge[entry / 64] >> (entry % 64)) & 1)) continue;
        const uint32_t other = neighbors[i * row + j];
        float w = 1.f - std::fabs(dot3(normals + 3 * i, normals + 3 * size_t(other)));
        w = std::max(w, 0.f);
        uint32_t bits;
        std::memcpy(&bits, &w, 4);
        keys[out++] = (uint64_t(bits) << 32) | uint64_t(i * row + j);
      }
  });
  std::vector<uint64_t>().swap(is_edge);
  sortDistinctKeys(keys.get(), keys.get() + edges, threads);

  std::vector<uint32_t> parent(count);
  for (size_t i = 0; i < count; ++i) parent[i] = uint32_t(i);
  // Tree edges as an adjacency in CSR form, built after the forest is known.
  std::vector<uint32_t> tree_a, tree_b;
  tree_a.reserve(count);
  tree_b.reserve(count);
  // The keys are in weight order, so each edge's neighbor entry and union-find records are
  // random reads: they are prefetched 32 edges ahead (the loop's time on a 2M-point set was
  // mostly those misses; 16 ahead left the orientation 4% slower, 64 the same as 32).
  constexpr size_t kAhead = 32;
  for (size_t q = 0; q < edges; ++q) {
    if (q + kAhead < edges) {
      const uint32_t ahead = uint32_t(keys[q + kAhead] & 0xffffffffu);
      prefetch(neighbors + ahead);
      prefetch(parent.data() + ahead / row);
    }
    if (q + kAhead / 2 < edges) prefetch(parent.data() + neighbors[uint32_t(keys[q + kAhead / 2] & 0xffffffffu)]);
    const uint32_t e = uint32_t(keys[q] & 0xffffffffu);
    const uint32_t a = e / row, b = neighbors[e];
    const uint32_t ra = findRoot(parent, a), rb = findRoot(parent, b);
    if (ra == rb) continue;
    parent[std::max(ra, rb)] = std::min(ra, rb);  // deterministic union: lower root wins
    tree_a.push_back(a);
    tree_b.push_back(b);
  }
  keys.reset();

  std::vector<uint32_t> offset(count + 1, 0), adjacency(2 * tree_a.size());
  for (size_t e = 0; e < tree_a.size(); ++e) {
    ++offset[tree_a[e] + 1];
    ++offset[tree_b[e] + 1];
  }
  for (size_t i = 0; i < count; ++i) offset[i + 1] += offset[i];
  {
    std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
    for (size_t e = 0; e < tree_a.size(); ++e) {
      adjacency[fill[tree_a[e]]++] = tree_b[e];
      adjacency[fill[tree_b[e]]++] = tree_a[e];
    }
  }
  std::vector<uint32_t>().swap(tree_a);
  std::vector<uint32_t>().swap(tree_b);

  // Components: dense ids in order of their lowest point index.
  std::vector<uint32_t> component(count);
  std::vector<uint32_t> root_to_component(count, kNoPoint);
  uint32_t components = 0;
  for (size_t i = 0; i < count; ++i) {
    const uint32_t r = findRoot(parent, uint32_t(i));
    if (root_to_component[r] == kNoPoint) root_to_component[r] = components++;
    component[i] = root_to_component[r];
  }
  std::vector<uint32_t>().swap(root_to_component);
  std::vector<uint32_t>().swap(parent);

  // Per component: whether it has fixed normals, its centroid, and its farthest point.
  std::vector<uint8_t> has_fixed(components, 0);
  std::vector<double> centroid(3 * size_t(components), 0.0);
  std::vector<uint32_t> members(components, 0);
  for (size_t i = 0; i < count; ++i) {
    const uint32_t c = component[i];
    if (fixed && fixed[i]) has_fixed[c] = 1;
    for (int d = 0; d < 3; ++d) centroid[3 * size_t(c) + d] += positions[3 * i + d];
    ++members[c];
  }
  for (uint32_t c = 0; c < components; ++c)
    for (int d = 0; d < 3; ++d) centroid[3 * size_t(c) + d] /= double(members[c]);
  std::vector<uint32_t> farthest(components, kNoPoint);
  std::vector<double> farthest_d2(components, -1.0);
  for (size_t i = 0; i < count; ++i) {
    const uint32_t c = component[i];
    if (has_fixed[c]) continue;
    double d2 = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double x = positions[3 * i + d] - centroid[3 * size_t(c) + d];
      d2 += x * x;
    }
    if (d2 > farthest_d2[c]) {  // strict: the lowest index wins ties
      farthest_d2[c] = d2;
      farthest[c] = uint32_t(i);
    }
  }

  // Breadth-first propagation from the seeds (all fixed points in index order, then the
  // farthest point of each component without fixed normals).
  std::vector<uint8_t> visited(count, 0);
  std::vector<uint32_t> queue;
  queue.reserve(count);
  for (size_t i = 0; i < count; ++i)
    if (fixed && fixed[i]) {
      visited[i] = 1;
      queue.push_back(uint32_t(i));
    }
  for (uint32_t c = 0; c < components; ++c) {
    if (has_fixed[c]) continue;
    const uint32_t s = farthest[c];
    float away[3];
    for (int d = 0; d < 3; ++d) away[d] = float(positions[3 * size_t(s) + d] - centroid[3 * size_t(c) + d]);
    if (dot3(normals + 3 * size_t(s), away) < 0.f) flip(normals + 3 * size_t(s));
    visited[s] = 1;
    queue.push_back(s);
  }
  for (size_t head = 0; head < queue.size(); ++head) {
    const uint32_t a = queue[head];
    for (uint32_t e = offset[a]; e < offset[a + 1]; ++e) {
      const uint32_t b = adjacency[e];
      if (visited[b]) continue;
      visited[b] = 1;
      if (dot3(normals + 3 * size_t(a), normals + 3 * size_t(b)) < 0.f) flip(normals + 3 * size_t(b));
      queue.push_back(b);
    }
  }
  assert(queue.size() == count);
  return components;
}

}  // namespace fas
