#pragma once
// The bumpy, striped torus the benchmarks bake (bench_scale, bench_runtime --baked-torus): a
// colored point set generated in memory, no file, as a scan's PLY gives it (positions and
// 8-bit sRGB colors, no normals or radii). R = 1, a = 0.35, bumps of 0.01, noise of 0.0005;
// a fixed seed per size, so every run bakes the same points.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "fas/baker/neighbors.h"
#include "fas/data/model.h"

namespace fas {
namespace bench {

// The sRGB decode of an 8-bit value, as the readers do.
inline float srgbToLinear(uint8_t v) {
  const float c = float(v) / 255.f;
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

// Area-uniform points on the torus by rejection, a fixed seed per size (splitmix64).
inline fas::InputModel makeTorus(size_t n) {
  uint64_t state = 0x5eed0000ull + n;
  auto uniform = [&state] {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return double((z ^ (z >> 31)) >> 11) * (1.0 / 9007199254740992.0);
  };
  const double kPi = 3.14159265358979323846, R = 1.0, a = 0.35;
  fas::InputModel m;
  m.positions.resize(3 * n);
  m.colors.resize(3 * n);
  for (size_t i = 0; i < n; ++i) {
    double u, v;
    do {
      u = 2 * kPi * uniform();
      v = 2 * kPi * uniform();
    } while (uniform() * (R + a) > R + a * std::cos(v));
    const double r = a + 0.01 * std::sin(17 * u) * std::sin(11 * v) + 0.0005 * (uniform() - 0.5);
    m.positions[3 * i] = float((R + r * std::cos(v)) * std::cos(u));
    m.positions[3 * i + 1] = float((R + r * std::cos(v)) * std::sin(u));
    m.positions[3 * i + 2] = float(r * std::sin(v));
    const bool stripe = std::fmod(u * 40 / (2 * kPi), 1.0) < 0.5;
    const uint8_t c[3] = {uint8_t(stripe ? 220 : 40), uint8_t(128 + 100 * std::sin(v)), uint8_t(stripe ? 30 : 200)};
    for (int k = 0; k < 3; ++k) m.colors[3 * i + k] = srgbToLinear(c[k]);
  }
  return m;
}

// Puts the points in Morton order (fas::spatialOrder): a scan's file is in scan order,
// neighbors mostly near in the file, and the rejection sampling above is not.
inline void sortSpatially(fas::InputModel& m) {
  std::vector<uint32_t> order;
  fas::spatialOrder(order, m.positions.data(), m.vertexCount());
  fas::InputModel sorted;
  sorted.positions.resize(m.positions.size());
  sorted.colors.resize(m.colors.size());
  for (size_t i = 0; i < order.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      sorted.positions[3 * i + k] = m.positions[3 * size_t(order[i]) + k];
      sorted.colors[3 * i + k] = m.colors[3 * size_t(order[i]) + k];
    }
  m = std::move(sorted);
}

}  // namespace bench
}  // namespace fas

