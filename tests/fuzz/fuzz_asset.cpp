// libFuzzer target: the baked-asset reader (readAssetFromMemory) and, on every asset it
// accepts, the runtime on the hierarchy it returns: validateHierarchy with the arrays' real
// sizes must agree (Ok), and selection from several views must stay in bounds.
//
// Input: a GLB, or glTF JSON. For JSON, an external buffer can ride along: the bytes after the
// line "#FAS-FUZZ-BIN#" are written to "asset.bin" in a private temporary folder, which is the
// reader's base_dir (seeds name their buffer "asset.bin"). Without the marker the folder holds
// no file, so every external uri is missing.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "fas/formats/asset_reader.h"
#include "fas/runtime/select.h"
#include "fuzz_common.h"

namespace {

using fas::fuzz::broken;
using namespace fas::rt;

std::string g_dir;
std::string g_bin;
constexpr char kMarker[] = "\n#FAS-FUZZ-BIN#\n";

void removeDir() {
  std::remove(g_bin.c_str());
  rmdir(g_dir.c_str());
}

void checkAsset(const fas::ReadAsset& a) {
  const fas::BakedAsset& b = a.asset;
  const size_t n = b.parent.size();
  if (b.first_child.size() != n || b.child_count.size() != n || b.step.size() != n || b.error.size() != n ||
      b.bounds.size() != 4 * n)
    broken("hierarchy arrays of different lengths");
  if (b.pool.size() != n || b.pool.positions.size() != 3 * n || b.pool.normals.size() != 3 * n ||
      b.pool.colors.size() != 3 * n)
    broken("node pool size differs from the node count");
  if (a.level_points.size() != b.levels.size() || a.level_error.size() != b.levels.size() ||
      a.level_size.size() != b.levels.size())
    broken("per-level arrays of different lengths");
  for (size_t l = 0; l < b.levels.size(); ++l) {
    if (a.level_points[l].size() != b.levels[l].nodes.size()) broken("level mesh size differs from its node list");
    for (uint32_t node : b.levels[l].nodes)
      if (node >= n) broken("level node out of range");
  }

  const HierarchyView view = a.view();
  HierarchyArraySizes sizes;
  sizes.parent = b.parent.size();
  sizes.first_child = b.first_child.size();
  sizes.child_count = b.child_count.size();
  sizes.step = b.step.size();
  sizes.error = b.error.size();
  sizes.bounds = b.bounds.size();
  sizes.level_error = a.level_error.size();
  sizes.level_size = a.level_size.size();
  std::vector<uint8_t> scratch(validateScratchBound(view.node_count));
  const Status s = validateHierarchy(view, sizes, scratch.data(), scratch.size());
  if (s != Status::Ok) broken("the reader accepted a hierarchy the runtime refuses:", statusString(s));

  // A few views: from outside, from inside, with a budget; frustum culling on the last.
  const uint32_t bound = selectCutBound(view);
  std::vector<uint32_t> nodes(bound), parents(bound);
  std::vector<float> morph(bound);
  std::vector<uint8_t> select_scratch(selectScratchBound(view));
  float sphere[4];
  modelBoundingSphere(sphere, view);
  const float planes[24] = {1, 0, 0, 1, -1, 0, 0, 1, 0, 1, 0, 1, 0, -1, 0, 1, 0, 0, 1, 1, 0, 0, -1, 1};
  for (int k = 0; k < 4; ++k) {
    ViewParams p;
    p.camera_position[2] = k == 1 ? 0.f : 10.f * float(k + 1);
    p.fov_y = 1.f;
    p.viewport_height = 1080.f;
    p.pixel_error = k == 3 ? 0.f : 1.f;
    p.surfel_budget = k == 2 ? 3 : 0;
    if (k == 3) p.frustum_planes = planes;
    CutOutput out;
    out.nodes = nodes.data();
    out.parents = parents.data();
    out.morph = morph.data();
    out.capacity = bound;
    const Status c = selectCut(out, view, p, select_scratch.data(), select_scratch.size());
    if (c != Status::Ok) broken("selectCut failed on a validated asset hierarchy:", statusString(c));
    if (out.count > bound) broken("cut larger than its bound");
    for (uint32_t i = 0; i < out.count; ++i)
      if (out.nodes[i] >= n) broken("cut node out of range");
    LevelSelector levels;
    uint32_t level = 0;
    if (selectLevel(&level, levels, view, p, sphere) == Status::Ok && level >= view.level_count)
      broken("selectLevel picked a level that does not exist");
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* env = std::getenv("TMPDIR");
  struct stat st;
  std::string base = env && *env ? env : (stat("/dev/shm", &st) == 0 ? "/dev/shm" : "/tmp");
  std::string templ = base + "/fas-fuzz-asset-XXXXXX";
  if (!mkdtemp(templ.data())) {
    std::perror("fuzz_asset: mkdtemp");
    std::abort();
  }
  g_dir = templ;
  g_bin = g_dir + "/asset.bin";
  std::atexit(removeDir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string kName = "fuzz_asset.gltf";
  const uint8_t* end = data + size;
  const uint8_t* marker = std::search(data, end, kMarker, kMarker + sizeof(kMarker) - 1);
  size_t doc_size = size;
  std::remove(g_bin.c_str());
  if (marker != end) {
    doc_size = size_t(marker - data);
    const uint8_t* bin = marker + sizeof(kMarker) - 1;
    FILE* f = std::fopen(g_bin.c_str(), "wb");
    if (!f || (bin < end && std::fwrite(bin, 1, size_t(end - bin), f) != size_t(end - bin)) || std::fclose(f) != 0) {
      std::perror("fuzz_asset: cannot write asset.bin");
      std::abort();
    }
  }
  fas::ReadAsset asset;
  std::string error;
  const bool ok = fas::readAssetFromMemory(data, doc_size, kName, g_dir, asset, error);
  static const bool verbose = std::getenv("FAS_FUZZ_VERBOSE") != nullptr;  // for looking at seeds
  if (verbose) std::fprintf(stderr, "fuzz_asset: %s\n", ok ? "read" : error.c_str());
  if (ok) {
    checkAsset(asset);
  } else {
    fas::fuzz::checkError(error, kName);
    if (!asset.asset.parent.empty() || !asset.level_points.empty()) broken("asset not empty after a failed read");
  }
  return 0;
}
