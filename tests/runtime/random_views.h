#pragma once
// Random views shared by the runtime's tests: a seeded generator for camera paths and a random
// perspective frustum towards a model.

#include <cstdint>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "fas/runtime/select.h"

namespace fas {
namespace test {

// SplitMix64 for camera paths.
struct Rng {
  uint64_t state;
  float uniform(float lo, float hi) {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return lo + (hi - lo) * float(z >> 40) * (1.f / 16777216.f);
  }
};

// Planes of a random perspective frustum from `eye` towards the model's sphere.
inline void randomFrustum(Rng& rng, float planes[24], const glm::vec3& eye, const float sphere[4]) {
  const glm::vec3 target(sphere[0] + rng.uniform(-sphere[3], sphere[3]), sphere[1], sphere[2]);
  const glm::mat4 vp = glm::perspective(rng.uniform(0.3f, 1.5f), 1.5f, 0.01f, 50.f * sphere[3] + 1.f) *
                       glm::lookAt(eye, target + glm::vec3(0.f, 0.f, 1e-3f), glm::vec3(0, 0, 1));
  fas::rt::frustumPlanesFromMatrix(planes, glm::value_ptr(vp));
}

}  // namespace test
}  // namespace fas
