// libFuzzer target for the PLY reader (FAS_BUILD_FUZZERS, clang). Any input must give a clean
// true/false; on true the model must satisfy what InputModel promises.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fas/formats/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;
  if (!fas::readPlyFromMemory(data, size, "fuzz.ply", model, report, error)) {
    if (error.rfind("fuzz.ply: ", 0) != 0 || !model.positions.empty()) std::abort();
    return 0;
  }
  const size_t n = model.vertexCount();
  if (n == 0 || model.positions.size() != 3 * n) std::abort();
  for (float p : model.positions)
    if (!std::isfinite(p)) std::abort();
  for (float r : model.radii)
    if (!(r > 0.f) || !std::isfinite(r)) std::abort();
  for (float c : model.colors)
    if (!(c >= 0.f && c <= 1.f)) std::abort();
  for (uint32_t i : model.triangles)
    if (i >= n) std::abort();
  if (!model.normals.empty() && model.normals.size() != 3 * n) std::abort();
  if (!model.radii.empty() && model.radii.size() != n) std::abort();
  return 0;
}
