#include <catch2/catch.hpp>

#include <cmath>

#include "common/synthetic.h"
#include "fas/baker/knn.h"
#include "fas/baker/radii.h"
#include "fas/baker/surfelize.h"

namespace {

using fas::test::Rng;

// Share of a dense grid over [lo, hi]^2 (z = 0) covered by some disk of `cloud`.
double coverage(const fas::SurfelCloud& cloud, float lo, float hi, float step) {
  fas::KdTree tree;
  tree.build(cloud.positions.data(), cloud.size());
  size_t total = 0, covered = 0;
  uint32_t idx[32];
  float d2[32];
  for (float y = lo; y <= hi; y += step)
    for (float x = lo; x <= hi; x += step) {
      const float q[3] = {x, y, 0.f};
      const uint32_t found = tree.nearest(idx, d2, q, 32);
      bool in = false;
      for (uint32_t j = 0; j < found && !in; ++j) in = d2[j] <= cloud.radii[idx[j]] * cloud.radii[idx[j]];
      ++total;
      if (in) ++covered;
    }
  return double(covered) / double(total);
}

}  // namespace

TEST_CASE("estimateRadii") {
  SECTION("radius is the scale times the k-th neighbor distance") {
    const float dist2[4] = {1.f, 4.f, 9.f, 16.f};
    float r = 0.f;
    REQUIRE(fas::estimateRadii(&r, dist2, 1, 4, 3, 1.5f, nullptr) == 0);
    REQUIRE(r == Approx(4.5f));
  }

  SECTION("duplicates use the farthest neighbor, all-duplicates the mean") {
    const float dist2[2 * 3] = {0.f, 0.f, 4.f, 0.f, 0.f, 0.f};
    float r[2] = {0.f, 0.f};
    REQUIRE(fas::estimateRadii(r, dist2, 2, 3, 2, 1.f, nullptr) == 1);
    REQUIRE(r[0] == Approx(2.f));
    REQUIRE(r[1] == Approx(2.f));
  }

  SECTION("masked radii are kept") {
    const float dist2[2] = {1.f, 1.f};
    float r[2] = {5.f, 0.f};
    const uint8_t mask[2] = {0, 1};
    fas::estimateRadii(r, dist2, 2, 1, 1, 2.f, mask);
    REQUIRE(r[0] == 5.f);
    REQUIRE(r[1] == Approx(2.f));
  }
}

TEST_CASE("surfelize point radii") {
  fas::SurfelCloud cloud;
  fas::SurfelizeReport report;

  SECTION("a randomly sampled plane is covered without holes") {
    for (uint64_t seed : {41u, 42u, 43u}) {
      fas::InputModel m;
      Rng rng(seed);
      const size_t n = 5000;
      for (size_t i = 0; i < n; ++i) m.positions.insert(m.positions.end(), {rng.uniform(), rng.uniform(), 0.f});
      fas::surfelize(cloud, report, m, fas::SurfelizeOptions());
      REQUIRE(report.radii_estimated);
      const float spacing = 1.f / std::sqrt(float(n));  // sqrt(area per point)
      CAPTURE(seed);
      REQUIRE(coverage(cloud, 0.05f, 0.95f, spacing / 6.f) == 1.0);
      // Not absurdly large either.
      REQUIRE(report.radius_mean < 3.f * spacing);
      REQUIRE(report.radius_max < 8.f * spacing);
    }
  }

  SECTION("given radii are kept and invalid ones re-estimated") {
    const fas::SurfelCloud grid = fas::test::makePlaneGrid(10, 10, 0.1f, 0.075f);
    fas::InputModel m;
    m.positions = grid.positions;
    m.normals = grid.normals;
    m.radii = grid.radii;
    m.radii[55] = 0.f;
    m.radii[4] = NAN;
    fas::surfelize(cloud, report, m, fas::SurfelizeOptions());
    REQUIRE(report.radii_reestimated == 2);
    REQUIRE(cloud.radii[0] == 0.075f);
    // Interior grid point: its 8th neighbor is a diagonal one at 0.1 * sqrt(2).
    REQUIRE(cloud.radii[55] == Approx(0.1 * std::sqrt(2.0) * fas::SurfelizeOptions().radius_scale));
    REQUIRE(cloud.radii[4] > 0.f);
  }

  SECTION("a single point gets a positive radius") {
    fas::InputModel m;
    m.positions = {1, 2, 3};
    fas::surfelize(cloud, report, m, fas::SurfelizeOptions());
    REQUIRE(cloud.size() == 1);
    REQUIRE(cloud.radii[0] > 0.f);
    REQUIRE(std::isfinite(cloud.normals[0]));
  }
}
