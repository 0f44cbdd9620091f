#include <catch2/catch.hpp>

#include "fas/baker/cut.h"

namespace {
// Leaves 0..4. Step 1 (node 5) collapses {0, 1}; step 2 (node 6) collapses {5, 2, 3}.
// Leaf 4 stays isolated.
fas::SurfelHierarchy makeForest() {
  fas::SurfelHierarchy h;
  h.leaf_count = 5;
  h.parent = {5, 5, 6, 6, fas::kNoParent, 6, fas::kNoParent};
  h.child_offset = {0, 0, 0, 0, 0, 0, 2, 5};
  h.children = {0, 1, 5, 2, 3};
  h.error = {0, 0, 0, 0, 0, 1, 2};
  h.surfels.resize(7);
  return h;
}
}  // namespace

TEST_CASE("cutAfterCollapses") {
  const fas::SurfelHierarchy h = makeForest();
  std::vector<uint32_t> cut;
  SECTION("zero collapses gives the leaves") {
    REQUIRE(fas::cutAfterCollapses(cut, h, 0) == 5);
    REQUIRE(cut == std::vector<uint32_t>{0, 1, 2, 3, 4});
  }
  SECTION("one collapse replaces its children by the representative") {
    REQUIRE(fas::cutAfterCollapses(cut, h, 1) == 4);
    REQUIRE(cut == std::vector<uint32_t>{2, 3, 4, 5});
  }
  SECTION("all collapses give the roots, isolated surfels included") {
    REQUIRE(fas::cutAfterCollapses(cut, h, 2) == 2);
    REQUIRE(cut == std::vector<uint32_t>{4, 6});
  }
  SECTION("liveCountAfter agrees with the cut size") {
    for (uint32_t k = 0; k <= h.collapseCount(); ++k)
      REQUIRE(fas::liveCountAfter(h, k) == fas::cutAfterCollapses(cut, h, k));
  }
}

TEST_CASE("collapsesForCount picks the closest cut, the finer one on ties") {
  const fas::SurfelHierarchy h = makeForest();
  REQUIRE(fas::collapsesForCount(h, 5) == 0);
  REQUIRE(fas::collapsesForCount(h, 4) == 1);
  REQUIRE(fas::collapsesForCount(h, 3) == 1);  // 4 and 2 are equally close: keep the finer
  REQUIRE(fas::collapsesForCount(h, 1) == 2);  // cannot go below the two roots
}
