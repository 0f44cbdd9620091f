#pragma once
// readModel: reads any supported input (PLY, PCD, glTF/GLB, OBJ) into an InputModel, choosing the
// reader by the file's magic bytes first and its extension second.

#include <string>

#include "fas/data/model.h"

namespace fas {

struct ReadOptions {
  std::string texture_path;  // OBJ without .mtl: the texture image to use ("" = none / from .mtl)
};

// Returns false with a one-line "<path>: <problem>" error. Warnings go into report.warnings.
bool readModel(const std::string& path, const ReadOptions& options, InputModel& model,
               ReadReport& report, std::string& error);

}  // namespace fas
