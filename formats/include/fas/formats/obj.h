#pragma once
// Wavefront OBJ input through tinyobjloader, with UVs and a texture image (from the .mtl, or
// given explicitly with texture_path when there is no .mtl).

#include <string>

#include "fas/data/model.h"

namespace fas {

bool readObj(const std::string& path, const std::string& texture_path, InputModel& model,
             ReadReport& report, std::string& error);

}  // namespace fas
