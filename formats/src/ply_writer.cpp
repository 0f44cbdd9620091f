// Surfel PLY writer: binary little-endian, one `vertex` element,
// float x y z nx ny nz radius [uchar red green blue]. Colors go out as sRGB bytes
// (linearToSrgbByte), the exact inverse of the reader's srgbByteToLinear, so bytes survive a
// round trip. Floats are copied bit for bit (byte-swapped on a big-endian host).

#include <bit>
#include <cassert>
#include <cstring>
#include <string>

#include "fas/data/color.h"
#include "fas/formats/io.h"
#include "fas/formats/ply.h"

namespace fas {
namespace {

inline void putFloat(uint8_t* dst, float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  if constexpr (std::endian::native == std::endian::big)
    bits = (bits >> 24) | ((bits >> 8) & 0xff00u) | ((bits << 8) & 0xff0000u) | (bits << 24);
  std::memcpy(dst, &bits, 4);
}

}  // namespace

void writePlyToMemory(const SurfelCloud& surfels, std::vector<uint8_t>& out) {
  const size_t n = surfels.size();
  assert(surfels.positions.size() == 3 * n && surfels.normals.size() == 3 * n);
  assert(!surfels.has_color || surfels.colors.size() == 3 * n);
  const bool color = surfels.has_color && surfels.colors.size() == 3 * n;
  std::string header =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "comment written by fas; colors are sRGB-encoded\n"
      "element vertex " +
      std::to_string(n) +
      "\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property float nx\n"
      "property float ny\n"
      "property float nz\n"
      "property float radius\n";
  if (color) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "end_header\n";
  const size_t record = 28 + (color ? 3 : 0);
  out.resize(header.size() + n * record);
  std::memcpy(out.data(), header.data(), header.size());
  uint8_t* p = out.data() + header.size();
  const float* pos = surfels.positions.data();
  const float* nrm = surfels.normals.data();
  const float* rad = surfels.radii.data();
  const float* col = surfels.colors.data();
  for (size_t i = 0; i < n; ++i, p += record) {
    for (int c = 0; c < 3; ++c) putFloat(p + 4 * c, pos[3 * i + size_t(c)]);
    for (int c = 0; c < 3; ++c) putFloat(p + 12 + 4 * c, nrm[3 * i + size_t(c)]);
    putFloat(p + 24, rad[i]);
    if (color)
      for (int c = 0; c < 3; ++c) p[28 + c] = linearToSrgbByte(col[3 * i + size_t(c)]);
  }
}

bool writePly(const std::string& path, const SurfelCloud& surfels, std::string& error) {
  std::vector<uint8_t> bytes;
  writePlyToMemory(surfels, bytes);
  return writeFileAtomic(path, bytes.data(), bytes.size(), error);
}

}  // namespace fas
