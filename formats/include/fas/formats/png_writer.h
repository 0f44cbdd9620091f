#pragma once
// PNG output of 8-bit RGBA images (previews, plots) through stb_image_write. Deterministic:
// the same pixels give the same bytes.

#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/model.h"

namespace fas {

// Encodes `image` (RGBA8, rows top to bottom) as PNG bytes. `name` is only used in the message.
bool encodePng(std::vector<uint8_t>& out, const Image& image, const std::string& name, std::string& error);
// Encodes and writes atomically.
bool writePng(const std::string& path, const Image& image, std::string& error);

}  // namespace fas
