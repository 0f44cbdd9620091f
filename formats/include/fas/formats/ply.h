#pragma once
// PLY reader (ASCII, binary little- and big-endian) and surfel PLY writer.
// Accepted elements and property names: docs/inputs.md ("PLY"). What counts as an error and
// what is fixed with a warning: docs/input-validation.md and the table atop ply_reader.cpp.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/model.h"
#include "fas/data/surfels.h"

namespace fas {

// The header may be at most this long (bytes up to and including the end_header line); longer
// headers are rejected before anything is allocated.
inline constexpr size_t kPlyMaxHeaderBytes = size_t(1) << 20;

// Triangle bookkeeping beyond ReadReport, for callers (and tests) that want the exact numbers.
struct PlyReadStats {
  uint64_t face_triangles = 0;         // triangles fanned from `face` polygons, degenerate included
  uint64_t strip_triangles = 0;        // triangles of `tristrips`, degenerate included
  uint64_t strips = 0;                 // strips (runs between -1 separators) in `tristrips`
  uint64_t degenerate_dropped = 0;     // triangles with a repeated vertex index, dropped
  uint64_t short_faces_dropped = 0;    // faces with fewer than 3 indices, dropped
  uint64_t normals_zeroed = 0;         // zero-length or non-finite normals set to (0, 0, 0)
  uint64_t colors_clamped = 0;         // float/integer color channels outside [0, 1], clamped
};

// `name` is used in error messages ("<name>: <problem>"). On failure `model` is left empty.
// `stats` may be null.
bool readPlyFromMemory(const uint8_t* data, size_t size, const std::string& name, InputModel& model,
                       ReadReport& report, std::string& error, PlyReadStats* stats = nullptr);
bool readPly(const std::string& path, InputModel& model, ReadReport& report, std::string& error,
             PlyReadStats* stats = nullptr);

// Binary little-endian surfel PLY, element vertex only: float x y z nx ny nz radius, then
// uchar red green blue (sRGB bytes via linearToSrgbByte). When surfels.has_color is false the
// color properties are left out, so reading the file back gives a geometry-only model.
// readPly reads it back exactly: positions, normals and radii bit-identical, color bytes identical.
void writePlyToMemory(const SurfelCloud& surfels, std::vector<uint8_t>& out);
// Writes through writeFileAtomic: no partial file on failure.
bool writePly(const std::string& path, const SurfelCloud& surfels, std::string& error);

}  // namespace fas
