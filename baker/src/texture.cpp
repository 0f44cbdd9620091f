// Bilinear texture sampling in linear RGB with REPEAT wrapping (glTF 2.0 sampler defaults;
// see texture.h for the conventions). Used by surfelize() to color mesh surfels at their
// interpolated UVs.

#include "fas/baker/texture.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include "fas/data/color.h"

namespace fas {
namespace {

// 256-entry sRGB byte -> linear table; built once, immutable afterwards (thread-safe static init).
const std::array<float, 256>& srgbTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[size_t(i)] = srgbByteToLinear(uint8_t(i));
    return t;
  }();
  return table;
}

// Fractional part in [0, 1), computed in double so that large UVs (tiling textures) keep their
// precision; non-finite values map to 0.
double wrapUnit(float t) {
  if (!std::isfinite(t)) return 0.0;
  double f = double(t) - std::floor(double(t));
  if (f >= 1.0) f = 0.0;  // t slightly below an integer can round up to exactly 1
  return f;
}

}  // namespace

bool textureIsValid(const Image& image) {
  return image.width > 0 && image.height > 0 &&
         image.rgba.size() == size_t(image.width) * size_t(image.height) * 4;
}

void texelAt(size_t& out_column, size_t& out_row, const Image& image, float u, float v) {
  assert(textureIsValid(image));
  out_column = std::min(size_t(wrapUnit(u) * image.width), size_t(image.width) - 1);
  out_row = std::min(size_t(wrapUnit(v) * image.height), size_t(image.height) - 1);
}

void sampleTexture(float out_rgb[3], const Image& image, float u, float v) {
  assert(textureIsValid(image));
  const std::array<float, 256>& lut = srgbTable();
  const size_t w = image.width, h = image.height;
  // Continuous texel coordinate with texel centers on integers.
  const double x = wrapUnit(u) * double(w) - 0.5;
  const double y = wrapUnit(v) * double(h) - 0.5;
  const double x0f = std::floor(x), y0f = std::floor(y);
  const float fx = float(x - x0f), fy = float(y - y0f);
  // x0f >= -1 and < w, so adding w keeps the index non-negative before the modulo.
  const size_t x0 = size_t(long(x0f) + long(w)) % w, x1 = (x0 + 1) % w;
  const size_t y0 = size_t(long(y0f) + long(h)) % h, y1 = (y0 + 1) % h;
  const uint8_t* p00 = &image.rgba[(y0 * w + x0) * 4];
  const uint8_t* p10 = &image.rgba[(y0 * w + x1) * 4];
  const uint8_t* p01 = &image.rgba[(y1 * w + x0) * 4];
  const uint8_t* p11 = &image.rgba[(y1 * w + x1) * 4];
  const float w00 = (1.f - fx) * (1.f - fy), w10 = fx * (1.f - fy);
  const float w01 = (1.f - fx) * fy, w11 = fx * fy;
  for (int c = 0; c < 3; ++c)
    out_rgb[c] = w00 * lut[p00[c]] + w10 * lut[p10[c]] + w01 * lut[p01[c]] + w11 * lut[p11[c]];
}

}  // namespace fas
