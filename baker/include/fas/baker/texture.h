#pragma once
// Texture sampling for surfelization: bilinear lookup of an 8-bit sRGB image in linear RGB.
//
// Conventions (glTF 2.0 sampler defaults):
//  - uv (0, 0) is the top-left corner of the top-left texel, u grows right, v grows down
//    (fas::Image stores rows top to bottom, so v maps to the row directly).
//  - Wrap mode REPEAT on both axes: only the fractional part of u and v matters, and the
//    bilinear footprint wraps across the image edges.
//  - Texel centers are at ((i + 0.5) / width, (j + 0.5) / height).
//  - Each of the four texels is converted sRGB -> linear (fas::srgbByteToLinear) *before* the
//    bilinear weights are applied: filtering light is linear; filtering encoded values would
//    darken edges between contrasting texels.
//  - The alpha channel is ignored (surfels are opaque).

#include <cstddef>

#include "fas/data/model.h"

namespace fas {

// True when `image` can be sampled: width and height > 0 and rgba.size() == width * height * 4.
bool textureIsValid(const Image& image);

// Linear RGB at (u, v), bilinear, REPEAT. `image` must be valid (asserted). Non-finite u or v
// sample at 0 (a reader's bad UV must not crash the baker).
void sampleTexture(float out_rgb[3], const Image& image, float u, float v);

// The texel (column, row) whose area contains (u, v) under REPEAT: for tests and tools.
void texelAt(size_t& out_column, size_t& out_row, const Image& image, float u, float v);

}  // namespace fas
