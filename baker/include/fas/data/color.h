#pragma once
// sRGB <-> linear conversion (IEC 61966-2-1). Colors are converted exactly once on the way in
// (formats/ readers) and once on the way out (writers); everything in between is linear.

#include <cmath>
#include <cstdint>

namespace fas {

inline float srgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

inline float linearToSrgb(float c) {
  c = c < 0.f ? 0.f : (c > 1.f ? 1.f : c);
  return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}

// Byte of an sRGB-encoded channel -> linear float. Exact inverse of linearToSrgbByte.
inline float srgbByteToLinear(uint8_t b) { return srgbToLinear(b / 255.f); }

inline uint8_t linearToSrgbByte(float c) {
  return static_cast<uint8_t>(std::lround(linearToSrgb(c) * 255.f));
}

}  // namespace fas
