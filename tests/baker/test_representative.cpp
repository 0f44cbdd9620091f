#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "common/synthetic.h"
#include "fas/baker/representative.h"

using namespace fas;
using Catch::Detail::Approx;

namespace {

SurfelArrays arraysOf(const SurfelCloud& s) {
  return {s.positions.data(), s.normals.data(), s.radii.data(), s.colors.data()};
}

std::vector<uint32_t> allOf(const SurfelCloud& s) {
  std::vector<uint32_t> m(s.size());
  for (uint32_t i = 0; i < m.size(); ++i) m[i] = i;
  return m;
}

}  // namespace

TEST_CASE("fitPlane", "[representative]") {
  SECTION("recovers a tilted plane and orients it with the member normals") {
    // Points on the plane x + z = 1 (normal (1, 0, 1) / sqrt 2), members facing -normal.
    SurfelCloud s;
    const float h = 0.70710678f;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 4; ++j) {
        const float x = 0.1f * i, y = 0.13f * j;
        test::pushSurfel(s, x, y, 1.f - x, -h, 0.f, -h, 0.05f + 0.01f * i);
      }
    float c[3], n[3];
    const auto m = allOf(s);
    REQUIRE(fitPlane(c, n, arraysOf(s), m.data(), m.size()));
    REQUIRE(n[0] == Approx(-h).epsilon(1e-5));
    REQUIRE(n[1] == Approx(0.0).margin(1e-5));
    REQUIRE(n[2] == Approx(-h).epsilon(1e-5));
    REQUIRE(c[0] + c[2] == Approx(1.0).epsilon(1e-5));
  }
  SECTION("orients the normal along the area-weighted mean normal, not a majority") {
    // Three small disks face -z, one big disk faces +z: the mean (by area) faces +z.
    SurfelCloud s;
    test::pushSurfel(s, 0, 0, 0, 0, 0, -1, 0.1f);
    test::pushSurfel(s, 1, 0, 0, 0, 0, -1, 0.1f);
    test::pushSurfel(s, 0, 1, 0, 0, 0, -1, 0.1f);
    test::pushSurfel(s, 1, 1, 0, 0, 0, 1, 1.f);
    float c[3], n[3];
    const auto m = allOf(s);
    fitPlane(c, n, arraysOf(s), m.data(), m.size());
    REQUIRE(n[2] == Approx(1.0));
  }
  SECTION("falls back on two members: the plane holds both centers, normal closest to the mean") {
    SurfelCloud s;
    test::pushSurfel(s, 0, 0, 0, 0, 0, 1, 1.f);
    test::pushSurfel(s, 2, 0, 0, 0.8660254f, 0, 0.5f, 1.f);
    float c[3], n[3];
    const auto m = allOf(s);
    REQUIRE_FALSE(fitPlane(c, n, arraysOf(s), m.data(), m.size()));
    REQUIRE(n[0] == Approx(0.0).margin(1e-6));
    REQUIRE(n[2] == Approx(1.0));
  }
  SECTION("falls back on collinear centers") {
    SurfelCloud s;
    for (int i = 0; i < 4; ++i) test::pushSurfel(s, float(i), float(i), 0, 0, 0.6f, 0.8f, 0.5f);
    float c[3], n[3];
    const auto m = allOf(s);
    REQUIRE_FALSE(fitPlane(c, n, arraysOf(s), m.data(), m.size()));
    // Orthogonal to the line (1,1,0)/sqrt2 and closest to (0, .6, .8).
    REQUIRE(n[0] + n[1] == Approx(0.0).margin(1e-6));
    REQUIRE(n[2] > 0.8f);
    REQUIRE(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) == Approx(1.0));
  }
  SECTION("falls back on coincident centers to the mean normal") {
    SurfelCloud s;
    test::pushSurfel(s, 0, 0, 0, 0, 0, 1, 1.f);
    test::pushSurfel(s, 0, 0, 0, 1, 0, 0, 1.f);
    test::pushSurfel(s, 0, 0, 0, 0, 0, 1, 1.f);
    float c[3], n[3];
    const auto m = allOf(s);
    REQUIRE_FALSE(fitPlane(c, n, arraysOf(s), m.data(), m.size()));
    REQUIRE(n[0] == Approx(1.0 / std::sqrt(5.0)));
    REQUIRE(n[2] == Approx(2.0 / std::sqrt(5.0)));
  }
}

TEST_CASE("fitPlane of the disks", "[representative]") {
  SECTION("adds each disk's extent to its center's moments, so noisy centers tilt the plane less") {
    // Four unit disks facing +z whose centers lie on the plane z = 0.2 x (heights +-0.2 at
    // x = +-1, as depth noise would put them). The centers' plane is that tilted plane; the
    // disks add r^2 / 4 per disk along x and y. By hand (area weights 1, centroid 0):
    // xx = 4 + 1, yy = 4 + 1, zz = 0.16, xz = 0.8, so n_x / n_z = -0.8 / (5 - l) with
    // l = (5.16 - sqrt(4.84^2 + 4 * 0.64)) / 2, the smallest eigenvalue of the xz block.
    SurfelCloud s;
    for (const float y : {-1.f, 1.f})
      for (const float x : {-1.f, 1.f}) test::pushSurfel(s, x, y, 0.2f * x, 0, 0, 1, 1.f);
    float c[3], n_centers[3], n_disks[3];
    const auto m = allOf(s);
    REQUIRE(fitPlane(c, n_centers, arraysOf(s), m.data(), m.size()));
    REQUIRE(n_centers[0] / n_centers[2] == Approx(-0.2).epsilon(1e-5));
    REQUIRE(fitPlane(c, n_disks, arraysOf(s), m.data(), m.size(), true));
    const double l = (5.16 - std::sqrt(4.84 * 4.84 + 4 * 0.64)) / 2;
    REQUIRE(n_disks[0] / n_disks[2] == Approx(-0.8 / (5 - l)).epsilon(1e-5));  // -0.161: 9.2 degrees, not 11.3
    REQUIRE(n_disks[1] == Approx(0.0).margin(1e-6));
    REQUIRE(n_disks[2] > 0.f);
    REQUIRE(std::sqrt(n_disks[0] * n_disks[0] + n_disks[1] * n_disks[1] + n_disks[2] * n_disks[2]) == Approx(1.0));
    REQUIRE(c[0] == Approx(0.0).margin(1e-6));
    REQUIRE(c[2] == Approx(0.0).margin(1e-6));
  }
  SECTION("two members are no degenerate fit: the disks tell the planes through their centers apart") {
    SurfelCloud s;
    test::pushSurfel(s, 0, 0, 0, 0, 0, 1, 1.f);
    test::pushSurfel(s, 2, 0, 0, 0, 0, 1, 1.f);
    float c[3], n[3];
    const auto m = allOf(s);
    REQUIRE(fitPlane(c, n, arraysOf(s), m.data(), m.size(), true));
    REQUIRE(n[2] == Approx(1.0));
    // A second disk tilted 60 degrees about y (the fallback's example above): the plane tilts
    // a little towards it. By hand: xx = 2 + 0.25 + 0.0625, zz = 0.1875, xz = -0.25 * 0.866 * 0.5,
    // so n_x / n_z = 0.10825 / (2.3125 - l) with l the xz block's smallest eigenvalue.
    SurfelCloud t;
    test::pushSurfel(t, 0, 0, 0, 0, 0, 1, 1.f);
    test::pushSurfel(t, 2, 0, 0, 0.8660254f, 0, 0.5f, 1.f);
    REQUIRE(fitPlane(c, n, arraysOf(t), m.data(), m.size(), true));
    const double xx = 2.3125, zz = 0.1875, xz = -0.25 * 0.8660254 * 0.5;
    const double l = (xx + zz - std::sqrt((xx - zz) * (xx - zz) + 4 * xz * xz)) / 2;
    REQUIRE(n[0] / n[2] == Approx(-xz / (xx - l)).epsilon(1e-4));
    REQUIRE(n[1] == Approx(0.0).margin(1e-6));
  }
  SECTION("falls back only for collinear disks tiny against their distance") {
    SurfelCloud s;
    test::pushSurfel(s, 0, 0, 0, 0, 0, 1, 1e-6f);
    test::pushSurfel(s, 1, 0, 0, 0, 0, 1, 1e-6f);
    float c[3], n[3];
    const auto m = allOf(s);
    REQUIRE_FALSE(fitPlane(c, n, arraysOf(s), m.data(), m.size(), true));
    REQUIRE(n[2] == Approx(1.0));
  }
}

TEST_CASE("representativePosition", "[representative]") {
  SECTION("weights the projected centers by |r_j^2 n_j . n_P| (Eq. 7)") {
    SurfelCloud s;
    test::pushSurfel(s, 0, 0, 0.3f, 0, 0, 1, 1.f);                 // weight 1
    test::pushSurfel(s, 2, 0, -0.1f, 0.8660254f, 0, 0.5f, 1.f);    // weight 1/2
    const float c[3] = {0, 0, 0}, n[3] = {0, 0, 1};
    float p[3];
    const auto m = allOf(s);
    representativePosition(p, arraysOf(s), m.data(), m.size(), c, n);
    REQUIRE(p[0] == Approx(2.0 / 3.0));
    REQUIRE(p[2] == Approx(0.0).margin(1e-7));
  }
  SECTION("uses the area-weighted mean when every member stands perpendicular to the plane") {
    SurfelCloud s;
    test::pushSurfel(s, 0, 0, 0, 1, 0, 0, 1.f);
    test::pushSurfel(s, 3, 0, 0, 1, 0, 0, 2.f);
    const float c[3] = {0, 0, 0}, n[3] = {0, 0, 1};
    float p[3];
    const auto m = allOf(s);
    representativePosition(p, arraysOf(s), m.data(), m.size(), c, n);
    REQUIRE(p[0] == Approx(12.0 / 5.0));
  }
}

TEST_CASE("representativeRadius", "[representative]") {
  SurfelCloud s;
  test::pushSurfel(s, 0, 0, 0, 0, 0, 1, 1.f);
  test::pushSurfel(s, 2, 0, 0, 0.8660254f, 0, 0.5f, 1.f);
  const float p[3] = {2.f / 3.f, 0, 0}, n[3] = {0, 0, 1};
  const auto m = allOf(s);
  SECTION("literal Eq. 8 adds the minor semi-axis |r_j n_j . n_P|") {
    REQUIRE(representativeRadius(arraysOf(s), m.data(), m.size(), p, n, true) == Approx(4.0 / 3.0 + 0.5));
  }
  SECTION("the default covers every member's projection (adds r_j, paper-notes 4)") {
    REQUIRE(representativeRadius(arraysOf(s), m.data(), m.size(), p, n, false) == Approx(4.0 / 3.0 + 1.0));
  }
}

TEST_CASE("visibilityColor", "[representative]") {
  // Two stacked unit disks: red at z = 0, blue at z = 0.1.
  SurfelCloud s;
  test::pushSurfel(s, 0, 0, 0, 0, 0, 1, 1.f, 1, 0, 0);
  test::pushSurfel(s, 0, 0, 0.1f, 0, 0, 1, 1.f, 0, 0, 1);
  const auto m = allOf(s);
  const float p[3] = {0, 0, 0.05f};
  SECTION("the disk facing the viewer wins (viewer far out along +n, Eq. 9)") {
    const float up[3] = {0, 0, 1}, down[3] = {0, 0, -1};
    float c[3];
    RepresentativeInfo info;
    visibilityColor(c, &info, arraysOf(s), m.data(), m.size(), p, up, 0.99f, 42);
    REQUIRE(c[0] == 0.f);
    REQUIRE(c[2] == 1.f);
    REQUIRE(info.eq9_hits == info.eq9_samples);
    visibilityColor(c, nullptr, arraysOf(s), m.data(), m.size(), p, down, 0.99f, 42);
    REQUIRE(c[0] == 1.f);
    REQUIRE(c[2] == 0.f);
  }
  SECTION("the same seed gives the same color, bit for bit") {
    SurfelCloud t;
    test::pushSurfel(t, 0, 0, 0, 0, 0, 1, 1.f, 1, 0, 0);
    test::pushSurfel(t, 1.2f, 0, 0, 0, 0, 1, 1.f, 0, 1, 0);
    const auto mt = allOf(t);
    const float q[3] = {0.6f, 0, 0}, up[3] = {0, 0, 1};
    float a[3], b[3], c[3];
    visibilityColor(a, nullptr, arraysOf(t), mt.data(), 2, q, up, 1.6f, 7);
    visibilityColor(b, nullptr, arraysOf(t), mt.data(), 2, q, up, 1.6f, 7);
    visibilityColor(c, nullptr, arraysOf(t), mt.data(), 2, q, up, 1.6f, 8);
    REQUIRE(std::memcmp(a, b, sizeof a) == 0);
    REQUIRE(a[0] + a[1] == Approx(1.0));  // a mix of the two colors only
    REQUIRE(std::memcmp(a, c, sizeof a) != 0);
  }
  SECTION("samples that hit no member get b_m = 0") {
    SurfelCloud t;
    test::pushSurfel(t, -1, 0, 0, 0, 0, 1, 0.5f, 1, 0, 0);
    test::pushSurfel(t, 1, 0, 0, 0, 0, 1, 0.5f, 1, 0, 0);
    const auto mt = allOf(t);
    const float q[3] = {0, 0, 0}, up[3] = {0, 0, 1};
    float c[3];
    RepresentativeInfo info;
    visibilityColor(c, &info, arraysOf(t), mt.data(), 2, q, up, 1.5f, 3);
    REQUIRE(info.eq9_hits > 0);
    REQUIRE(info.eq9_hits < info.eq9_samples);
    REQUIRE(c[0] == 1.f);  // misses do not darken the color
    REQUIRE(c[1] == 0.f);
  }
  SECTION("falls back to the area-weighted mean when no sample hits (paper-notes 6)") {
    const float side[3] = {1, 0, 0};  // lines parallel to every member: no hit possible
    float c[3];
    RepresentativeInfo info;
    visibilityColor(c, &info, arraysOf(s), m.data(), m.size(), p, side, 0.99f, 1);
    REQUIRE(info.eq9_hits == 0);
    REQUIRE(c[0] == Approx(0.5));
    REQUIRE(c[2] == Approx(0.5));
  }
  SECTION("draws samples in proportion to the area, within the cap") {
    RepresentativeInfo small, big;
    float c[3];
    const float up[3] = {0, 0, 1};
    visibilityColor(c, &small, arraysOf(s), m.data(), m.size(), p, up, 2.f, 1);
    visibilityColor(c, &big, arraysOf(s), m.data(), m.size(), p, up, 5.f, 1);
    REQUIRE(small.eq9_samples == uint32_t(4.f * kEq9SamplesPerMemberArea));  // 4x the member area
    REQUIRE(small.eq9_samples < big.eq9_samples);
    REQUIRE(big.eq9_samples == kEq9MaxSamples);
  }
}

TEST_CASE("diskToDiskDistanceBound", "[representative]") {
  SECTION("bounds the distance of every rim point of the child to the parent disk") {
    test::Rng rng(5);
    for (int trial = 0; trial < 200; ++trial) {
      float q[3], m[3], p[3], n[3];
      for (int a = 0; a < 3; ++a) q[a] = rng.uniform(-1, 1), p[a] = rng.uniform(-1, 1);
      float ml = 0, nl = 0;
      for (int a = 0; a < 3; ++a) m[a] = rng.uniform(-1, 1), n[a] = rng.uniform(-1, 1);
      for (int a = 0; a < 3; ++a) ml += m[a] * m[a], nl += n[a] * n[a];
      for (int a = 0; a < 3; ++a) m[a] /= std::sqrt(ml), n[a] /= std::sqrt(nl);
      const float rho = rng.uniform(0.01f, 1.f), r = rng.uniform(0.01f, 2.f);
      const float bound = diskToDiskDistanceBound(q, m, rho, p, n, r);
      // Rim of the child disk.
      float u[3] = {m[1], -m[0], 0};
      if (std::fabs(m[2]) > 0.9f) u[0] = 0, u[1] = m[2], u[2] = -m[1];
      const float ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
      for (float& x : u) x /= ul;
      const float v[3] = {m[1] * u[2] - m[2] * u[1], m[2] * u[0] - m[0] * u[2], m[0] * u[1] - m[1] * u[0]};
      for (int k = 0; k < 64; ++k) {
        const double ang = 6.283185307 * k / 64.0;
        double x[3], h = 0, t2 = 0;
        for (int a = 0; a < 3; ++a) x[a] = q[a] + rho * (std::cos(ang) * u[a] + std::sin(ang) * v[a]) - p[a];
        for (int a = 0; a < 3; ++a) h += x[a] * n[a];
        for (int a = 0; a < 3; ++a) t2 += (x[a] - h * n[a]) * (x[a] - h * n[a]);
        const double out = std::max(0.0, std::sqrt(t2) - r);
        REQUIRE(std::sqrt(h * h + out * out) <= bound);
      }
    }
  }
  SECTION("is (almost) zero for a disk inside its parent") {
    const float q[3] = {0.1f, 0, 0}, m[3] = {0, 0, 1}, p[3] = {0, 0, 0};
    REQUIRE(diskToDiskDistanceBound(q, m, 0.2f, p, m, 1.f) < 1e-6f);
  }
}

TEST_CASE("computeRepresentative", "[representative]") {
  SECTION("covers the members of a flat patch and is reproducible") {
    SurfelCloud s = test::makePlaneGrid(3, 3, 1.f, 0.75f);
    const auto m = allOf(s);
    float p[3], n[3], r, c[3], p2[3], n2[3], r2, c2[3];
    RepresentativeInfo info;
    RepresentativeOptions opt;
    computeRepresentative(p, n, &r, c, &info, arraysOf(s), m.data(), m.size(), opt, 17);
    computeRepresentative(p2, n2, &r2, c2, nullptr, arraysOf(s), m.data(), m.size(), opt, 17);
    REQUIRE(p[0] == Approx(1.0));
    REQUIRE(p[1] == Approx(1.0));
    REQUIRE(n[2] == Approx(1.0));
    REQUIRE(r == Approx(std::sqrt(2.0) + 0.75));
    REQUIRE(c[0] == Approx(kNeutralLinearGray));
    REQUIRE_FALSE(info.degenerate_fit);
    REQUIRE(std::memcmp(c, c2, sizeof c) == 0);
    REQUIRE(r == r2);
  }
}
