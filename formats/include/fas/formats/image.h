#pragma once
// PNG / JPEG decoding into fas::Image (RGBA8, sRGB-encoded, rows top to bottom) and PNG encoding
// of 8-bit RGBA / RGB pixel buffers, through stb_image and stb_image_write.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/model.h"

namespace fas {

// Largest image a reader accepts: 16384 x 16384 texels (1 GiB of RGBA8). A texture beyond that
// is a data error, not something to allocate for.
inline constexpr uint64_t kMaxImagePixels = uint64_t(16384) * 16384;

// Decodes a PNG or JPEG (also the other formats stb_image knows: BMP, TGA, GIF first frame, PSD,
// HDR is refused) held in memory. Any channel count is expanded to RGBA8 (gray -> r=g=b, missing
// alpha -> 255); 16-bit PNGs are reduced to 8 bits. The bytes are kept as stored: sRGB-encoded,
// no color conversion. Embedded gamma or ICC profiles are ignored. `name` is used in errors:
// "<name>: cannot decode image (<reason>)".
bool decodeImage(const uint8_t* data, size_t size, const std::string& name, Image& image,
                 std::string& error);
// Reads and decodes an image file; errors are "<path>: <problem>".
bool readImage(const std::string& path, Image& image, std::string& error);

// Encodes `width` x `height` pixels of `channels` bytes each (3 = RGB8, 4 = RGBA8), rows top to
// bottom and tightly packed, as a PNG. The output is deterministic (fixed zlib level and filter
// choice) so previews compare byte for byte. Fails only on bad arguments (zero size, other
// channel counts, a too large image).
bool encodePng(const uint8_t* pixels, uint32_t width, uint32_t height, int channels,
               std::vector<uint8_t>& png, std::string& error);
// encodePng + writeFileAtomic: no partial file on failure. Errors are "<path>: <problem>".
bool writePng(const std::string& path, const uint8_t* pixels, uint32_t width, uint32_t height,
              int channels, std::string& error);
bool writePng(const std::string& path, const Image& image, std::string& error);

}  // namespace fas
