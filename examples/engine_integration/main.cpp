// engine_integration: what an engine does with fas::runtime, end to end.
//
//   load time:  get a HierarchyView over the asset's FAS_surfel_hierarchy arrays, validate it
//               (with the array sizes the file provided), size every buffer once;
//   per frame:  pick the discrete level (for engines drawing the stored level meshes) and the
//               continuous cut with morph factors (for engines drawing the node pool), into the
//               buffers from load time: nothing is allocated per frame.
//
// The asset is a baked file read with the formats asset reader (--asset FILE), or else a
// synthetic hierarchy built in memory (1M leaves on a height field). An engine with its own
// glTF loader points the view at the FAS_surfel_hierarchy accessors it read instead; only
// fas::runtime is needed at run time. The camera flies from far to near; each frame prints the
// level, the cut size and the time.
//
// With --budget N the cut never holds more than N surfels (a point budget, as streaming
// engines set): the threshold rises where the 1-pixel cut would exceed it, and the frames go
// through selectCutCoherent, whose CutState keeps where the last budget stopped so that the
// next frame starts there (docs/runtime.md, "Budget").
//
// Where the asset allows (fas-bake's sibling order), the load step also builds the inner-node
// index (cut_index.h) and the frames without a budget cut through it: the same cut, reading
// only the inner nodes (docs/runtime.md, "The inner-node index").
//
// Usage: engine_integration [--asset FILE] [--leaves N] [--frames F] [--budget N]

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "fas/runtime/cut_index.h"
#include "fas/runtime/select.h"
#include "runtime/synthetic_hierarchy.h"
#if __has_include("fas/formats/asset_reader.h")
#include "fas/formats/asset_reader.h"
#define FAS_EXAMPLE_HAS_ASSET_READER 1
#endif
#include <string>

int main(int argc, char** argv) {
  uint32_t leaves = 1u << 20, frames = 40, budget = 0;
  std::string asset_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--asset") && i + 1 < argc) {
      asset_path = argv[++i];
      continue;
    }
    if (!std::strcmp(argv[i], "--leaves") && i + 1 < argc) leaves = uint32_t(std::strtoul(argv[++i], nullptr, 10));
    else if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = uint32_t(std::strtoul(argv[++i], nullptr, 10));
    else if (!std::strcmp(argv[i], "--budget") && i + 1 < argc) budget = uint32_t(std::strtoul(argv[++i], nullptr, 10));
    else {
      std::fprintf(stderr, "usage: engine_integration [--asset FILE] [--leaves N] [--frames F] [--budget N]\n");
      return 1;
    }
  }
  if (frames < 2) frames = 2;

  // --- load time ---------------------------------------------------------------------------
  fas::test::SyntheticHierarchy synthetic;
  fas::rt::HierarchyView view;
#ifdef FAS_EXAMPLE_HAS_ASSET_READER
  fas::ReadAsset read;  // owns the arrays the view points at
#endif
  if (!asset_path.empty()) {
#ifdef FAS_EXAMPLE_HAS_ASSET_READER
    std::string error;
    if (!fas::readAsset(asset_path, read, error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 2;
    }
    view = read.view();
#else
    std::fprintf(stderr, "--asset: this build has no asset reader\n");
    return 1;
#endif
  } else {
    const uint32_t side = uint32_t(std::ceil(std::sqrt(double(leaves))));
    synthetic = fas::test::makeGridHierarchy(side, side, 128, 10.f);
    view = synthetic.view();
  }
  // A loader passes the element counts of the accessors it read; here they are exact.
  const fas::rt::HierarchyArraySizes sizes = fas::rt::requiredArraySizes(view);
  std::vector<uint8_t> validate_scratch(fas::rt::validateScratchBound(view.node_count));
  const fas::rt::Status valid =
      fas::rt::validateHierarchy(view, sizes, validate_scratch.data(), validate_scratch.size());
  if (valid != fas::rt::Status::Ok) {
    std::fprintf(stderr, "asset: %s\n", fas::rt::statusString(valid));
    return 2;
  }
  std::vector<uint32_t> nodes(fas::rt::selectCutBound(view)), parents(nodes.size());
  std::vector<float> morph(nodes.size());
  std::vector<uint8_t> scratch(fas::rt::selectScratchBound(view));
  // Frame-to-frame state of the budgeted cut (caller memory, sized once).
  std::vector<uint32_t> state_memory(fas::rt::cutStateBytes(view) / sizeof(uint32_t) + 1);
  fas::rt::CutState cut_state;
  if (fas::rt::initCutState(cut_state, state_memory.data(), state_memory.size() * sizeof(uint32_t), view) !=
      fas::rt::Status::Ok) {
    std::fprintf(stderr, "initCutState failed\n");
    return 2;
  }
  // The inner-node index, built once (caller memory); a hierarchy whose leaves come before an
  // inner sibling has none, and its frames take selectCut.
  std::vector<uint8_t> index_memory(fas::rt::cutIndexBytes(view));
  fas::rt::CutIndex index;
  const bool indexed =
      fas::rt::buildCutIndex(index, index_memory.data(), index_memory.size(), view) == fas::rt::Status::Ok;
  if (indexed) std::printf("inner-node index: %u inner nodes, %.1f MB\n", index.inner_count, index_memory.size() / 1e6);
  else std::printf("inner-node index: not built (a leaf before an inner sibling); cuts from the roots\n");
  fas::rt::LevelSelector level_state;
  float model_sphere[4];
  fas::rt::modelBoundingSphere(model_sphere, view);
  std::printf("asset: %u nodes, %u leaves, %u levels; model sphere radius %.1f\n", view.node_count,
              view.leaf_count, view.level_count, model_sphere[3]);
  std::printf("%5s %10s %5s %10s %10s %8s %9s%s\n", "frame", "distance", "level", "level size", "cut", "mean t",
              "ms/frame", budget ? "  threshold (px)" : "");

  // --- per frame -----------------------------------------------------------------------------
  for (uint32_t f = 0; f < frames; ++f) {
    // From 20 model radii down to 0.05 above the surface's bounding sphere, geometrically.
    const float u = float(f) / float(frames - 1);
    const float distance = model_sphere[3] * (1.f + 20.f * std::pow(0.0025f, u));
    fas::rt::ViewParams params;
    params.camera_position[0] = model_sphere[0] + 0.3f * distance;
    params.camera_position[1] = model_sphere[1] - 0.5f * distance;
    params.camera_position[2] = model_sphere[2] + 0.81f * distance;
    params.fov_y = 1.0472f;
    params.viewport_height = 1080.f;
    params.pixel_error = 1.f;
    params.surfel_budget = budget;  // 0: none

    const auto start = std::chrono::steady_clock::now();
    uint32_t level = 0;
    fas::rt::selectLevel(&level, level_state, view, params, model_sphere);
    fas::rt::CutOutput out;
    out.nodes = nodes.data();
    out.parents = parents.data();
    out.morph = morph.data();
    out.capacity = uint32_t(nodes.size());
    // From the roots: this flight closes in by 14% of its distance per frame (10% with
    // --frames 60), and refining so much of the previous cut costs more than cutting anew
    // (Igea, 60 frames: 20.6 against 11.8 ms in all through selectCutCoherent). The
    // frame-coherent update (selectCutCoherent with a CutState) pays at a game's small steps,
    // 1.3-1.4x with morph factors up to 300k surfels and even at 1M (docs/runtime.md, "Morph
    // factors of the coherent cut"), and with a binding budget, whose state carries where it
    // stopped.
    const fas::rt::Status s =
        budget    ? fas::rt::selectCutCoherent(out, cut_state, view, params, scratch.data(), scratch.size())
        : indexed ? fas::rt::selectCutIndexed(out, view, index, params, scratch.data(), scratch.size())
                  : fas::rt::selectCut(out, view, params, scratch.data(), scratch.size());
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (s != fas::rt::Status::Ok) {
      std::fprintf(stderr, "frame %u: %s\n", f, fas::rt::statusString(s));
      return 3;
    }
    if (budget && out.count > budget && !out.budget_exceeded) {
      std::fprintf(stderr, "frame %u: %u surfels over the budget of %u\n", f, out.count, budget);
      return 3;
    }
    double mean_t = 0.0;  // the renderer draws lerp(parent, node, t) per node
    for (uint32_t i = 0; i < out.count; ++i) mean_t += morph[i];
    mean_t /= out.count ? out.count : 1;
    std::printf("%5u %10.1f %5u %10u %10u %8.3f %9.3f", f, distance, level, view.level_size[level], out.count,
                mean_t, ms);
    if (budget) std::printf("  %.3f%s", out.threshold, out.budget_limited ? " (budget)" : "");
    std::printf("\n");
  }
  return 0;
}
