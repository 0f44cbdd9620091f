#include <catch2/catch.hpp>

#include <vector>

#include "fas/runtime/hierarchy.h"

using fas::rt::HierarchyView;
using fas::rt::kNoNode;
using fas::rt::Status;

namespace {
// A root (0) with two children (1, 2); node 1 has two leaf children (3, 4). Leaves: 2, 3, 4.
//        0
//       / \
//      1   2
//     / \
//    3   4
struct Tiny {
  std::vector<uint32_t> parent{kNoNode, 0, 0, 1, 1};
  std::vector<uint32_t> first_child{1, 3, 0, 0, 0};
  std::vector<uint32_t> child_count{2, 2, 0, 0, 0};
  std::vector<uint32_t> step{2, 1, 0, 0, 0};
  std::vector<float> error{2.f, 1.f, 0.f, 0.f, 0.f};
  std::vector<float> bounds = std::vector<float>(20, 1.f);
  std::vector<uint8_t> scratch = std::vector<uint8_t>(16);

  HierarchyView view() const {
    HierarchyView v;
    v.version = fas::rt::kHierarchyVersion;
    v.node_count = 5;
    v.leaf_count = 3;
    v.root_count = 1;
    v.parent = parent.data();
    v.first_child = first_child.data();
    v.child_count = child_count.data();
    v.step = step.data();
    v.error = error.data();
    v.bounds = bounds.data();
    return v;
  }
  Status validate() { return fas::rt::validateHierarchy(view(), scratch.data(), scratch.size()); }
};
}  // namespace

TEST_CASE("validateHierarchy") {
  Tiny t;
  SECTION("a well-formed hierarchy is accepted") { REQUIRE(t.validate() == Status::Ok); }
  SECTION("an unknown version is rejected") {
    HierarchyView v = t.view();
    v.version = 99;
    REQUIRE(fas::rt::validateHierarchy(v, t.scratch.data(), t.scratch.size()) == Status::WrongVersion);
  }
  SECTION("a child index out of range is rejected") {
    t.first_child[1] = 4;
    REQUIRE(t.validate() == Status::IndexOutOfRange);
  }
  SECTION("a child pointing back to an ancestor is rejected") {
    t.first_child[1] = 0;
    REQUIRE(t.validate() == Status::BadTopology);
  }
  SECTION("a parent link that disagrees with the child list is rejected") {
    t.parent[3] = 2;
    REQUIRE(t.validate() == Status::BadTopology);
  }
  SECTION("a child error above its parent's is rejected") {
    t.error[3] = 5.f;
    REQUIRE(t.validate() == Status::NotMonotone);
  }
  SECTION("a scratch buffer that is too small is reported") {
    REQUIRE(fas::rt::validateHierarchy(t.view(), t.scratch.data(), 2) == Status::BufferTooSmall);
  }
}
