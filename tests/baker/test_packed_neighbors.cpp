#include <catch2/catch.hpp>

#include <algorithm>
#include <utility>
#include <vector>

#include "common/synthetic.h"
#include "fas/baker/packed_neighbors.h"

using namespace fas;

namespace {

std::vector<uint32_t> unpacked(const PackedNeighborLists& p, uint32_t i) {
  std::vector<uint32_t> out;
  p.forEach(i, [&](uint32_t j) { out.push_back(j); });
  return out;
}

// Owners with hand-made lists (neighbor ids need not be owners here: the codec takes any id).
NeighborLists handMade(const std::vector<std::vector<uint32_t>>& lists) {
  NeighborLists nl;
  for (const auto& l : lists) {
    nl.begin.push_back(nl.list.size());
    nl.count.push_back(static_cast<uint32_t>(l.size()));
    nl.list.insert(nl.list.end(), l.begin(), l.end());
  }
  return nl;
}

}  // namespace

TEST_CASE("queryAllNeighborsPacked", "[neighbors]") {
  SECTION("equals brute force on random disks of mixed radii, including huge ones") {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const SurfelCloud s = test::mixedDisks(9000, seed);  // three chunks of the search
      PackedNeighborLists fast;
      queryAllNeighborsPacked(fast, s.positions.data(), s.radii.data(), s.size(), 2);
      NeighborLists slow;
      buildNeighborListsBruteForce(slow, s);
      REQUIRE(fast.size() == s.size());
      for (uint32_t i = 0; i < s.size(); ++i) {
        INFO("seed " << seed << ", owner " << i);
        REQUIRE(fast.count[i] == slow.count[i]);
        const std::vector<uint32_t> l = unpacked(fast, i);
        REQUIRE(std::equal(l.begin(), l.end(), slow.of(i), slow.of(i) + slow.count[i]));
      }
    }
  }
  SECTION("is identical for any thread count, in owner id order, and equals packing the unpacked lists") {
    const SurfelCloud s = test::mixedDisks(30000, 7);  // eight chunks of the search
    PackedNeighborLists one, three, packed;
    queryAllNeighborsPacked(one, s.positions.data(), s.radii.data(), s.size(), 1);
    queryAllNeighborsPacked(three, s.positions.data(), s.radii.data(), s.size(), 3);
    REQUIRE(one.begin == three.begin);
    REQUIRE(one.count == three.count);
    REQUIRE(one.bytes == three.bytes);
    NeighborLists unpacked_lists;
    buildNeighborListsBruteForce(unpacked_lists, s);
    packNeighborLists(packed, std::move(unpacked_lists), 1);
    REQUIRE(one.begin == packed.begin);
    REQUIRE(one.count == packed.count);
    REQUIRE(one.bytes == packed.bytes);
  }
  SECTION("an empty set and a single disk") {
    PackedNeighborLists p;
    queryAllNeighborsPacked(p, nullptr, nullptr, 0, 1);
    REQUIRE(p.size() == 0);
    SurfelCloud one;
    test::pushSurfel(one, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 1.f);
    queryAllNeighborsPacked(p, one.positions.data(), one.radii.data(), 1, 1);
    REQUIRE(p.count == std::vector<uint32_t>{0});
    REQUIRE(unpacked(p, 0).empty());
  }
}

TEST_CASE("packNeighborLists", "[neighbors]") {
  SECTION("round-trips lists below and above the owner, varint boundaries and the full id range") {
    const std::vector<std::vector<uint32_t>> lists = {
        {1, 2, 129, 130, 16514, 16515},       // owner 0: gaps 0, 0, 126, 0, 16383, 0
        {0, 2},                               // owner 1: first neighbor below the owner
        {},                                   // owner 2: no neighbor
        {0, 0x7fffffffu, 0xffffffffu},        // owner 3: gaps of 2^31 and more (5-byte varints)
        {4, 0xfffffffeu},                     // owner 4: its own id first (a codec corner case)
    };
    PackedNeighborLists p;
    packNeighborLists(p, handMade(lists), 1);
    REQUIRE(p.size() == lists.size());
    for (uint32_t i = 0; i < lists.size(); ++i) {
      INFO("owner " << i);
      REQUIRE(p.count[i] == lists[i].size());
      REQUIRE(unpacked(p, i) == lists[i]);
    }
    // Sizes: owner 0 is 1 + 1 + 1 + 1 + 2 + 1 bytes (16383 needs two), owner 1 two bytes.
    REQUIRE(p.begin[1] - p.begin[0] == 7);
    REQUIRE(p.begin[2] - p.begin[1] == 2);
    REQUIRE(p.begin[3] == p.begin[2]);
  }
  SECTION("round-trips real neighbor lists, identically for any thread count") {
    test::Rng rng(11);
    SurfelCloud s;
    for (int i = 0; i < 150000; ++i)
      test::pushSurfel(s, rng.uniform(), rng.uniform(), rng.uniform(), 0.f, 0.f, 1.f, rng.uniform(0.002f, 0.01f));
    NeighborLists reference, a, b;
    buildNeighborLists(reference, s, 1);
    a = reference;
    b = reference;
    PackedNeighborLists one, three;
    packNeighborLists(one, std::move(a), 1);
    packNeighborLists(three, std::move(b), 3);
    REQUIRE(one.begin == three.begin);
    REQUIRE(one.count == three.count);
    REQUIRE(one.bytes == three.bytes);
    size_t entries = 0;
    for (uint32_t i = 0; i < s.size(); ++i) {
      const std::vector<uint32_t> l = unpacked(one, i);
      REQUIRE(std::equal(l.begin(), l.end(), reference.of(i), reference.of(i) + reference.count[i]));
      entries += l.size();
    }
    REQUIRE(entries == reference.list.size());
    REQUIRE(one.bytes.size() < 4 * entries);  // smaller than the uint32 lists even in random id order
  }
  SECTION("an empty set of lists") {
    PackedNeighborLists p;
    packNeighborLists(p, NeighborLists{}, 1);
    REQUIRE(p.size() == 0);
    REQUIRE(p.bytes.empty());
  }
}
