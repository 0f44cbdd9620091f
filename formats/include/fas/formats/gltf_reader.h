#pragma once
// glTF 2.0 / GLB input through tinygltf: triangle meshes (node transforms applied) and POINTS.

#include <cstddef>
#include <cstdint>
#include <string>

#include "fas/data/model.h"

namespace fas {

// `name` is used in error messages and, for .gltf, to resolve external buffers and images.
bool readGltfFromMemory(const uint8_t* data, size_t size, const std::string& name, InputModel& model,
                        ReadReport& report, std::string& error);
bool readGltf(const std::string& path, InputModel& model, ReadReport& report, std::string& error);

}  // namespace fas
