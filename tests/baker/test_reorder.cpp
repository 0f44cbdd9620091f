#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "baker/asset_checks.h"
#include "common/synthetic.h"
#include "fas/baker/bake.h"
#include "fas/baker/neighbors.h"
#include "fas/baker/reorder.h"

namespace {

// The surfels of `cloud` in the order `order` (new k = old order[k]).
fas::SurfelCloud permuted(const fas::SurfelCloud& cloud, const std::vector<uint32_t>& order) {
  fas::SurfelCloud out;
  out.has_color = cloud.has_color;
  for (const uint32_t i : order) {
    out.positions.insert(out.positions.end(), cloud.positions.begin() + 3 * i, cloud.positions.begin() + 3 * i + 3);
    out.normals.insert(out.normals.end(), cloud.normals.begin() + 3 * i, cloud.normals.begin() + 3 * i + 3);
    out.radii.push_back(cloud.radii[i]);
    out.colors.insert(out.colors.end(), cloud.colors.begin() + 3 * i, cloud.colors.begin() + 3 * i + 3);
  }
  return out;
}

std::vector<uint32_t> shuffledIds(size_t n, uint32_t seed) {
  std::vector<uint32_t> ids(n);
  std::iota(ids.begin(), ids.end(), 0u);
  std::mt19937 rng(seed);
  for (size_t i = n; i > 1; --i) std::swap(ids[i - 1], ids[rng() % i]);  // same on every library
  return ids;
}

// Every surfel as one sortable record, to compare clouds as multisets.
std::vector<std::array<float, 10>> records(const fas::SurfelCloud& c) {
  std::vector<std::array<float, 10>> r(c.size());
  for (size_t i = 0; i < c.size(); ++i)
    r[i] = {c.positions[3 * i], c.positions[3 * i + 1], c.positions[3 * i + 2], c.normals[3 * i],
            c.normals[3 * i + 1], c.normals[3 * i + 2], c.radii[i], c.colors[3 * i], c.colors[3 * i + 1],
            c.colors[3 * i + 2]};
  std::sort(r.begin(), r.end());
  return r;
}

// A colored bumpy sheet of points (a scan's PLY: no normals, no radii), in row order.
fas::InputModel scanSheet(int n) {
  fas::InputModel m;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float fx = float(x) * 0.01f, fy = float(y) * 0.01f;
      m.positions.insert(m.positions.end(), {fx, fy, 0.02f * std::sin(9.f * fx) * std::cos(7.f * fy)});
      const bool stripe = (x / 10) % 2 == 0;
      m.colors.insert(m.colors.end(), {stripe ? 0.8f : 0.1f, float(y) / float(n), 0.3f});
    }
  return m;
}

fas::InputModel shuffledModel(const fas::InputModel& m, uint32_t seed) {
  const std::vector<uint32_t> ids = shuffledIds(m.vertexCount(), seed);
  fas::InputModel out;
  for (const uint32_t i : ids) {
    out.positions.insert(out.positions.end(), m.positions.begin() + 3 * i, m.positions.begin() + 3 * i + 3);
    out.colors.insert(out.colors.end(), m.colors.begin() + 3 * i, m.colors.begin() + 3 * i + 3);
  }
  return out;
}

}  // namespace

TEST_CASE("orderCoherence") {
  // 100 x 100 disks of radius 0.75 at spacing 1, in row order: every consecutive pair but the
  // 99 row ends is near (the row end to the next row's start is 99 apart).
  const fas::SurfelCloud grid = fas::test::makePlaneGrid(100, 100, 1.f, 0.75f);
  const double rows = fas::orderCoherence(grid.positions.data(), grid.radii.data(), grid.size());
  REQUIRE(rows == Approx(1.0 - 99.0 / 9999.0));
  SECTION("shuffled, a pair is near only by chance (a disk of reach 6 holds 1.1% of the grid)") {
    const fas::SurfelCloud shuffled = permuted(grid, shuffledIds(grid.size(), 7));
    const double c = fas::orderCoherence(shuffled.positions.data(), shuffled.radii.data(), shuffled.size());
    REQUIRE(c < 0.03);
    REQUIRE(c < fas::kIncoherentOrderBelow);
  }
  SECTION("the reach is four times the two radii, exclusive") {
    const float positions[6] = {0.f, 0.f, 0.f, 8.f, 0.f, 0.f};
    const float near[2] = {1.f, 1.0001f}, far[2] = {1.f, 1.f};
    REQUIRE(fas::orderCoherence(positions, near, 2) == 1.0);
    REQUIRE(fas::orderCoherence(positions, far, 2) == 0.0);
  }
  SECTION("fewer than two surfels are coherent") {
    REQUIRE(fas::orderCoherence(grid.positions.data(), grid.radii.data(), 1) == 1.0);
    REQUIRE(fas::orderCoherence(nullptr, nullptr, 0) == 1.0);
  }
}

TEST_CASE("reorderSpatially") {
  fas::SurfelCloud cloud = permuted(fas::test::mixedDisks(5000, 3), shuffledIds(5000, 11));
  for (size_t i = 0; i < cloud.size(); ++i) cloud.colors[3 * i] = float(i) / 5000.f;  // tell surfels apart
  const fas::SurfelCloud before = cloud;
  fas::reorderSpatially(cloud);
  SECTION("every attribute moves with its surfel, in spatialOrder's order") {
    REQUIRE(cloud.size() == before.size());
    REQUIRE(records(cloud) == records(before));
    std::vector<uint32_t> order;
    fas::spatialOrder(order, before.positions.data(), before.size());
    const fas::SurfelCloud expected = permuted(before, order);
    REQUIRE(cloud.positions == expected.positions);
    REQUIRE(cloud.normals == expected.normals);
    REQUIRE(cloud.radii == expected.radii);
    REQUIRE(cloud.colors == expected.colors);
  }
  SECTION("a shuffled sheet becomes coherent") {
    fas::SurfelCloud sheet = permuted(fas::test::makePlaneGrid(100, 100, 1.f, 0.75f), shuffledIds(10000, 5));
    REQUIRE(fas::orderCoherence(sheet.positions.data(), sheet.radii.data(), sheet.size()) < 0.03);
    fas::reorderSpatially(sheet);
    REQUIRE(fas::orderCoherence(sheet.positions.data(), sheet.radii.data(), sheet.size()) > 0.95);
  }
  SECTION("an empty cloud stays empty") {
    fas::SurfelCloud empty;
    fas::reorderSpatially(empty);
    REQUIRE(empty.size() == 0);
  }
}

TEST_CASE("bake reorders a shuffled input") {
  const fas::InputModel scan = scanSheet(90);
  const fas::InputModel shuffled = shuffledModel(scan, 3);
  auto baked = [](const fas::InputModel& m, fas::SpatialReorder reorder, uint32_t threads, fas::BakeStats& stats) {
    fas::BakeConfig config = fas::defaultBakeConfig();
    config.reorder = reorder;
    config.threads = threads;
    fas::BakedAsset a;
    fas::bake(a, stats, m, config);
    return a;
  };
  fas::BakeStats auto_stats, never_stats, always_stats;
  const fas::BakedAsset automatic = baked(shuffled, fas::SpatialReorder::Auto, 1, auto_stats);
  SECTION("auto: the shuffled scan is reordered, as with always, on any thread count") {
    REQUIRE(auto_stats.order_coherence < fas::kIncoherentOrderBelow);
    REQUIRE(auto_stats.reordered);
    REQUIRE(automatic.leaf_count == 8100);
    fas::test::requireSameAsset(automatic, baked(shuffled, fas::SpatialReorder::Always, 1, always_stats));
    REQUIRE(always_stats.reordered);
    fas::test::requireSameAsset(automatic, baked(shuffled, fas::SpatialReorder::Auto, 3, always_stats));
  }
  SECTION("the reordered bake's simplifier holds less memory than the shuffled one's") {
    const fas::BakedAsset never = baked(shuffled, fas::SpatialReorder::Never, 1, never_stats);
    REQUIRE_FALSE(never_stats.reordered);
    REQUIRE(never.leaf_count == automatic.leaf_count);
    INFO("reordered " << auto_stats.simplify.peak_working_bytes << " B, shuffled "
                      << never_stats.simplify.peak_working_bytes << " B");
    REQUIRE(double(auto_stats.simplify.peak_working_bytes) < 0.9 * double(never_stats.simplify.peak_working_bytes));
  }
  SECTION("auto: a scan in row order is baked in its own order") {
    fas::BakeStats row_stats;
    const fas::BakedAsset rows = baked(scan, fas::SpatialReorder::Auto, 1, row_stats);
    REQUIRE(row_stats.order_coherence > 0.9);
    REQUIRE_FALSE(row_stats.reordered);
    fas::test::requireSameAsset(rows, baked(scan, fas::SpatialReorder::Never, 1, never_stats));
  }
}
