#include <catch2/catch.hpp>

#include <algorithm>
#include <vector>

#include "common/synthetic.h"
#include "sort_ids.h"  // internal to the baker (baker/src)

TEST_CASE("sortIds sorts like std::sort") {
  fas::test::Rng rng(11);
  std::vector<uint32_t> scratch;
  // Every length around the network's blocks of eight and the merges' powers of two, with
  // random ids, many duplicates, sorted, reversed and all-equal input.
  for (size_t n = 0; n <= 300; n += (n < 40 ? 1 : 7))
    for (int kind = 0; kind < 5; ++kind) {
      std::vector<uint32_t> v(n);
      for (size_t i = 0; i < n; ++i) {
        const uint32_t r = uint32_t(rng.uniform() * 4294967295.0);
        v[i] = kind == 0 ? r : kind == 1 ? r % 7 : kind == 2 ? uint32_t(i) : kind == 3 ? uint32_t(n - i) : 5u;
      }
      if (kind == 0 && n > 0) v[0] = 0xffffffffu;  // the largest id sorts last
      std::vector<uint32_t> expected = v;
      std::sort(expected.begin(), expected.end());
      fas::sortIds(v.data(), v.size(), scratch);
      INFO("n = " << n << ", kind " << kind);
      REQUIRE(v == expected);
    }
}

TEST_CASE("sortKeys sorts like std::sort") {
  fas::test::Rng rng(12);
  auto key = [&] { return (uint64_t(rng.next()) << 32) ^ uint64_t(rng.next()); };
  // Sizes around the cutoff to std::sort (384) and well past it; keys spread over all bytes,
  // keys that share their top bytes (the weights' float exponents), many equal keys, and a
  // top byte that every key shares but one.
  for (size_t n : {0, 1, 2, 383, 384, 385, 1000, 20000, 100000})
    for (int kind = 0; kind < 4; ++kind) {
      std::vector<uint64_t> v(n);
      for (size_t i = 0; i < n; ++i) {
        const uint64_t k = key();
        v[i] = kind == 0 ? k : kind == 1 ? (0x3a00000000000000ull | (k >> 16)) : kind == 2 ? k % 97 : (k >> 8);
      }
      if (kind == 3 && n > 0) v[n / 2] = ~uint64_t(0);
      std::vector<uint64_t> expected = v;
      std::sort(expected.begin(), expected.end());
      fas::sortKeys(v.data(), v.data() + v.size());
      INFO("n = " << n << ", kind " << kind);
      REQUIRE(v == expected);
    }
}
