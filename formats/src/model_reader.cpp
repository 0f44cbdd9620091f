#include "fas/formats/model_reader.h"

#include <cstdio>
#include <cstring>
#include <vector>

#include "fas/formats/gltf_reader.h"
#include "fas/formats/io.h"
#include "fas/formats/obj.h"
#include "fas/formats/ply.h"

namespace fas {

bool readModel(const std::string& path, const ReadOptions& options, InputModel& model,
               ReadReport& report, std::string& error) {
  model = InputModel{};
  report = ReadReport{};
  std::vector<uint8_t> bytes;
  if (!readFileBytes(path, bytes, error)) return false;
  if (bytes.empty()) {
    error = path + ": file is empty (0 bytes)";
    return false;
  }
  report.file_bytes = bytes.size();

  auto starts_with = [&](const char* magic) {
    const size_t n = std::strlen(magic);
    return bytes.size() >= n && std::memcmp(bytes.data(), magic, n) == 0;
  };
  const std::string ext = fileExtension(path);

  bool ok = false;
  if (starts_with("ply")) {
    ok = readPlyFromMemory(bytes.data(), bytes.size(), path, model, report, error);
  } else if (starts_with("glTF") || ext == ".gltf" || ext == ".glb") {
    ok = readGltfFromMemory(bytes.data(), bytes.size(), path, model, report, error);
  } else if (ext == ".obj") {
    ok = readObj(path, options.texture_path, model, report, error);
  } else if (ext == ".ply") {
    error = path + ": not a PLY file (missing 'ply' magic line)";
    return false;
  } else {
    error = path + ": unknown input format (expected .ply, .gltf, .glb or .obj)";
    return false;
  }
  if (!ok) model = InputModel{};
  report.file_bytes = bytes.size();
  return ok;
}

}  // namespace fas
