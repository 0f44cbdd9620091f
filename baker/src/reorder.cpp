#include "fas/baker/reorder.h"

#include <cstdint>
#include <vector>

#include "fas/baker/neighbors.h"

namespace fas {

double orderCoherence(const float* positions, const float* radii, size_t count) {
  if (count < 2) return 1.0;
  size_t near = 0;
  for (size_t i = 0; i + 1 < count; ++i) {
    const float* p = positions + 3 * i;
    const double dx = double(p[3]) - p[0], dy = double(p[4]) - p[1], dz = double(p[5]) - p[2];
    const double reach = 4.0 * (double(radii[i]) + double(radii[i + 1]));
    if (dx * dx + dy * dy + dz * dz < reach * reach) ++near;
  }
  return double(near) / double(count - 1);
}

namespace {

// values[k * width ...] = old[order[k] * width ...], through one scratch array at a time.
void permute(std::vector<float>& values, const std::vector<uint32_t>& order, size_t width) {
  std::vector<float> permuted(values.size());
  for (size_t k = 0; k < order.size(); ++k)
    for (size_t c = 0; c < width; ++c) permuted[k * width + c] = values[size_t(order[k]) * width + c];
  values.swap(permuted);
}

}  // namespace

void reorderSpatially(SurfelCloud& cloud) {
  std::vector<uint32_t> order;
  spatialOrder(order, cloud.positions.data(), cloud.size());
  permute(cloud.positions, order, 3);
  permute(cloud.normals, order, 3);
  permute(cloud.radii, order, 1);
  permute(cloud.colors, order, 3);
}

}  // namespace fas
