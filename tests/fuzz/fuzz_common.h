#pragma once
// Checks shared by the fuzz targets: what every reader promises about its result, whatever the
// input bytes. A broken promise aborts (libFuzzer records it as a crash with the input).
//
//  - failure: `error` is one line "<name>: <problem>" and the model is empty;
//  - success: `error` is untouched, every array has the size InputModel documents, every
//    index is in range, positions are finite, normals finite, colors in [0, 1], radii > 0.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "fas/data/model.h"

namespace fas::fuzz {

// FAS_FUZZ_REPLAY: the target is compiled into the regression test, which wants an exception
// (a test failure with the message) rather than an abort.
[[noreturn]] inline void broken(const char* what, const std::string& detail = {}) {
#ifdef FAS_FUZZ_REPLAY
  throw std::runtime_error(std::string("fuzz invariant broken: ") + what + " " + detail);
#else
  std::fprintf(stderr, "fuzz invariant broken: %s %s\n", what, detail.c_str());
  std::abort();
#endif
}

inline void checkError(const std::string& error, const std::string& name) {
  if (error.rfind(name + ": ", 0) != 0) broken("error does not start with '<name>: '", error);
  if (error.size() <= name.size() + 2) broken("error has no problem text", error);
  if (error.find('\n') != std::string::npos) broken("error is more than one line", error);
}

inline void checkEmpty(const InputModel& m) {
  if (!m.positions.empty() || !m.normals.empty() || !m.colors.empty() || !m.radii.empty() || !m.uvs.empty() ||
      !m.triangles.empty() || !m.triangle_materials.empty() || !m.materials.empty() || !m.images.empty())
    broken("model not empty after a failed read");
}

inline bool finite(float x) { return std::isfinite(x); }

inline void checkModel(const InputModel& m) {
  const size_t n = m.vertexCount();
  if (m.positions.size() != 3 * n) broken("positions not a multiple of 3");
  if (n == 0) broken("successful read with no vertices");
  for (float x : m.positions)
    if (!finite(x)) broken("non-finite position");
  if (!m.normals.empty() && m.normals.size() != 3 * n) broken("normals size");
  for (float x : m.normals)
    if (!finite(x)) broken("non-finite normal");
  if (!m.colors.empty() && m.colors.size() != 3 * n) broken("colors size");
  for (float x : m.colors)
    if (!(x >= 0.f && x <= 1.f)) broken("color outside [0, 1]");
  if (!m.radii.empty() && m.radii.size() != n) broken("radii size");
  for (float r : m.radii)
    if (!(finite(r) && r > 0.f)) broken("radius not finite and > 0");
  if (!m.uvs.empty() && m.uvs.size() != 2 * n) broken("uvs size");
  if (m.triangles.size() % 3 != 0) broken("triangles not a multiple of 3");
  for (uint32_t i : m.triangles)
    if (i >= n) broken("triangle index out of range");
  if (!m.triangle_materials.empty() && m.triangle_materials.size() != m.triangleCount())
    broken("triangle_materials size");
  for (uint32_t t : m.triangle_materials)
    if (t >= m.materials.size()) broken("triangle material out of range");
  for (const Material& mat : m.materials) {
    if (mat.base_color_image >= 0 && size_t(mat.base_color_image) >= m.images.size())
      broken("material image out of range");
    for (float c : mat.base_color_factor)
      if (!(c >= 0.f && c <= 1.f)) broken("base color factor outside [0, 1]");
  }
  for (const Image& img : m.images)
    if (img.width == 0 || img.height == 0 || img.rgba.size() != size_t(img.width) * img.height * 4)
      broken("image size");
}

// One call to check whatever a reader returned.
inline void checkResult(bool ok, const InputModel& m, const std::string& error, const std::string& name) {
  if (ok) {
    checkModel(m);
  } else {
    checkError(error, name);
    checkEmpty(m);
  }
}

}  // namespace fas::fuzz
