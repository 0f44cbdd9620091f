#pragma once
// Comparison of two baked assets, array by array (tests that bake the same input two ways).

#include <catch2/catch.hpp>

#include "fas/data/asset.h"

namespace fas {
namespace test {

inline void requireSameAsset(const BakedAsset& a, const BakedAsset& b) {
  REQUIRE(a.leaf_count == b.leaf_count);
  REQUIRE(a.root_count == b.root_count);
  REQUIRE(a.pool.positions == b.pool.positions);
  REQUIRE(a.pool.normals == b.pool.normals);
  REQUIRE(a.pool.radii == b.pool.radii);
  REQUIRE(a.pool.colors == b.pool.colors);
  REQUIRE(a.parent == b.parent);
  REQUIRE(a.first_child == b.first_child);
  REQUIRE(a.child_count == b.child_count);
  REQUIRE(a.step == b.step);
  REQUIRE(a.error == b.error);
  REQUIRE(a.bounds == b.bounds);
  REQUIRE(a.levels.size() == b.levels.size());
  for (size_t l = 0; l < a.levels.size(); ++l) {
    REQUIRE(a.levels[l].nodes == b.levels[l].nodes);
    REQUIRE(a.levels[l].geometric_error == b.levels[l].geometric_error);
    REQUIRE(a.levels[l].screen_coverage == b.levels[l].screen_coverage);
  }
}

}  // namespace test
}  // namespace fas
