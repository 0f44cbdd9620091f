#include <catch2/catch.hpp>

#include "common/synthetic.h"
#include "fas/baker/neighbors.h"

using namespace fas;

namespace {

bool sameLists(const NeighborLists& a, const NeighborLists& b) {
  if (a.count != b.count) return false;
  for (size_t i = 0; i < a.count.size(); ++i)
    if (!std::equal(a.of(i), a.of(i) + a.count[i], b.of(i))) return false;
  return true;
}

}  // namespace

TEST_CASE("buildNeighborLists", "[neighbors]") {
  SECTION("equals brute force on random disks of mixed radii, including huge ones") {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const SurfelCloud s = test::mixedDisks(1500, seed);
      NeighborLists fast, slow;
      buildNeighborLists(fast, s, 1);
      buildNeighborListsBruteForce(slow, s);
      REQUIRE(sameLists(fast, slow));
    }
  }
  SECTION("uses the strict relation: touching disks are not neighbors") {
    SurfelCloud s;
    test::pushSurfel(s, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.5f);
    test::pushSurfel(s, 1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.5f);      // |p| = r + r: not neighbors
    test::pushSurfel(s, -0.999f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.5f);  // just inside
    NeighborLists nl;
    buildNeighborLists(nl, s, 1);
    REQUIRE(nl.count == std::vector<uint32_t>{1, 0, 1});
    REQUIRE(nl.of(0)[0] == 2);
    REQUIRE(nl.of(2)[0] == 0);
  }
  SECTION("is identical for any thread count") {
    const SurfelCloud s = test::mixedDisks(20000, 7);
    NeighborLists one, three;
    buildNeighborLists(one, s, 1);
    buildNeighborLists(three, s, 3);
    REQUIRE(one.begin == three.begin);
    REQUIRE(one.count == three.count);
    REQUIRE(one.list == three.list);
  }
  SECTION("handles an empty cloud and a single surfel") {
    NeighborLists nl;
    buildNeighborLists(nl, SurfelCloud{}, 1);
    REQUIRE(nl.count.empty());
    SurfelCloud one;
    test::pushSurfel(one, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 1.f);
    buildNeighborLists(nl, one, 1);
    REQUIRE(nl.count == std::vector<uint32_t>{0});
  }
}

TEST_CASE("SpatialHash", "[neighbors]") {
  SECTION("a dynamic set (erase small disks, insert growing ones) matches brute force") {
    SurfelCloud s = test::mixedDisks(800, 11);
    const uint32_t n0 = uint32_t(s.size());
    // Room for 400 more ids; positions must not move while inserted, so reserve.
    s.reserve(n0 + 400);
    SpatialHash grid;
    grid.init(n0 / 2, suggestedBaseCell(s.radii.data(), n0), n0);  // ids beyond the capacity grow it
    std::vector<uint8_t> in(n0 + 400, 0);
    for (uint32_t i = 0; i < n0; ++i) grid.insert(i, s.positions.data(), s.radii.data()), in[i] = 1;
    test::Rng rng(3);
    for (uint32_t k = 0; k < 400; ++k) {
      // Remove two, add one larger (as a collapse does).
      for (int t = 0; t < 2; ++t) {
        const uint32_t victim = uint32_t(rng.next() % (n0 + k));
        if (in[victim]) grid.erase(victim, s.positions.data()), in[victim] = 0;
      }
      test::pushSurfel(s, rng.uniform(), rng.uniform(), rng.uniform(), 0.f, 0.f, 1.f, rng.uniform(0.01f, 0.6f));
      grid.insert(n0 + k, s.positions.data(), s.radii.data());
      in[n0 + k] = 1;
    }
    std::vector<uint32_t> got;
    for (uint32_t q = 0; q < n0 + 400; q += 7) {
      got.clear();
      grid.query(got, s.positions.data() + 3 * q, s.radii[q], q, s.positions.data(), s.radii.data());
      std::vector<uint32_t> want;
      for (uint32_t j = 0; j < n0 + 400; ++j) {
        if (!in[j] || j == q) continue;
        double d2 = 0;
        for (int a = 0; a < 3; ++a) {
          const double d = double(s.positions[3 * q + a]) - s.positions[3 * j + a];
          d2 += d * d;
        }
        const double sum = double(s.radii[q]) + s.radii[j];
        if (d2 < sum * sum) want.push_back(j);
      }
      REQUIRE(got == want);
    }
  }
}
