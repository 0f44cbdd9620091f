// bench_runtime: time of the runtime's per-view selection, per query and per selected surfel,
// next to a baseline measured in the same run (a linear pass writing the same number of
// indices: the memory-bandwidth floor of producing the list). Target: <= 2 ns per selected
// surfel on one core (a 300k cut in < 1 ms). The "memory floor" row is the time of a
// sequential read of as many bytes as the cut's visited nodes occupy in whole cache lines of
// the node arrays: about the least that reading them can cost on this machine.
//
// Hierarchies: a synthetic 10M-leaf binary hierarchy over a height-field grid (built here);
// when the data folder is present, Igea as paper-style surfels (~1.07M, 4 per triangle) baked
// in-process (surfelize + simplify + buildBakedAsset: the real collapse hierarchy) or, with
// --kd-igea, a kd-split binary hierarchy over the same surfels (fast stand-in); with
// --baked-torus N, bench_scale's torus of N points baked in-process as fas-bake bakes it (a
// collapse hierarchy of any size, from the real baker: 10M points take about 75 s and 2.3 GB);
// and any baked asset given with --asset (read with the formats asset reader).
//
// Usage: bench_runtime [--leaves N] [--cuts N,N,...] [--kernel avx512|avx2|scalar] [--no-igea] [--kd-igea]
//                      [--baked-torus N] [--huge-pages] [--data DIR] [--asset FILE]
// (--cuts: the cut sizes to time, default 10000,100000,300000,1000000; --kernel: the widest
// selection kernel to use, default the widest the CPU has; --huge-pages: the hierarchy and the
// buffers on 2 MB pages, as an engine can put them)

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <time.h>
#include <vector>
#ifdef __linux__
#include <sys/mman.h>
#endif

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "fas/baker/surfelize.h"
#include "fas/formats/model_reader.h"
// The bake pipeline and the asset reader arrived on main after this bench; without them the
// bench falls back to the kd stand-in and refuses --asset.
#if __has_include("fas/baker/simplify.h") && __has_include("fas/baker/bake.h")
#include "fas/baker/bake.h"
#include "fas/baker/simplify.h"
#define FAS_BENCH_HAS_BAKE 1
#include "torus.h"
#endif
#if __has_include("fas/formats/asset_reader.h")
#include "fas/formats/asset_reader.h"
#define FAS_BENCH_HAS_ASSET_READER 1
#endif
#include "fas/runtime/cut_index.h"
#include "fas/runtime/select.h"
#include "runtime/synthetic_hierarchy.h"

namespace {

using Clock = std::chrono::steady_clock;

// Thread CPU time: the build machine is shared, and wall time would count other processes'
// time slices. Cache pollution by other processes is still included.
struct CpuClock {
  using time_point = double;
  static double now() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
  }
  // The thread clock is a system call in a VM (about 1.2 us here, more than a small cut takes),
  // so its own cost is measured once (the least of many back-to-back readings) and taken off
  // every interval. Taking off the least reading never reports less than the work took.
  static double overhead() {
    static const double least = [] {
      double best = 1e30;
      for (int i = 0; i < 2000; ++i) {
        const double a = now();
        best = std::min(best, now() - a);
      }
      return best;
    }();
    return least;
  }
  static double since(double start) { return std::max(now() - start - overhead(), 0.0); }
};

using fas::rt::CutOutput;
using fas::rt::HierarchyView;
using fas::rt::Status;
using fas::rt::ViewParams;

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// --huge-pages: the hierarchy arrays and every per-query buffer in memory the kernel is asked
// to back with 2 MB pages (Linux transparent huge pages, madvise). A cut reads nodes spread
// over the whole hierarchy, so with 4 KB pages its runs may also miss the TLB (on the
// development machine it made no difference: docs/runtime.md).
bool g_huge_pages = false;

template <class T>
struct HugeAllocator {
  using value_type = T;
  HugeAllocator() = default;
  template <class U>
  HugeAllocator(const HugeAllocator<U>&) {}
  static constexpr size_t kHuge = size_t(2) << 20;
  T* allocate(size_t n) {
#ifdef __linux__
    if (g_huge_pages && n * sizeof(T) >= kHuge) {
      const size_t bytes = (n * sizeof(T) + kHuge - 1) / kHuge * kHuge;
      // Over-allocate by one huge page to align the start on a 2 MB boundary.
      void* raw = mmap(nullptr, bytes + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (raw == MAP_FAILED) throw std::bad_alloc();
      // The next 2 MB boundary after the mapping's (page-aligned) start: at least a page of
      // unused head, where the mapping's start is kept for deallocate().
      const uintptr_t start = (reinterpret_cast<uintptr_t>(raw) + kHuge) / kHuge * kHuge;
      madvise(reinterpret_cast<void*>(start), bytes, MADV_HUGEPAGE);
      reinterpret_cast<void**>(start)[-1] = raw;
      return reinterpret_cast<T*>(start);
    }
#endif
    return static_cast<T*>(::operator new(n * sizeof(T)));
  }
  void deallocate(T* p, size_t n) {
#ifdef __linux__
    if (g_huge_pages && n * sizeof(T) >= kHuge) {
      const size_t bytes = (n * sizeof(T) + kHuge - 1) / kHuge * kHuge;
      munmap(reinterpret_cast<void**>(p)[-1], bytes + kHuge);
      return;
    }
#endif
    ::operator delete(p);
  }
  template <class U>
  bool operator==(const HugeAllocator<U>&) const { return true; }
};
template <class T>
using HugeVector = std::vector<T, HugeAllocator<T>>;

// The view's arrays copied into HugeVectors (only with --huge-pages; else the view as given).
struct HugeCopy {
  HugeVector<uint32_t> parent, first_child, child_count, step;
  HugeVector<float> error, bounds;
  HierarchyView view;
  explicit HugeCopy(const HierarchyView& v) : view(v) {
    if (!g_huge_pages) return;
    const size_t n = v.node_count;
    parent.assign(v.parent, v.parent + n), first_child.assign(v.first_child, v.first_child + n);
    child_count.assign(v.child_count, v.child_count + n), step.assign(v.step, v.step + n);
    error.assign(v.error, v.error + n), bounds.assign(v.bounds, v.bounds + 4 * n);
    view.parent = parent.data(), view.first_child = first_child.data(), view.child_count = child_count.data();
    view.step = step.data(), view.error = error.data(), view.bounds = bounds.data();
  }
};

// AnonHugePages of this process, kB (-1 where unknown).
long anonHugeKb() {
  std::FILE* f = std::fopen("/proc/self/smaps_rollup", "r");
  if (!f) return -1;
  char line[256];
  long kb = -1;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "AnonHugePages: %ld kB", &kb) == 1) break;
  std::fclose(f);
  return kb;
}

struct Buffers {
  HugeVector<uint32_t> nodes, parents, copy;
  HugeVector<float> morph;
  HugeVector<uint8_t> scratch;
  HugeVector<uint32_t> state_memory;
  fas::rt::CutState state;
  HugeVector<uint8_t> index_memory;
  fas::rt::CutIndex index;
  explicit Buffers(const HierarchyView& v)
      : nodes(fas::rt::selectCutBound(v)), parents(nodes.size()), copy(nodes.size()), morph(nodes.size()),
        scratch(fas::rt::selectScratchBound(v)), state_memory(fas::rt::cutStateBytes(v) / 4),
        index_memory(fas::rt::cutIndexBytes(v)) {
    fas::rt::initCutState(state, state_memory.data(), state_memory.size() * 4, v);
    // The synthetic grid's odd splits put a leaf before its inner sibling: no index there.
    index_ok = fas::rt::buildCutIndex(index, index_memory.data(), index_memory.size(), v) == Status::Ok;
  }
  bool index_ok = false;
  CutOutput output(bool extras) {
    CutOutput o;
    o.nodes = nodes.data();
    o.capacity = uint32_t(nodes.size());
    if (extras) o.parents = parents.data(), o.morph = morph.data();
    return o;
  }
};

CutOutput runCut(Buffers& b, const HierarchyView& v, const ViewParams& p, bool extras) {
  CutOutput o = b.output(extras);
  if (fas::rt::selectCut(o, v, p, b.scratch.data(), b.scratch.size()) != Status::Ok) {
    std::fprintf(stderr, "bench_runtime: selectCut failed\n");
    std::exit(1);
  }
  return o;
}

// Best (minimum) time of one call of `fn`, over samples until ~0.25 s or 200 samples. A
// sample times as many calls in a row as take about 50 us (at least one) and divides: a
// single small cut is too short for the thread clock to time alone.
template <class Fn>
double bestTime(Fn&& fn) {
  double a = CpuClock::now();
  fn();
  const double first = CpuClock::since(a);
  const int calls = int(std::clamp(std::ceil(50e-6 / std::max(first, 1e-9)), 1.0, 256.0));
  double best = 1e30, total = 0.0;
  for (int rep = 0; rep < 200 && (total < 0.25 || rep < 3); ++rep) {
    a = CpuClock::now();
    for (int c = 0; c < calls; ++c) fn();
    const double t = CpuClock::since(a);
    best = std::min(best, t / calls);
    total += t;
  }
  return best;
}

// Baseline: a linear pass writing `count` indices (read the previous list, write a new one):
// the least any selection producing the list must cost.
double baselineTime(Buffers& b, uint32_t count) {
  volatile uint32_t salt = 1;
  return bestTime([&] {
    const uint32_t x = salt;
    const uint32_t* src = b.nodes.data();
    uint32_t* dst = b.copy.data();
    for (uint32_t i = 0; i < count; ++i) dst[i] = src[i] ^ x;
    salt = dst[count / 2];
  });
}

// The cache lines of the node arrays that a cut without culling must read: the error, child
// count and first child (4 B each) and the bounds (16 B) of every visited node, i.e. the roots
// and the children of every refined node (refined: the ancestors of the selected nodes). A
// lower bound of what the kernels read (they load whole vectors from each run's start).
// `lines` gets one address per line in the order the kernels first read them: the visited
// nodes in index order (level after level, the breadth-first layout), each node's lines of
// the four arrays. Returns their bytes, as whole 64-byte lines.
uint64_t touchedLines(const HierarchyView& v, const CutOutput& cut, std::vector<const char*>& lines) {
  std::vector<uint8_t> refined(v.node_count, 0), visited(v.node_count, 0);
  for (uint32_t r = 0; r < v.root_count; ++r) visited[r] = 1;
  for (uint32_t i = 0; i < cut.count; ++i)
    for (uint32_t n = v.parent[cut.nodes[i]]; n != fas::rt::kNoNode && !refined[n]; n = v.parent[n]) refined[n] = 1;
  for (uint32_t n = 0; n < v.node_count; ++n)
    if (refined[n])
      for (uint32_t c = v.first_child[n]; c < v.first_child[n] + v.child_count[n]; ++c) visited[c] = 1;
  const char* const arrays[4] = {reinterpret_cast<const char*>(v.error), reinterpret_cast<const char*>(v.child_count),
                                 reinterpret_cast<const char*>(v.first_child), reinterpret_cast<const char*>(v.bounds)};
  const size_t record[4] = {4, 4, 4, 16};
  const char* last[4] = {nullptr, nullptr, nullptr, nullptr};
  lines.clear();
  for (uint32_t n = 0; n < v.node_count; ++n) {
    if (!visited[n]) continue;
    for (int a = 0; a < 4; ++a) {
      const char* line = reinterpret_cast<const char*>(reinterpret_cast<uintptr_t>(arrays[a] + record[a] * n) &
                                                       ~uintptr_t(63));
      if (line != last[a]) lines.push_back(line), last[a] = line;
    }
  }
  return 64 * uint64_t(lines.size());
}

// Line floor: the best time of one 8-byte load from each of `lines`, in their order, with a
// prefetch 64 lines ahead (of 0, 16, 64 and 256 here, 64 and 256 were the fastest, within 10%
// of each other): what reading the cut's lines in the cut's order costs before any work on
// them. Above the memory floor where the lines are spread (short runs with gaps, four arrays).
double lineTouchTime(const std::vector<const char*>& lines) {
  volatile uint64_t sink = 0;
  return bestTime([&] {
    uint64_t sum = 0;
    const size_t count = lines.size();
    for (size_t i = 0; i < count; ++i) {
      if (i + 64 < count) __builtin_prefetch(lines[i + 64]);
      uint64_t word;
      std::memcpy(&word, lines[i], sizeof word);
      sum += word;
    }
    sink = sum;
  });
}

// Memory floor: the best time of a sequential read of `bytes` (summing 64-bit words), from a
// buffer of that size, so it comes from the same level of the cache hierarchy as the cut's
// lines in the repeated runs: the least time any cut reading those lines can take here.
double streamReadTime(uint64_t bytes) {
  std::vector<uint64_t> buffer(std::max<uint64_t>(bytes / 8, 16), 1);
  volatile uint64_t sink = 0;
  return bestTime([&] {
    // Sixteen independent sums: fewer left the cached sizes short of the cache's bandwidth
    // here (58 GB/s with four on 1 MB, 89 with sixteen; 32 GB/s from memory either way).
    uint64_t acc[16] = {};
    const uint64_t* w = buffer.data();
    const size_t n = buffer.size() / 16 * 16;
    for (size_t i = 0; i < n; i += 16)
      for (int k = 0; k < 16; ++k) acc[k] += w[i + k];
    uint64_t total = 0;
    for (const uint64_t a : acc) total += a;
    sink = total;
  });
}

// Pixel threshold giving a cut of about `target` nodes from `eye` (bisection in log space).
float thresholdFor(Buffers& b, const HierarchyView& v, ViewParams p, uint32_t target) {
  float lo = 1e-4f, hi = 1e4f;
  for (int it = 0; it < 40; ++it) {
    const float mid = std::sqrt(lo * hi);
    p.pixel_error = mid;
    const uint32_t count = runCut(b, v, p, false).count;
    if (count > target) lo = mid; else hi = mid;
  }
  return std::sqrt(lo * hi);
}

void benchHierarchy(const char* name, const HierarchyView& given, const float center[3], float extent,
                    const std::vector<uint32_t>& targets) {
  std::printf("\n== %s: %u nodes, %u leaves, %u roots ==\n", name, given.node_count, given.leaf_count,
              given.root_count);
  const HugeCopy huge(given);
  const HierarchyView& v = huge.view;
  Buffers b(v);
  if (g_huge_pages) std::printf("huge pages: %ld MB of this process on 2 MB pages\n", anonHugeKb() / 1024);
  ViewParams p;
  // Camera above and in front of the model, looking at its center, 60 degrees, 1080p.
  const glm::vec3 c(center[0], center[1], center[2]);
  const glm::vec3 eye = c + glm::vec3(0.3f, -0.6f, 0.8f) * (0.9f * extent);
  p.camera_position[0] = eye.x, p.camera_position[1] = eye.y, p.camera_position[2] = eye.z;
  p.fov_y = 1.0472f;
  p.viewport_height = 1080.f;
  const glm::mat4 vp = glm::perspective(p.fov_y, 16.f / 9.f, 0.01f * extent, 10.f * extent) *
                       glm::lookAt(eye, c, glm::vec3(0, 0, 1));
  float planes[24];
  fas::rt::frustumPlanesFromMatrix(planes, glm::value_ptr(vp));

  std::printf("%-9s %-22s %10s %11s %9s %12s %8s\n", "cut", "mode", "ms/query", "ns/surfel", "visited",
              "baseline ns", "ratio");
  for (const uint32_t target : targets) {
    if (target > v.leaf_count) continue;
    p.pixel_error = thresholdFor(b, v, p, target);
    const CutOutput ref = runCut(b, v, p, false);
    const uint32_t n = ref.count;
    const double base = baselineTime(b, n);
    auto row = [&](const char* mode, double t, uint32_t count, uint32_t visited) {
      const double per = t * 1e9 / std::max(count, 1u);
      std::printf("%-9u %-22s %10.3f %11.2f %9u %12.3f %8.1f\n", n, mode, t * 1e3, per, visited,
                  base * 1e9 / std::max(n, 1u), per / (base * 1e9 / std::max(n, 1u)));
    };
    row("from roots", bestTime([&] { runCut(b, v, p, false); }), n, ref.visited);
    if (b.index_ok) {
      // The same cut through the inner-node index (cut_index.h), built once per hierarchy.
      CutOutput o = b.output(false);
      auto indexed = [&] {
        if (fas::rt::selectCutIndexed(o, v, b.index, p, b.scratch.data(), b.scratch.size()) != Status::Ok) {
          std::fprintf(stderr, "bench_runtime: selectCutIndexed failed\n");
          std::exit(1);
        }
      };
      indexed();
      if (o.count != n || o.visited != ref.visited) {
        std::fprintf(stderr, "bench_runtime: the indexed cut differs from selectCut\n");
        std::exit(1);
      }
      row("indexed, from roots", bestTime(indexed), n, ref.visited);
      o = b.output(true);
      row("indexed + morph", bestTime(indexed), n, ref.visited);
    }
    {
      std::vector<const char*> lines;
      const uint64_t line_bytes = touchedLines(v, ref, lines);
      row("memory floor", streamReadTime(line_bytes), n, ref.visited);
      std::printf("%-9s (a read of the %.1f MB of node-array lines the cut touches, %.1f B per selected surfel)\n", "",
                  double(line_bytes) / 1e6, double(line_bytes) / std::max(n, 1u));
      row("line floor", lineTouchTime(lines), n, ref.visited);
      std::printf("%-9s (one load from each of those lines, in the cut's order)\n", "");
    }
    if (fas::rt::selectKernel() == fas::rt::SelectKernel::Avx512) {  // the AVX2 kernel, for the ratio
      fas::rt::setSelectKernelLimit(fas::rt::SelectKernel::Avx2);
      row("from roots, AVX2", bestTime([&] { runCut(b, v, p, false); }), n, ref.visited);
      fas::rt::setSelectKernelLimit(fas::rt::SelectKernel::Avx512);
    }
    if (fas::rt::selectSimdActive()) {  // the same cut with the scalar loop, for the ratio
      const fas::rt::SelectKernel kernel = fas::rt::selectKernel();
      fas::rt::setSelectSimd(false);
      row("from roots, scalar", bestTime([&] { runCut(b, v, p, false); }), n, ref.visited);
      fas::rt::setSelectKernelLimit(kernel);
    }
    row("from roots + morph", bestTime([&] { runCut(b, v, p, true); }), n, ref.visited);
    {
      ViewParams q = p;
      q.frustum_planes = planes;
      const CutOutput fo = runCut(b, v, q, false);
      row("frustum culled", bestTime([&] { runCut(b, v, q, false); }), fo.count, fo.visited);
    }
    {
      ViewParams q = p;
      q.pixel_error = p.pixel_error * 0.25f;  // finer than the budget allows: the budget binds
      q.surfel_budget = n;
      const CutOutput bo = runCut(b, v, q, false);
      row("budget (binding)", bestTime([&] { runCut(b, v, q, false); }), bo.count, bo.visited);
      q.pixel_error = p.pixel_error;  // the plain cut fits: the budget does not bind
      const CutOutput fo = runCut(b, v, q, false);
      row("budget (not binding)", bestTime([&] { runCut(b, v, q, false); }), fo.count, fo.visited);
    }
    {
      // Frame coherence: the camera moves 0.05% of its distance towards the model per frame.
      const int frames = 60;
      std::vector<ViewParams> path(frames, p);
      for (int f = 0; f < frames; ++f) {
        const glm::vec3 e = c + (eye - c) * std::pow(0.9995f, float(f));
        path[f].camera_position[0] = e.x, path[f].camera_position[1] = e.y, path[f].camera_position[2] = e.z;
      }
      // The path is run three times and each mode's best pass is kept (shared machine); then
      // again with parents and morph factors (what a pop-free renderer asks for every frame),
      // and with a budget of the cut's size under a 4x finer threshold (binding every frame,
      // as "budget (binding)": the coherent call carries the bucket where it stopped).
      // Last, the camera also turns (0.1 degree per frame) with frustum culling: every plane's
      // orientation changes each frame, no slack carries over, and the coherent call is the
      // cut from the roots.
      std::vector<std::array<float, 24>> turning_planes(frames);
      for (int f = 0; f < frames; ++f) {
        const glm::vec3 e(path[f].camera_position[0], path[f].camera_position[1], path[f].camera_position[2]);
        const float a = glm::radians(0.1f * float(f));
        const glm::vec3 d = c - e;
        const glm::vec3 turned(d.x * std::cos(a) - d.y * std::sin(a), d.x * std::sin(a) + d.y * std::cos(a), d.z);
        const glm::mat4 tvp = glm::perspective(p.fov_y, 16.f / 9.f, 0.01f * extent, 10.f * extent) *
                              glm::lookAt(e, e + turned, glm::vec3(0, 0, 1));
        fas::rt::frustumPlanesFromMatrix(turning_planes[f].data(), glm::value_ptr(tvp));
      }
      for (int mode = 0; mode < 4; ++mode) {
        const bool morph = mode == 1, budget = mode == 2, turning = mode == 3;
        if (budget)
          for (ViewParams& q : path) q.pixel_error = p.pixel_error * 0.25f, q.surfel_budget = n;
        if (turning)
          for (int f = 0; f < frames; ++f)
            path[f].pixel_error = p.pixel_error, path[f].surfel_budget = 0,
            path[f].frustum_planes = turning_planes[f].data();
        double t_roots = 1e30, t_coherent = 1e30, t_first = 1e30;
        uint32_t first_count = 0;
        uint64_t selected = 0, visited_roots = 0, visited_coherent = 0;
        for (int pass = 0; pass < 3; ++pass) {
          double pass_roots = 0.0, pass_coherent = 0.0;
          selected = visited_roots = visited_coherent = 0;
          // The first frame from an empty state (it builds the front and its slacks), timed
          // apart: what a camera cut or a restart costs.
          fas::rt::initCutState(b.state, b.state_memory.data(), b.state_memory.size() * 4, v);
          CutOutput warm = b.output(morph);
          const double w = CpuClock::now();
          fas::rt::selectCutCoherent(warm, b.state, v, path[0], b.scratch.data(), b.scratch.size());
          t_first = std::min(t_first, CpuClock::since(w));
          first_count = warm.count;
          for (int f = 1; f < frames; ++f) {
            double a = CpuClock::now();
            const CutOutput ro = runCut(b, v, path[f], morph);
            pass_roots += CpuClock::since(a);
            visited_roots += ro.visited;
            CutOutput co = b.output(morph);
            a = CpuClock::now();
            fas::rt::selectCutCoherent(co, b.state, v, path[f], b.scratch.data(), b.scratch.size());
            pass_coherent += CpuClock::since(a);
            visited_coherent += co.visited;
            selected += co.count;
            if (co.count != ro.count || co.threshold != ro.threshold) {
              std::fprintf(stderr, "bench_runtime: coherent cut differs from the from-roots cut\n");
              std::exit(1);
            }
          }
          t_roots = std::min(t_roots, pass_roots);
          t_coherent = std::min(t_coherent, pass_coherent);
        }
        const uint32_t avg = uint32_t(selected / (frames - 1));
        const char* const roots_name[] = {"moving, from roots", "moving + morph, roots", "moving + budget, roots",
                                          "turning, from roots"};
        const char* const coherent_name[] = {"moving, coherent", "moving + morph, coh.", "moving + budget, coh.",
                                             "turning, coherent"};
        row(roots_name[mode], t_roots / (frames - 1), avg, uint32_t(visited_roots / (frames - 1)));
        row(coherent_name[mode], t_coherent / (frames - 1), avg, uint32_t(visited_coherent / (frames - 1)));
        if (mode == 0) row("coherent, 1st frame", t_first, first_count, 0);
        // The turning path's first frame is culled: what a camera that stops turning costs.
        if (mode == 3) row("1st frame, culled", t_first, first_count, 0);
        std::printf("%-9s coherent speedup %.2fx%s\n", "", t_roots / t_coherent,
                    morph ? " (with morph)" : budget ? " (binding budget)" : turning ? " (turning, culled)" : "");
      }
    }
  }
}

#ifdef FAS_BENCH_HAS_BAKE
HierarchyView viewOf(const fas::BakedAsset& a, std::vector<float>& level_error, std::vector<uint32_t>& level_size) {
  level_error.clear();
  level_size.clear();
  for (const auto& l : a.levels) {
    level_error.push_back(l.geometric_error);
    level_size.push_back(uint32_t(l.nodes.size()));
  }
  HierarchyView v;
  v.version = fas::rt::kHierarchyVersion;
  v.node_count = uint32_t(a.parent.size());
  v.leaf_count = a.leaf_count;
  v.root_count = a.root_count;
  v.parent = a.parent.data();
  v.first_child = a.first_child.data();
  v.child_count = a.child_count.data();
  v.step = a.step.data();
  v.error = a.error.data();
  v.bounds = a.bounds.data();
  v.level_count = uint32_t(level_error.size());
  v.level_error = level_error.data();
  v.level_size = level_size.data();
  return v;
}
#endif

// "10000,300000" -> {10000, 300000}; exits on anything else.
std::vector<uint32_t> parseCuts(const char* text) {
  std::vector<uint32_t> cuts;
  for (const char* s = text; *s;) {
    char* end = nullptr;
    const unsigned long long n = std::strtoull(s, &end, 10);
    if (end == s || n == 0 || n > 0xffffffffull || (*end && *end != ',')) {
      std::fprintf(stderr, "bench_runtime: --cuts: expected positive counts separated by commas, got '%s'\n", text);
      std::exit(1);
    }
    cuts.push_back(uint32_t(n));
    s = *end ? end + 1 : end;
  }
  return cuts;
}

bool validView(const HierarchyView& v, const char* name) {
  std::vector<uint8_t> scratch(fas::rt::validateScratchBound(v.node_count));
  const Status s = fas::rt::validateHierarchy(v, scratch.data(), scratch.size());
  if (s != Status::Ok) std::printf("%s: hierarchy rejected: %s\n", name, fas::rt::statusString(s));
  return s == Status::Ok;
}

void benchView(const char* name, const HierarchyView& v, const std::vector<uint32_t>& cuts) {
  if (!validView(v, name)) return;
  float sphere[4];
  fas::rt::modelBoundingSphere(sphere, v);
  std::vector<uint32_t> targets;
  for (const uint32_t t : cuts)
    if (t < v.leaf_count) targets.push_back(t);  // Igea (1.07M leaves) gets its 1M cut too
  benchHierarchy(name, v, sphere, 2.f * sphere[3], targets);
}
}  // namespace

int main(int argc, char** argv) {
  uint64_t leaves = 10'000'000;
  bool igea = true, kd_igea = false;
  size_t torus_points = 0;
  std::string asset_path;
  std::string data_dir = FAS_DATA_DIR;
  std::vector<uint32_t> cuts = {10'000, 100'000, 300'000, 1'000'000};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--leaves") && i + 1 < argc) leaves = std::strtoull(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--cuts") && i + 1 < argc) cuts = parseCuts(argv[++i]);
    else if (!std::strcmp(argv[i], "--kernel") && i + 1 < argc && !std::strcmp(argv[i + 1], "avx512"))
      ++i, fas::rt::setSelectKernelLimit(fas::rt::SelectKernel::Avx512);
    else if (!std::strcmp(argv[i], "--kernel") && i + 1 < argc && !std::strcmp(argv[i + 1], "avx2"))
      ++i, fas::rt::setSelectKernelLimit(fas::rt::SelectKernel::Avx2);
    else if (!std::strcmp(argv[i], "--kernel") && i + 1 < argc && !std::strcmp(argv[i + 1], "scalar"))
      ++i, fas::rt::setSelectKernelLimit(fas::rt::SelectKernel::Scalar);
    else if (!std::strcmp(argv[i], "--no-igea")) igea = false;
    else if (!std::strcmp(argv[i], "--huge-pages")) g_huge_pages = true;
    else if (!std::strcmp(argv[i], "--kd-igea")) kd_igea = true;
    else if (!std::strcmp(argv[i], "--baked-torus") && i + 1 < argc && std::strtoull(argv[i + 1], nullptr, 10) >= 1000)
      torus_points = size_t(std::strtoull(argv[++i], nullptr, 10));
    else if (!std::strcmp(argv[i], "--asset") && i + 1 < argc) asset_path = argv[++i];
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data_dir = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_runtime [--leaves N] [--cuts N,N,...] [--kernel avx512|avx2|scalar] [--no-igea] [--kd-igea] [--baked-torus N (>= 1000)] [--huge-pages] [--data DIR] [--asset FILE]\n");
      return 1;
    }
  }
  std::printf("bench_runtime: one thread, thread CPU time; best of repeated runs; ns/surfel = time / selected nodes;\n"
              "baseline = linear pass writing the same number of indices; ratio = ns/surfel / baseline.\n");
  std::printf("thread clock: %.0f ns per reading, taken off every interval; small cuts are timed in batches\n",
              CpuClock::overhead() * 1e9);
  const fas::rt::SelectKernel kernel = fas::rt::selectKernel();
  std::printf("from-roots cut kernel: %s\n", kernel == fas::rt::SelectKernel::Avx512 ? "AVX-512"
                                            : kernel == fas::rt::SelectKernel::Avx2 ? "AVX2" : "scalar");
  {
    const uint32_t side = uint32_t(std::ceil(std::sqrt(double(leaves))));
    const auto a = Clock::now();
    const auto h = fas::test::makeGridHierarchy(side, side, 256, 20.f);
    std::printf("synthetic build: %.2f s, %.1f MB of hierarchy arrays\n", seconds(a, Clock::now()),
                double(h.nodeCount()) * 36.0 / 1e6);
    const float center[3] = {side * 0.5f, side * 0.5f, 0.f};
    benchHierarchy("synthetic grid", h.view(), center, float(side), cuts);
  }
  if (torus_points > 0) {
#ifdef FAS_BENCH_HAS_BAKE
    // In spatial order, as a scan's file is; bake() as fas-bake runs it (normals and radii
    // estimated, the full hierarchy, five levels).
    fas::InputModel model = fas::bench::makeTorus(torus_points);
    fas::bench::sortSpatially(model);
    fas::BakedAsset baked;
    fas::BakeStats stats;
    const auto a = Clock::now();
    fas::bake(baked, stats, std::move(model), fas::defaultBakeConfig());
    std::printf("\ntorus: %zu points baked in-process (%.1f s): %llu nodes, %llu collapses\n", torus_points,
                seconds(a, Clock::now()), (unsigned long long)stats.hierarchy_nodes,
                (unsigned long long)stats.simplify.collapses);
    std::vector<float> le;
    std::vector<uint32_t> ls;
    benchView("baked torus, the collapse hierarchy", viewOf(baked, le, ls), cuts);
#else
    std::printf("\n--baked-torus: the bake pipeline is not in this build\n");
    return 2;
#endif
  }
  if (igea) {
    const std::string path = data_dir + "/igea/igea.ply";
    fas::InputModel model;
    fas::ReadReport report;
    std::string error;
    if (!fas::readModel(path, fas::ReadOptions{}, model, report, error)) {
      std::printf("\nIgea skipped: %s\n", error.c_str());
      return 0;
    }
    fas::SurfelCloud surfels;
    fas::SurfelizeReport sr;
    const auto a = Clock::now();
    fas::surfelize(surfels, sr, model, fas::SurfelizeOptions{});
#ifndef FAS_BENCH_HAS_BAKE
    if (!kd_igea) std::printf("\nIgea: the bake pipeline is not in this build; using the kd stand-in\n");
    kd_igea = true;
#endif
    if (kd_igea) {
      const auto h = fas::test::makeKdHierarchy(surfels.positions.data(), surfels.radii.data(),
                                                uint32_t(surfels.size()));
      std::printf("\nIgea: %zu surfels (surfelize + kd hierarchy %.2f s)\n", surfels.size(), seconds(a, Clock::now()));
      benchView("Igea surfels, kd hierarchy (stand-in)", h.view(), cuts);
    }
#ifdef FAS_BENCH_HAS_BAKE
    else {
      fas::SurfelHierarchy forest;
      fas::simplify(forest, surfels, fas::defaultSimplifyConfig());
      fas::BakedAsset baked;
      fas::buildBakedAsset(baked, forest, fas::defaultLevelConfig());
      std::printf("\nIgea: %zu surfels (surfelize + simplify + bake %.1f s)\n", surfels.size(), seconds(a, Clock::now()));
      std::vector<float> le;
      std::vector<uint32_t> ls;
      benchView("Igea surfels, baked collapse hierarchy", viewOf(baked, le, ls), cuts);
    }
#endif
  }
  if (!asset_path.empty()) {
#ifndef FAS_BENCH_HAS_ASSET_READER
    std::printf("\n--asset: the asset reader is not in this build\n");
    return 2;
#else
    fas::ReadAsset read;
    std::string error;
    if (!fas::readAsset(asset_path, read, error)) {
      std::printf("\n%s\n", error.c_str());
      return 2;
    }
    benchView(asset_path.c_str(), read.view(), cuts);
#endif
  }
  return 0;
}
