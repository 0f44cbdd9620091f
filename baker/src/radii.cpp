// Spacing-based surfel radii for point sets (paper-notes 11): r_i = scale * d_k(i), the distance
// to the k-th nearest other point. The constant is measured in docs/surfelization.md ("Radii").

#include "fas/baker/radii.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace fas {

uint64_t estimateRadii(float* radii, const float* dist2, size_t count, uint32_t row, uint32_t k,
                       float scale, const uint8_t* estimate) {
  assert(scale > 0.f);
  if (row == 0) {  // a single point: no spacing to measure
    for (size_t i = 0; i < count; ++i)
      if (!estimate || estimate[i]) radii[i] = 1.f;
    return 0;
  }
  k = std::clamp<uint32_t>(k, 1, row);
  double sum = 0.0;
  size_t positive = 0;
  uint64_t fallback = 0;
  for (size_t i = 0; i < count; ++i) {
    if (estimate && !estimate[i]) {
      sum += radii[i];
      ++positive;
      continue;
    }
    const float* d = dist2 + i * row;
    // Duplicates: when the k-th neighbor coincides with p_i, use the farthest one found.
    const float d2 = d[k - 1] > 0.f ? d[k - 1] : d[row - 1];
    radii[i] = scale * std::sqrt(d2);
    if (radii[i] > 0.f) {
      sum += radii[i];
      ++positive;
    }
  }
  const float mean = positive > 0 ? float(sum / double(positive)) : 1.f;
  for (size_t i = 0; i < count; ++i)
    if ((!estimate || estimate[i]) && !(radii[i] > 0.f)) {
      radii[i] = mean;
      ++fallback;
    }
  return fallback;
}

}  // namespace fas
