// libFuzzer target: the PCD reader (readPcdFromMemory) on arbitrary bytes.
#include <cstddef>
#include <cstdint>

#include "fas/formats/pcd.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string kName = "fuzz.pcd";
  fas::InputModel model;
  fas::ReadReport report;
  fas::PcdReadStats stats;
  std::string error;
  const bool ok = fas::readPcdFromMemory(data, size, kName, model, report, error, &stats);
  fas::fuzz::checkResult(ok, model, error, kName);
  // Points with a non-finite coordinate are dropped, every other one is kept.
  if (ok && report.vertices != model.vertexCount() + stats.points_dropped)
    fas::fuzz::broken("report.vertices is not the points kept plus those dropped");
  if (ok && !model.normals.empty() && stats.normals_zeroed > model.vertexCount())
    fas::fuzz::broken("more normals zeroed than points");
  return 0;
}
