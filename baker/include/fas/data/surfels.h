#pragma once
// fas::SurfelCloud: a surfel set as structure-of-arrays. Plain data, shared by every module.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace fas {

struct SurfelCloud {
  std::vector<float> positions;  // 3 per surfel, model units
  std::vector<float> normals;    // 3 per surfel, unit length, oriented outward
  std::vector<float> radii;      // 1 per surfel, > 0, model units
  std::vector<float> colors;     // 3 per surfel, linear RGB in [0, 1]; always filled (neutral when !has_color)
  bool has_color = true;         // false: geometry-only input; the cost then uses normals only

  size_t size() const { return radii.size(); }

  void resize(size_t n) {
    positions.resize(3 * n);
    normals.resize(3 * n);
    radii.resize(n);
    colors.resize(3 * n);
  }

  void reserve(size_t n) {
    positions.reserve(3 * n);
    normals.reserve(3 * n);
    radii.reserve(n);
    colors.reserve(3 * n);
  }
};

// Linear-RGB color given to surfels of geometry-only inputs: 18% gray, the photographic middle gray
// (sRGB byte 118), so previews of such models are neither too dark nor too bright.
inline constexpr float kNeutralLinearGray = 0.18f;

}  // namespace fas
