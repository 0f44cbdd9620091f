#include <catch2/catch.hpp>

#include <algorithm>
#include <numeric>

#include "common/synthetic.h"
#include "fas/baker/knn.h"

namespace {

std::vector<float> randomPoints(size_t n, uint64_t seed, bool quantized) {
  fas::test::Rng rng(seed);
  std::vector<float> p(3 * n);
  // Quantized coordinates create many exactly equal distances: the tie rule is then exercised.
  for (float& x : p) x = quantized ? float(int(rng.uniform() * 8.f)) : rng.uniform(-1.f, 1.f);
  return p;
}

// Brute force: all other points sorted by (squared distance, index).
std::vector<uint32_t> bruteForce(const std::vector<float>& p, size_t i, uint32_t k) {
  const size_t n = p.size() / 3;
  std::vector<std::pair<float, uint32_t>> all;
  for (size_t j = 0; j < n; ++j) {
    if (j == i) continue;
    const float dx = p[3 * j] - p[3 * i], dy = p[3 * j + 1] - p[3 * i + 1], dz = p[3 * j + 2] - p[3 * i + 2];
    all.push_back({dx * dx + dy * dy + dz * dz, uint32_t(j)});
  }
  std::sort(all.begin(), all.end());
  std::vector<uint32_t> out;
  for (uint32_t j = 0; j < k && j < all.size(); ++j) out.push_back(all[j].second);
  return out;
}

}  // namespace

TEST_CASE("knnAll") {
  std::vector<uint32_t> nbr;
  std::vector<float> d2;

  SECTION("neighbors equal brute force, ties broken by index") {
    // Every point: each query's search starts from a bound taken from the one before it.
    for (bool quantized : {false, true})
      for (uint32_t want : {12u, 48u, 144u}) {  // 144: past the local buffer (the widened normals)
        const std::vector<float> p = randomPoints(1500, quantized ? 7 : 8, quantized);
        fas::KdTree tree;
        tree.build(p.data(), 1500);
        const uint32_t k = fas::knnAll(nbr, &d2, tree, want, 1);
        REQUIRE(k == want);
        for (size_t i = 0; i < 1500; ++i) {
          const std::vector<uint32_t> expected = bruteForce(p, i, k);
          const std::vector<uint32_t> got(nbr.begin() + i * k, nbr.begin() + (i + 1) * k);
          REQUIRE(got == expected);
          for (uint32_t j = 1; j < k; ++j) REQUIRE(d2[i * k + j - 1] <= d2[i * k + j]);
        }
        std::vector<uint32_t> without_distances;
        fas::knnAll(without_distances, nullptr, tree, want, 1);
        REQUIRE(without_distances == nbr);
      }
  }

  SECTION("the result is identical for any thread count") {
    const std::vector<float> p = randomPoints(20000, 9, false);
    fas::KdTree tree;
    tree.build(p.data(), 20000);
    std::vector<uint32_t> nbr4;
    std::vector<float> d4;
    fas::knnAll(nbr, &d2, tree, 8, 1);
    fas::knnAll(nbr4, &d4, tree, 8, 4);
    REQUIRE(nbr == nbr4);
    REQUIRE(d2 == d4);
  }

  SECTION("knnEach visits the selected points with knnAll's rows, for any thread count") {
    const std::vector<float> p = randomPoints(3000, 10, false);
    fas::KdTree tree;
    tree.build(p.data(), 3000);
    const uint32_t k = fas::knnAll(nbr, &d2, tree, 20, 1);
    std::vector<uint8_t> select(3000);
    for (size_t i = 0; i < 3000; ++i) select[i] = i % 3 == 1;
    for (uint32_t threads : {1u, 3u}) {
      std::vector<uint32_t> rows(nbr.size(), fas::kNoPoint);
      std::vector<float> dists(nbr.size(), -1.f);
      std::vector<uint8_t> visits(3000, 0);  // each i is visited by one worker only
      REQUIRE(fas::knnEach(tree, 20, select.data(), threads, [&](uint32_t i, const uint32_t* r, const float* dd) {
                ++visits[i];
                std::copy(r, r + k, rows.begin() + size_t(i) * k);
                std::copy(dd, dd + k, dists.begin() + size_t(i) * k);
              }) == k);
      for (size_t i = 0; i < 3000; ++i) {
        REQUIRE(visits[i] == select[i]);
        if (!select[i]) continue;
        REQUIRE(std::equal(rows.begin() + i * k, rows.begin() + (i + 1) * k, nbr.begin() + i * k));
        REQUIRE(std::equal(dists.begin() + i * k, dists.begin() + (i + 1) * k, d2.begin() + i * k));
      }
    }
  }

  SECTION("fewer points than k gives every other point") {
    const std::vector<float> p = randomPoints(5, 10, false);
    fas::KdTree tree;
    tree.build(p.data(), 5);
    REQUIRE(fas::knnAll(nbr, &d2, tree, 16) == 4);
    REQUIRE(nbr.size() == 20);
    for (uint32_t i = 0; i < 5; ++i) {
      std::vector<uint32_t> row(nbr.begin() + 4 * i, nbr.begin() + 4 * i + 4);
      REQUIRE(std::find(row.begin(), row.end(), i) == row.end());
    }
  }

  SECTION("coincident points are each other's nearest at distance zero, lowest indices first") {
    // 30,000 points at one place (a scan's duplicate pixels) plus one far away: the queries must
    // not scan the whole cluster each (this section would then take minutes).
    const size_t dup = 30000;
    std::vector<float> p(3 * dup, 0.5f);
    p.push_back(2.f);
    p.push_back(2.f);
    p.push_back(2.f);
    fas::KdTree tree;
    tree.build(p.data(), dup + 1);
    REQUIRE(fas::knnAll(nbr, &d2, tree, 3) == 3);
    REQUIRE(nbr[0] == 1);
    REQUIRE(nbr[1] == 2);
    REQUIRE(nbr[2] == 3);
    REQUIRE(d2[0] == 0.f);
    REQUIRE(nbr[3 * 5] == 0);
    REQUIRE(nbr[3 * 5 + 1] == 1);
    REQUIRE(nbr[3 * 5 + 2] == 2);
    REQUIRE(nbr[3 * dup] == 0);  // the far point's nearest: the lowest indices of the cluster
    REQUIRE(nbr[3 * dup + 2] == 2);
  }

  SECTION("an empty or single point set has no neighbors") {
    fas::KdTree tree;
    tree.build(nullptr, 0);
    REQUIRE(fas::knnAll(nbr, &d2, tree, 8) == 0);
    const float one[3] = {1, 2, 3};
    tree.build(one, 1);
    REQUIRE(fas::knnAll(nbr, &d2, tree, 8) == 0);
    REQUIRE(nbr.empty());
  }
}

TEST_CASE("KdTree::nearest") {
  const std::vector<float> p = randomPoints(3000, 11, false);
  fas::KdTree tree;
  tree.build(p.data(), 3000);

  SECTION("a query away from the points matches brute force") {
    const float q[3] = {1.5f, -0.2f, 0.3f};
    uint32_t idx[10];
    REQUIRE(tree.nearest(idx, nullptr, q, 10) == 10);
    std::vector<std::pair<float, uint32_t>> all;
    for (uint32_t j = 0; j < 3000; ++j) {
      const float dx = p[3 * j] - q[0], dy = p[3 * j + 1] - q[1], dz = p[3 * j + 2] - q[2];
      all.push_back({dx * dx + dy * dy + dz * dz, j});
    }
    std::sort(all.begin(), all.end());
    for (int j = 0; j < 10; ++j) REQUIRE(idx[j] == all[size_t(j)].second);
  }

  SECTION("large k beyond the local buffer works") {
    const float q[3] = {0, 0, 0};
    std::vector<uint32_t> idx(100);
    REQUIRE(tree.nearest(idx.data(), nullptr, q, 100) == 100);
    std::vector<uint32_t> sorted = idx;
    std::sort(sorted.begin(), sorted.end());
    REQUIRE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end());
  }
}
