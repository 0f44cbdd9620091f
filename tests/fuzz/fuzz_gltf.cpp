// libFuzzer target: the glTF / GLB reader (readGltfFromMemory) on arbitrary bytes. The name
// puts the file in a folder that does not exist, so external buffer and image URIs resolve to
// nothing: the target exercises the reader, not the file system.
#include <cstddef>
#include <cstdint>

#include "fas/formats/gltf_reader.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string kName = "/nonexistent-fas-fuzz-dir/fuzz.gltf";
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;
  const bool ok = fas::readGltfFromMemory(data, size, kName, model, report, error);
  fas::fuzz::checkResult(ok, model, error, kName);
  return 0;
}
