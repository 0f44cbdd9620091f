#pragma once
// Wavefront OBJ input through tinyobjloader, with UVs and a texture image (from the .mtl, or
// given explicitly with texture_path when there is no .mtl). Conventions (UV origin, vertex
// color encoding, which Kd applies): docs/inputs.md "OBJ"; errors: docs/input-validation.md.

#include <cstddef>
#include <cstdint>
#include <string>

#include "fas/data/model.h"

namespace fas {

// Reads `path`; its .mtl files (mtllib) are looked up beside it, and map_Kd relative to the
// .mtl. A non-empty `texture_path` is the base color texture of every face, overriding map_Kd.
// On failure `model` is left empty and `error` is "<path>: <problem>".
bool readObj(const std::string& path, const std::string& texture_path, InputModel& model,
             ReadReport& report, std::string& error);

// The same for bytes already in memory; `path` names them in errors and locates the .mtl files.
bool readObjFromMemory(const uint8_t* data, size_t size, const std::string& path,
                       const std::string& texture_path, InputModel& model, ReadReport& report,
                       std::string& error);

}  // namespace fas
