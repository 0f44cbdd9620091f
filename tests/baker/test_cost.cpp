#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "common/synthetic.h"
#include "fas/baker/cost.h"

using namespace fas;
using Catch::Detail::Approx;

namespace {

// A three-surfel neighborhood with hand-computed terms:
//   radii 1, 2, 3        -> rbar = 2, stddev = sqrt(2/3)
//   normals +z, +z, +x   -> area weights 1, 4, 9 (sum 14), nbar = (9, 0, 5) / 14
//   colors  0, 0, (1,0,0) with normalizer 2
struct Fixture {
  uint32_t members[3] = {0, 1, 2};
  float radii[3] = {1.f, 2.f, 3.f};
  float normals[9] = {0, 0, 1, 0, 0, 1, 1, 0, 0};
  float colors[9] = {0, 0, 0, 0, 0, 0, 1, 0, 0};
  MemberView view() const { return {members, 3, radii, normals, colors}; }
};

constexpr double kPi = 3.14159265358979323846;
// sum_j r_j^2 |n_j - nbar|^2 = (1 + 4) * 162/196 + 9 * 50/196 = 1260/196
const double kF = 0.5 * std::sqrt(1260.0 / 196.0 / 14.0);
// sum_j r_j^2 |c_j - cbar|^2 = (1 + 4) * 81/196 + 9 * 25/196 = 630/196
const double kG = std::sqrt(630.0 / 196.0 / 14.0) / 2.0;

}  // namespace

TEST_CASE("sizeTerm", "[cost]") {
  Fixture fx;
  SECTION("is |B| pi rbar^2 (Eq. 3)") { REQUIRE(sizeTerm(fx.view()) == Approx(3.0 * kPi * 4.0)); }
}

TEST_CASE("radiusRegularity", "[cost]") {
  Fixture fx;
  SECTION("is stddev / mean of the radii (Eq. 2)") {
    REQUIRE(radiusRegularity(fx.view()) == Approx(std::sqrt(2.0 / 3.0) / 2.0));
  }
  SECTION("is exactly zero for equal radii (paper-notes 1)") {
    fx.radii[0] = fx.radii[1] = fx.radii[2] = 0.7f;
    REQUIRE(radiusRegularity(fx.view()) == 0.f);
  }
}

TEST_CASE("normalVariation", "[cost]") {
  Fixture fx;
  SECTION("is half the area-weighted stddev of the normals (Eq. 4)") {
    REQUIRE(normalVariation(fx.view()) == Approx(kF).epsilon(1e-6));
  }
  SECTION("is zero on a flat neighborhood") {
    fx.normals[6] = 0, fx.normals[8] = 1;
    REQUIRE(normalVariation(fx.view()) == 0.f);
  }
  SECTION("reaches 1/2 for two equal disks facing opposite ways") {
    float n[6] = {0, 0, 1, 0, 0, -1};
    const MemberView v{fx.members, 2, fx.radii, n, nullptr};
    fx.radii[1] = 1.f;
    REQUIRE(normalVariation(v) == Approx(0.5));
  }
}

TEST_CASE("colorVariation", "[cost]") {
  Fixture fx;
  SECTION("is the area-weighted stddev of the colors over the normalizer (Eq. 5)") {
    REQUIRE(colorVariation(fx.view(), 2.f) == Approx(kG).epsilon(1e-6));
  }
  SECTION("is zero when all colors are equal") {
    fx.colors[6] = 0.f;
    REQUIRE(colorVariation(fx.view(), 2.f) == 0.f);
  }
  SECTION("is zero when the normalizer is zero (all input colors equal, paper-notes 3)") {
    REQUIRE(colorVariation(fx.view(), 0.f) == 0.f);
  }
  SECTION("is zero without colors (geometry-only input)") {
    MemberView v = fx.view();
    v.colors = nullptr;
    REQUIRE(colorVariation(v, 2.f) == 0.f);
  }
}

TEST_CASE("costTerms gives the separate terms bit for bit", "[cost]") {
  // costTerms sums everything in two passes; each term must stay the separate function's own.
  test::Rng rng(5);
  const size_t n = 400;
  std::vector<float> radii(n), normals(3 * n), colors(3 * n);
  for (size_t i = 0; i < n; ++i) {
    radii[i] = i % 50 == 0 ? 0.f : rng.uniform(0.001f, 0.1f);  // some zero radii
    float v[3] = {rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f), rng.uniform(0.1f, 1.f)};
    const float l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int a = 0; a < 3; ++a) normals[3 * i + a] = v[a] / l, colors[3 * i + a] = rng.uniform();
  }
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint32_t> m;
    const size_t count = trial % 7 == 0 ? 1 : 2 + rng.next() % 80;
    for (size_t k = 0; k < count; ++k) m.push_back(uint32_t(rng.next() % n));
    if (trial % 11 == 0) m.assign(count, 0);  // only a zero radius: no weights
    const bool with_colors = trial % 3 != 0;
    const float normalizer = trial % 5 == 0 ? 0.f : 0.7f;
    const MemberView v{m.data(), m.size(), radii.data(), normals.data(), with_colors ? colors.data() : nullptr};
    const CostTerms t = costTerms(v, normalizer);
    REQUIRE(t.a == sizeTerm(v));
    REQUIRE(t.e == radiusRegularity(v));
    REQUIRE(t.f == normalVariation(v));
    REQUIRE(t.g == colorVariation(v, normalizer));
  }
  const MemberView empty{nullptr, 0, radii.data(), normals.data(), colors.data()};
  const CostTerms t = costTerms(empty, 1.f);
  REQUIRE((t.a == 0.f && t.e == 0.f && t.f == 0.f && t.g == 0.f));
}

TEST_CASE("adaptiveWeight", "[cost]") {
  SECTION("is f / (f + g) (Eq. 6)") { REQUIRE(adaptiveWeight(float(kF), float(kG)) == Approx(kF / (kF + kG))); }
  SECTION("is 1/2 when f = g = 0 (paper-notes 2)") { REQUIRE(adaptiveWeight(0.f, 0.f) == 0.5f); }
  SECTION("is 1 without color variation") { REQUIRE(adaptiveWeight(0.3f, 0.f) == 1.f); }
}

TEST_CASE("combineCost", "[cost]") {
  Fixture fx;
  const CostTerms t = costTerms(fx.view(), 2.f);
  const double a = 12.0 * kPi, e = std::sqrt(2.0 / 3.0) / 2.0, w = kF / (kF + kG);
  SECTION("Literal is Eq. 1 with the adaptive weight") {
    const double h = a * e * (0.5 * w * kF + 0.5 * (1 - w) * kG);
    REQUIRE(combineCost(t, 0.5f, CostVariant::Literal, true) == Approx(h).epsilon(1e-5));
  }
  SECTION("Robust is the floored convex combination") {
    const double h = a * (e + kRadiusRegularityFloor) * (0.25 * kF + 0.75 * kG + kVariationFloor);
    REQUIRE(combineCost(t, 0.25f, CostVariant::Robust, true) == Approx(h).epsilon(1e-5));
  }
  SECTION("Literal is zero for equal radii, Robust is not (paper-notes 1)") {
    CostTerms eq = t;
    eq.e = 0.f;
    REQUIRE(combineCost(eq, 0.5f, CostVariant::Literal, true) == 0.f);
    REQUIRE(combineCost(eq, 0.5f, CostVariant::Robust, true) > 0.f);
  }
  SECTION("Robust is positive on a flat single-colored neighborhood, Literal is zero") {
    CostTerms flat = t;
    flat.f = flat.g = 0.f;
    REQUIRE(combineCost(flat, 0.f, CostVariant::Literal, true) == 0.f);
    REQUIRE(combineCost(flat, 1.f, CostVariant::Robust, true) > 0.f);
    REQUIRE(combineCost(flat, 0.f, CostVariant::Robust, true) > 0.f);
  }
  SECTION("Robust is monotone in alpha the way the terms say, Literal is not") {
    // More color variation must never make a neighborhood cheaper.
    CostTerms lo = t, hi = t;
    hi.g = lo.g * 2.f;
    for (float alpha : {0.f, 0.5f, 1.f})
      REQUIRE(combineCost(hi, alpha, CostVariant::Robust, true) >= combineCost(lo, alpha, CostVariant::Robust, true));
    // At alpha = 1, Eq. 6 makes the bracket f^2 / (f + g): more color variation lowers the cost.
    REQUIRE(combineCost(hi, 1.f, CostVariant::Literal, true) < combineCost(lo, 1.f, CostVariant::Literal, true));
  }
  SECTION("geometry-only: Robust ignores alpha, Literal scales with it") {
    REQUIRE(combineCost(t, 0.f, CostVariant::Robust, false) == combineCost(t, 1.f, CostVariant::Robust, false));
    REQUIRE(combineCost(t, 0.f, CostVariant::Literal, false) == 0.f);
    REQUIRE(combineCost(t, 1.f, CostVariant::Literal, false) == Approx(a * e * kF).epsilon(1e-5));
  }
}

TEST_CASE("pointSetDiameter", "[cost]") {
  auto brute = [](const std::vector<float>& p) {
    double best = 0.0;
    for (size_t a = 0; a < p.size() / 3; ++a)
      for (size_t b = a + 1; b < p.size() / 3; ++b) {
        double s = 0;
        for (int k = 0; k < 3; ++k) {
          const double d = double(p[3 * a + k]) - double(p[3 * b + k]);
          s += d * d;
        }
        best = std::max(best, s);
      }
    return float(std::sqrt(best));
  };
  SECTION("equals brute force on uniform, clustered and spherical sets") {
    for (uint64_t seed = 1; seed <= 6; ++seed) {
      test::Rng rng(seed);
      std::vector<float> p;
      for (int i = 0; i < 1500; ++i) {
        float x = rng.uniform(), y = rng.uniform(), z = rng.uniform();
        if (seed % 3 == 1) {  // clustered around a few colors
          const int c = int(rng.next() % 4);
          x = 0.2f * c + 0.01f * x, y = 0.5f + 0.01f * y, z = 0.9f - 0.2f * c + 0.01f * z;
        } else if (seed % 3 == 2) {  // on a sphere: every point is extreme in some direction
          const float u = rng.uniform(-1.f, 1.f), phi = rng.uniform(0.f, 6.2831853f), s = std::sqrt(1 - u * u);
          x = 0.5f + 0.5f * s * std::cos(phi), y = 0.5f + 0.5f * s * std::sin(phi), z = 0.5f + 0.5f * u;
        }
        p.insert(p.end(), {x, y, z});
      }
      REQUIRE(pointSetDiameter(p.data(), p.size() / 3) == brute(p));
    }
  }
  SECTION("equals brute force where values repeat, lie on a line, or span many magnitudes") {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      test::Rng rng(seed);
      std::vector<float> p;
      for (int i = 0; i < 3000; ++i) {
        const int kind = int(seed);
        if (kind == 1) {  // 8-bit colors: few distinct values, each many times
          const auto q = [&](float v) { return std::round(v * 255.f) / 255.f; };
          p.insert(p.end(), {q(0.1f * float(rng.next() % 3)), q(rng.uniform(0.4f, 0.45f)), q(0.9f)});
        } else if (kind == 2) {  // two values only
          const float v = (rng.next() % 2) ? 1.f : 0.f;
          p.insert(p.end(), {v, 0.5f * v, 0.25f});
        } else if (kind == 3) {  // on a line
          const float t = rng.uniform(-1.f, 1.f);
          p.insert(p.end(), {0.3f * t, 0.6f * t, -0.2f * t});
        } else {  // magnitudes from 1e-30 to 1e30: the middle of a side rounds onto its end
          const float m = std::pow(10.f, rng.uniform(-30.f, 30.f));
          p.insert(p.end(), {(rng.next() % 2 ? m : -m) * 1e-10f, m * 1e-10f, float(rng.next() % 5)});
        }
      }
      REQUIRE(pointSetDiameter(p.data(), p.size() / 3) == brute(p));
    }
  }
  SECTION("measures few pairs on a large 8-bit color set") {
    // 400,000 points with a few hundred distinct 8-bit colors in two clusters at the ends of
    // the range: the fixed 16^3 cell grid this replaced measured every pair across its
    // farthest cells, 3.7 * 10^8 here. The tree treats a node of equal points as one.
    test::Rng rng(7);
    std::vector<float> p;
    for (int i = 0; i < 400000; ++i) {
      const bool a = rng.next() % 2;
      const auto q = [&](float v) { return std::round(v * 255.f) / 255.f; };
      p.insert(p.end(), {q(a ? rng.uniform(0.f, 0.05f) : rng.uniform(0.95f, 1.f)), q(rng.uniform(0.4f, 0.5f)),
                         q(a ? 0.9f : 0.1f)});
    }
    uint64_t measured = 0;
    const float d = pointSetDiameter(p.data(), p.size() / 3, &measured);
    // The exact answer from the distinct values alone.
    std::vector<float> distinct;
    {
      std::vector<std::array<float, 3>> v;
      for (size_t i = 0; i < p.size(); i += 3) v.push_back({p[i], p[i + 1], p[i + 2]});
      std::sort(v.begin(), v.end());
      v.erase(std::unique(v.begin(), v.end()), v.end());
      for (const auto& x : v) distinct.insert(distinct.end(), x.begin(), x.end());
    }
    REQUIRE(distinct.size() / 3 < 2000);
    REQUIRE(d == brute(distinct));
    REQUIRE(measured < 100000);
  }
  SECTION("is zero for one point and for equal points") {
    const float one[3] = {0.1f, 0.2f, 0.3f};
    REQUIRE(pointSetDiameter(one, 1) == 0.f);
    const float same[9] = {0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};
    REQUIRE(pointSetDiameter(same, 3) == 0.f);
  }
  SECTION("is the distance of two points") {
    const float two[6] = {0, 0, 0, 1, 1, 1};
    REQUIRE(pointSetDiameter(two, 2) == Approx(std::sqrt(3.0)));
  }
}

TEST_CASE("linearRgbToOklab", "[cost]") {
  SECTION("maps black to 0 and white to L = 1, a = b = 0") {
    float lab[3];
    const float black[3] = {0, 0, 0}, white[3] = {1, 1, 1};
    linearRgbToOklab(lab, black);
    REQUIRE(lab[0] == Approx(0.0).margin(1e-6));
    linearRgbToOklab(lab, white);
    REQUIRE(lab[0] == Approx(1.0).epsilon(1e-4));
    REQUIRE(lab[1] == Approx(0.0).margin(1e-4));
    REQUIRE(lab[2] == Approx(0.0).margin(1e-4));
  }
  SECTION("spaces dark steps wider than light ones, as the eye does") {
    float a[3], b[3], c[3], d[3];
    const float g1[3] = {0.01f, 0.01f, 0.01f}, g2[3] = {0.02f, 0.02f, 0.02f};
    const float g3[3] = {0.80f, 0.80f, 0.80f}, g4[3] = {0.81f, 0.81f, 0.81f};
    linearRgbToOklab(a, g1), linearRgbToOklab(b, g2), linearRgbToOklab(c, g3), linearRgbToOklab(d, g4);
    REQUIRE(b[0] - a[0] > 5.f * (d[0] - c[0]));
  }
}
