#pragma once
// PLY reader (ASCII, binary little- and big-endian) and surfel PLY writer. See README "Inputs".

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/model.h"
#include "fas/data/surfels.h"

namespace fas {

// `name` is used in error messages ("<name>: <problem>").
bool readPlyFromMemory(const uint8_t* data, size_t size, const std::string& name, InputModel& model,
                       ReadReport& report, std::string& error);
bool readPly(const std::string& path, InputModel& model, ReadReport& report, std::string& error);

// Binary little-endian surfel PLY: float x y z nx ny nz radius, uchar red green blue (sRGB).
void writePlyToMemory(const SurfelCloud& surfels, std::vector<uint8_t>& out);
bool writePly(const std::string& path, const SurfelCloud& surfels, std::string& error);

}  // namespace fas
