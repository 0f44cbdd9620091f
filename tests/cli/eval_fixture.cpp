// Writes the inputs of the fas-eval end-to-end test into a folder: a colored torus as a surfel
// PLY, and the asset baked from it (read back and surfelized exactly as fas-eval will, so level 0
// is the original itself).

#include <cmath>
#include <cstdio>
#include <string>

#include "common/synthetic.h"
#include "fas/baker/bake.h"
#include "fas/baker/simplify.h"
#include "fas/baker/surfelize.h"
#include "fas/formats/asset_writer.h"
#include "fas/formats/model_reader.h"
#include "fas/formats/ply.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: eval_fixture DIR\n");
    return 1;
  }
  const std::string dir = argv[1];
  fas::SurfelCloud torus = fas::test::makeTorus(90, 30, 1.f, 0.35f);
  for (size_t i = 0; i < torus.size(); ++i) {
    // Two color bands and a gradient, so color error has something to measure.
    const float u = float(i % 90) / 90.f;
    torus.colors[3 * i + 0] = (i / 90) % 10 < 5 ? 0.8f : 0.1f;
    torus.colors[3 * i + 1] = u;
    torus.colors[3 * i + 2] = 0.3f;
  }
  std::string error;
  const std::string ply = dir + "/torus.ply";
  if (!fas::writePly(ply, torus, error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 3;
  }
  fas::InputModel model;
  fas::ReadReport report;
  if (!fas::readModel(ply, {}, model, report, error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 2;
  }
  fas::SurfelCloud cloud;
  fas::SurfelizeReport surfelize_report;
  fas::surfelize(cloud, surfelize_report, model, {});
  fas::SurfelHierarchy h;
  fas::simplify(h, cloud, fas::defaultSimplifyConfig());
  fas::BakedAsset asset;
  fas::buildBakedAsset(asset, h, fas::defaultLevelRatios(3));
  if (!fas::writeAsset(dir + "/torus.gltf", asset, {}, error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 3;
  }
  return 0;
}
