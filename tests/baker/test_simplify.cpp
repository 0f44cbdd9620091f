// Behaviour of fas::simplify on small synthetic inputs with known features: even disks on flat
// regions, color edges and creases kept better than the paper's RAND baseline, alpha as a
// monotone slider, the zero-cost runaway guard, determinism.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "common/data.h"
#include "common/synthetic.h"
#include "fas/baker/cut.h"
#include "fas/baker/metrics.h"
#include "fas/baker/representative.h"
#include "fas/baker/simplify.h"
#include "fas/baker/surfelize.h"
#include "fas/formats/model_reader.h"
#include "simplify_checks.h"

using namespace fas;
using Catch::Detail::Approx;

namespace {

SurfelHierarchy run(const SurfelCloud& s, SimplifyConfig cfg, SimplifyStats* st = nullptr) {
  SurfelHierarchy h;
  simplify(h, s, cfg, nullptr, st);
  return h;
}

SimplifyConfig cfgWith(CollapseOrder order, float alpha = 0.5f) {
  SimplifyConfig c = defaultSimplifyConfig();
  c.order = order;
  c.alpha = alpha;
  c.threads = 1;
  return c;
}

SurfelCloud levelCloud(const SurfelHierarchy& h, double ratio) {
  std::vector<uint32_t> cut;
  cutAfterCollapses(cut, h, collapsesForCount(h, size_t(std::lround(ratio * h.leaf_count))));
  SurfelCloud c;
  c.has_color = h.surfels.has_color;
  for (uint32_t n : cut) {
    c.positions.insert(c.positions.end(), h.surfels.positions.begin() + 3 * n, h.surfels.positions.begin() + 3 * n + 3);
    c.normals.insert(c.normals.end(), h.surfels.normals.begin() + 3 * n, h.surfels.normals.begin() + 3 * n + 3);
    c.colors.insert(c.colors.end(), h.surfels.colors.begin() + 3 * n, h.surfels.colors.begin() + 3 * n + 3);
    c.radii.push_back(h.surfels.radii[n]);
  }
  return c;
}

double radiusCv(const std::vector<test::Disk>& d) {
  double m = 0, m2 = 0;
  for (const auto& x : d) m += x.r, m2 += double(x.r) * x.r;
  m /= double(d.size()), m2 /= double(d.size());
  return std::sqrt(std::max(0.0, m2 - m * m)) / m;
}

// 60 x 60 plane, red for x < 29.5, blue beyond: one straight color edge.
SurfelCloud edgePlane() {
  SurfelCloud s = test::makePlaneGrid(60, 60, 1.f, 0.75f);
  for (size_t i = 0; i < s.size(); ++i) {
    const bool left = s.positions[3 * i] < 29.5f;
    s.colors[3 * i + 0] = left ? 0.9f : 0.02f;
    s.colors[3 * i + 1] = left ? 0.1f : 0.3f;
    s.colors[3 * i + 2] = left ? 0.05f : 0.9f;
  }
  return s;
}

// A cube with diagonal color stripes: creases and color edges that do not coincide.
SurfelCloud stripedCube() {
  SurfelCloud s = test::makeCube(20, 1.f);
  for (size_t i = 0; i < s.size(); ++i) {
    const float x = s.positions[3 * i], y = s.positions[3 * i + 1];
    const bool band = std::fmod(std::fabs(x * 1.5f + y + 10.f), 2.f) < 1.f;
    s.colors[3 * i + 0] = band ? 0.8f : 0.05f;
    s.colors[3 * i + 1] = 0.2f;
    s.colors[3 * i + 2] = band ? 0.1f : 0.7f;
  }
  return s;
}

// The largest angle (degrees) between node n's normal and the normal of any leaf under it.
double leafConeDeg(const SurfelHierarchy& h, uint32_t n) {
  const float* a = h.surfels.normals.data() + 3 * size_t(n);
  double worst = 0;
  std::vector<uint32_t> stack{n};
  while (!stack.empty()) {
    const uint32_t x = stack.back();
    stack.pop_back();
    for (uint32_t e = h.child_offset[x]; e < h.child_offset[x + 1]; ++e) stack.push_back(h.children[e]);
    if (x >= h.leaf_count) continue;
    const float* b = h.surfels.normals.data() + 3 * size_t(x);
    const double dot = std::clamp(double(a[0]) * b[0] + double(a[1]) * b[1] + double(a[2]) * b[2], -1.0, 1.0);
    worst = std::max(worst, std::acos(dot) * 180.0 / 3.14159265358979);
  }
  return worst;
}

bool bitIdentical(const SurfelHierarchy& a, const SurfelHierarchy& b) {
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
  };
  return a.leaf_count == b.leaf_count && same(a.surfels.positions, b.surfels.positions) &&
         same(a.surfels.normals, b.surfels.normals) && same(a.surfels.radii, b.surfels.radii) &&
         same(a.surfels.colors, b.surfels.colors) && same(a.parent, b.parent) && same(a.child_offset, b.child_offset) &&
         same(a.children, b.children) && same(a.error, b.error);
}

// Whether a and b made the same first `count` collapses (same children, in order).
bool sameCollapses(const SurfelHierarchy& a, const SurfelHierarchy& b, size_t count) {
  if (a.collapseCount() < count || b.collapseCount() < count) return false;
  for (size_t k = 0; k < count; ++k) {
    const uint32_t node = uint32_t(a.leaf_count + k);
    if (a.childCount(node) != b.childCount(node) ||
        !std::equal(a.children.begin() + a.child_offset[node], a.children.begin() + a.child_offset[node + 1],
                    b.children.begin() + b.child_offset[node]))
      return false;
  }
  return true;
}

}  // namespace

TEST_CASE("simplify", "[simplify]") {
  SECTION("a flat single-colored patch collapses to evenly sized disks") {
    // Equal input radii. A collapse replaces 3-9 grid surfels, so even an ideal greedy tiling
    // mixes disks of radius ratio ~sqrt(3) (CV ~0.2-0.3); RAND's disks differ by orders of
    // magnitude (CV 1.7 measured). Bound: 0.4, measured 0.32.
    const SurfelCloud s = test::makePlaneGrid(50, 50, 1.f, 0.75f);
    const double cv = radiusCv(test::levelDisks(run(s, cfgWith(CollapseOrder::Cost)), 0.1));
    const double cv_rand = radiusCv(test::levelDisks(run(s, cfgWith(CollapseOrder::Random)), 0.1));
    INFO("CV FAS " << cv << " RAND " << cv_rand);
    REQUIRE(cv < 0.4);
    REQUIRE(cv_rand > 2 * cv);
  }
  SECTION("a sharp color edge is kept better than by RAND at the same count") {
    const SurfelCloud s = edgePlane();
    auto near_edge = [&](size_t i) { return std::fabs(s.positions[3 * i] - 29.5f) < 3.f; };
    for (const double ratio : {0.2, 0.1}) {
      const auto fas = test::errorsAgainst(s, test::levelDisks(run(s, cfgWith(CollapseOrder::Cost)), ratio), near_edge);
      const auto rnd = test::errorsAgainst(s, test::levelDisks(run(s, cfgWith(CollapseOrder::Random)), ratio), near_edge);
      INFO("ratio " << ratio << " color RMSE near the edge: FAS " << fas.color << " RAND " << rnd.color);
      REQUIRE(fas.color < 0.5 * rnd.color);
    }
  }
  SECTION("cube edges keep their normals better than with RAND") {
    const SurfelCloud s = test::makeCube(20, 1.f);
    auto near_crease = [&](size_t i) {
      int near = 0;
      for (int a = 0; a < 3; ++a) near += std::fabs(std::fabs(s.positions[3 * i + a]) - 1.f) < 0.25f;
      return near >= 2;
    };
    for (const double ratio : {0.2, 0.1}) {
      const auto fas = test::errorsAgainst(s, test::levelDisks(run(s, cfgWith(CollapseOrder::Cost)), ratio), near_crease);
      const auto rnd = test::errorsAgainst(s, test::levelDisks(run(s, cfgWith(CollapseOrder::Random)), ratio), near_crease);
      INFO("ratio " << ratio << " normal error at the creases [rad]: FAS " << fas.normal << " RAND " << rnd.normal);
      REQUIRE(fas.normal < 0.5 * rnd.normal);
    }
  }
  SECTION("raising alpha lowers the geometric error and raises the color error (paper Fig. 6)") {
    const SurfelCloud s = stripedCube();
    for (const double ratio : {0.2, 0.1}) {
      test::Errors e[3];
      const float alphas[3] = {0.f, 0.5f, 1.f};
      for (int k = 0; k < 3; ++k)
        e[k] = test::errorsAgainst(s, test::levelDisks(run(s, cfgWith(CollapseOrder::Cost, alphas[k])), ratio));
      INFO("ratio " << ratio << " geometric " << e[0].geometric << " " << e[1].geometric << " " << e[2].geometric
                    << " color " << e[0].color << " " << e[1].color << " " << e[2].color);
      REQUIRE(e[2].geometric < e[0].geometric);
      REQUIRE(e[2].color > e[0].color);
      REQUIRE(e[1].geometric <= e[0].geometric);
      REQUIRE(e[2].geometric <= e[1].geometric);
      REQUIRE(e[1].color <= e[2].color);
    }
  }
  SECTION("the Robust cost never re-merges a representative at cost 0 and leaves no holes down to 1%") {
    // Uniform flat single-colored plane with equal radii: every literal cost is 0 (paper-notes 1).
    const SurfelCloud s = test::makePlaneGrid(50, 50, 1.f, 0.75f);
    SimplifyStats robust, literal;
    const SurfelHierarchy h = run(s, cfgWith(CollapseOrder::Cost), &robust);
    SimplifyConfig lit = literalSimplifyConfig();
    lit.threads = 1;
    run(s, lit, &literal);
    REQUIRE(robust.zero_cost_remerges == 0);
    REQUIRE(literal.zero_cost_remerges > 0);  // the guard is not vacuous
    for (const double ratio : {0.5, 0.2, 0.1, 0.05, 0.01}) {
      SurfelSetError e;
      MetricsOptions mo;
      mo.threads = 1;
      compareSurfelSets(e, s, levelCloud(h, ratio), mo);
      INFO("ratio " << ratio << " coverage " << e.coverage);
      REQUIRE(e.coverage >= 0.995);
    }
  }
  SECTION("the coverage guard keeps every disk within 60 degrees of its leaves while it can") {
    // A cube: merging across a crease makes a disk whose normal is 45 degrees or more off the
    // faces' on both sides; corners, more. With the guard such merges wait until no other is left.
    const SurfelCloud cube = test::makeCube(20, 1.f);
    SimplifyConfig on = cfgWith(CollapseOrder::Cost), off = on;
    off.coverage_guard_deg = 0.f;
    SimplifyStats st_on, st_off;
    const SurfelHierarchy h_on = run(cube, on, &st_on), h_off = run(cube, off, &st_off);
    REQUIRE(st_on.guard_deferrals > 0);
    REQUIRE(st_off.guard_deferrals == 0);
    auto worstInCut = [](const SurfelHierarchy& h, double ratio) {
      std::vector<uint32_t> cut;
      cutAfterCollapses(cut, h, collapsesForCount(h, size_t(std::lround(ratio * h.leaf_count))));
      double worst = 0;
      for (uint32_t n : cut) worst = std::max(worst, leafConeDeg(h, n));
      return worst;
    };
    for (const double ratio : {0.2, 0.1, 0.05, 0.02}) {
      INFO("ratio " << ratio << ": worst cone with the guard " << worstInCut(h_on, ratio) << ", without "
                    << worstInCut(h_off, ratio));
      REQUIRE(worstInCut(h_on, ratio) <= 60.0);
    }
    REQUIRE(worstInCut(h_off, 0.02) > 60.0);  // without it a crease is merged before 2%
    // Off is the paper's order (Literal turns it off too).
    REQUIRE(literalSimplifyConfig().coverage_guard_deg == 0.f);
  }
  SECTION("the guard release lets a region of creases merge once its surroundings have grown") {
    // A sphere whose cap has facet-like normals (each tilted 70 degrees, in a random
    // direction): every neighborhood there spans more than the coverage guard's 60 degrees, as
    // on a low-polygon mesh's detailed part. Without the release the cap waits until the rest of
    // the sphere is done, so a cut holds the cap at full resolution and the rest in large disks
    // that stray from the curved surface; with it the cap merges once the live surfels' rms
    // radius has caught up with its disks.
    SurfelCloud s = test::makeSphere(4000, 1.f);
    test::Rng rng(7);
    for (size_t k = 0; k < s.radii.size(); ++k) {
      float* n = s.normals.data() + 3 * k;
      if (n[2] < 0.6f) continue;
      // Tangent basis at n, then tilt by 70 degrees towards a random tangent direction.
      const float t0[3] = {-n[1], n[0], 0.f};
      const float l0 = std::sqrt(t0[0] * t0[0] + t0[1] * t0[1]);
      const float u[3] = {t0[0] / l0, t0[1] / l0, 0.f};
      const float v[3] = {n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
      const float phi = rng.uniform(0.f, 6.2831853f), tilt = 70.f * 3.14159265f / 180.f;
      float m[3];
      for (int c = 0; c < 3; ++c)
        m[c] = std::cos(tilt) * n[c] + std::sin(tilt) * (std::cos(phi) * u[c] + std::sin(phi) * v[c]);
      std::copy(m, m + 3, n);
    }
    SimplifyConfig held = cfgWith(CollapseOrder::Cost), released = held;
    held.guard_release = 0.f;
    released.guard_release = 1.f;
    released.guard_release_below = 1.f;  // from the first collapse
    // The release alone: held, the cap's merges are forced while it is a fifth of the input,
    // which would narrow them as early forced merges (tested on their own further down).
    held.early_forced_above = released.early_forced_above = 1.f;
    SimplifyStats st_held, st_released;
    const SurfelHierarchy h_held = run(s, held, &st_held), h_released = run(s, released, &st_released);
    REQUIRE(st_held.guard_releases == 0);
    REQUIRE(st_released.guard_releases > 0);
    auto untouched = [](const SurfelHierarchy& h, double ratio) {
      std::vector<uint32_t> cut;
      cutAfterCollapses(cut, h, collapsesForCount(h, size_t(std::lround(ratio * h.leaf_count))));
      size_t leaves = 0;
      for (uint32_t n : cut) leaves += n < h.leaf_count;
      return double(leaves) / double(cut.size());
    };
    // Measured: 70% -> 48% of the 20% cut are input surfels; geo rms 35%, 15% and 52% lower.
    REQUIRE(untouched(h_released, 0.2) < 0.8 * untouched(h_held, 0.2));
    for (const double ratio : {0.2, 0.1, 0.05}) {
      SurfelSetError e_held, e_released;
      MetricsOptions mo;
      mo.threads = 1;
      compareSurfelSets(e_held, s, levelCloud(h_held, ratio), mo);
      compareSurfelSets(e_released, s, levelCloud(h_released, ratio), mo);
      INFO("ratio " << ratio << ": geo rms held " << e_held.geo_rms << ", released " << e_released.geo_rms);
      REQUIRE(e_released.geo_rms < 0.95 * e_held.geo_rms);
    }
    // Started later, the release leaves the sequence as it was until the live count falls to
    // the start, and still acts after it. From the first collapse it changes the sequence at
    // 29% of the input (measured), so a start at 20% is a real restriction.
    SimplifyConfig late = released;
    late.guard_release_below = 0.2f;
    SimplifyStats st_late;
    const SurfelHierarchy h_late = run(s, late, &st_late);
    REQUIRE(st_late.guard_releases > 0);
    const size_t before = collapsesForCount(h_held, size_t(0.2 * double(h_held.leaf_count)));
    REQUIRE_FALSE(sameCollapses(h_released, h_held, before));
    REQUIRE(sameCollapses(h_late, h_held, before));
    REQUIRE_FALSE(bitIdentical(h_late, h_held));
    // Measured: geo rms at 5% 23% lower (at 10% and 2% within 0.5%).
    SurfelSetError e_held, e_late;
    MetricsOptions mo;
    mo.threads = 1;
    compareSurfelSets(e_held, s, levelCloud(h_held, 0.05), mo);
    compareSurfelSets(e_late, s, levelCloud(h_late, 0.05), mo);
    CAPTURE(e_held.geo_rms, e_late.geo_rms);
    REQUIRE(e_late.geo_rms < 0.9 * e_held.geo_rms);
    REQUIRE(defaultSimplifyConfig().guard_release == 0.5f);
    REQUIRE(defaultSimplifyConfig().guard_release_below == 0.1f);
    REQUIRE(literalSimplifyConfig().guard_release == 0.f);
  }
  SECTION("a forced merge takes only the members aligned with its owner") {
    // The cube of the coverage-guard section: below 49 live surfels every neighborhood spans a
    // crease or a corner, so each merge left crosses the guard. One whose disk would turn more
    // than 90 degrees from a leaf merges only the owner and the members closest to its normal
    // instead of folding faces together.
    const SurfelCloud cube = test::makeCube(20, 1.f);
    SimplifyConfig narrow = cfgWith(CollapseOrder::Cost), whole = narrow;
    whole.forced_merge_deg = 0.f;
    SimplifyStats st_narrow, st_whole;
    const SurfelHierarchy h_narrow = run(cube, narrow, &st_narrow), h_whole = run(cube, whole, &st_whole);
    REQUIRE(defaultSimplifyConfig().forced_merge_deg == 90.f);
    REQUIRE(literalSimplifyConfig().forced_merge_deg == 0.f);
    REQUIRE(st_whole.forced_merges > 0);
    REQUIRE(st_whole.narrowed_merges == 0);
    REQUIRE(st_narrow.narrowed_merges > 0);
    REQUIRE(st_narrow.narrowed_merges <= st_narrow.forced_merges);
    // The same sequence until a forced merge whose disk would bend by more than 90 degrees; the
    // narrowed one takes fewer members there.
    size_t first = 0;
    while (first < h_whole.collapseCount() && sameCollapses(h_narrow, h_whole, first + 1)) ++first;
    REQUIRE(first < h_whole.collapseCount());
    const uint32_t node = uint32_t(h_whole.leaf_count + first);
    CAPTURE(first, leafConeDeg(h_whole, node), leafConeDeg(h_narrow, node));
    REQUIRE(leafConeDeg(h_whole, node) > 90.0);  // measured: 94.8 (step 697)
    REQUIRE(leafConeDeg(h_narrow, node) <= 90.0);
    REQUIRE(h_narrow.childCount(node) < h_whole.childCount(node));
    // At 1% (24 disks), measured: whole coverage 0.980, geo rms 2.27e-2; the default (90
    // degrees) 0.980, 2.17e-2; a limit at the guard's 60 degrees, which narrows the merges
    // across an edge too, 0.986, 1.58e-2.
    SimplifyConfig at_guard = narrow;
    at_guard.forced_merge_deg = 60.f;
    const SurfelHierarchy h_at_guard = run(cube, at_guard);
    SurfelSetError e_narrow, e_whole, e_at_guard;
    MetricsOptions mo;
    mo.threads = 1;
    compareSurfelSets(e_narrow, cube, levelCloud(h_narrow, 0.01), mo);
    compareSurfelSets(e_whole, cube, levelCloud(h_whole, 0.01), mo);
    compareSurfelSets(e_at_guard, cube, levelCloud(h_at_guard, 0.01), mo);
    CAPTURE(e_whole.coverage, e_narrow.coverage, e_at_guard.coverage, e_whole.geo_rms, e_narrow.geo_rms,
            e_at_guard.geo_rms);
    REQUIRE(e_narrow.coverage >= e_whole.coverage);
    REQUIRE(e_narrow.geo_rms < e_whole.geo_rms);
    REQUIRE(e_at_guard.coverage > e_whole.coverage);
    REQUIRE(e_at_guard.geo_rms < 0.8 * e_whole.geo_rms);
    // Only while more than 1% of the input is live (forced_merge_above): above the 1% level the
    // merges are whole again, so the forest's top keeps its fan-out for the runtime's small cuts.
    REQUIRE(defaultSimplifyConfig().forced_merge_above == 0.01f);
    SimplifyConfig to_roots = narrow;
    to_roots.forced_merge_above = 0.f;
    SimplifyStats st_to_roots;
    const SurfelHierarchy h_to_roots = run(cube, to_roots, &st_to_roots);
    REQUIRE(st_to_roots.narrowed_merges > st_narrow.narrowed_merges);
    size_t below = 0;  // collapses until at most 1% is live
    for (size_t live = cube.size(); live > cube.size() / 100; ++below)
      live -= h_narrow.childCount(uint32_t(h_narrow.leaf_count + below)) - 1;
    REQUIRE(sameCollapses(h_to_roots, h_narrow, below));
    auto fanOutAfter = [](const SurfelHierarchy& h, size_t from) {  // mean children per collapse
      size_t children = 0;
      for (size_t k = from; k < h.collapseCount(); ++k) children += h.childCount(uint32_t(h.leaf_count + k));
      return double(children) / double(h.collapseCount() - from);
    };
    CAPTURE(below, fanOutAfter(h_narrow, below), fanOutAfter(h_to_roots, below));
    REQUIRE(fanOutAfter(h_narrow, below) > fanOutAfter(h_to_roots, below));  // measured: 2.92, 2.28
  }
  SECTION("two runs give bit-identical hierarchies, for any thread count") {
    const SurfelCloud s = stripedCube();
    for (const float release : {0.f, 0.5f, 1.f}) {  // the guard release's queue too
      SimplifyConfig c = cfgWith(CollapseOrder::Cost);
      c.guard_release = release;
      if (release == 1.f) c.guard_release_below = 1.f;
      const SurfelHierarchy a = run(s, c), b = run(s, c);
      c.threads = 2;
      const SurfelHierarchy t2 = run(s, c);
      c.threads = 0;
      const SurfelHierarchy t0 = run(s, c);
      REQUIRE(bitIdentical(a, b));
      REQUIRE(bitIdentical(a, t2));
      REQUIRE(bitIdentical(a, t0));
    }
  }
  SECTION("the seed fixes the Random order and the Eq. 9 samples") {
    const SurfelCloud s = stripedCube();
    SimplifyConfig c = cfgWith(CollapseOrder::Random);
    const SurfelHierarchy a = run(s, c), b = run(s, c);
    c.seed = 2;
    const SurfelHierarchy other = run(s, c);
    REQUIRE(bitIdentical(a, b));
    REQUIRE_FALSE(bitIdentical(a, other));
  }
  SECTION("a geometry-only input uses normals only: alpha changes nothing and no color is sampled") {
    SurfelCloud s = test::makeTorus(60, 24, 1.f, 0.3f);
    s.has_color = false;
    SimplifyStats st;
    const SurfelHierarchy a = run(s, cfgWith(CollapseOrder::Cost, 0.f), &st);
    const SurfelHierarchy b = run(s, cfgWith(CollapseOrder::Cost, 1.f));
    REQUIRE(bitIdentical(a, b));
    REQUIRE(st.eq9_samples == 0);
    REQUIRE_FALSE(a.surfels.has_color);
    for (size_t i = 0; i < a.surfels.colors.size(); ++i) REQUIRE(a.surfels.colors[i] == Approx(kNeutralLinearGray));
  }
  SECTION("the statistics count what happened") {
    const SurfelCloud s = stripedCube();
    SimplifyStats st;
    const SurfelHierarchy h = run(s, cfgWith(CollapseOrder::Cost), &st);
    REQUIRE(st.collapses == h.collapseCount());
    REQUIRE(st.removed_members == h.children.size());
    REQUIRE(st.eq9_hits <= st.eq9_samples);
    REQUIRE(st.eq9_samples > 0);
    REQUIRE(st.roots == liveCountAfter(h, h.collapseCount()));
    REQUIRE(st.color_normalizer > 0.f);
    REQUIRE(st.peak_working_bytes > 0);
    REQUIRE(st.hierarchy_bytes > 0);
  }
  SECTION("all input colors equal: the color normalizer is 0 and g plays no part") {
    const SurfelCloud s = test::makeCube(12, 1.f);  // neutral gray everywhere
    SimplifyStats st;
    run(s, cfgWith(CollapseOrder::Cost), &st);
    REQUIRE(st.color_normalizer == 0.f);
  }
}

TEST_CASE("simplify: the plane of the disks on a noisy scan", "[simplify]") {
  // A flat scan whose centers carry depth noise (heights uniform in +-0.3 spacing), normals
  // facing +z as a scanner's smoothed estimate would: the centers' plane of a few members
  // follows the noise, the disks' plane much less.
  SurfelCloud s;
  uint64_t state = 7;
  for (int j = 0; j < 48; ++j)
    for (int i = 0; i < 48; ++i) {
      const double u = double(splitMix64(state) >> 11) * 0x1.0p-53;
      test::pushSurfel(s, float(i), float(j), float(0.6 * u - 0.3), 0, 0, 1, 0.8f);
    }
  SimplifyConfig centers = cfgWith(CollapseOrder::Cost), disks = centers;
  REQUIRE_FALSE(defaultSimplifyConfig().plane_of_disks);
  disks.plane_of_disks = true;
  const SurfelHierarchy h_centers = run(s, centers), h_disks = run(s, disks);
  // Mean angle of the merged disks' normals from the plane's, over the cut at `ratio`.
  auto meanTilt = [](const SurfelHierarchy& h, double ratio) {
    std::vector<uint32_t> cut;
    cutAfterCollapses(cut, h, collapsesForCount(h, size_t(std::lround(ratio * h.leaf_count))));
    double sum = 0;
    size_t merged = 0;
    for (uint32_t n : cut) {
      if (n < h.leaf_count) continue;
      sum += std::acos(std::min(1.0, double(h.surfels.normals[3 * n + 2]))) * 180.0 / 3.14159265358979323846;
      ++merged;
    }
    return merged ? sum / double(merged) : 0.0;
  };
  // Measured, mean tilt centers / disks: 12.1 / 7.6 degrees at 20%, 11.1 / 7.1 at 10%, 5.0 / 3.0
  // at 5%. The geometric error, measured against the noisy centers themselves, which the
  // centers' plane follows: 3-5% higher with the disks; coverage 1.0 either way.
  MetricsOptions mo;
  mo.threads = 1;
  for (const double ratio : {0.2, 0.1, 0.05}) {
    SurfelSetError e_centers, e_disks;
    compareSurfelSets(e_centers, s, levelCloud(h_centers, ratio), mo);
    compareSurfelSets(e_disks, s, levelCloud(h_disks, ratio), mo);
    CAPTURE(ratio, meanTilt(h_centers, ratio), meanTilt(h_disks, ratio), e_centers.coverage, e_disks.coverage,
            e_centers.geo_rms, e_disks.geo_rms);
    REQUIRE(meanTilt(h_disks, ratio) < 0.7 * meanTilt(h_centers, ratio));
    REQUIRE(e_disks.coverage >= e_centers.coverage);
    REQUIRE(e_disks.geo_rms < 1.1 * e_centers.geo_rms);
  }
}

TEST_CASE("simplify: forced merges that begin early are narrowed to the guard's angle", "[simplify]") {
  // A flat scan whose estimated normals scatter up to 75 degrees around the plane's (as a depth
  // camera's do): merges cross the coverage guard long before the coarsest levels.
  SurfelCloud noisy;
  uint64_t state = 11;
  auto uniform = [&] { return double(splitMix64(state) >> 11) * 0x1.0p-53; };
  for (int j = 0; j < 48; ++j)
    for (int i = 0; i < 48; ++i) {
      const double tilt = 75.0 * 3.14159265358979323846 / 180.0 * uniform(), turn = 6.283185307179586 * uniform();
      test::pushSurfel(noisy, float(i), float(j), 0.f, float(std::sin(tilt) * std::cos(turn)),
                       float(std::sin(tilt) * std::sin(turn)), float(std::cos(tilt)), 0.8f);
    }
  SimplifyConfig def = cfgWith(CollapseOrder::Cost), never = def, at_guard = def;
  REQUIRE(defaultSimplifyConfig().early_forced_above == 0.2f);
  REQUIRE(def.forced_merge_deg == 90.f);
  never.early_forced_above = 1.f;
  at_guard.forced_merge_deg = 60.f;
  at_guard.early_forced_above = 1.f;
  SimplifyStats st_def, st_never;
  const SurfelHierarchy h_def = run(noisy, def, &st_def), h_never = run(noisy, never, &st_never);
  const SurfelHierarchy h_at_guard = run(noisy, at_guard);
  CAPTURE(st_def.first_forced_live, st_def.forced_merges, st_never.forced_merges);
  REQUIRE(st_def.early_forced);
  REQUIRE_FALSE(st_never.early_forced);
  REQUIRE(st_def.first_forced_live > noisy.size() / 5);
  REQUIRE(st_never.first_forced_live == st_def.first_forced_live);  // the same sequence up to it
  // From the first forced merge on, the limit is the guard's: the hierarchy of a 60 degree limit.
  REQUIRE(bitIdentical(h_def, h_at_guard));
  REQUIRE_FALSE(bitIdentical(h_def, h_never));
  // It keeps the surface covered where the 90 degree limit lets disks turn away from their
  // samples. Measured coverage, default / 90 degrees throughout: 0.905 / 0.843 at 20%, 0.890 /
  // 0.817 at 10%, 0.866 / 0.814 at 5% (the first forced merge at 1,573 of 2,304 live).
  MetricsOptions mo;
  mo.threads = 1;
  for (const double ratio : {0.2, 0.1, 0.05}) {
    SurfelSetError e_def, e_never;
    compareSurfelSets(e_def, noisy, levelCloud(h_def, ratio), mo);
    compareSurfelSets(e_never, noisy, levelCloud(h_never, ratio), mo);
    CAPTURE(ratio, e_def.coverage, e_never.coverage, e_def.geo_rms, e_never.geo_rms);
    REQUIRE(e_def.coverage > e_never.coverage + 0.03);
  }
  // A clean shape's forced merges come at its coarsest levels: the cube's below 49 of 2,400
  // surfels. Nothing changes there.
  const SurfelCloud cube = test::makeCube(20, 1.f);
  SimplifyStats st_cube;
  const SurfelHierarchy h_cube = run(cube, def, &st_cube);
  CAPTURE(st_cube.first_forced_live);
  REQUIRE(st_cube.forced_merges > 0);
  REQUIRE_FALSE(st_cube.early_forced);
  REQUIRE(st_cube.first_forced_live < cube.size() / 20);
  REQUIRE(bitIdentical(h_cube, run(cube, never)));
}

TEST_CASE("simplify: the size guard stops the disk runaway on real models", "[simplify][data]") {
  // Where the coverage guard has deferred the curved neighborhoods (the Duck: eyes, beak, tail)
  // or the cost sees little curvature (sven's torso at alpha 0.75), flat representatives were
  // merged again and again into disks ten and more times the rms radius, which stand off the
  // surface (docs/algorithm.md "Size guard"). Checked at the 5% level, where it showed.
  struct Case {
    const char* file;
    float alpha;
  };
  for (const Case c : {Case{"duck/Duck.glb", 0.5f}, Case{"standardcyborg_sven/Expected.ply", 0.75f}}) {
    FAS_REQUIRE_DATA(c.file);
    INFO(c.file);
    InputModel model;
    ReadReport read;
    std::string error;
    REQUIRE(readModel(test::dataPath(c.file), ReadOptions{}, model, read, error));
    SurfelCloud cloud;
    SurfelizeReport report;
    surfelize(cloud, report, model, SurfelizeOptions());
    SimplifyConfig on = cfgWith(CollapseOrder::Cost), off = on;
    on.alpha = off.alpha = c.alpha;
    // The guard alone: the guard release (on by default, below 10%) ends the Duck's runaway by
    // itself, and then the two are equal there.
    on.guard_release = off.guard_release = 0.f;
    off.size_guard = 0.f;
    SimplifyStats st_on;
    const SurfelHierarchy h_on = run(cloud, on, &st_on), h_off = run(cloud, off);
    REQUIRE(st_on.size_deferrals > 0);
    MetricsOptions mo;
    mo.threads = 1;
    SurfelSetError e_on, e_off;
    compareSurfelSets(e_on, cloud, levelCloud(h_on, 0.05), mo);
    compareSurfelSets(e_off, cloud, levelCloud(h_off, 0.05), mo);
    CAPTURE(e_on.geo_rms, e_off.geo_rms, e_on.color_rmse, e_off.color_rmse, e_on.coverage);
    REQUIRE(e_on.geo_rms < 0.9 * e_off.geo_rms);
    REQUIRE(e_on.color_rmse < 1.02 * e_off.color_rmse);
    REQUIRE(e_on.coverage >= 0.995);
  }
}

TEST_CASE("simplify: the guard release keeps the Duck's 5% level from running away", "[simplify][data]") {
  // The Duck's detailed head spans more than the coverage guard's angle everywhere: held back,
  // it stays at full resolution while the body is merged into large disks (at 5%, geo rms
  // 3.4 times the 10% level's). With guard_release 0.5 the head merges once the body's disks
  // have grown to twice its own (measured: 5% geo rms 2.60e-3 -> 1.02e-3, 20% and 10% 6% and
  // 12% lower, coverage >= 0.9956 down to 1%). The default starts it below 10% of the input:
  // the 20% and 10% levels are the held ones, the 5% level still gets the fix (1.05e-3).
  FAS_REQUIRE_DATA("duck/Duck.glb");
  InputModel model;
  ReadReport read;
  std::string error;
  REQUIRE(readModel(test::dataPath("duck/Duck.glb"), ReadOptions{}, model, read, error));
  SurfelCloud cloud;
  SurfelizeReport report;
  surfelize(cloud, report, model, SurfelizeOptions());
  const SimplifyConfig defaults = cfgWith(CollapseOrder::Cost);
  SimplifyConfig held = defaults, released = defaults;
  held.guard_release = 0.f;
  released.guard_release_below = 1.f;
  SimplifyStats st_released, st_default;
  const SurfelHierarchy h_held = run(cloud, held), h_released = run(cloud, released, &st_released);
  const SurfelHierarchy h_default = run(cloud, defaults, &st_default);
  REQUIRE(st_released.guard_releases > 0);
  REQUIRE(st_default.guard_releases > 0);
  MetricsOptions mo;
  mo.threads = 1;
  for (const double ratio : {0.2, 0.1, 0.05, 0.02, 0.01}) {
    SurfelSetError e_held, e_released, e_default;
    compareSurfelSets(e_held, cloud, levelCloud(h_held, ratio), mo);
    compareSurfelSets(e_released, cloud, levelCloud(h_released, ratio), mo);
    compareSurfelSets(e_default, cloud, levelCloud(h_default, ratio), mo);
    CAPTURE(ratio, e_held.geo_rms, e_released.geo_rms, e_default.geo_rms, e_released.coverage, e_default.coverage);
    REQUIRE(e_released.coverage >= 0.995);
    REQUIRE(e_default.coverage >= 0.995);
    if (ratio >= 0.05) REQUIRE(e_released.geo_rms < (ratio == 0.05 ? 0.6 : 1.0) * e_held.geo_rms);
    if (ratio >= 0.1) {  // the default's finer levels are the held ones
      REQUIRE(e_default.geo_rms == e_held.geo_rms);
      REQUIRE(e_default.color_rmse == e_held.color_rmse);
    }
    if (ratio == 0.05) REQUIRE(e_default.geo_rms < 0.6 * e_held.geo_rms);
  }
}

TEST_CASE("simplify: narrowed forced merges keep Spot and the Duck covered down to 1%", "[simplify][data]") {
  // Below about 2% of Spot (500 disks for the whole cow) every neighborhood left spans more
  // than the coverage guard's 60 degrees, so the last merges cross it. Whole, they fold legs,
  // ears and horns into disks that miss their back sides: coverage at 1% 0.986-0.996 by alpha
  // (docs/algorithm.md "Narrow forced merges"). Narrowed, every alpha keeps 0.996 and more.
  FAS_REQUIRE_DATA("spot/spot_triangulated.obj");
  FAS_REQUIRE_DATA("duck/Duck.glb");
  auto load = [](const char* file, const char* texture) {
    InputModel model;
    ReadReport read;
    std::string error;
    ReadOptions options;
    if (texture) options.texture_path = test::dataPath(texture);
    REQUIRE(readModel(test::dataPath(file), options, model, read, error));
    SurfelCloud cloud;
    SurfelizeReport report;
    surfelize(cloud, report, model, SurfelizeOptions());
    return cloud;
  };
  const SurfelCloud spot = load("spot/spot_triangulated.obj", "spot/spot_texture.png");
  const SurfelCloud duck = load("duck/Duck.glb", nullptr);
  MetricsOptions mo;
  mo.threads = 1;
  auto errorsAt = [&](const SurfelCloud& cloud, const SurfelHierarchy& h, double ratio) {
    SurfelSetError e;
    compareSurfelSets(e, cloud, levelCloud(h, ratio), mo);
    return e;
  };
  for (const float alpha : {0.f, 0.25f, 0.5f, 0.75f, 1.f}) {
    const SurfelHierarchy h = run(spot, cfgWith(CollapseOrder::Cost, alpha));
    for (const double ratio : {0.02, 0.01}) {
      const SurfelSetError e = errorsAt(spot, h, ratio);
      INFO("Spot, alpha " << alpha << ", ratio " << ratio << ": coverage " << e.coverage);
      REQUIRE(e.coverage >= 0.995);
    }
  }
  // Alpha 0, where whole forced merges did worst (measured: Spot 0.986 -> 0.9989 at 1%, geo rms
  // 12% lower; the Duck 0.990 -> 0.9993).
  for (const bool is_spot : {true, false}) {
    const SurfelCloud& cloud = is_spot ? spot : duck;
    SimplifyConfig narrow = cfgWith(CollapseOrder::Cost, 0.f), whole = narrow;
    whole.forced_merge_deg = 0.f;
    const SurfelSetError e_narrow = errorsAt(cloud, run(cloud, narrow), 0.01);
    const SurfelSetError e_whole = errorsAt(cloud, run(cloud, whole), 0.01);
    INFO((is_spot ? "Spot" : "the Duck") << ": coverage whole " << e_whole.coverage << ", narrow "
                                         << e_narrow.coverage);
    REQUIRE(e_whole.coverage < 0.995);
    REQUIRE(e_narrow.coverage >= 0.995);
    if (is_spot) REQUIRE(e_narrow.geo_rms < 0.9 * e_whole.geo_rms);
  }
}

TEST_CASE("simplify: early forced merges keep the office scan covered", "[simplify][data]") {
  // The Kinect frame's estimated normals scatter so much that merges cross the coverage guard
  // from about a third of the input on. Narrowed to the guard's angle from there, its levels
  // cover 99% of the surface; at 90 degrees 98% (docs/algorithm.md "Early forced merges").
  FAS_REQUIRE_DATA("pcl_office1/office1.pcd");
  InputModel model;
  ReadReport read;
  std::string error;
  REQUIRE(readModel(test::dataPath("pcl_office1/office1.pcd"), ReadOptions(), model, read, error));
  SurfelCloud cloud;
  SurfelizeReport report;
  surfelize(cloud, report, model, SurfelizeOptions());
  REQUIRE(report.viewpoint_from_model);
  SimplifyConfig def = cfgWith(CollapseOrder::Cost), never = def;
  def.threads = never.threads = 0;
  never.early_forced_above = 1.f;
  SimplifyStats st_def, st_never;
  const SurfelHierarchy h_def = run(cloud, def, &st_def), h_never = run(cloud, never, &st_never);
  CAPTURE(st_def.first_forced_live, cloud.size());
  REQUIRE(st_def.early_forced);
  REQUIRE(st_def.first_forced_live > cloud.size() / 4);  // measured: 84,082 of 254,456
  MetricsOptions mo;
  mo.threads = 0;
  for (const double ratio : {0.2, 0.01}) {
    SurfelSetError e_def, e_never;
    compareSurfelSets(e_def, cloud, levelCloud(h_def, ratio), mo);
    compareSurfelSets(e_never, cloud, levelCloud(h_never, ratio), mo);
    CAPTURE(ratio, e_def.coverage, e_never.coverage, e_def.geo_rms, e_never.geo_rms);
    // Measured: coverage 0.9914 / 0.9822 at 20%, 0.9926 / 0.9841 at 1%; geo rms 9% and 5% lower.
    REQUIRE(e_def.coverage >= 0.99);
    REQUIRE(e_def.coverage > e_never.coverage + 0.005);
    REQUIRE(e_def.geo_rms < e_never.geo_rms);
  }
}
