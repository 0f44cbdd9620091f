#pragma once
// PNG output of 8-bit RGBA images (previews, plots) through stb_image_write. Deterministic:
// the same pixels give the same bytes. Interim: to be replaced by the encoder of image.h once
// that is on main (the names differ so both can link meanwhile).

#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/model.h"

namespace fas {

// Encodes `image` (RGBA8, rows top to bottom) as PNG bytes. `name` is only used in the message.
bool encodeRgbaPng(std::vector<uint8_t>& out, const Image& image, const std::string& name, std::string& error);
// Encodes and writes atomically.
bool writeRgbaPng(const std::string& path, const Image& image, std::string& error);

}  // namespace fas
