// bench_scale: how a whole bake grows with the input. A colored point set is generated here at
// each size (no file): points on a bumpy torus (R = 1, a = 0.35, bumps of 0.01, noise of
// 0.0005), 8-bit sRGB colors in stripes and a gradient, as a scan's PLY gives them. fas bakes
// it as fas-bake does (bake(): normals and radii estimated, the full hierarchy, five levels),
// and meshopt_simplifyPoints (meshoptimizer 0.18) runs to 10% on the same positions in the same
// process as the baseline. Printed per size: seconds per stage, points per second, the heap
// peak over the bake per input point (and on a second line in each progress stage), and the
// time per point against the smallest size's and against meshopt's, so that growth beyond
// linear shows as a rising ratio.
//
// Usage: bench_scale [--points N,N,...] [--threads T] [--random-order] [--no-reorder]
// (default 250000,1000000,2000000 and all threads; 10M points take about 1.5 minutes and 2.5 GB
// of heap here.) The points are in spatial order, as in a scan's file; --random-order keeps
// the generator's order, where every neighbor read misses the cache once the arrays outgrow it.
// bake() then finds the order incoherent and puts the surfels in Morton order after surfelize
// (BakeConfig::reorder); --no-reorder bakes them in the order given.
#include <meshoptimizer.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "fas/baker/bake.h"
#include "fas/baker/context.h"
#include "fas/baker/neighbors.h"
#include "heap_counter.h"
#include "torus.h"

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The heap's peak in each progress stage of bake(): at the first report of a stage, the peak
// so far goes to the stage before and the peak restarts from the live bytes.
struct StagePeaks {
  std::vector<std::string> stage;
  std::vector<size_t> peak;
  void report(const char* name) {
    if (!stage.empty() && stage.back() == name) return;
    if (!stage.empty()) peak.push_back(g_peak.load());
    stage.emplace_back(name);
    g_peak.store(g_live.load());
  }
  void finish() {
    if (stage.empty()) stage.emplace_back("bake");  // no report at all: the whole bake
    if (peak.size() < stage.size()) peak.push_back(g_peak.load());
  }
};

std::vector<size_t> parseSizes(const char* s) {
  std::vector<size_t> out;
  while (*s) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(s, &end, 10);
    if (end == s || v < 1000) return {};
    out.push_back(size_t(v));
    s = *end == ',' ? end + 1 : end;
    if (*end && *end != ',') return {};
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<size_t> sizes = {250000, 1000000, 2000000};
  uint32_t threads = 0;
  bool random_order = false, reorder = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--random-order")) {
      random_order = true;
    } else if (!std::strcmp(argv[i], "--no-reorder")) {
      reorder = false;
    } else if (!std::strcmp(argv[i], "--points") && i + 1 < argc) {
      sizes = parseSizes(argv[++i]);
    } else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      threads = uint32_t(std::strtoul(argv[++i], nullptr, 10));
    } else {
      sizes.clear();
    }
    if (sizes.empty()) {
      std::fprintf(stderr, "usage: bench_scale [--points N,N,...] [--threads T] [--random-order] [--no-reorder]   (each N >= 1000)\n");
      return 1;
    }
  }
  std::printf("bench_scale: a colored point set on a bumpy torus, baked whole (normals and radii estimated);\n"
              "baseline meshopt_simplifyPoints to 10%% on the same positions; threads %u (0 = all); points %s;\n"
              "surfels reordered by bake() when incoherent: %s\n",
              threads, random_order ? "in random order" : "in spatial (Morton) order, as a scan's file",
              reorder ? "yes (auto)" : "no (--no-reorder)");
  std::printf("%10s %9s %9s %9s %9s %9s %9s %11s %9s %10s %9s\n", "points", "surfelize", "neighbors", "costs",
              "collapse", "levels", "total s", "points/s", "heap B/pt", "x smallest", "x meshopt");
  double first_per_point = 0.0;
  for (const size_t n : sizes) {
    fas::InputModel model = fas::bench::makeTorus(n);
    if (!random_order) fas::bench::sortSpatially(model);

    // Baseline: meshopt on the same positions, best of two.
    double meshopt = 1e30;
    {
      std::vector<unsigned int> kept(n);
      for (int rep = 0; rep < 2; ++rep) {
        const auto t = Clock::now();
        meshopt_simplifyPoints(kept.data(), model.positions.data(), n, 12, n / 10);
        meshopt = std::min(meshopt, secondsSince(t));
      }
    }

    fas::BakeConfig config = fas::defaultBakeConfig();
    config.threads = threads;
    if (!reorder) config.reorder = fas::SpatialReorder::Never;
    fas::BakedAsset asset;
    fas::BakeStats stats;
    const size_t live0 = g_live.load();
    g_peak.store(live0);
    StagePeaks stages;
    fas::Context context;
    context.progress = [&](const char* stage, float) { stages.report(stage); };
    const auto t = Clock::now();
    fas::bake(asset, stats, std::move(model), config, &context);
    const double total = secondsSince(t);
    stages.finish();
    // The model (24 B per point here) is counted at the start and released after surfelize.
    auto perPoint = [&](size_t peak) { return double(peak - live0 + 24 * n) / double(n); };
    const double heap_per_point = perPoint(*std::max_element(stages.peak.begin(), stages.peak.end()));
    const double per_point = total / double(n);
    if (first_per_point == 0.0) first_per_point = per_point;
    const fas::SimplifyStats& s = stats.simplify;
    std::printf("%10zu %9.2f %9.2f %9.2f %9.2f %9.2f %9.2f %11.0f %9.1f %10.2f %9.1f\n", n, stats.seconds_surfelize,
                s.seconds_neighbors, s.seconds_initial_costs, s.seconds_collapse, stats.seconds_levels, total,
                double(n) / total, heap_per_point, per_point / first_per_point, total / meshopt);
    std::printf("%10s heap peak by stage, B/pt:", "");
    for (size_t k = 0; k < stages.stage.size(); ++k) std::printf(" %s %.1f", stages.stage[k].c_str(), perPoint(stages.peak[k]));
    std::printf("\n");
    std::fflush(stdout);
  }
  std::printf("(heap B/pt: the heap's peak over bake() per input point, the input model's 24 B included;\n"
              " x smallest: time per point over the first size's; x meshopt: total over meshopt's time)\n");
  return 0;
}
