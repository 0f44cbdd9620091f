// Invariants of the collapse forest written by fas::simplify (fas/data/hierarchy.h contract).

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <utility>

#include "common/synthetic.h"
#include "fas/baker/cut.h"
#include "fas/baker/simplify.h"
#include "simplify_checks.h"

using namespace fas;

namespace {

void checkForest(const SurfelHierarchy& h, const SurfelCloud& input) {
  const uint32_t n0 = h.leaf_count, nodes = h.nodeCount();
  REQUIRE(n0 == input.size());
  REQUIRE(h.surfels.size() == nodes);
  REQUIRE(h.error.size() == nodes);
  REQUIRE(h.child_offset.size() == size_t(nodes) + 1);
  REQUIRE(h.children.size() == h.child_offset.back());
  // Leaves are the input, in input order.
  REQUIRE(std::equal(input.positions.begin(), input.positions.end(), h.surfels.positions.begin()));
  REQUIRE(std::equal(input.radii.begin(), input.radii.end(), h.surfels.radii.begin()));
  for (uint32_t n = 0; n < n0; ++n) {
    REQUIRE(h.childCount(n) == 0);
    REQUIRE(h.error[n] == 0.f);
  }
  std::vector<uint32_t> seen_as_child(nodes, 0);
  for (uint32_t s = n0; s < nodes; ++s) {
    REQUIRE(h.childCount(s) >= 2);
    for (uint32_t e = h.child_offset[s]; e < h.child_offset[s + 1]; ++e) {
      const uint32_t c = h.children[e];
      // Children existed before their parent and were live at its step: their parent is s,
      // which is the step that removed them.
      REQUIRE(c < s);
      REQUIRE(h.parent[c] == s);
      ++seen_as_child[c];
      // Error is monotone towards the roots.
      REQUIRE(h.error[s] >= h.error[c]);
    }
  }
  for (uint32_t n = 0; n < nodes; ++n) {
    REQUIRE(seen_as_child[n] == (h.parent[n] == kNoParent ? 0u : 1u));
    if (h.parent[n] != kNoParent) REQUIRE(h.parent[n] > n);
  }
}

// Every leaf lies under exactly one node of the cut.
void checkCutPartitions(const SurfelHierarchy& h, uint32_t collapses) {
  std::vector<uint32_t> cut;
  cutAfterCollapses(cut, h, collapses);
  REQUIRE(cut.size() == liveCountAfter(h, collapses));
  std::vector<uint8_t> hit(h.leaf_count, 0);
  std::vector<uint32_t> stack;
  for (uint32_t n : cut) {
    stack.assign(1, n);
    while (!stack.empty()) {
      const uint32_t x = stack.back();
      stack.pop_back();
      if (x < h.leaf_count) {
        REQUIRE(hit[x] == 0);
        hit[x] = 1;
      }
      for (uint32_t e = h.child_offset[x]; e < h.child_offset[x + 1]; ++e) stack.push_back(h.children[e]);
    }
  }
  for (uint8_t v : hit) REQUIRE(v == 1);
}

SurfelCloud colored(SurfelCloud s) {
  for (size_t i = 0; i < s.size(); ++i) {
    const float x = s.positions[3 * i], y = s.positions[3 * i + 1];
    const bool band = std::fmod(std::fabs(x * 3.f + y), 2.f) < 1.f;
    s.colors[3 * i + 0] = band ? 0.8f : 0.05f;
    s.colors[3 * i + 1] = 0.2f;
    s.colors[3 * i + 2] = band ? 0.1f : 0.7f;
  }
  return s;
}

struct Baked {
  std::string name;
  SurfelCloud cloud;
  SurfelHierarchy h;
  SimplifyStats st;
};

// Every fixture baked with Robust and Literal, FAS and RAND order; computed once per process.
const std::vector<Baked>& bakedCases() {
  static const std::vector<Baked> baked = [] {
    std::vector<std::pair<std::string, SurfelCloud>> clouds;
    clouds.push_back({"plane", test::makePlaneGrid(40, 40, 1.f, 0.75f)});
    clouds.push_back({"colored sphere", colored(test::makeSphere(2000, 1.f))});
    clouds.push_back({"cube", test::makeCube(16, 1.f)});
    clouds.push_back({"torus", colored(test::makeTorus(60, 24, 1.f, 0.3f))});
    {  // Two clusters far apart plus an isolated surfel: the forest has several roots.
      SurfelCloud s = test::makePlaneGrid(10, 10, 1.f, 0.75f);
      SurfelCloud t = test::makePlaneGrid(10, 10, 1.f, 0.75f);
      for (size_t i = 0; i < t.size(); ++i) t.positions[3 * i] += 100.f;
      s.positions.insert(s.positions.end(), t.positions.begin(), t.positions.end());
      s.normals.insert(s.normals.end(), t.normals.begin(), t.normals.end());
      s.radii.insert(s.radii.end(), t.radii.begin(), t.radii.end());
      s.colors.insert(s.colors.end(), t.colors.begin(), t.colors.end());
      test::pushSurfel(s, -50.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.5f);
      clouds.push_back({"two clusters and an isolated surfel", s});
    }
    std::vector<Baked> out;
    for (const CollapseOrder order : {CollapseOrder::Cost, CollapseOrder::Random})
      for (const auto& c : clouds)
        for (const bool literal : {false, true}) {
          SimplifyConfig cfg = literal ? literalSimplifyConfig() : defaultSimplifyConfig();
          cfg.order = order;
          cfg.threads = 1;
          Baked b;
          b.name = c.first + (literal ? " literal" : " robust") + (order == CollapseOrder::Random ? " RAND" : " FAS");
          b.cloud = c.second;
          simplify(b.h, b.cloud, cfg, nullptr, &b.st);
          out.push_back(std::move(b));
        }
    return out;
  }();
  return baked;
}

}  // namespace

TEST_CASE("simplify: hierarchy invariants", "[simplify][hierarchy]") {
  SECTION("each input surfel is a leaf of exactly one tree, children are live at their parent's step") {
    for (const Baked& b : bakedCases()) {
      INFO(b.name);
      checkForest(b.h, b.cloud);
    }
  }
  SECTION("every cut partitions the leaves") {
    for (const Baked& b : bakedCases()) {
      INFO(b.name);
      const SurfelHierarchy& h = b.h;
      for (uint32_t k = 0; k <= h.collapseCount(); k += std::max<uint32_t>(1, h.collapseCount() / 23))
        checkCutPartitions(h, k);
      checkCutPartitions(h, h.collapseCount());
    }
  }
  SECTION("levels reach their targets, or the roots explain the shortfall") {
    for (const Baked& b : bakedCases()) {
      const SurfelHierarchy& h = b.h;
      const size_t roots = liveCountAfter(h, h.collapseCount());
      REQUIRE(roots == b.st.roots);
      for (const double ratio : {0.5, 0.2, 0.1, 0.05, 0.01}) {
        const size_t target = size_t(std::lround(ratio * h.leaf_count));
        const uint32_t k = collapsesForCount(h, target);
        const size_t live = liveCountAfter(h, k);
        INFO(b.name << ": ratio " << ratio << " target " << target << " live " << live << " roots " << roots);
        if (roots >= target) {
          REQUIRE(live == roots);  // cannot go lower: isolated surfels and final roots stay
        } else {
          // The closest cut is off by at most half of the step that crosses the target, and in
          // any case within 1% of the input count.
          const size_t jump_next = k < h.collapseCount() ? h.childCount(h.leaf_count + k) - 1 : 0;
          const size_t jump_prev = k > 0 ? h.childCount(h.leaf_count + k - 1) - 1 : 0;
          const size_t jump = std::max(jump_next, jump_prev);
          const size_t slack = std::max<size_t>(target / 100, (jump + 1) / 2 + 1);
          REQUIRE(live <= target + slack);
          REQUIRE(live + slack >= target);
          REQUIRE(std::abs(double(live) - double(target)) <= 0.01 * h.leaf_count);
        }
      }
    }
  }
  SECTION("final roots do not overlap one another") {
    for (const Baked& b : bakedCases()) {
      INFO(b.name);
      const SurfelHierarchy& h = b.h;
      std::vector<uint32_t> cut;
      cutAfterCollapses(cut, h, h.collapseCount());
      for (size_t x = 0; x < cut.size(); ++x)
        for (size_t y = x + 1; y < cut.size(); ++y) {
          double d2 = 0;
          for (int a = 0; a < 3; ++a) {
            const double d = double(h.surfels.positions[3 * cut[x] + a]) - h.surfels.positions[3 * cut[y] + a];
            d2 += d * d;
          }
          const double sum = double(h.surfels.radii[cut[x]]) + h.surfels.radii[cut[y]];
          REQUIRE(d2 >= sum * sum);
        }
    }
  }
  SECTION("the error bound holds for every leaf disk under a node") {
    for (const Baked& b : bakedCases()) {
      INFO(b.name);
      const SurfelHierarchy& h = b.h;
      std::vector<uint32_t> stack;
      for (uint32_t n = h.leaf_count; n < h.nodeCount(); n += 3) {
        const std::vector<test::Disk> one = test::disksOfCut(h, {n});
        stack.assign(1, n);
        while (!stack.empty()) {
          const uint32_t x = stack.back();
          stack.pop_back();
          for (uint32_t e = h.child_offset[x]; e < h.child_offset[x + 1]; ++e) stack.push_back(h.children[e]);
          if (x >= h.leaf_count) continue;
          // Center and 8 rim points of the leaf disk.
          const float* p = h.surfels.positions.data() + 3 * x;
          const float* m = h.surfels.normals.data() + 3 * x;
          const float r = h.surfels.radii[x];
          float u[3] = {m[1], -m[0], 0.f};
          if (std::fabs(m[2]) > 0.9f) u[0] = 0.f, u[1] = m[2], u[2] = -m[1];
          const float ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
          for (float& t : u) t /= ul;
          const float v[3] = {m[1] * u[2] - m[2] * u[1], m[2] * u[0] - m[0] * u[2], m[0] * u[1] - m[1] * u[0]};
          // The test's own rim points carry float rounding of the coordinates' magnitude.
          const float tol = 4e-7f * (1.f + std::fabs(p[0]) + std::fabs(p[1]) + std::fabs(p[2]) + r);
          REQUIRE(test::pointDiskDistance(p, one[0]) <= h.error[n] + tol);
          for (int k = 0; k < 8; ++k) {
            const float ang = 0.785398f * k;
            float q[3];
            for (int a = 0; a < 3; ++a) q[a] = p[a] + r * (std::cos(ang) * u[a] + std::sin(ang) * v[a]);
            REQUIRE(test::pointDiskDistance(q, one[0]) <= h.error[n] + tol);
          }
        }
      }
    }
  }
}

TEST_CASE("simplify: degenerate inputs", "[simplify][hierarchy]") {
  SECTION("an empty cloud gives an empty forest") {
    SurfelHierarchy h;
    simplify(h, SurfelCloud{}, defaultSimplifyConfig());
    REQUIRE(h.nodeCount() == 0);
    REQUIRE(h.child_offset == std::vector<uint32_t>{0});
  }
  SECTION("a single surfel stays a root") {
    SurfelCloud s;
    test::pushSurfel(s, 0, 0, 0, 0, 0, 1, 1);
    SurfelHierarchy h;
    simplify(h, s, defaultSimplifyConfig());
    REQUIRE(h.nodeCount() == 1);
    REQUIRE(h.parent[0] == kNoParent);
  }
  SECTION("isolated surfels are never collapsed and stay roots") {
    SurfelCloud s;
    for (int i = 0; i < 10; ++i) test::pushSurfel(s, 10.f * i, 0, 0, 0, 0, 1, 1);
    SurfelHierarchy h;
    SimplifyStats st;
    simplify(h, s, defaultSimplifyConfig(), nullptr, &st);
    REQUIRE(h.nodeCount() == 10);
    REQUIRE(st.roots == 10);
    REQUIRE(st.stale_pops == 0);
  }
}

TEST_CASE("simplify: taking the input over, and forests larger than the first reservation", "[simplify][hierarchy]") {
  SECTION("a moved-in input gives the same forest as a copied one") {
    const SurfelCloud s = test::makeTorus(60, 30, 1.f, 0.3f);
    SurfelHierarchy copied, moved;
    simplify(copied, s, defaultSimplifyConfig());
    SurfelCloud taken = s;
    simplify(moved, std::move(taken), defaultSimplifyConfig());
    REQUIRE(taken.size() == 0);
    checkForest(moved, s);
    REQUIRE(moved.surfels.positions == copied.surfels.positions);
    REQUIRE(moved.surfels.normals == copied.surfels.normals);
    REQUIRE(moved.surfels.radii == copied.surfels.radii);
    REQUIRE(moved.surfels.colors == copied.surfels.colors);
    REQUIRE(moved.parent == copied.parent);
    REQUIRE(moved.error == copied.error);
    REQUIRE(moved.children == copied.children);
    REQUIRE(moved.child_offset == copied.child_offset);
  }
  SECTION("isolated pairs make a forest of 1.5 N nodes: the per-node arrays grow in steps") {
    // The simplifier reserves 7/6 N nodes first; 1000 pairs need 1.5 N and three growth steps.
    SurfelCloud s;
    for (int i = 0; i < 1000; ++i) {
      const float x = 10.f * float(i % 40), y = 10.f * float(i / 40);
      test::pushSurfel(s, x, y, 0.f, 0.f, 0.f, 1.f, 1.f);
      test::pushSurfel(s, x + 1.f, y, 0.f, 0.f, 0.f, 1.f, 1.f);
    }
    for (const bool take : {false, true}) {
      SurfelHierarchy h;
      SimplifyStats st;
      SurfelCloud input = s;
      if (take)
        simplify(h, std::move(input), defaultSimplifyConfig(), nullptr, &st);
      else
        simplify(h, input, defaultSimplifyConfig(), nullptr, &st);
      REQUIRE(h.nodeCount() == 3000);
      REQUIRE(st.roots == 1000);
      checkForest(h, s);
      for (uint32_t n = h.leaf_count; n < h.nodeCount(); ++n) REQUIRE(h.childCount(n) == 2);
    }
  }
}
