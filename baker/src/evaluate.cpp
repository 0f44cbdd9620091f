// Level evaluation = surfel-set metrics + image-space error over the canonical views.
// Renders are independent per view, so they run one view per thread; each render is itself
// sequential, so the pixels (and the metrics) do not depend on the thread count.

#include "fas/baker/evaluate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

namespace fas {
namespace {

void renderAll(std::vector<Framebuffer>& frames, const SurfelCloud& cloud, const std::vector<RenderView>& views,
               const EvaluateOptions& options) {
  frames.assign(views.size(), Framebuffer{});
  uint32_t threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min<uint32_t>(threads, uint32_t(views.size()));
  std::vector<std::thread> pool;
  for (uint32_t t = 1; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (size_t v = t; v < views.size(); v += threads) renderSurfels(frames[v], cloud, views[v], options.render);
    });
  for (size_t v = 0; v < views.size(); v += std::max(1u, threads)) renderSurfels(frames[v], cloud, views[v], options.render);
  for (std::thread& th : pool) th.join();
}

}  // namespace

void renderReference(ReferenceRenders& out, const SurfelCloud& original, const EvaluateOptions& options) {
  out = ReferenceRenders{};
  if (!options.images || original.size() == 0) return;
  float center[3], radius;
  boundingSphere(center, radius, original);
  canonicalViews(out.views, center, radius);
  renderAll(out.frames, original, out.views, options);
}

void evaluateLevel(LevelEvaluation& out, std::vector<Framebuffer>* out_frames, const SurfelCloud& original,
                   const ReferenceRenders& reference, const SurfelCloud& level, const EvaluateOptions& options) {
  out = LevelEvaluation{};
  MetricsOptions metrics = options.metrics;
  if (metrics.threads == 0) metrics.threads = options.threads;
  compareSurfelSets(out.set, original, level, metrics);
  out.image_psnr = out.image_ssim = std::numeric_limits<double>::quiet_NaN();
  if (!options.images || reference.views.empty()) return;
  std::vector<Framebuffer> frames;
  renderAll(frames, level, reference.views, options);
  double mse_sum = 0.0, ssim_sum = 0.0;
  for (size_t v = 0; v < frames.size(); ++v) {
    ViewError e;
    e.view = reference.views[v].name;
    e.psnr = imagePsnr(reference.frames[v], frames[v]);
    e.ssim = imageSsim(reference.frames[v], frames[v]);
    mse_sum += std::isinf(e.psnr) ? 0.0 : std::pow(10.0, -e.psnr / 10.0);
    ssim_sum += e.ssim;
    out.views.push_back(e);
  }
  const double mse = mse_sum / double(frames.size());
  out.image_psnr = mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
  out.image_ssim = ssim_sum / double(frames.size());
  if (out_frames) *out_frames = std::move(frames);
}

}  // namespace fas
