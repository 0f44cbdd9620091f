// buildBakedAsset: breadth-first node pool, conservative bounding spheres and the levels of a
// baked asset, read off the collapse forest that the simplifier recorded (paper Sec. 4: every
// level of detail is the live set after some number of collapses, i.e. a cut of the forest).
// See bake.h for the order and the formulas.
#include "fas/baker/bake.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "fas/baker/cut.h"
#include "fas/baker/neighbors.h"
#include "fas/runtime/hierarchy.h"
#include "parallel.h"
#include "prefetch.h"

namespace fas {

std::vector<double> defaultLevelRatios(uint32_t level_count) {
  assert(level_count >= 1 && level_count <= 32);
  std::vector<double> ratios(level_count);
  double r = 1.0;
  for (uint32_t i = 0; i < level_count; ++i, r *= 0.25) ratios[i] = r;
  return ratios;
}

LevelConfig defaultLevelConfig() {
  LevelConfig c;
  c.ratios = defaultLevelRatios(5);
  return c;
}

bool validateLevelRatios(const std::vector<double>& ratios, const char** reason) {
  const char* why = nullptr;
  if (ratios.empty()) why = "at least one level is needed";
  else if (ratios.size() > 32) why = "at most 32 levels";
  for (size_t i = 0; !why && i < ratios.size(); ++i) {
    if (!std::isfinite(ratios[i]) || ratios[i] <= 0.0 || ratios[i] > 1.0)
      why = "each ratio must be in (0, 1]";
    else if (i > 0 && ratios[i] >= ratios[i - 1])
      why = "ratios must be strictly decreasing (finest level first)";
  }
  if (reason) *reason = why;
  return why == nullptr;
}

double projectedErrorPixels(double error, double distance, double viewport_px, double fov_y) {
  if (!(distance > 0.0)) return std::numeric_limits<double>::infinity();
  const double projection_scale = viewport_px / (2.0 * std::tan(0.5 * fov_y));
  return error * projection_scale / distance;
}

double screenCoverageForError(double error, double bounding_radius, double tolerance_px,
                              double viewport_px) {
  if (!(error > 0.0)) return std::numeric_limits<double>::infinity();
  return tolerance_px * 2.0 * bounding_radius / (error * viewport_px);
}

void boundingSphere(float out_sphere[4], const SurfelCloud& s) {
  const size_t n = s.size();
  out_sphere[0] = out_sphere[1] = out_sphere[2] = out_sphere[3] = 0.f;
  if (n == 0) return;
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = s.positions[a];
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], double(s.positions[3 * i + a]));
      hi[a] = std::max(hi[a], double(s.positions[3 * i + a]));
    }
  double c[3];
  for (int a = 0; a < 3; ++a) c[a] = 0.5 * (lo[a] + hi[a]);
  double r = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double dx = s.positions[3 * i] - c[0], dy = s.positions[3 * i + 1] - c[1],
                 dz = s.positions[3 * i + 2] - c[2];
    r = std::max(r, std::sqrt(dx * dx + dy * dy + dz * dz) + double(s.radii[i]));
  }
  for (int a = 0; a < 3; ++a) out_sphere[a] = float(c[a]);
  // Rounded up so that the float sphere still contains every disk.
  out_sphere[3] = std::nextafter(float(r), std::numeric_limits<float>::infinity());
}

namespace {

// Bounding spheres in creation order: children are created before their parent, so one
// ascending pass sees every child's sphere before its parent's.
void computeBounds(std::vector<float>& bounds, const SurfelHierarchy& h) {
  const uint32_t n = h.nodeCount();
  bounds.assign(4 * size_t(n), 0.f);
  const float kInf = std::numeric_limits<float>::infinity();
  for (uint32_t i = 0; i < n; ++i) {
    const float* p = &h.surfels.positions[3 * size_t(i)];
    // Centered on the node's own surfel, so the sphere of a leaf is exactly its disk's.
    double r = h.surfels.radii[i];
    for (uint32_t k = h.child_offset[i]; k < h.child_offset[i + 1]; ++k) {
      const uint32_t c = h.children[k];
      assert(c < i);
      const float* b = &bounds[4 * size_t(c)];
      const double dx = double(b[0]) - p[0], dy = double(b[1]) - p[1], dz = double(b[2]) - p[2];
      r = std::max(r, std::sqrt(dx * dx + dy * dy + dz * dz) + double(b[3]));
    }
    float* out = &bounds[4 * size_t(i)];
    out[0] = p[0];
    out[1] = p[1];
    out[2] = p[2];
    // Leaves keep their radius exactly; parents round up so float rounding never lets a
    // child's sphere poke out of its parent's.
    out[3] = h.child_offset[i] == h.child_offset[i + 1] ? h.surfels.radii[i]
                                                        : std::nextafter(float(r), kInf);
    // The runtime's validator checks nesting with this exact predicate; make sure it holds.
    for (uint32_t k = h.child_offset[i]; k < h.child_offset[i + 1]; ++k)
      while (!rt::sphereContains(out, &bounds[4 * size_t(h.children[k])])) out[3] = std::nextafter(out[3], kInf);
  }
}

}  // namespace

void buildBakedAsset(BakedAsset& out, const SurfelHierarchy& h, const LevelConfig& config, uint32_t threads) {
  assert(validateLevelRatios(config.ratios, nullptr));
  const uint32_t n = h.nodeCount();
  assert(h.surfels.size() == n && h.child_offset.size() == size_t(n) + 1 && h.error.size() == n);

  // Breadth-first order: roots by descending creation index, then children of each pool node
  // in turn, each group by descending creation index.
  std::vector<uint32_t> order;  // pool index -> creation index
  order.reserve(n);
  for (uint32_t i = n; i-- > 0;)
    if (h.parent[i] == kNoParent) order.push_back(i);
  const uint32_t root_count = uint32_t(order.size());
  std::vector<uint32_t> scratch;
  for (size_t head = 0; head < order.size(); ++head) {
    const uint32_t c = order[head];
    scratch.assign(h.children.begin() + h.child_offset[c], h.children.begin() + h.child_offset[c + 1]);
    std::sort(scratch.begin(), scratch.end(), [](uint32_t a, uint32_t b) { return a > b; });
    order.insert(order.end(), scratch.begin(), scratch.end());
  }
  assert(order.size() == n);
  std::vector<uint32_t> pool_of(n);  // creation index -> pool index
  for (uint32_t p = 0; p < n; ++p) pool_of[order[p]] = p;

  std::vector<float> creation_bounds;
  computeBounds(creation_bounds, h);

  out = BakedAsset{};
  out.leaf_count = h.leaf_count;
  out.root_count = root_count;
  out.pool.resize(n);
  out.pool.has_color = h.surfels.has_color;
  out.parent.resize(n);
  out.first_child.resize(n);
  out.child_count.resize(n);
  out.step.resize(n);
  out.error.resize(n);
  out.bounds.resize(4 * size_t(n));
  // Children of pool node p start where the breadth-first queue appended them: an exclusive
  // prefix sum of the child counts in pool order, before the copy below runs by chunk.
  for (uint32_t p = 0, next_child = root_count; p < n; ++p) {
    const uint32_t cc = h.childCount(order[p]);
    out.first_child[p] = cc ? next_child : 0;
    next_child += cc;
  }
  // The copy into pool order gathers every node's record from its creation index, reads that
  // miss the cache: on `threads` workers, each fetching 16 nodes ahead. Each node is written
  // once from its own index, so the result is the same for any thread count.
  constexpr size_t kChunk = 65536, kAhead = 16;
  const uint32_t workers = resolveThreadCount(threads);
  forEachChunk(n, kChunk, workers, [&](uint32_t, size_t, size_t begin, size_t end) {
    for (size_t p = begin; p < end; ++p) {
      if (p + kAhead < end) {
        const uint32_t ahead = order[p + kAhead];
        prefetch(&h.surfels.positions[3 * size_t(ahead)]);
        prefetch(&h.surfels.normals[3 * size_t(ahead)]);
        prefetch(&h.surfels.colors[3 * size_t(ahead)]);
        prefetch(&creation_bounds[4 * size_t(ahead)]);
        prefetch(&h.parent[ahead]);
        prefetch(&h.error[ahead]);
        prefetch(&h.surfels.radii[ahead]);
      }
      const uint32_t c = order[p];
      for (int a = 0; a < 3; ++a) {
        out.pool.positions[3 * p + a] = h.surfels.positions[3 * size_t(c) + a];
        out.pool.normals[3 * p + a] = h.surfels.normals[3 * size_t(c) + a];
        out.pool.colors[3 * p + a] = h.surfels.colors[3 * size_t(c) + a];
      }
      for (int a = 0; a < 4; ++a) out.bounds[4 * p + a] = creation_bounds[4 * size_t(c) + a];
      out.pool.radii[p] = h.surfels.radii[c];
      out.parent[p] = h.parent[c] == kNoParent ? kNoParent : pool_of[h.parent[c]];
      out.child_count[p] = h.childCount(c);
      out.step[p] = c < h.leaf_count ? 0 : c - h.leaf_count + 1;
      out.error[p] = h.error[c];
    }
  });

  float sphere[4];
  SurfelCloud leaves;  // the input surfels are the first leaf_count nodes in creation order
  leaves.positions.assign(h.surfels.positions.begin(), h.surfels.positions.begin() + 3 * size_t(h.leaf_count));
  leaves.radii.assign(h.surfels.radii.begin(), h.surfels.radii.begin() + h.leaf_count);
  boundingSphere(sphere, leaves);

  // The levels are independent cuts: one per worker at a time (the finest, all the leaves,
  // is the largest).
  out.levels.resize(config.ratios.size());
  forEachChunk(config.ratios.size(), 1, workers, [&](uint32_t, size_t l, size_t, size_t) {
    std::vector<uint32_t> cut, remap;
    std::vector<float> cut_positions;
    BakedLevel& level = out.levels[l];
    level.ratio = config.ratios[l];
    const size_t target = std::max<size_t>(1, size_t(std::llround(level.ratio * double(h.leaf_count))));
    cutAfterCollapses(cut, h, collapsesForCount(h, target));
    float err = 0.f;
    cut_positions.resize(3 * cut.size());
    for (size_t i = 0; i < cut.size(); ++i) {
      err = std::max(err, h.error[cut[i]]);
      for (int a = 0; a < 3; ++a) cut_positions[3 * i + a] = h.surfels.positions[3 * size_t(cut[i]) + a];
    }
    level.geometric_error = err;
    remap.resize(cut.size());
    if (!cut.empty())
      meshopt_spatialSortRemap(remap.data(), cut_positions.data(), cut.size(), 3 * sizeof(float));
    level.nodes.resize(cut.size());
    for (size_t i = 0; i < cut.size(); ++i) level.nodes[remap[i]] = pool_of[cut[i]];
  });
  // LOD l is shown from the coverage at which LOD l + 1 becomes acceptable upwards; the
  // coarsest level down to 0. A running minimum keeps the thresholds non-increasing even where
  // two levels have equal error.
  double previous = 1.0;
  for (size_t l = 0; l < out.levels.size(); ++l) {
    double c = 0.0;
    if (l + 1 < out.levels.size())
      c = std::min(previous, screenCoverageForError(out.levels[l + 1].geometric_error, sphere[3],
                                                    config.error_tolerance_px,
                                                    config.reference_viewport_px));
    out.levels[l].screen_coverage = float(c);
    previous = c;
  }
}

BakeConfig defaultBakeConfig() {
  BakeConfig c;
  c.simplify = defaultSimplifyConfig();
  c.levels = defaultLevelConfig();
  return c;
}

namespace {

// `release`: the model itself when the caller handed it over, freed after surfelize.
void bakeImpl(BakedAsset& out, BakeStats& stats, const InputModel& model, InputModel* release,
              const BakeConfig& config, const Context* context) {
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  stats = BakeStats{};
  SurfelizeOptions surfelize_options = config.surfelize;
  SimplifyConfig simplify_config = config.simplify;
  surfelize_options.threads = config.threads;
  simplify_config.threads = config.threads;

  const auto t0 = Clock::now();
  SurfelCloud cloud;
  surfelize(cloud, stats.surfelize, model, surfelize_options, context);
  if (release) *release = InputModel{};
  stats.order_coherence = orderCoherence(cloud.positions.data(), cloud.radii.data(), cloud.size());
  stats.reordered = config.reorder == SpatialReorder::Always ||
                    (config.reorder == SpatialReorder::Auto && stats.order_coherence < kIncoherentOrderBelow);
  if (stats.reordered) reorderSpatially(cloud);
  const auto t1 = Clock::now();
  SurfelHierarchy hierarchy;
  simplify(hierarchy, std::move(cloud), simplify_config, context, &stats.simplify);  // the leaves
  const auto t2 = Clock::now();
  if (context) context->report("levels", 0.f);
  buildBakedAsset(out, hierarchy, config.levels, config.threads);
  if (context) context->report("levels", 1.f);
  const auto t3 = Clock::now();
  stats.seconds_surfelize = seconds(t0, t1);
  stats.seconds_simplify = seconds(t1, t2);
  stats.seconds_levels = seconds(t2, t3);
  stats.hierarchy_nodes = hierarchy.nodeCount();
}

}  // namespace

void bake(BakedAsset& out, BakeStats& stats, const InputModel& model, const BakeConfig& config,
          const Context* context) {
  bakeImpl(out, stats, model, nullptr, config, context);
}

void bake(BakedAsset& out, BakeStats& stats, InputModel&& model, const BakeConfig& config, const Context* context) {
  bakeImpl(out, stats, model, &model, config, context);
}

void buildBakedAsset(BakedAsset& out, const SurfelHierarchy& h, const std::vector<double>& ratios,
                     uint32_t threads) {
  LevelConfig config = defaultLevelConfig();
  config.ratios = ratios;
  buildBakedAsset(out, h, config, threads);
}

}  // namespace fas
