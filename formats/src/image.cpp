// Image decoding (stb_image) and PNG encoding (stb_image_write). libstb carries the
// implementations; this file only includes the headers.
#include "fas/formats/image.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <algorithm>
#include <cstring>

#include "fas/formats/io.h"

namespace fas {
namespace {

// stb allocates the whole decoded image from the header's size before it reads the pixel data,
// so a 128-byte PNG claiming 16384x16384 cost a 1 GiB allocation (found by a fuzz seed,
// tests/regression/hostile_png_16384_claim.gltf). This refuses sizes the bytes present cannot
// hold, with bounds no real encoder beats:
//  - PNG: the filtered scanlines (IHDR size, bit depth, channels) are deflated, and deflate
//    expands at most 1032:1, so the IDAT chunks must hold raw / 1032 bytes;
//  - JPEG: every 8x8 block of a component costs at least one bit (its DC code), so the file
//    holds at least w * h / 512 bytes;
//  - other stb formats (BMP, TGA, GIF, PSD, PNM): at most 8192 pixels per byte (GIF's LZW is
//    the most compact, about 1365 pixels per byte at best).
bool bytesCanHold(const uint8_t* data, size_t size, uint64_t w, uint64_t h) {
  constexpr uint64_t kSlack = 4096;
  if (size >= 33 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0) {
    const unsigned depth = data[24], color = data[25];
    const unsigned channels = color == 2 ? 3 : color == 4 ? 2 : color == 6 ? 4 : 1;
    const uint64_t raw = h * (1 + (w * channels * std::max(depth, 1u) + 7) / 8);
    uint64_t idat = 0;
    for (size_t at = 8; at + 8 <= size;) {
      const uint64_t len = uint64_t(data[at]) << 24 | uint64_t(data[at + 1]) << 16 | uint64_t(data[at + 2]) << 8 | data[at + 3];
      if (std::memcmp(data + at + 4, "IDAT", 4) == 0) idat += std::min<uint64_t>(len, size - at - 8);
      if (len > size - at - 8) break;
      at += 12 + size_t(len);
    }
    return raw <= idat * 1032 + kSlack;
  }
  if (size >= 2 && data[0] == 0xFF && data[1] == 0xD8) return w * h <= uint64_t(size) * 512 + kSlack;
  return w * h <= uint64_t(size) * 8192 + kSlack;
}

// stb grows its IDAT buffer to each chunk's declared length before reading it, so a 73-byte
// PNG whose IDAT declared 1.9 GB cost a 1.9 GB allocation (found by fuzz_gltf). Every chunk up
// to IEND must fit in the bytes present. Returns the first chunk that does not, or "" when all
// fit; `declared` and `remaining` describe it.
std::string pngChunkPastEnd(const uint8_t* data, size_t size, uint64_t& declared, uint64_t& remaining) {
  for (size_t at = 8; at + 8 <= size;) {
    const uint64_t len = uint64_t(data[at]) << 24 | uint64_t(data[at + 1]) << 16 | uint64_t(data[at + 2]) << 8 | data[at + 3];
    std::string type(reinterpret_cast<const char*>(data + at + 4), 4);
    for (char& c : type)
      if (c < 0x20 || c > 0x7e) c = '?';
    if (len + 4 > size - at - 8) {  // data and CRC
      declared = len;
      remaining = size - at - 8;
      return type;
    }
    if (type == "IEND") break;
    at += 12 + size_t(len);
  }
  return "";
}

}  // namespace

bool decodeImage(const uint8_t* data, size_t size, const std::string& name, Image& image,
                 std::string& error) {
  image = Image{};
  if (size == 0) {
    error = name + ": cannot decode image (no data)";
    return false;
  }
  // stb takes an int length.
  if (size > size_t(0x7fffffff)) {
    error = name + ": cannot decode image (larger than 2 GiB)";
    return false;
  }
  const int length = int(size);
  if (stbi_is_hdr_from_memory(data, length)) {
    error = name + ": HDR (Radiance) images are not supported as textures";
    return false;
  }
  if (size >= 8 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0) {
    uint64_t declared = 0, remaining = 0;
    const std::string chunk = pngChunkPastEnd(data, size, declared, remaining);
    if (!chunk.empty()) {
      error = name + ": PNG chunk " + chunk + " declares " + std::to_string(declared) + " bytes but only " +
              std::to_string(remaining) + " remain (truncated)";
      return false;
    }
  }
  int width = 0, height = 0, channels = 0;
  // stb refuses PNGs over 2^30 decoded bytes itself, but then reports "unknown image type";
  // reading the IHDR size here gives the real reason.
  if (size >= 24 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0 && std::memcmp(data + 12, "IHDR", 4) == 0) {
    auto be32 = [&](size_t at) {
      return uint32_t(data[at]) << 24 | uint32_t(data[at + 1]) << 16 | uint32_t(data[at + 2]) << 8 | data[at + 3];
    };
    const uint32_t w = be32(16), h = be32(20);
    if (w == 0 || h == 0 || uint64_t(w) * h > kMaxImagePixels) {
      error = name + ": image is " + std::to_string(w) + "x" + std::to_string(h) +
              ", larger than the supported 16384x16384";
      if (w == 0 || h == 0) error = name + ": image has a zero size (" + std::to_string(w) + "x" + std::to_string(h) + ")";
      return false;
    }
  }
  if (!stbi_info_from_memory(data, length, &width, &height, &channels)) {
    const char* reason = stbi_failure_reason();
    error = name + ": cannot decode image (" + (reason ? reason : "unknown format") + ")";
    return false;
  }
  // Checked before decoding, so a header that lies about its size costs no allocation.
  if (width <= 0 || height <= 0 || uint64_t(width) * uint64_t(height) > kMaxImagePixels) {
    error = name + ": image is " + std::to_string(width) + "x" + std::to_string(height) +
            ", larger than the supported 16384x16384";
    return false;
  }
  if (!bytesCanHold(data, size, uint64_t(width), uint64_t(height))) {
    error = name + ": image header claims " + std::to_string(width) + "x" + std::to_string(height) +
            " pixels, more than its " + std::to_string(size) + " bytes can hold (truncated or hostile)";
    return false;
  }
  stbi_uc* pixels = stbi_load_from_memory(data, length, &width, &height, &channels, 4);
  if (!pixels) {
    const char* reason = stbi_failure_reason();
    error = name + ": cannot decode image (" + (reason ? reason : "corrupt data") + ")";
    return false;
  }
  image.width = uint32_t(width);
  image.height = uint32_t(height);
  image.rgba.assign(pixels, pixels + size_t(width) * size_t(height) * 4);
  stbi_image_free(pixels);
  return true;
}

bool readImage(const std::string& path, Image& image, std::string& error) {
  image = Image{};
  std::vector<uint8_t> bytes;
  if (!readFileBytes(path, bytes, error)) return false;
  return decodeImage(bytes.data(), bytes.size(), path, image, error);
}

namespace {
void appendBytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<uint8_t>*>(context);
  const auto* bytes = static_cast<const uint8_t*>(data);
  out->insert(out->end(), bytes, bytes + size);
}
}  // namespace

bool encodePng(const uint8_t* pixels, uint32_t width, uint32_t height, int channels,
               std::vector<uint8_t>& png, std::string& error) {
  png.clear();
  if (width == 0 || height == 0 || pixels == nullptr) {
    error = "encodePng: empty image";
    return false;
  }
  if (channels != 3 && channels != 4) {
    error = "encodePng: " + std::to_string(channels) + " channels (expected 3 or 4)";
    return false;
  }
  if (uint64_t(width) * height > kMaxImagePixels || uint64_t(width) * uint32_t(channels) > 0x7fffffff) {
    error = "encodePng: image too large";
    return false;
  }
  // stb_image_write keeps its settings in globals; these are its defaults, and this file never
  // changes them, so the output depends on the pixels only.
  const int ok = stbi_write_png_to_func(appendBytes, &png, int(width), int(height), channels, pixels,
                                        int(width) * channels);
  if (!ok) {
    png.clear();
    error = "encodePng: encoder failed";
    return false;
  }
  return true;
}

bool writePng(const std::string& path, const uint8_t* pixels, uint32_t width, uint32_t height,
              int channels, std::string& error) {
  std::vector<uint8_t> png;
  if (!encodePng(pixels, width, height, channels, png, error)) {
    error = path + ": " + error;
    return false;
  }
  return writeFileAtomic(path, png.data(), png.size(), error);
}

bool writePng(const std::string& path, const Image& image, std::string& error) {
  if (image.rgba.size() != size_t(image.width) * image.height * 4) {
    error = path + ": image buffer holds " + std::to_string(image.rgba.size()) + " bytes, not " +
            std::to_string(image.width) + " x " + std::to_string(image.height) + " x 4";
    return false;
  }
  return writePng(path, image.rgba.data(), image.width, image.height, 4, error);
}

}  // namespace fas
