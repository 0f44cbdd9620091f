// readModel: one entry point for every input format (PLY, PCD, glTF/GLB, OBJ). The reader is chosen by the file's magic
// bytes first (a GLB or PLY with the wrong extension still reads), its extension second; the
// file is read once and handed to the reader in memory.
#include "fas/formats/model_reader.h"

#include <cstring>
#include <vector>

#include "fas/formats/gltf_reader.h"
#include "fas/formats/io.h"
#include "fas/formats/obj.h"
#include "fas/formats/pcd.h"
#include "fas/formats/ply.h"

namespace fas {
namespace {

bool startsWith(const std::vector<uint8_t>& bytes, const void* magic, size_t n) {
  return bytes.size() >= n && std::memcmp(bytes.data(), magic, n) == 0;
}

// Names formats that are often passed by mistake (a texture instead of the model), so the
// message says what the file is rather than only what it is not.
const char* knownNonModel(const std::vector<uint8_t>& bytes) {
  if (startsWith(bytes, "\x89PNG\r\n\x1a\n", 8)) return "a PNG image";
  if (startsWith(bytes, "\xff\xd8\xff", 3)) return "a JPEG image";
  if (startsWith(bytes, "v/1\x01", 4)) return "an OpenEXR image";
  if (startsWith(bytes, "PK\x03\x04", 4)) return "a ZIP archive";
  if (startsWith(bytes, "\x1f\x8b", 2)) return "a gzip archive";
  return nullptr;
}

// PCL writes "# .PCD v0.7 - Point Cloud Data file format" first; the comment is optional, the
// VERSION line (0.7) is not always there either (0.5 files start at FIELDS).
bool looksLikePcd(const std::vector<uint8_t>& bytes) {
  return startsWith(bytes, "# .PCD", 6) || startsWith(bytes, "VERSION", 7) || startsWith(bytes, "FIELDS", 6);
}

}  // namespace

bool readModel(const std::string& path, const ReadOptions& options, InputModel& model,
               ReadReport& report, std::string& error) {
  model = InputModel{};
  report = ReadReport{};
  std::vector<uint8_t> bytes;
  if (!readModelFileBytes(path, bytes, error)) return false;
  const std::string ext = fileExtension(path);

  bool ok = false;
  bool uses_texture_option = false;
  if (startsWith(bytes, "ply", 3)) {
    ok = readPlyFromMemory(bytes.data(), bytes.size(), path, model, report, error);
  } else if (looksLikePcd(bytes)) {
    ok = readPcdFromMemory(bytes.data(), bytes.size(), path, model, report, error);
  } else if (startsWith(bytes, "glTF", 4)) {
    ok = readGltfFromMemory(bytes.data(), bytes.size(), path, model, report, error);
  } else if (const char* what = knownNonModel(bytes)) {
    error = path + ": this is " + what + ", not a 3D model (expected PLY, PCD, glTF/GLB or OBJ)";
    return false;
  } else if (ext == ".gltf" || ext == ".glb") {
    ok = readGltfFromMemory(bytes.data(), bytes.size(), path, model, report, error);
  } else if (ext == ".obj") {
    uses_texture_option = true;
    ok = readObjFromMemory(bytes.data(), bytes.size(), path, options.texture_path, model, report, error);
  } else if (ext == ".pcd") {
    ok = readPcdFromMemory(bytes.data(), bytes.size(), path, model, report, error);
  } else if (ext == ".ply") {
    error = path + ": not a PLY file (missing 'ply' magic line)";
    return false;
  } else {
    error = path + ": unknown input format (expected .ply, .pcd, .gltf, .glb or .obj)";
    return false;
  }
  if (!ok) {
    model = InputModel{};
    return false;
  }
  if (!options.texture_path.empty() && !uses_texture_option)
    report.warnings.push_back("the texture option applies to OBJ input only: " + options.texture_path + " ignored");
  report.file_bytes = bytes.size();
  return true;
}

}  // namespace fas
