#pragma once
// Synthetic surfel hierarchies with answers known by construction, for the runtime's tests,
// benchmark and examples: the leaves are a width x height grid of disks (spacing 1) on a
// height field z = amplitude * sin(x / 7) * cos(y / 5); the grid is split into root tiles,
// and each tile is split in half along its longer side until single cells remain (a binary
// tree, like the baker's pairwise collapses). Node order is breadth-first from the roots with
// contiguous children, as in a baked asset.
//
//   tile 4x2 -> 2x2 | 2x2 -> 1x2 | 1x2 ... -> 1x1 leaves
//
// Bounds are merged bottom-up (each child's sphere lies inside its parent's: nested), the
// error of an interior node is kErrorScale times its sphere radius (monotone towards the
// roots; a merged disk deviates from its leaves by a fraction of its extent), leaves have
// error 0. Levels: level 0 is the leaves; level l >= 1 is the cut at error kErrorScale * 2^l.
// Build time and memory are O(nodes): ~40 bytes per node without surfel attributes.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "fas/runtime/hierarchy.h"

namespace fas {
namespace test {

inline constexpr float kErrorScale = 0.05f;

struct SyntheticHierarchy {
  uint32_t leaf_count = 0;
  uint32_t root_count = 0;
  std::vector<uint32_t> parent, first_child, child_count, step;
  std::vector<float> error, bounds;
  std::vector<float> level_error;
  std::vector<uint32_t> level_size;
  // Surfel attributes of every node (only with `with_surfels`): pool data for renderers.
  std::vector<float> positions, normals, radii, colors;

  uint32_t nodeCount() const { return uint32_t(parent.size()); }

  rt::HierarchyView view() const {
    rt::HierarchyView v;
    v.version = rt::kHierarchyVersion;
    v.node_count = nodeCount();
    v.leaf_count = leaf_count;
    v.root_count = root_count;
    v.parent = parent.data();
    v.first_child = first_child.data();
    v.child_count = child_count.data();
    v.step = step.data();
    v.error = error.data();
    v.bounds = bounds.data();
    v.level_count = uint32_t(level_error.size());
    v.level_error = level_error.data();
    v.level_size = level_size.data();
    return v;
  }
};

inline float syntheticHeight(float x, float y, float amplitude) {
  return amplitude * std::sin(x / 7.f) * std::cos(y / 5.f);
}

// Interior nodes from their children, bottom-up (children have larger indices than their
// parent); leaves' bounds (and surfel attributes) must be set. Binary trees only.
inline void finishBottomUp(SyntheticHierarchy& s, bool with_surfels) {
  const size_t n = s.parent.size();
  for (size_t i = n; i-- > 0;) {
    if (s.child_count[i] == 0) continue;
    float* b = &s.bounds[4 * i];
    const uint32_t c0 = s.first_child[i], c_end = c0 + s.child_count[i];
    auto childBounds = [&](uint32_t ch) { return &s.bounds[4 * size_t(ch)]; };
    // Sphere of spheres, children in order, in double.
    const float* a = childBounds(c0);
    double c[3] = {a[0], a[1], a[2]}, r = a[3];
    for (uint32_t ch = c0 + 1; ch < c_end; ++ch) {
      const float* e = childBounds(ch);
      const double d[3] = {double(e[0]) - c[0], double(e[1]) - c[1], double(e[2]) - c[2]};
      const double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (dist + e[3] <= r) continue;
      if (dist + r <= e[3]) {
        c[0] = e[0], c[1] = e[1], c[2] = e[2], r = e[3];
        continue;
      }
      const double merged = 0.5 * (dist + r + e[3]);
      const double t = (merged - r) / dist;
      for (int k = 0; k < 3; ++k) c[k] += d[k] * t;
      r = merged;
    }
    b[0] = float(c[0]), b[1] = float(c[1]), b[2] = float(c[2]);
    // Round up so each child's sphere is inside the parent's in float arithmetic too.
    float rf = float(r * (1.0 + 1e-6)) + 1e-6f;
    for (uint32_t ch = c0; ch < c_end; ++ch) {
      const float* e = childBounds(ch);
      const float dx = e[0] - b[0], dy = e[1] - b[1], dz = e[2] - b[2];
      rf = std::max(rf, std::sqrt(dx * dx + dy * dy + dz * dz) + e[3]);
    }
    b[3] = rf;
    // validateHierarchy checks nesting in double (rt::sphereContains).
    for (uint32_t ch = c0; ch < c_end; ++ch)
      while (!rt::sphereContains(b, childBounds(ch))) rf = b[3] = std::nextafter(rf, INFINITY);
    s.error[i] = kErrorScale * rf;
    s.step[i] = uint32_t(n - i);
    if (with_surfels) {
      const float inv = 1.f / float(c_end - c0);
      for (int k = 0; k < 3; ++k) {
        float pos = 0.f, normal = 0.f, color = 0.f;
        for (uint32_t ch = c0; ch < c_end; ++ch) {
          pos += s.positions[3 * ch + k];
          normal += s.normals[3 * ch + k];
          color += s.colors[3 * ch + k];
        }
        s.positions[3 * i + k] = pos * inv;
        s.normals[3 * i + k] = normal;
        s.colors[3 * i + k] = color * inv;
      }
      const float* nn = &s.normals[3 * i];
      const float len = std::sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
      for (int k = 0; k < 3; ++k) s.normals[3 * i + k] /= len > 0.f ? len : 1.f;
      // The disk covering all children's disks (no holes when a renderer draws the cut).
      float cover = 0.f;
      for (uint32_t ch = c0; ch < c_end; ++ch) {
        const float dx = s.positions[3 * ch] - s.positions[3 * i], dy = s.positions[3 * ch + 1] - s.positions[3 * i + 1],
                    dz = s.positions[3 * ch + 2] - s.positions[3 * i + 2];
        cover = std::max(cover, std::sqrt(dx * dx + dy * dy + dz * dz) + s.radii[ch]);
      }
      s.radii[i] = cover;
    }
  }
}

// Levels: 0 = leaves; l >= 1 = nodes with error <= kErrorScale * 2^l whose parent's error is larger.
inline void addLevels(SyntheticHierarchy& s, uint32_t level_count) {
  const size_t n = s.parent.size();
  s.level_error.assign(1, 0.f);
  s.level_size.assign(1, s.leaf_count);
  for (uint32_t l = 1; l < level_count; ++l) {
    const float limit = kErrorScale * std::ldexp(1.f, int(l));
    uint32_t size = 0;
    float max_error = 0.f;
    for (size_t i = 0; i < n; ++i) {
      const bool within = s.error[i] <= limit;
      const bool parent_over = s.parent[i] == rt::kNoNode || s.error[s.parent[i]] > limit;
      if (within && parent_over) {
        ++size;
        max_error = std::max(max_error, s.error[i]);
      }
    }
    s.level_error.push_back(max_error);
    s.level_size.push_back(size);
  }
}

// width, height <= 65535; root tiles of tile x tile cells (the last row/column may be smaller).
inline SyntheticHierarchy makeGridHierarchy(uint32_t width, uint32_t height, uint32_t tile,
                                            float amplitude = 0.f, bool with_surfels = false,
                                            uint32_t level_count = 5) {
  struct Rect {
    uint16_t x, y, w, h;
  };
  SyntheticHierarchy s;
  const uint64_t leaves = uint64_t(width) * height;
  const uint32_t tiles_x = (width + tile - 1) / tile, tiles_y = (height + tile - 1) / tile;
  s.leaf_count = uint32_t(leaves);
  s.root_count = tiles_x * tiles_y;
  const size_t n = size_t(2 * leaves - s.root_count);
  s.parent.resize(n);
  s.first_child.assign(n, 0);
  s.child_count.assign(n, 0);
  s.step.assign(n, 0);
  s.error.assign(n, 0.f);
  s.bounds.resize(4 * n);
  std::vector<Rect> rects(n);

  size_t count = 0;
  for (uint32_t ty = 0; ty < tiles_y; ++ty)
    for (uint32_t tx = 0; tx < tiles_x; ++tx) {
      const uint32_t x = tx * tile, y = ty * tile;
      rects[count] = Rect{uint16_t(x), uint16_t(y), uint16_t(std::min(tile, width - x)),
                          uint16_t(std::min(tile, height - y))};
      s.parent[count] = rt::kNoNode;
      ++count;
    }
  // Top-down split in index order: appending children keeps the order breadth-first.
  for (size_t i = 0; i < count; ++i) {
    const Rect r = rects[i];
    if (r.w * uint32_t(r.h) == 1) continue;
    Rect a = r, b = r;
    if (r.w >= r.h) {
      a.w = uint16_t(r.w / 2);
      b.x = uint16_t(r.x + a.w);
      b.w = uint16_t(r.w - a.w);
    } else {
      a.h = uint16_t(r.h / 2);
      b.y = uint16_t(r.y + a.h);
      b.h = uint16_t(r.h - a.h);
    }
    s.first_child[i] = uint32_t(count);
    s.child_count[i] = 2;
    rects[count] = a;
    s.parent[count++] = uint32_t(i);
    rects[count] = b;
    s.parent[count++] = uint32_t(i);
  }

  const float leaf_radius = 0.75f;  // covers the unit grid
  if (with_surfels) {
    s.positions.resize(3 * n);
    s.normals.resize(3 * n);
    s.radii.resize(n);
    s.colors.resize(3 * n);
  }
  for (size_t i = 0; i < n; ++i) {
    if (s.child_count[i]) continue;
    float* b = &s.bounds[4 * i];
    const float x = rects[i].x, y = rects[i].y;
    b[0] = x, b[1] = y, b[2] = syntheticHeight(x, y, amplitude), b[3] = leaf_radius;
    if (with_surfels) {
      s.positions[3 * i] = b[0], s.positions[3 * i + 1] = b[1], s.positions[3 * i + 2] = b[2];
      // Height-field normal (-dz/dx, -dz/dy, 1), normalized.
      const float gx = amplitude / 7.f * std::cos(x / 7.f) * std::cos(y / 5.f);
      const float gy = -amplitude / 5.f * std::sin(x / 7.f) * std::sin(y / 5.f);
      const float len = std::sqrt(gx * gx + gy * gy + 1.f);
      s.normals[3 * i] = -gx / len, s.normals[3 * i + 1] = -gy / len, s.normals[3 * i + 2] = 1.f / len;
      s.radii[i] = leaf_radius;
      // A checker of 8-cell squares with a smooth gradient: detail that LOD visibly averages.
      const bool odd = ((rects[i].x / 8) + (rects[i].y / 8)) % 2;
      s.colors[3 * i] = odd ? 0.9f : 0.1f + 0.6f * x / float(width);
      s.colors[3 * i + 1] = odd ? 0.8f : 0.2f;
      s.colors[3 * i + 2] = odd ? 0.2f : 0.1f + 0.7f * y / float(height);
    }
  }
  rects = std::vector<Rect>();
  finishBottomUp(s, with_surfels);
  addLevels(s, level_count);
  return s;
}

// A hierarchy over arbitrary surfels (e.g. a real model's): top-down splits along the longest
// axis of each node's leaf bounding box, until single surfels remain; one root. With
// max_fanout 2, median splits (binary); above, each node splits into between 2 and
// max_fanout equal parts, varying from node to node like the baker's collapse neighborhoods.
// Stand-in for the baker's collapse hierarchy where a real surfel distribution matters.
// Deterministic (ties broken by surfel index).
inline SyntheticHierarchy makeKdHierarchy(const float* positions, const float* radii, uint32_t count,
                                          uint32_t level_count = 5, uint32_t max_fanout = 2) {
  struct Range {
    uint32_t begin, end;
  };
  SyntheticHierarchy s;
  s.leaf_count = count;
  s.root_count = 1;
  size_t n = 2 * size_t(count) - 1;  // the most nodes a tree of `count` leaves can have
  s.parent.resize(n);
  s.first_child.assign(n, 0);
  s.child_count.assign(n, 0);
  s.step.assign(n, 0);
  s.error.assign(n, 0.f);
  s.bounds.resize(4 * n);
  std::vector<uint32_t> order(count);
  for (uint32_t i = 0; i < count; ++i) order[i] = i;
  std::vector<Range> ranges(n);
  ranges[0] = Range{0, count};
  s.parent[0] = rt::kNoNode;
  size_t made = 1;
  for (size_t i = 0; i < made; ++i) {
    const Range r = ranges[i];
    if (r.end - r.begin == 1) {
      const uint32_t p = order[r.begin];
      float* b = &s.bounds[4 * i];
      b[0] = positions[3 * p], b[1] = positions[3 * p + 1], b[2] = positions[3 * p + 2], b[3] = radii[p];
      continue;
    }
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t k = r.begin; k < r.end; ++k)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], positions[3 * order[k] + a]);
        hi[a] = std::max(hi[a], positions[3 * order[k] + a]);
      }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
    auto less = [&](uint32_t x, uint32_t y) {
      const float px = positions[3 * x + axis], py = positions[3 * y + axis];
      return px < py || (px == py && x < y);
    };
    const uint32_t size = r.end - r.begin;
    uint32_t parts = 2;
    if (max_fanout > 2) parts = std::min(size, 2 + uint32_t((i * 2654435761u) >> 7) % (max_fanout - 1));
    if (parts == 2) {
      std::nth_element(order.begin() + r.begin, order.begin() + r.begin + size / 2, order.begin() + r.end, less);
    } else {
      std::sort(order.begin() + r.begin, order.begin() + r.end, less);
    }
    s.first_child[i] = uint32_t(made);
    s.child_count[i] = parts;
    for (uint32_t k = 0; k < parts; ++k) {
      ranges[made] = Range{r.begin + uint32_t(uint64_t(size) * k / parts), r.begin + uint32_t(uint64_t(size) * (k + 1) / parts)};
      s.parent[made++] = uint32_t(i);
    }
  }
  n = made;
  s.parent.resize(n);
  s.first_child.resize(n);
  s.child_count.resize(n);
  s.step.resize(n);
  s.error.resize(n);
  s.bounds.resize(4 * n);
  finishBottomUp(s, false);
  addLevels(s, level_count);
  return s;
}

// One root over `count` chains of single-child nodes, `depth` nodes below the root (the last
// one a leaf at positions[i], radii[i]): below the root every sibling range holds one node, so
// consecutive lanes of a SIMD chunk all have different parents. Errors grow up each chain.
inline SyntheticHierarchy makeCombHierarchy(const float* positions, const float* radii, uint32_t count, uint32_t depth) {
  SyntheticHierarchy s;
  s.leaf_count = count;
  s.root_count = 1;
  const size_t n = 1 + size_t(count) * depth;
  s.parent.resize(n);
  s.first_child.assign(n, 0);
  s.child_count.assign(n, 0);
  s.step.assign(n, 0);
  s.error.assign(n, 0.f);
  s.bounds.assign(4 * n, 0.f);
  s.parent[0] = rt::kNoNode;
  s.first_child[0] = 1;
  s.child_count[0] = count;
  for (uint32_t d = 1; d <= depth; ++d)
    for (uint32_t i = 0; i < count; ++i) {
      const size_t node = 1 + size_t(d - 1) * count + i;
      s.parent[node] = d == 1 ? 0u : uint32_t(node - count);
      if (d < depth) {
        s.first_child[node] = uint32_t(node + count);
        s.child_count[node] = 1;
      } else {
        float* b = &s.bounds[4 * node];
        b[0] = positions[3 * i], b[1] = positions[3 * i + 1], b[2] = positions[3 * i + 2], b[3] = radii[i];
      }
    }
  finishBottomUp(s, false);
  // Nearly equal errors along a chain (each the rounded-up sphere's) would all refine at once:
  // spread them, level d by depth - d + 1 (still never smaller than a child's).
  for (uint32_t d = 1; d < depth; ++d)
    for (uint32_t i = 0; i < count; ++i) s.error[1 + size_t(d - 1) * count + i] *= float(depth - d + 1);
  s.error[0] *= float(depth + 1);
  addLevels(s, 3);
  return s;
}

}  // namespace test
}  // namespace fas
