// libFuzzer target: the PLY reader (readPlyFromMemory) on arbitrary bytes.
#include <cstddef>
#include <cstdint>

#include "fas/formats/ply.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string kName = "fuzz.ply";
  fas::InputModel model;
  fas::ReadReport report;
  fas::PlyReadStats stats;
  std::string error;
  const bool ok = fas::readPlyFromMemory(data, size, kName, model, report, error, &stats);
  fas::fuzz::checkResult(ok, model, error, kName);
  if (ok && report.vertices != model.vertexCount()) fas::fuzz::broken("report.vertices differs from the model");
  return 0;
}
