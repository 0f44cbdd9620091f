// Tests of fas::compareSurfelSets and fas::nearestDisks on hand-made sets with known answers.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include "common/synthetic.h"
#include "fas/baker/metrics.h"
#include "fas/data/color.h"

namespace {

// Brute-force point-to-disk distance, written independently of the library's.
double diskDistance(const float* p, const fas::SurfelCloud& s, size_t j) {
  double v[3], h = 0.0, len2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    v[k] = double(p[k]) - s.positions[3 * j + k];
    h += v[k] * s.normals[3 * j + k];
    len2 += v[k] * v[k];
  }
  const double rho = std::sqrt(std::max(0.0, len2 - h * h));
  const double e = std::max(0.0, rho - s.radii[j]);
  return std::sqrt(h * h + e * e);
}

}  // namespace

TEST_CASE("compareSurfelSets", "[metrics]") {
  SECTION("identical sets have zero error and full coverage") {
    const fas::SurfelCloud s = fas::test::makeSphere(3000, 1.f);
    fas::SurfelSetError e;
    fas::compareSurfelSets(e, s, s);
    CHECK(e.count == s.size());
    CHECK(e.geo_rms == 0.0);
    CHECK(e.geo_max == 0.0);
    CHECK(e.rev_rms == 0.0);
    CHECK(e.rev_max == 0.0);
    CHECK(e.normal_mean_deg == 0.0);
    CHECK(e.color_rmse == 0.0);
    CHECK(std::isinf(e.color_psnr));
    CHECK(e.coverage == 1.0);
    CHECK(e.diagonal == Approx(2.0 * std::sqrt(3.0)).epsilon(0.01));
  }

  SECTION("a set shifted by d along the normal has error d / diagonal both ways") {
    const fas::SurfelCloud s = fas::test::makePlaneGrid(40, 30, 1.f, 0.75f);
    fas::SurfelCloud shifted = s;
    const float d = 0.05f;
    for (size_t i = 0; i < shifted.size(); ++i) shifted.positions[3 * i + 2] += d;
    fas::SurfelSetError e;
    fas::compareSurfelSets(e, s, shifted);
    const double diagonal = std::sqrt(39.0 * 39.0 + 29.0 * 29.0);
    CHECK(e.diagonal == Approx(diagonal));
    CHECK(e.geo_rms == Approx(d / diagonal).epsilon(1e-4));
    CHECK(e.geo_max == Approx(d / diagonal).epsilon(1e-4));
    CHECK(e.rev_rms == Approx(d / diagonal).epsilon(1e-4));
    CHECK(e.rev_max == Approx(d / diagonal).epsilon(1e-4));
    // 0.05 is within the slab (0.25 * 0.75) of the shifted disks; 0.5 is not.
    CHECK(e.coverage == 1.0);
    for (size_t i = 0; i < shifted.size(); ++i) shifted.positions[3 * i + 2] += 0.45f;
    fas::compareSurfelSets(e, s, shifted);
    CHECK(e.geo_rms == Approx(0.5 / diagonal).epsilon(1e-4));
    CHECK(e.coverage == 0.0);
  }

  SECTION("a sphere scaled outward by d has error d / diagonal") {
    const fas::SurfelCloud s = fas::test::makeSphere(2000, 1.f);
    fas::SurfelCloud grown = s;
    for (float& p : grown.positions) p *= 1.02f;
    fas::SurfelSetError e;
    fas::compareSurfelSets(e, s, grown);
    CHECK(e.geo_max == Approx(0.02 / e.diagonal).epsilon(1e-3));
    CHECK(e.geo_rms == Approx(0.02 / e.diagonal).epsilon(1e-3));
  }

  SECTION("a set with a hole has coverage below 1 by the hole's area fraction") {
    // Disks of radius 0.4 on a unit grid do not overlap, so each original disk is covered by
    // itself or not at all: removing 10 x 10 of 40 x 40 equal disks leaves 15/16 covered.
    const fas::SurfelCloud s = fas::test::makePlaneGrid(40, 40, 1.f, 0.4f);
    fas::SurfelCloud holed;
    for (int j = 0; j < 40; ++j)
      for (int i = 0; i < 40; ++i)
        if (!(i >= 10 && i < 20 && j >= 15 && j < 25))
          fas::test::pushSurfel(holed, float(i), float(j), 0.f, 0.f, 0.f, 1.f, 0.4f);
    fas::MetricsOptions options;
    options.coverage_samples_per_surfel = 8;
    fas::SurfelSetError e;
    fas::compareSurfelSets(e, s, holed, options);
    CHECK(e.coverage == Approx(1.0 - 100.0 / 1600.0).margin(0.002));
    CHECK(e.count == 1500);
    // The worst original center is in the middle of the hole: 5 grid steps to the nearest
    // kept center, minus the kept disk's radius.
    CHECK(e.geo_max * e.diagonal == Approx(4.6).epsilon(1e-4));
    CHECK(e.rev_max == 0.0);
  }

  SECTION("coverage of a partly covering level follows the covered area") {
    // One original disk of radius 1, the level a disk of radius 0.5 at its center: a quarter.
    fas::SurfelCloud a, b;
    fas::test::pushSurfel(a, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 1.f);
    fas::test::pushSurfel(b, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.5f);
    fas::MetricsOptions options;
    options.coverage_samples_per_surfel = 20000;
    fas::SurfelSetError e;
    fas::compareSurfelSets(e, a, b, options);
    CHECK(e.coverage == Approx(0.25).margin(0.01));
  }

  SECTION("a disk facing the other way does not cover") {
    fas::SurfelCloud a, b;
    fas::test::pushSurfel(a, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 1.f);
    fas::test::pushSurfel(b, 0.f, 0.f, 0.f, 0.f, 0.f, -1.f, 1.f);
    fas::SurfelSetError e;
    fas::compareSurfelSets(e, a, b);
    CHECK(e.coverage == 0.0);
    CHECK(e.normal_mean_deg == Approx(180.0));
  }

  SECTION("color error is measured on sRGB-encoded values") {
    fas::SurfelCloud s = fas::test::makePlaneGrid(20, 20, 1.f, 0.4f);
    fas::SurfelCloud t = s;
    for (size_t i = 0; i < s.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const float base = 0.2f + 0.03f * float(k) + 0.001f * float(i % 100);
        s.colors[3 * i + k] = fas::srgbToLinear(base);
        t.colors[3 * i + k] = fas::srgbToLinear(base + 0.1f);
      }
    fas::SurfelSetError e;
    fas::compareSurfelSets(e, s, t);
    CHECK(e.color_rmse == Approx(0.1).epsilon(1e-3));
    CHECK(e.color_psnr == Approx(20.0).margin(0.01));
    s.has_color = false;
    fas::compareSurfelSets(e, s, t);
    CHECK(std::isnan(e.color_rmse));
  }

  SECTION("normal error is the mean angle to the nearest disk's normal") {
    const fas::SurfelCloud s = fas::test::makePlaneGrid(20, 20, 1.f, 0.4f);
    fas::SurfelCloud t = s;
    const double a = 10.0 * 3.14159265358979 / 180.0;
    for (size_t i = 0; i < t.size(); ++i) {
      t.normals[3 * i + 0] = float(std::sin(a));
      t.normals[3 * i + 2] = float(std::cos(a));
    }
    fas::SurfelSetError e;
    fas::compareSurfelSets(e, s, t);
    CHECK(e.normal_mean_deg == Approx(10.0).epsilon(1e-3));
    CHECK(e.geo_max == 0.0);
  }

  SECTION("results do not depend on the thread count") {
    const fas::SurfelCloud s = fas::test::makeSphere(30000, 1.f);
    const fas::SurfelCloud t = fas::test::makeSphere(3000, 1.002f);
    fas::MetricsOptions one, many;
    one.threads = 1;
    many.threads = 3;
    fas::SurfelSetError a, b;
    fas::compareSurfelSets(a, s, t, one);
    fas::compareSurfelSets(b, s, t, many);
    CHECK(std::memcmp(&a, &b, sizeof(a)) == 0);
    CHECK(a.geo_rms > 0.0);
    CHECK(a.coverage > 0.5);
    CHECK(a.coverage < 1.0);
  }
}

TEST_CASE("nearestDisks", "[metrics]") {
  SECTION("finds the exact nearest disk among mixed radii") {
    fas::test::Rng rng(7);
    fas::SurfelCloud disks;
    for (int i = 0; i < 3000; ++i) {
      float n[3] = {rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f)};
      const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) + 1e-6f;
      // Mostly small disks plus a few very large ones: the search must not miss the large.
      const float r = (i % 97 == 0) ? rng.uniform(2.f, 5.f) : rng.uniform(0.001f, 0.1f);
      fas::test::pushSurfel(disks, rng.uniform(-10.f, 10.f), rng.uniform(-10.f, 10.f), rng.uniform(-10.f, 10.f),
                            n[0] / len, n[1] / len, n[2] / len, r);
    }
    std::vector<float> queries;
    for (int i = 0; i < 2000; ++i)
      for (int k = 0; k < 3; ++k) queries.push_back(rng.uniform(-12.f, 12.f));
    std::vector<uint32_t> index(2000);
    std::vector<float> dist(2000);
    fas::nearestDisks(index.data(), dist.data(), queries.data(), 2000, disks, 2);
    int mismatches = 0;
    for (size_t q = 0; q < 2000; ++q) {
      double best = 1e300;
      size_t best_j = 0;
      for (size_t j = 0; j < disks.size(); ++j) {
        const double d = diskDistance(&queries[3 * q], disks, j);
        if (d < best) {
          best = d;
          best_j = j;
        }
      }
      // Same distance (to float rounding); the index may only differ on a numerical tie.
      if (std::fabs(double(dist[q]) - best) > 1e-4 * (1.0 + best)) ++mismatches;
      if (index[q] != best_j && std::fabs(diskDistance(&queries[3 * q], disks, index[q]) - best) > 1e-4 * (1.0 + best))
        ++mismatches;
    }
    CHECK(mismatches == 0);
  }
}
