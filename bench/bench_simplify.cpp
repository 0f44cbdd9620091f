// bench_simplify: bakes the full collapse hierarchy (down to the last roots) of the Stanford
// Bunny as paper-style surfels (each triangle split into four, one surfel per sub-triangle:
// about 277,804 surfels) and prints surfels/s, the time of each phase and the peak memory,
// next to meshopt_simplifyPoints (meshoptimizer 0.18, positions only) run to 10% on the same
// positions in the same process.
//
// Targets: full hierarchy <= 1 s on one core, <= 5x meshopt_simplifyPoints, <= 200 B per input
// surfel. Peak memory is measured with a counting allocator (operator new/delete of this
// process): the growth of live heap bytes over the call, and the simplifier's own accounting.
//
// Usage: bench_simplify [model path]   (default: the Bunny beside the checkout; skips with a
// message when the file is absent).
#include <meshoptimizer.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <new>
#include <string>
#include <vector>

#include "fas/baker/simplify.h"
#include "fas/baker/surfelize.h"
#include "fas/formats/model_reader.h"
#include "heap_counter.h"

namespace {

using Clock = std::chrono::steady_clock;

double cpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Timing {
  double wall = 0, cpu = 0;
};

template <class F>
Timing timeIt(F&& f) {
  const auto w0 = Clock::now();
  const double c0 = cpuSeconds();
  f();
  return {std::chrono::duration<double>(Clock::now() - w0).count(), cpuSeconds() - c0};
}

long maxRssKb() {
  rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : std::string(FAS_DATA_DIR) + "/bunny/bun_zipper.ply";
  fas::InputModel model;
  fas::ReadReport read_report;
  std::string error;
  if (!fas::readModel(path, fas::ReadOptions{}, model, read_report, error)) {
    std::printf("bench_simplify: skipped: %s\n", error.c_str());
    return 0;
  }
  fas::SurfelCloud surfels;
  fas::SurfelizeReport sreport;
  fas::surfelize(surfels, sreport, model, fas::SurfelizeOptions{});
  model = fas::InputModel{};
  const size_t n = surfels.size();
  std::printf("bench_simplify: %s -> %zu surfels (%s)\n", path.c_str(), n, surfels.has_color ? "color" : "geometry only");

  // Baseline: meshopt_simplifyPoints to 10% on the same positions (best of 3).
  std::vector<unsigned int> kept(n);
  Timing meshopt{1e30, 1e30};
  size_t meshopt_count = 0, meshopt_heap = 0;
  for (int rep = 0; rep < 3; ++rep) {
    const size_t live0 = g_live.load();
    g_peak.store(live0);
    const Timing t = timeIt([&] {
      meshopt_count = meshopt_simplifyPoints(kept.data(), surfels.positions.data(), n, 12, n / 10);
    });
    meshopt_heap = g_peak.load() - live0;
    meshopt.wall = std::min(meshopt.wall, t.wall);
    meshopt.cpu = std::min(meshopt.cpu, t.cpu);
  }

  // fas: full hierarchy, one thread (best of 3), then all threads.
  fas::SimplifyConfig config = fas::defaultSimplifyConfig();
  config.threads = 1;
  fas::SimplifyStats stats, best_stats;
  Timing one{1e30, 1e30};
  size_t heap_growth = 0, hierarchy_bytes = 0;
  const long rss_before = maxRssKb();
  for (int rep = 0; rep < 3; ++rep) {
    fas::SurfelHierarchy h;
    const size_t live0 = g_live.load();
    g_peak.store(live0);
    const Timing t = timeIt([&] { fas::simplify(h, surfels, config, nullptr, &stats); });
    if (t.cpu < one.cpu) {
      one = t;
      best_stats = stats;
    }
    heap_growth = g_peak.load() - live0;
    hierarchy_bytes = g_live.load() - live0;
  }
  const long rss_after = maxRssKb();
  config.threads = 0;
  fas::SurfelHierarchy hp;
  const Timing par = timeIt([&] { fas::simplify(hp, surfels, config, nullptr, &stats); });

  // The input taken over as the leaves (fas-bake's path): the peak counts the input itself,
  // since it becomes part of the output instead of staying beside it.
  size_t moved_peak = 0;
  bool moved_identical = false;
  const size_t input_bytes =
      (surfels.positions.size() + surfels.normals.size() + surfels.radii.size() + surfels.colors.size()) * sizeof(float);
  {
    fas::SurfelCloud moved = surfels;  // exact capacities, as surfelize leaves them
    fas::SurfelHierarchy hm, hc;
    config.threads = 1;
    const size_t live0 = g_live.load();
    g_peak.store(live0);
    fas::simplify(hm, std::move(moved), config);
    moved_peak = g_peak.load() - live0 + input_bytes;
    fas::simplify(hc, surfels, config);
    moved_identical = hm.surfels.positions == hc.surfels.positions && hm.surfels.normals == hc.surfels.normals &&
                      hm.surfels.radii == hc.surfels.radii && hm.surfels.colors == hc.surfels.colors &&
                      hm.parent == hc.parent && hm.error == hc.error && hm.children == hc.children &&
                      hm.child_offset == hc.child_offset;
  }

  const fas::SimplifyStats& s = best_stats;
  std::printf("meshopt_simplifyPoints to 10%%: %zu points, %.3f s wall, %.3f s cpu, heap peak %.1f B/input point\n",
              meshopt_count, meshopt.wall, meshopt.cpu, double(meshopt_heap) / double(n));
  std::printf("fas simplify, full hierarchy, 1 thread: %.3f s wall, %.3f s cpu, %.0f surfels/s (cpu)\n", one.wall,
              one.cpu, double(n) / one.cpu);
  std::printf("  phases (cpu): neighbors %.3f s, initial costs %.3f s, collapse loop %.3f s\n",
              s.cpu_seconds_neighbors, s.cpu_seconds_initial_costs, s.cpu_seconds_collapse);
  std::printf("  phases (wall): neighbors %.3f s, initial costs %.3f s, collapse loop %.3f s\n", s.seconds_neighbors,
              s.seconds_initial_costs, s.seconds_collapse);
  std::printf("  coverage guard deferrals %llu, size guard deferrals %llu\n", (unsigned long long)s.guard_deferrals,
              (unsigned long long)s.size_deferrals);
  std::printf("  collapses %llu, roots %llu, stale pops %llu, re-costs %llu, virtual rebuilds %llu (isolated %llu),\n"
              "  union rule empty %llu, degenerate fits %llu, eq9 samples %llu (hits %.1f%%), zero-cost re-merges %llu\n",
              (unsigned long long)s.collapses, (unsigned long long)s.roots, (unsigned long long)s.stale_pops,
              (unsigned long long)s.cost_refreshes, (unsigned long long)s.virtual_rebuilds,
              (unsigned long long)s.isolated_rebuilds, (unsigned long long)s.union_empty,
              (unsigned long long)s.degenerate_fits, (unsigned long long)s.eq9_samples,
              s.eq9_samples ? 100.0 * double(s.eq9_hits) / double(s.eq9_samples) : 0.0,
              (unsigned long long)s.zero_cost_remerges);
  std::printf("fas simplify, all threads: %.3f s wall (output identical by construction and test)\n", par.wall);
  std::printf("memory: heap peak growth during simplify %.1f B/input surfel (of which output hierarchy %.1f B),\n"
              "        simplifier working set (own accounting) %.1f B, ru_maxrss growth %.1f B/input surfel\n",
              double(heap_growth) / double(n), double(hierarchy_bytes) / double(n),
              double(s.peak_working_bytes) / double(n), 1024.0 * double(rss_after - rss_before) / double(n));
  std::printf("        input taken over as the leaves (as fas-bake does): heap peak counting the input %.1f B/input\n"
              "        surfel (input copied: %.1f B counting the input); output %s to the copying call's\n",
              double(moved_peak) / double(n), double(heap_growth + input_bytes) / double(n),
              moved_identical ? "identical" : "DIFFERENT");
  std::printf("ratio fas (full hierarchy, cpu) / meshopt (10%%, cpu): %.2fx   [target <= 5x]\n", one.cpu / meshopt.cpu);
  std::printf("target full hierarchy <= 1 s on one core: %s (%.3f s cpu)\n", one.cpu <= 1.0 ? "met" : "NOT met", one.cpu);
  std::printf("target <= 200 B per input surfel (heap peak growth incl. output): %s (%.1f B)\n",
              double(heap_growth) / double(n) <= 200.0 ? "met" : "NOT met", double(heap_growth) / double(n));
  return 0;
}
