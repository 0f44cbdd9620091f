#include <catch2/catch.hpp>

#include <cmath>

#include "common/synthetic.h"
#include "fas/baker/knn.h"
#include "fas/baker/normals.h"
#include "fas/baker/surfelize.h"

namespace {

using fas::test::Rng;

constexpr float kPi = 3.14159265358979f;

// n points uniformly on the unit sphere around `center` with radial noise of +-noise.
std::vector<float> spherePoints(size_t n, float noise, uint64_t seed, const float center[3]) {
  Rng rng(seed);
  std::vector<float> p;
  while (p.size() < 3 * n) {
    const float x = rng.uniform(-1, 1), y = rng.uniform(-1, 1), z = rng.uniform(-1, 1);
    const float l = std::sqrt(x * x + y * y + z * z);
    if (l < 0.1f || l > 1.f) continue;
    const float r = 1.f + noise * rng.uniform(-1, 1);
    p.insert(p.end(), {center[0] + r * x / l, center[1] + r * y / l, center[2] + r * z / l});
  }
  return p;
}

// n points uniformly (by area) on a torus around z, major radius R, minor a.
std::vector<float> torusPoints(size_t n, float R, float a, float noise, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> p;
  while (p.size() < 3 * n) {
    const float u = rng.uniform(0, 2 * kPi), v = rng.uniform(0, 2 * kPi);
    if (rng.uniform() * (R + a) > R + a * std::cos(v)) continue;  // area element (R + a cos v)
    const float rr = a + noise * rng.uniform(-1, 1);
    p.insert(p.end(), {(R + rr * std::cos(v)) * std::cos(u), (R + rr * std::cos(v)) * std::sin(u),
                       rr * std::sin(v)});
  }
  return p;
}

struct Estimated {
  std::vector<float> normals;
  uint64_t components = 0;
};

Estimated estimateAndOrient(const std::vector<float>& p, uint32_t k, const float* viewpoint = nullptr) {
  const size_t n = p.size() / 3;
  fas::KdTree tree;
  tree.build(p.data(), n);
  std::vector<uint32_t> nbr;
  const uint32_t row = fas::knnAll(nbr, nullptr, tree, k);
  Estimated e;
  e.normals.assign(3 * n, 0.f);
  REQUIRE(fas::estimateNormals(e.normals.data(), p.data(), n, nbr.data(), row, row, nullptr) == 0);
  e.components = fas::orientNormals(e.normals.data(), p.data(), n, nbr.data(), row, row, nullptr, viewpoint);
  return e;
}

// Mean angle (degrees) between normals and the reference directions, and the count of normals
// pointing against them.
void compare(double& mean_deg, size_t& inward, const std::vector<float>& normals,
             const std::vector<float>& reference) {
  double sum = 0.0;
  inward = 0;
  const size_t n = normals.size() / 3;
  for (size_t i = 0; i < n; ++i) {
    const float* a = &normals[3 * i];
    const float* b = &reference[3 * i];
    const double lb = std::sqrt(double(b[0]) * b[0] + double(b[1]) * b[1] + double(b[2]) * b[2]);
    const double c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / lb;
    if (c <= 0.0) ++inward;
    sum += std::acos(std::fmin(1.0, std::fabs(c))) * 180.0 / 3.14159265358979;
  }
  mean_deg = sum / double(n);
}

std::vector<float> sphereReference(const std::vector<float>& p, const float center[3]) {
  std::vector<float> r(p.size());
  for (size_t i = 0; i < p.size(); ++i) r[i] = p[i] - center[i % 3];
  return r;
}

std::vector<float> torusReference(const std::vector<float>& p, float R) {
  std::vector<float> r(p.size());
  for (size_t i = 0; i < p.size(); i += 3) {
    const float l = std::sqrt(p[i] * p[i] + p[i + 1] * p[i + 1]);
    r[i] = p[i] - R * p[i] / l;  // p minus the tube center
    r[i + 1] = p[i + 1] - R * p[i + 1] / l;
    r[i + 2] = p[i + 2];
  }
  return r;
}

}  // namespace

TEST_CASE("estimateNormals") {
  SECTION("points on a plane get its normal") {
    const fas::SurfelCloud grid = fas::test::makePlaneGrid(20, 20, 0.1f, 0.075f);
    fas::KdTree tree;
    tree.build(grid.positions.data(), grid.size());
    std::vector<uint32_t> nbr;
    const uint32_t row = fas::knnAll(nbr, nullptr, tree, 16);
    std::vector<float> normals(grid.positions.size());
    REQUIRE(fas::estimateNormals(normals.data(), grid.positions.data(), grid.size(), nbr.data(), row, row, nullptr) == 0);
    for (size_t i = 0; i < grid.size(); ++i) REQUIRE(std::fabs(normals[3 * i + 2]) == Approx(1.0).margin(1e-6));
  }

  SECTION("coincident points count as degenerate and get +z") {
    std::vector<float> p(3 * 20, 1.f);
    std::vector<uint32_t> nbr;
    fas::KdTree tree;
    tree.build(p.data(), 20);
    const uint32_t row = fas::knnAll(nbr, nullptr, tree, 8);
    std::vector<float> normals(p.size());
    REQUIRE(fas::estimateNormals(normals.data(), p.data(), 20, nbr.data(), row, row, nullptr) == 20);
    REQUIRE(normals[2] == 1.f);
  }

  SECTION("only the masked points are written") {
    const fas::SurfelCloud grid = fas::test::makePlaneGrid(10, 10, 0.1f, 0.075f);
    fas::KdTree tree;
    tree.build(grid.positions.data(), grid.size());
    std::vector<uint32_t> nbr;
    const uint32_t row = fas::knnAll(nbr, nullptr, tree, 8);
    std::vector<float> normals(grid.positions.size(), 7.f);
    std::vector<uint8_t> mask(grid.size(), 0);
    mask[5] = 1;
    fas::estimateNormals(normals.data(), grid.positions.data(), grid.size(), nbr.data(), row, row, mask.data());
    REQUIRE(normals[0] == 7.f);
    REQUIRE(std::fabs(normals[3 * 5 + 2]) == Approx(1.0));
  }
}

TEST_CASE("orientNormals") {
  double mean_deg = 0.0;
  size_t inward = 0;

  SECTION("a sampled sphere's normals are accurate and all outward") {
    const float center[3] = {3.f, -2.f, 5.f};  // off the origin: the rule must not assume it
    for (float noise : {0.f, 0.002f}) {
      const std::vector<float> p = spherePoints(6000, noise, 21, center);
      const Estimated e = estimateAndOrient(p, 16);
      compare(mean_deg, inward, e.normals, sphereReference(p, center));
      CAPTURE(noise, mean_deg);
      REQUIRE(mean_deg < 2.0);
      REQUIRE(inward == 0);
      REQUIRE(e.components == 1);
    }
  }

  SECTION("a sampled torus's normals are accurate and all outward from the tube") {
    for (float noise : {0.f, 0.002f}) {
      const std::vector<float> p = torusPoints(12000, 1.f, 0.35f, noise, 22);
      const Estimated e = estimateAndOrient(p, 16);
      compare(mean_deg, inward, e.normals, torusReference(p, 1.f));
      CAPTURE(noise, mean_deg);
      REQUIRE(mean_deg < 2.0);
      REQUIRE(inward == 0);
    }
  }

  SECTION("the torus grid fixture is oriented outward") {
    const fas::SurfelCloud t = fas::test::makeTorus(96, 32, 1.f, 0.3f);
    const Estimated e = estimateAndOrient(t.positions, 16);
    compare(mean_deg, inward, e.normals, t.normals);
    REQUIRE(inward == 0);
    REQUIRE(mean_deg < 2.0);
  }

  SECTION("separate components are each oriented outward") {
    const float c1[3] = {0, 0, 0}, c2[3] = {10, 0, 0};
    std::vector<float> p = spherePoints(3000, 0.f, 23, c1);
    const std::vector<float> q = spherePoints(3000, 0.f, 24, c2);
    p.insert(p.end(), q.begin(), q.end());
    const Estimated e = estimateAndOrient(p, 16);
    REQUIRE(e.components == 2);
    std::vector<float> ref = sphereReference(p, c1);
    for (size_t i = 3 * 3000; i < p.size(); ++i) ref[i] = p[i] - c2[i % 3];
    compare(mean_deg, inward, e.normals, ref);
    REQUIRE(inward == 0);
  }

  SECTION("with a viewpoint every normal faces it") {
    // A single-view scan: the half sphere facing a sensor at (0, 0, 5), seen from inside
    // would be wrong; seen from the sensor the normals point towards +z.
    const float c[3] = {0, 0, 0};
    std::vector<float> p;
    const std::vector<float> all = spherePoints(6000, 0.f, 25, c);
    for (size_t i = 0; i < all.size(); i += 3)
      if (all[i + 2] > 0.2f) p.insert(p.end(), {all[i], all[i + 1], all[i + 2]});
    const float view[3] = {0, 0, 5};
    const Estimated e = estimateAndOrient(p, 16, view);
    REQUIRE(e.components == 0);
    compare(mean_deg, inward, e.normals, sphereReference(p, c));
    REQUIRE(inward == 0);
  }

  SECTION("fixed normals seed the propagation and are kept") {
    const float c[3] = {0, 0, 0};
    const std::vector<float> p = spherePoints(4000, 0.f, 26, c);
    const size_t n = p.size() / 3;
    fas::KdTree tree;
    tree.build(p.data(), n);
    std::vector<uint32_t> nbr;
    const uint32_t row = fas::knnAll(nbr, nullptr, tree, 16);
    // Inward-pointing given normals: the propagation must follow them, not the outward rule.
    std::vector<float> normals(p.size());
    std::vector<uint8_t> fixed(n, 0), estimate(n, 1);
    for (size_t i = 0; i < n; i += 50) {
      fixed[i] = 1;
      estimate[i] = 0;
      for (int d = 0; d < 3; ++d) normals[3 * i + d] = -p[3 * i + d];
    }
    fas::estimateNormals(normals.data(), p.data(), n, nbr.data(), row, row, estimate.data());
    fas::orientNormals(normals.data(), p.data(), n, nbr.data(), row, row, fixed.data(), nullptr);
    compare(mean_deg, inward, normals, sphereReference(p, c));
    REQUIRE(inward == n);
    REQUIRE(normals[0] == -p[0]);
  }
}

TEST_CASE("estimateNormals and orientNormals do not depend on the thread count") {
  // 40,000 points: three chunks of 16,384 points and about 400,000 edge keys, so the keys are
  // built in parallel and sorted in two halves; every 7th normal fixed, every 5th left out of
  // the estimate.
  const std::vector<float> p = torusPoints(40000, 1.f, 0.35f, 0.002f, 31);
  const size_t n = p.size() / 3;
  fas::KdTree tree;
  tree.build(p.data(), n);
  std::vector<uint32_t> nbr;
  const uint32_t row = fas::knnAll(nbr, nullptr, tree, 16);
  std::vector<uint8_t> estimate(n, 1), fixed(n, 0);
  std::vector<float> given(p.size(), 0.f);
  for (size_t i = 0; i < n; i += 5) estimate[i] = 0;
  for (size_t i = 0; i < n; i += 7) {
    fixed[i] = 1;
    estimate[i] = 0;
    for (int d = 0; d < 3; ++d) given[3 * i + d] = d == 2 ? 1.f : 0.f;
  }
  struct Result {
    std::vector<float> free_normals, seeded_normals;
    uint64_t degenerate = 0, flat = 0, components = 0;
  };
  auto run = [&](uint32_t threads) {
    Result r;
    r.free_normals.assign(p.size(), 0.f);
    r.degenerate = fas::estimateNormals(r.free_normals.data(), p.data(), n, nbr.data(), row, row, nullptr, &r.flat,
                                        threads);
    r.components = fas::orientNormals(r.free_normals.data(), p.data(), n, nbr.data(), row, row, nullptr, nullptr,
                                      threads);
    r.seeded_normals = given;
    fas::estimateNormals(r.seeded_normals.data(), p.data(), n, nbr.data(), row, row, estimate.data(), nullptr, threads);
    fas::orientNormals(r.seeded_normals.data(), p.data(), n, nbr.data(), row, row, fixed.data(), nullptr, threads);
    return r;
  };
  const Result one = run(1);
  REQUIRE(one.components == 1);
  REQUIRE(one.degenerate == 0);
  double mean_deg = 0.0;
  size_t inward = 0;
  compare(mean_deg, inward, one.free_normals, torusReference(p, 1.f));
  REQUIRE(inward == 0);
  for (const uint32_t threads : {2u, 3u}) {
    CAPTURE(threads);
    const Result other = run(threads);
    REQUIRE(other.free_normals == one.free_normals);
    REQUIRE(other.seeded_normals == one.seeded_normals);
    REQUIRE(other.degenerate == one.degenerate);
    REQUIRE(other.flat == one.flat);
    REQUIRE(other.components == one.components);
  }
}

TEST_CASE("surfelize point normals") {
  const float c[3] = {0, 0, 0};
  const std::vector<float> p = spherePoints(4000, 0.f, 31, c);
  fas::InputModel m;
  m.positions = p;
  fas::SurfelCloud cloud;
  fas::SurfelizeReport report;
  double mean_deg = 0.0;
  size_t inward = 0;

  SECTION("zero normals in a point set are re-estimated and agree with their neighbors") {
    m.normals = p;  // exact outward normals, unit length
    for (size_t i = 0; i < m.vertexCount(); i += 10) m.normals[3 * i] = m.normals[3 * i + 1] = m.normals[3 * i + 2] = 0.f;
    m.normals[3 * 5] = NAN;
    fas::surfelize(cloud, report, m, fas::SurfelizeOptions());
    REQUIRE(report.normals_reestimated == 401);
    REQUIRE(report.normals_estimated);
    compare(mean_deg, inward, cloud.normals, p);
    REQUIRE(inward == 0);
    REQUIRE(mean_deg < 2.0);
  }

  SECTION("given normals are kept, renormalized") {
    m.normals = p;
    for (float& x : m.normals) x *= 3.f;
    fas::surfelize(cloud, report, m, fas::SurfelizeOptions());
    REQUIRE_FALSE(report.normals_estimated);
    REQUIRE(report.normals_reestimated == 0);
    for (size_t i = 0; i < 30; ++i) REQUIRE(cloud.normals[i] == Approx(p[i]).margin(1e-6));
  }

  SECTION("missing normals are estimated and oriented outward") {
    fas::surfelize(cloud, report, m, fas::SurfelizeOptions());
    REQUIRE(report.normals_estimated);
    REQUIRE(report.orientation_components == 1);
    REQUIRE(report.normals_exactly_planar == 0);
    REQUIRE(report.normal_neighbors == 16);
    compare(mean_deg, inward, cloud.normals, p);
    REQUIRE(inward == 0);
    REQUIRE(mean_deg < 2.0);
    for (size_t i = 0; i < cloud.size(); ++i) {
      const float* nn = &cloud.normals[3 * i];
      REQUIRE(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2] == Approx(1.0).margin(1e-5));
    }
  }

  SECTION("the result does not depend on the thread count") {
    fas::SurfelizeOptions one, many;
    one.threads = 1;
    many.threads = 4;
    fas::SurfelCloud other;
    fas::surfelize(cloud, report, m, one);
    fas::surfelize(other, report, m, many);
    REQUIRE(cloud.normals == other.normals);
    REQUIRE(cloud.radii == other.radii);
  }
}

namespace {

// The exactly flat neighborhoods among the k nearest of every point of `p`.
uint64_t exactlyFlatCount(const std::vector<float>& p, uint32_t k) {
  const size_t n = p.size() / 3;
  fas::KdTree tree;
  tree.build(p.data(), n);
  std::vector<uint32_t> nbr;
  const uint32_t row = fas::knnAll(nbr, nullptr, tree, k);
  std::vector<float> normals(p.size());
  uint64_t flat = ~uint64_t(0);
  fas::estimateNormals(normals.data(), p.data(), n, nbr.data(), row, row, nullptr, &flat);
  return flat;
}

// Angle between two unit lines (the sign of a normal ignored), degrees.
double lineAngleDeg(const float* a, const float* b) {
  const float d = std::fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
  return std::acos(std::min(1.f, d)) * 180.0 / kPi;
}

}  // namespace

// A plane tilted by atan(0.3) = 16.7 degrees about y, sampled on a unit grid with its height
// quantized to steps of 1.5 (as a depth camera quantizes depth): flat steps 5 columns wide.
TEST_CASE("estimateNormals on quantized depth: exactly flat neighborhoods are counted") {
  const int side = 60;
  const float step = 1.5f, slope = 0.3f;
  std::vector<float> p;
  Rng rng(5);
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      // A little lateral jitter keeps the nearest-neighbor lists free of ties.
      const float px = float(x) + rng.uniform(-0.05f, 0.05f), py = float(y) + rng.uniform(-0.05f, 0.05f);
      p.insert(p.end(), {px, py, step * std::round(slope * px / step)});
    }
  const size_t n = p.size() / 3;
  const float true_normal[3] = {-slope / std::sqrt(1.f + slope * slope), 0.f, 1.f / std::sqrt(1.f + slope * slope)};
  fas::KdTree tree;
  tree.build(p.data(), n);
  std::vector<uint32_t> nbr;
  const uint32_t row = fas::knnAll(nbr, nullptr, tree, 64);
  auto estimate = [&](uint32_t k, uint64_t& planar, double& mean_error_deg) {
    std::vector<float> normals(p.size());
    REQUIRE(fas::estimateNormals(normals.data(), p.data(), n, nbr.data(), row, k, nullptr, &planar) == 0);
    double sum = 0.0;
    size_t interior = 0;
    for (size_t i = 0; i < n; ++i) {
      if (p[3 * i] < 6.f || p[3 * i] > side - 7.f || p[3 * i + 1] < 6.f || p[3 * i + 1] > side - 7.f) continue;
      sum += lineAngleDeg(&normals[3 * i], true_normal);
      ++interior;
    }
    mean_error_deg = sum / double(interior);
  };
  uint64_t planar16 = 0, planar64 = 0;
  double error16 = 0.0, error64 = 0.0;
  estimate(16, planar16, error16);
  estimate(64, planar64, error64);
  CAPTURE(planar16, planar64, error16, error64);
  // The 16 nearest points mostly lie on one step: their normal is the step's (+-z, 16.7
  // degrees off), and they are counted.
  REQUIRE(planar16 > n / 4);
  REQUIRE(error16 > 10.0);
  // 64 points span two or more steps: the tilt comes back, and fewer are flat.
  REQUIRE(planar64 < planar16 / 2);
  REQUIRE(error64 < 0.5 * error16);

  SECTION("reestimateNormals gives, one point at a time, what a wider table gives") {
    std::vector<float> from_table(p.size()), redone(p.size());
    uint64_t planar = 0;
    fas::estimateNormals(from_table.data(), p.data(), n, nbr.data(), row, 64, nullptr, &planar);
    fas::estimateNormals(redone.data(), p.data(), n, nbr.data(), row, 16, nullptr);
    std::vector<uint8_t> redo(n, 1);
    redo[7] = 0;  // not asked for: keeps its 16-neighbor normal
    const std::vector<float> kept(redone.begin() + 21, redone.begin() + 24);
    REQUIRE(fas::reestimateNormals(redone.data(), p.data(), n, tree, 64, redo.data(), 2) == planar - (redo[7] ? 1 : 0));
    for (size_t i = 0; i < n; ++i) {
      if (i == 7) continue;
      for (int c = 0; c < 3; ++c) REQUIRE(redone[3 * i + c] == from_table[3 * i + c]);
    }
    REQUIRE(std::vector<float>(redone.begin() + 21, redone.begin() + 24) == kept);
    // The flags now mark the points still exactly planar at 64.
    uint64_t flagged = 0;
    for (uint8_t f : redo) flagged += f;
    REQUIRE(flagged <= planar);
  }

  SECTION("surfelize estimates them again from 48 neighbors, unless told a k") {
    fas::InputModel m;
    m.positions = p;
    auto notesWith = [](const fas::SurfelizeReport& r, const char* text) {
      size_t count = 0;
      for (const std::string& note : r.notes) count += note.find(text) != std::string::npos ? 1 : 0;
      return count;
    };
    auto meanError = [&](const fas::SurfelCloud& c) {
      double sum = 0.0;
      for (size_t i = 0; i < n; ++i) sum += lineAngleDeg(&c.normals[3 * i], true_normal);
      return sum / double(n);
    };
    fas::SurfelCloud widened, kept;
    fas::SurfelizeReport widened_report, kept_report;
    fas::surfelize(widened, widened_report, m, fas::SurfelizeOptions());
    REQUIRE(widened_report.normal_neighbors == 48);
    REQUIRE(notesWith(widened_report, "estimated again with k = 48") == 1);
    REQUIRE(widened_report.normals_exactly_planar < planar16 / 2);
    fas::SurfelizeOptions explicit_k;
    explicit_k.widen_flat_normals = false;
    fas::surfelize(kept, kept_report, m, explicit_k);
    REQUIRE(kept_report.normal_neighbors == 16);
    REQUIRE(kept_report.normals_exactly_planar == planar16);
    REQUIRE(notesWith(kept_report, "a larger --normal-neighbors") == 1);
    CAPTURE(meanError(widened), meanError(kept));
    REQUIRE(meanError(widened) < 0.5 * meanError(kept));
    REQUIRE(widened.positions == kept.positions);
    REQUIRE(widened.radii == kept.radii);  // radii come from the first 8 neighbors either way
  }

  SECTION("steps wide enough to stay flat at 48: every normal again from 144") {
    // A slope of 0.1: steps 15 columns wide, so 48 neighbors mostly lie on one step too.
    fas::InputModel m;
    for (size_t i = 0; i < n; ++i)
      m.positions.insert(m.positions.end(), {p[3 * i], p[3 * i + 1], step * std::round(0.1f * p[3 * i] / step)});
    fas::SurfelCloud c;
    fas::SurfelizeReport r;
    fas::surfelize(c, r, m, fas::SurfelizeOptions());
    CAPTURE(r.notes);
    REQUIRE(r.normal_neighbors == 48);  // the orientation's graph
    REQUIRE(r.normal_neighbors_max == 144);
    REQUIRE(4 * r.normals_exactly_planar < n);
    const float gentle[3] = {-0.1f / std::sqrt(1.01f), 0.f, 1.f / std::sqrt(1.01f)};  // 5.7 degrees
    auto interiorError = [&](const fas::SurfelCloud& cloud) {
      double sum = 0.0;
      size_t interior = 0;
      for (size_t i = 0; i < n; ++i) {
        if (p[3 * i] < 8.f || p[3 * i] > side - 9.f || p[3 * i + 1] < 8.f || p[3 * i + 1] > side - 9.f) continue;
        sum += lineAngleDeg(&cloud.normals[3 * i], gentle);
        ++interior;
      }
      return sum / double(interior);
    };
    fas::SurfelizeOptions once;
    once.normal_neighbors = 48;
    once.widen_flat_normals = false;
    fas::SurfelCloud c48;
    fas::SurfelizeReport r48;
    fas::surfelize(c48, r48, m, once);
    REQUIRE(4 * r48.normals_exactly_planar >= n);  // 48 was not enough
    CAPTURE(interiorError(c), interiorError(c48));
    REQUIRE(interiorError(c) < 0.7 * interiorError(c48));
    REQUIRE(c.radii == c48.radii);
  }

  SECTION("a measured surface is never flat to float precision; a synthetic plane always is") {
    std::vector<float> noisy(p);
    for (size_t i = 0; i < n; ++i) noisy[3 * i + 2] = slope * noisy[3 * i] + rng.uniform(-0.01f, 0.01f);
    REQUIRE(exactlyFlatCount(noisy, 16) == 0);
    const fas::SurfelCloud grid = fas::test::makePlaneGrid(20, 20, 0.1f, 0.075f);
    REQUIRE(exactlyFlatCount(grid.positions, 16) == grid.size());
  }
}
