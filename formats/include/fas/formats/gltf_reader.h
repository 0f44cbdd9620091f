#pragma once
// glTF 2.0 / GLB input through tinygltf: triangle meshes (node transforms applied) and POINTS.
// What is read, and the conventions: docs/inputs.md "glTF / GLB"; every error and warning:
// docs/input-validation.md.
//
// The result is one InputModel: the default scene's meshes merged, positions and normals in
// world space, COLOR_0 as linear RGB (glTF stores it linear), UVs in glTF's own convention
// (v down), the base color factor and texture (decoded to RGBA8, sRGB-encoded) per material, one
// material index per triangle when there are several. A file with POINTS primitives only gives
// a point set (with _RADIUS as radii); with triangles too, the triangles are read and the points
// skipped (warning). Compressed geometry (Draco, meshopt) and unsupported required extensions
// are rejected.

#include <cstddef>
#include <cstdint>
#include <string>

#include "fas/data/model.h"

namespace fas {

// Reads a .gltf (JSON) or .glb held in memory. `name` is used in error messages and, for
// external buffers and images, as the path whose folder they are looked up in; URIs outside
// that folder (absolute, or climbing out with "..") are refused. Returns false with a one-line
// "<name>: <problem>" error and an empty model; never throws.
bool readGltfFromMemory(const uint8_t* data, size_t size, const std::string& name, InputModel& model,
                        ReadReport& report, std::string& error);
// Reads the file at `path` (readFileBytes) and then as readGltfFromMemory(bytes, path, ...).
bool readGltf(const std::string& path, InputModel& model, ReadReport& report, std::string& error);

}  // namespace fas
