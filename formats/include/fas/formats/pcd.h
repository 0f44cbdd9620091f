#pragma once
// PCD reader: the Point Cloud Library's format (versions 0.5-0.7; DATA ascii, binary and
// binary_compressed), into an InputModel point set. Accepted fields and what is rejected:
// docs/inputs.md ("PCD") and docs/input-validation.md.
//
// Points whose x, y or z is not finite are dropped: in an organized cloud (a depth image,
// HEIGHT > 1) they are the pixels without a depth. The sensor position of the VIEWPOINT line
// becomes InputModel::viewpoint when the cloud is organized or the line is not the default pose
// (0 0 0 1 0 0 0), so a single depth frame's estimated normals face its sensor.

#include <cstddef>
#include <cstdint>
#include <string>

#include "fas/data/model.h"

namespace fas {

// The header (every line up to and including DATA) may be at most this long.
inline constexpr size_t kPcdMaxHeaderBytes = size_t(1) << 20;

struct PcdReadStats {
  uint64_t width = 0, height = 0;  // as the header gives them; height > 1: organized
  uint64_t points_dropped = 0;     // non-finite x, y or z (organized clouds: pixels without depth)
  uint64_t normals_zeroed = 0;     // zero-length or non-finite normals set to (0, 0, 0)
};

// `name` is used in error messages ("<name>: <problem>"). On failure `model` is left empty.
// `stats` may be null.
bool readPcdFromMemory(const uint8_t* data, size_t size, const std::string& name, InputModel& model,
                       ReadReport& report, std::string& error, PcdReadStats* stats = nullptr);
bool readPcd(const std::string& path, InputModel& model, ReadReport& report, std::string& error,
             PcdReadStats* stats = nullptr);

// LZF decompression (liblzf's stream format, which PCD's binary_compressed uses). True only
// when the stream is well formed and decodes to exactly `out_size` bytes; never reads or
// writes outside the two buffers.
bool lzfDecompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size);

}  // namespace fas
