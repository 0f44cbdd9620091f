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
