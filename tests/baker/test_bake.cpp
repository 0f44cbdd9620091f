#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "baker/asset_checks.h"
#include "baker/forest_fixture.h"
#include "common/synthetic.h"
#include "fas/baker/bake.h"
#include "fas/baker/cut.h"
#include "fas/runtime/hierarchy.h"

namespace {

fas::rt::HierarchyView viewOf(const fas::BakedAsset& a, std::vector<float>& level_error,
                              std::vector<uint32_t>& level_size) {
  fas::rt::HierarchyView v;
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
  level_error.clear();
  level_size.clear();
  for (const auto& l : a.levels) {
    level_error.push_back(l.geometric_error);
    level_size.push_back(uint32_t(l.nodes.size()));
  }
  v.level_count = uint32_t(a.levels.size());
  v.level_error = level_error.data();
  v.level_size = level_size.data();
  return v;
}

}  // namespace

TEST_CASE("defaultLevelRatios") {
  SECTION("each level keeps a quarter of the previous one") {
    const auto r = fas::defaultLevelRatios(5);
    REQUIRE(r == std::vector<double>{1.0, 0.25, 0.0625, 0.015625, 0.00390625});
  }
  SECTION("one level is the input itself") { REQUIRE(fas::defaultLevelRatios(1) == std::vector<double>{1.0}); }
  SECTION("the default config has five levels and a one-pixel tolerance") {
    const auto c = fas::defaultLevelConfig();
    REQUIRE(c.ratios.size() == 5);
    REQUIRE(c.error_tolerance_px == 1.0);
  }
}

TEST_CASE("validateLevelRatios") {
  const char* why = nullptr;
  SECTION("decreasing ratios in (0, 1] are accepted") {
    REQUIRE(fas::validateLevelRatios({1.0, 0.5, 0.1}, &why));
    REQUIRE(why == nullptr);
  }
  SECTION("an empty list is rejected") { REQUIRE_FALSE(fas::validateLevelRatios({}, &why)); }
  SECTION("a ratio above one, zero or NaN is rejected") {
    REQUIRE_FALSE(fas::validateLevelRatios({1.5}, &why));
    REQUIRE_FALSE(fas::validateLevelRatios({1.0, 0.0}, &why));
    REQUIRE_FALSE(fas::validateLevelRatios({std::nan("")}, &why));
  }
  SECTION("a non-decreasing list is rejected with a reason") {
    REQUIRE_FALSE(fas::validateLevelRatios({1.0, 0.5, 0.5}, &why));
    REQUIRE(std::string(why).find("decreasing") != std::string::npos);
  }
  SECTION("more than 32 levels are rejected") {
    std::vector<double> r(33);
    for (size_t i = 0; i < r.size(); ++i) r[i] = 1.0 / double(i + 1);
    REQUIRE_FALSE(fas::validateLevelRatios(r, &why));
  }
}

TEST_CASE("projectedErrorPixels") {
  SECTION("an error at distance d with a 90 degree field of view spans error * H / (2 d) pixels") {
    const double px = fas::projectedErrorPixels(0.01, 1.0, 1000.0, 3.14159265358979 / 2);
    REQUIRE(px == Approx(5.0).epsilon(1e-9));
  }
  SECTION("twice the distance halves the projected error") {
    const double a = fas::projectedErrorPixels(0.01, 2.0, 1080.0, 1.0);
    const double b = fas::projectedErrorPixels(0.01, 4.0, 1080.0, 1.0);
    REQUIRE(a == Approx(2 * b));
  }
  SECTION("a camera at or behind the error gives infinity") {
    REQUIRE(std::isinf(fas::projectedErrorPixels(0.01, 0.0, 1080.0, 1.0)));
  }
}

TEST_CASE("screenCoverageForError") {
  SECTION("the level's error projects to the tolerance exactly at the threshold") {
    const double R = 2.0, e = 0.004, H = 1080.0, tol = 1.0;
    const double c = fas::screenCoverageForError(e, R, tol, H);
    // At coverage c the model's diameter covers c * H pixels.
    REQUIRE(e * c * H / (2 * R) == Approx(tol));
  }
  SECTION("a larger error gives a smaller coverage") {
    REQUIRE(fas::screenCoverageForError(0.02, 1, 1, 1080) < fas::screenCoverageForError(0.01, 1, 1, 1080));
  }
  SECTION("zero error is always acceptable") { REQUIRE(std::isinf(fas::screenCoverageForError(0, 1, 1, 1080))); }
}

TEST_CASE("boundingSphere") {
  SECTION("the sphere contains every disk of a grid") {
    const auto g = fas::test::makePlaneGrid(4, 3, 1.f, 0.5f);
    float s[4];
    fas::boundingSphere(s, g);
    REQUIRE(s[0] == Approx(1.5f));
    REQUIRE(s[1] == Approx(1.0f));
    for (size_t i = 0; i < g.size(); ++i) {
      const float d = std::hypot(g.positions[3 * i] - s[0], g.positions[3 * i + 1] - s[1], g.positions[3 * i + 2] - s[2]);
      REQUIRE(d + g.radii[i] <= s[3]);
    }
  }
  SECTION("an empty set gives a zero sphere") {
    float s[4] = {1, 1, 1, 1};
    fas::boundingSphere(s, fas::SurfelCloud{});
    REQUIRE(s[3] == 0.f);
  }
}

TEST_CASE("buildBakedAsset") {
  const fas::SurfelHierarchy h = fas::test::makeRoundsForest(fas::test::makeSphere(203, 1.f));
  fas::BakedAsset a;
  fas::buildBakedAsset(a, h, fas::defaultLevelRatios(4));
  const uint32_t n = h.nodeCount();

  SECTION("the node pool is a valid breadth-first forest for the runtime") {
    std::vector<float> le;
    std::vector<uint32_t> ls;
    const auto v = viewOf(a, le, ls);
    std::vector<uint8_t> scratch(fas::rt::validateScratchBound(n));
    REQUIRE(fas::rt::validateHierarchy(v, scratch.data(), scratch.size()) == fas::rt::Status::Ok);
    REQUIRE(a.parent.size() == n);
    REQUIRE(a.root_count == 2);
    REQUIRE(a.leaf_count == h.leaf_count);
  }
  SECTION("roots come first, the last collapse's representative before the isolated surfel") {
    REQUIRE(a.parent[0] == fas::kNoParent);
    REQUIRE(a.parent[1] == fas::kNoParent);
    REQUIRE(a.step[0] == h.collapseCount());
    REQUIRE(a.step[1] == 0);  // the isolated leaf
    // breadth-first: parents never come after their children, and depth never decreases
    std::vector<uint32_t> depth(n, 0);
    for (uint32_t i = a.root_count; i < n; ++i) {
      REQUIRE(a.parent[i] < i);
      depth[i] = depth[a.parent[i]] + 1;
      REQUIRE(depth[i] >= depth[i - 1]);
    }
  }
  SECTION("per-node data is carried over from the creation-order node it came from") {
    // match pool nodes to creation nodes through the step (unique for inner nodes)
    for (uint32_t p = 0; p < n; ++p) {
      if (a.step[p] == 0) continue;
      const uint32_t c = h.leaf_count + a.step[p] - 1;
      REQUIRE(a.error[p] == h.error[c]);
      REQUIRE(a.pool.radii[p] == h.surfels.radii[c]);
      REQUIRE(a.pool.positions[3 * p] == h.surfels.positions[3 * c]);
      REQUIRE(a.child_count[p] == h.childCount(c));
    }
  }
  SECTION("each bounding sphere contains every descendant disk and its children's spheres") {
    for (uint32_t p = 0; p < n; ++p) {
      const float* b = &a.bounds[4 * p];
      REQUIRE(b[3] >= a.pool.radii[p]);
      if (a.parent[p] != fas::kNoParent) {
        const float* pb = &a.bounds[4 * a.parent[p]];
        REQUIRE(pb[3] >= b[3]);
      }
      // walk up from every leaf: its disk lies in each ancestor's sphere
      if (a.child_count[p] == 0) {
        for (uint32_t q = a.parent[p]; q != fas::kNoParent; q = a.parent[q]) {
          const float* qb = &a.bounds[4 * q];
          const double d = std::hypot(double(a.pool.positions[3 * p]) - qb[0], double(a.pool.positions[3 * p + 1]) - qb[1],
                                      double(a.pool.positions[3 * p + 2]) - qb[2]);
          REQUIRE(d + a.pool.radii[p] <= qb[3]);
        }
      }
    }
  }
  SECTION("each level is the forest's cut closest to its ratio, as a set of pool nodes") {
    REQUIRE(a.levels.size() == 4);
    REQUIRE(a.levels[0].nodes.size() == h.leaf_count);
    REQUIRE(a.levels[0].geometric_error == 0.f);
    std::vector<uint32_t> cut;
    for (const auto& level : a.levels) {
      const size_t target = size_t(std::llround(level.ratio * h.leaf_count));
      fas::cutAfterCollapses(cut, h, fas::collapsesForCount(h, target));
      REQUIRE(level.nodes.size() == cut.size());
      std::set<uint32_t> steps_expected, steps_got;
      float max_err = 0.f;
      for (uint32_t c : cut) {
        steps_expected.insert(c < h.leaf_count ? 1000000 + c : c - h.leaf_count + 1);
        max_err = std::max(max_err, h.error[c]);
      }
      for (uint32_t p : level.nodes) REQUIRE(p < n);
      REQUIRE(std::set<uint32_t>(level.nodes.begin(), level.nodes.end()).size() == level.nodes.size());
      REQUIRE(level.geometric_error == max_err);
      // inner nodes are identified by step; leaves by their position being in the cut's leaves
      size_t inner_expected = 0, inner_got = 0;
      for (uint32_t c : cut) inner_expected += c >= h.leaf_count;
      for (uint32_t p : level.nodes) {
        if (a.step[p]) {
          ++inner_got;
          REQUIRE(steps_expected.count(a.step[p]));
        }
      }
      REQUIRE(inner_got == inner_expected);
    }
  }
  SECTION("geometric errors grow and screen coverages shrink towards coarser levels") {
    for (size_t l = 1; l < a.levels.size(); ++l) {
      REQUIRE(a.levels[l].geometric_error >= a.levels[l - 1].geometric_error);
      REQUIRE(a.levels[l].screen_coverage <= a.levels[l - 1].screen_coverage);
    }
    REQUIRE(a.levels.back().screen_coverage == 0.f);
    REQUIRE(a.levels[0].screen_coverage > 0.f);
    REQUIRE(a.levels[0].screen_coverage <= 1.f);
  }
  SECTION("level 0's coverage is where level 1's error projects to one pixel") {
    float s[4];
    fas::SurfelCloud leaves = fas::test::makeSphere(203, 1.f);
    fas::boundingSphere(s, leaves);
    const double expected = std::min(1.0, fas::screenCoverageForError(a.levels[1].geometric_error, s[3], 1.0, 1080.0));
    REQUIRE(a.levels[0].screen_coverage == Approx(expected));
  }
  SECTION("levels are spatially sorted, so consecutive points are near each other") {
    const auto& nodes = a.levels[0].nodes;
    double sorted = 0;
    for (size_t i = 1; i < nodes.size(); ++i) {
      auto dist = [&](uint32_t x, uint32_t y) {
        return std::hypot(a.pool.positions[3 * x] - a.pool.positions[3 * y], a.pool.positions[3 * x + 1] - a.pool.positions[3 * y + 1],
                          a.pool.positions[3 * x + 2] - a.pool.positions[3 * y + 2]);
      };
      sorted += dist(nodes[i - 1], nodes[i]);
    }
    // a Fibonacci sphere in index order jumps around the sphere; sorted order must be shorter
    double fib = 0;
    for (uint32_t i = 1; i < h.leaf_count; ++i)
      fib += std::hypot(h.surfels.positions[3 * i] - h.surfels.positions[3 * i - 3],
                        h.surfels.positions[3 * i + 1] - h.surfels.positions[3 * i - 2],
                        h.surfels.positions[3 * i + 2] - h.surfels.positions[3 * i - 1]);
    REQUIRE(sorted < 0.8 * fib);
  }
  SECTION("building twice gives identical assets") {
    fas::BakedAsset b;
    fas::buildBakedAsset(b, h, fas::defaultLevelRatios(4));
    REQUIRE(b.parent == a.parent);
    REQUIRE(b.bounds == a.bounds);
    REQUIRE(b.pool.positions == a.pool.positions);
    for (size_t l = 0; l < a.levels.size(); ++l) REQUIRE(b.levels[l].nodes == a.levels[l].nodes);
  }
}

TEST_CASE("buildBakedAsset gives the same asset for any thread count") {
  // Enough nodes for the copy into pool order to run in several chunks (65,536 nodes each).
  const fas::SurfelHierarchy h = fas::test::makeRoundsForest(fas::test::makeSphere(90000, 1.f));
  REQUIRE(h.nodeCount() > 2 * 65536);
  fas::BakedAsset one;
  fas::buildBakedAsset(one, h, fas::defaultLevelRatios(5), 1);
  {
    std::vector<float> le;
    std::vector<uint32_t> ls;
    std::vector<uint8_t> scratch(fas::rt::validateScratchBound(h.nodeCount()));
    REQUIRE(fas::rt::validateHierarchy(viewOf(one, le, ls), scratch.data(), scratch.size()) == fas::rt::Status::Ok);
  }
  for (uint32_t threads : {2u, 3u}) {
    fas::BakedAsset b;
    fas::buildBakedAsset(b, h, fas::defaultLevelRatios(5), threads);
    INFO("threads " << threads);
    fas::test::requireSameAsset(b, one);
  }
}

TEST_CASE("bake") {
  // A 20 x 20 grid of quads with a color ramp: 800 triangles, 3200 surfels.
  fas::InputModel model;
  const int n = 21;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      model.positions.insert(model.positions.end(), {float(x), float(y), 0.1f * float((x * y) % 3)});
      model.colors.insert(model.colors.end(), {float(x) / (n - 1), float(y) / (n - 1), 0.5f});
    }
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const uint32_t a = uint32_t(y * n + x), b = a + 1, c = a + uint32_t(n), d = c + 1;
      model.triangles.insert(model.triangles.end(), {a, b, d, a, d, c});
    }
  const fas::BakeConfig config = fas::defaultBakeConfig();
  SECTION("a model handed over gives the same asset, and is released after surfelize") {
    fas::BakedAsset kept, handed;
    fas::BakeStats kept_stats, handed_stats;
    fas::bake(kept, kept_stats, model, config);
    fas::InputModel copy = model;
    fas::bake(handed, handed_stats, std::move(copy), config);
    REQUIRE(copy.positions.empty());
    REQUIRE(copy.triangles.empty());
    REQUIRE(kept.leaf_count == 3200);
    REQUIRE(handed.leaf_count == kept.leaf_count);
    REQUIRE(handed.pool.positions == kept.pool.positions);
    REQUIRE(handed.pool.colors == kept.pool.colors);
    REQUIRE(handed.parent == kept.parent);
    REQUIRE(handed.error == kept.error);
    REQUIRE(handed.bounds == kept.bounds);
    REQUIRE(handed.levels.size() == kept.levels.size());
    for (size_t l = 0; l < kept.levels.size(); ++l) REQUIRE(handed.levels[l].nodes == kept.levels[l].nodes);
    REQUIRE(handed_stats.hierarchy_nodes == kept_stats.hierarchy_nodes);
  }
}
