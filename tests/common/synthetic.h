#pragma once
// Deterministic synthetic surfel sets with answers known by construction, for tests of every
// module. Everything is seeded; nothing depends on the platform's <random> distributions.

#include <cmath>
#include <cstdint>
#include <vector>

#include "fas/data/surfels.h"

namespace fas::test {

// SplitMix64: tiny, fast, identical on every platform.
struct Rng {
  uint64_t state;
  explicit Rng(uint64_t seed) : state(seed) {}
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  float uniform() { return float(next() >> 40) * (1.0f / 16777216.0f); }  // [0, 1)
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
};

inline void pushSurfel(SurfelCloud& s, float x, float y, float z, float nx, float ny, float nz,
                       float r, float cr = kNeutralLinearGray, float cg = kNeutralLinearGray,
                       float cb = kNeutralLinearGray) {
  s.positions.insert(s.positions.end(), {x, y, z});
  s.normals.insert(s.normals.end(), {nx, ny, nz});
  s.radii.push_back(r);
  s.colors.insert(s.colors.end(), {cr, cg, cb});
}

// nx * ny surfels on the z = 0 plane, spacing `spacing`, normal +z, radius `radius`
// (spacing * 0.75 covers the plane: the cell's half-diagonal is spacing / sqrt(2)).
inline SurfelCloud makePlaneGrid(int nx, int ny, float spacing, float radius) {
  SurfelCloud s;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) pushSurfel(s, i * spacing, j * spacing, 0.f, 0.f, 0.f, 1.f, radius);
  return s;
}

// n surfels uniformly on a sphere (Fibonacci lattice), normals outward, radii covering it.
inline SurfelCloud makeSphere(int n, float sphere_radius) {
  SurfelCloud s;
  const float golden = 3.14159265358979f * (3.f - std::sqrt(5.f));
  // Area per point 4 pi R^2 / n; a disk of radius 1.2 * sqrt(area / pi) overlaps its neighbors.
  const float r = 1.2f * std::sqrt(4.f * sphere_radius * sphere_radius / float(n));
  for (int i = 0; i < n; ++i) {
    const float z = 1.f - 2.f * (i + 0.5f) / float(n);
    const float rho = std::sqrt(std::fmax(0.f, 1.f - z * z));
    const float phi = golden * i;
    const float x = rho * std::cos(phi), y = rho * std::sin(phi);
    pushSurfel(s, sphere_radius * x, sphere_radius * y, sphere_radius * z, x, y, z, r);
  }
  return s;
}

// Axis-aligned cube [-h, h]^3 sampled with an n x n grid per face, normals outward.
inline SurfelCloud makeCube(int n, float h) {
  SurfelCloud s;
  const float step = 2.f * h / float(n);
  const float r = step * 0.75f;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          float p[3], nrm[3] = {0.f, 0.f, 0.f};
          const int u = (axis + 1) % 3, v = (axis + 2) % 3;
          p[axis] = sign * h;
          p[u] = -h + (i + 0.5f) * step;
          p[v] = -h + (j + 0.5f) * step;
          nrm[axis] = float(sign);
          pushSurfel(s, p[0], p[1], p[2], nrm[0], nrm[1], nrm[2], r);
        }
  return s;
}

// Torus around z (major radius R, minor radius a), nu x nv grid, normals outward.
inline SurfelCloud makeTorus(int nu, int nv, float R, float a) {
  SurfelCloud s;
  const float two_pi = 6.28318530717959f;
  const float r = 0.75f * std::fmax(two_pi * (R + a) / nu, two_pi * a / nv);
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const float u = two_pi * i / nu, v = two_pi * j / nv;
      const float nx = std::cos(v) * std::cos(u), ny = std::cos(v) * std::sin(u), nz = std::sin(v);
      pushSurfel(s, (R + a * std::cos(v)) * std::cos(u), (R + a * std::cos(v)) * std::sin(u),
                 a * std::sin(v), nx, ny, nz, r);
    }
  return s;
}

// Random disks in a unit cube with mixed radii: most small, some medium, a few huge (the
// neighbor search's hard case).
inline SurfelCloud mixedDisks(int n, uint64_t seed) {
  Rng rng(seed);
  SurfelCloud s;
  for (int i = 0; i < n; ++i) {
    const float u = rng.uniform();
    float r = rng.uniform(0.005f, 0.03f);
    if (u > 0.9f) r = rng.uniform(0.05f, 0.2f);
    if (u > 0.99f) r = rng.uniform(0.5f, 2.f);
    pushSurfel(s, rng.uniform(), rng.uniform(), rng.uniform(), 0.f, 0.f, 1.f, r);
  }
  return s;
}

}  // namespace fas::test
