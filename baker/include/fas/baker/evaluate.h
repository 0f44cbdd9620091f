#pragma once
// Evaluation of a simplified level against its original, as fas-eval and bench_quality report it
// (docs/metrics.md): the surfel-set metrics of metrics.h plus image-space error between renders
// of the level and of the original from the canonical views (render.h), all framed by the
// original's bounding sphere so every level is seen from the same cameras.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fas/baker/metrics.h"
#include "fas/baker/render.h"
#include "fas/data/surfels.h"

namespace fas {

struct EvaluateOptions {
  MetricsOptions metrics;
  RenderOptions render;
  bool images = true;  // false: skip rendering (image_psnr / image_ssim stay NaN)
  uint32_t threads = 0;  // for the renders (one view per thread); 0 = hardware concurrency
};

// The original's canonical views and their renders, computed once per original.
struct ReferenceRenders {
  std::vector<RenderView> views;
  std::vector<Framebuffer> frames;
};

struct ViewError {
  std::string view;
  double psnr = 0.0;  // [dB]
  double ssim = 0.0;
};

struct LevelEvaluation {
  SurfelSetError set;
  // Over all views: PSNR of the pooled mean squared error [dB] (+inf when every view is
  // identical), and the mean of the per-view SSIMs.
  double image_psnr = 0.0;
  double image_ssim = 0.0;
  std::vector<ViewError> views;
};

void renderReference(ReferenceRenders& out, const SurfelCloud& original, const EvaluateOptions& options);

// Evaluates `level` against `original` (whose reference renders are `reference`, from the same
// options). When `out_frames` is not null it receives the level's renders, one per view.
void evaluateLevel(LevelEvaluation& out, std::vector<Framebuffer>* out_frames, const SurfelCloud& original,
                   const ReferenceRenders& reference, const SurfelCloud& level, const EvaluateOptions& options);

}  // namespace fas
