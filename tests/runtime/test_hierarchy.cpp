#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "fas/runtime/hierarchy.h"
#include "fas/runtime/select.h"
#include "synthetic_hierarchy.h"

using fas::rt::HierarchyView;
using fas::rt::kNoNode;
using fas::rt::Status;

namespace {
// A root (0) with two children (1, 2); node 1 has two leaf children (3, 4). Leaves: 2, 3, 4.
//        0
//       / \   (node 0 has children 1 and 2)
//      1   2
//     / \     (node 1 has children 3 and 4)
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
  SECTION("a child sphere poking out of its parent's is rejected") {
    t.bounds[4 * 3 + 3] = 1e3f;
    REQUIRE(t.validate() == Status::NotNested);
    REQUIRE(std::string(fas::rt::statusString(Status::NotNested)) ==
            "a child's bounding sphere is not inside its parent's");
  }
  SECTION("a scratch buffer that is too small is reported") {
    REQUIRE(fas::rt::validateHierarchy(t.view(), t.scratch.data(), 2) == Status::BufferTooSmall);
  }
}

TEST_CASE("validateHierarchy with array sizes") {
  Tiny t;
  const HierarchyView v = t.view();
  const fas::rt::HierarchyArraySizes full = fas::rt::requiredArraySizes(v);
  SECTION("arrays of the claimed sizes are accepted") {
    REQUIRE(fas::rt::validateHierarchy(v, full, t.scratch.data(), t.scratch.size()) == Status::Ok);
  }
  SECTION("a count larger than an array is reported as truncated") {
    for (int which = 0; which < 6; ++which) {
      fas::rt::HierarchyArraySizes s = full;
      size_t* fields[] = {&s.parent, &s.first_child, &s.child_count, &s.step, &s.error, &s.bounds};
      *fields[which] -= 1;
      REQUIRE(fas::rt::validateHierarchy(v, s, t.scratch.data(), t.scratch.size()) == Status::Truncated);
    }
  }
  SECTION("level arrays shorter than the level count are reported") {
    std::vector<float> level_error{0.f, 1.f};
    std::vector<uint32_t> level_size{3, 1};
    HierarchyView lv = v;
    lv.level_count = 2;
    lv.level_error = level_error.data();
    lv.level_size = level_size.data();
    fas::rt::HierarchyArraySizes s = fas::rt::requiredArraySizes(lv);
    REQUIRE(fas::rt::validateHierarchy(lv, s, t.scratch.data(), t.scratch.size()) == Status::Ok);
    s.level_size = 1;
    REQUIRE(fas::rt::validateHierarchy(lv, s, t.scratch.data(), t.scratch.size()) == Status::Truncated);
  }
  SECTION("the version is checked before the sizes") {
    HierarchyView wrong = v;
    wrong.version = 0;
    REQUIRE(fas::rt::validateHierarchy(wrong, full, t.scratch.data(), t.scratch.size()) == Status::WrongVersion);
  }
}

TEST_CASE("validateHierarchy rejects corrupt data") {
  Tiny t;
  SECTION("NaN in an error is rejected") {
    t.error[1] = NAN;
    REQUIRE(t.validate() == Status::NonFinite);
  }
  SECTION("Inf or a negative radius in the bounds is rejected") {
    t.bounds[7] = INFINITY;
    REQUIRE(t.validate() == Status::NonFinite);
    t.bounds[7] = -1.f;
    REQUIRE(t.validate() == Status::NonFinite);
  }
  SECTION("a node listed as a child twice is rejected") {
    t.first_child[1] = 2;  // node 1's children would be 2 and 3; node 2 is already node 0's
    REQUIRE(t.validate() == Status::BadTopology);
  }
  SECTION("a cycle through a self-parented node is rejected") {
    t.parent[1] = 1;
    REQUIRE(t.validate() == Status::BadTopology);
  }
  SECTION("a root with a parent or a non-root without one is rejected") {
    t.parent[0] = 1;
    REQUIRE(t.validate() == Status::BadTopology);
    t.parent[0] = kNoNode;
    t.parent[4] = kNoNode;
    REQUIRE(t.validate() == Status::BadTopology);
  }
  SECTION("a parent index beyond the nodes is rejected") {
    t.parent[4] = 77;
    REQUIRE(t.validate() == Status::IndexOutOfRange);
  }
  SECTION("a child range overflowing 32 bits is rejected") {
    t.first_child[1] = 0xfffffffeu;
    REQUIRE(t.validate() == Status::IndexOutOfRange);
  }
  SECTION("a wrong leaf count is rejected") {
    HierarchyView v = t.view();
    v.leaf_count = 2;
    REQUIRE(fas::rt::validateHierarchy(v, t.scratch.data(), t.scratch.size()) == Status::BadCounts);
  }
  SECTION("missing arrays are rejected") {
    HierarchyView v = t.view();
    v.bounds = nullptr;
    REQUIRE(fas::rt::validateHierarchy(v, t.scratch.data(), t.scratch.size()) == Status::MissingArray);
  }
  SECTION("more roots than nodes are rejected") {
    HierarchyView v = t.view();
    v.root_count = 9;
    REQUIRE(fas::rt::validateHierarchy(v, t.scratch.data(), t.scratch.size()) == Status::BadCounts);
  }
}

TEST_CASE("validateHierarchy fuzz") {
  // Random byte mutations of a valid hierarchy's arrays, and random counts: the validator
  // never reads out of bounds (checked by ASan builds) and whatever it accepts, the selection
  // walks without leaving the arrays.
  const auto h = fas::test::makeGridHierarchy(12, 10, 4, 1.f);
  uint64_t rng = 12345;
  auto next = [&]() {
    uint64_t z = (rng += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  uint32_t accepted = 0, rejected = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    auto m = h;  // a fresh copy to mutate
    std::vector<uint8_t*> arrays{reinterpret_cast<uint8_t*>(m.parent.data()),
                                 reinterpret_cast<uint8_t*>(m.first_child.data()),
                                 reinterpret_cast<uint8_t*>(m.child_count.data()),
                                 reinterpret_cast<uint8_t*>(m.error.data()),
                                 reinterpret_cast<uint8_t*>(m.bounds.data())};
    const size_t sizes[] = {m.parent.size() * 4, m.first_child.size() * 4, m.child_count.size() * 4,
                            m.error.size() * 4, m.bounds.size() * 4};
    const int mutations = 1 + int(next() % 4);
    for (int k = 0; k < mutations; ++k) {
      const size_t a = next() % arrays.size();
      arrays[a][next() % sizes[a]] = uint8_t(next());
    }
    HierarchyView v = m.view();
    fas::rt::HierarchyArraySizes provided = fas::rt::requiredArraySizes(v);
    switch (next() % 8) {  // sometimes lie about the counts
      case 0: v.node_count = uint32_t(next() % (2 * v.node_count + 2)); break;
      case 1: v.leaf_count = uint32_t(next() % (2 * v.leaf_count + 2)); break;
      case 2: v.root_count = uint32_t(next() % 40); break;
      default: break;
    }
    std::vector<uint8_t> scratch(fas::rt::validateScratchBound(std::max(v.node_count, 1u)));
    const Status s = fas::rt::validateHierarchy(v, provided, scratch.data(), scratch.size());
    if (s != Status::Ok) {
      ++rejected;
      continue;
    }
    ++accepted;
    std::vector<uint32_t> nodes(fas::rt::selectCutBound(v));
    std::vector<uint8_t> select_scratch(fas::rt::selectScratchBound(v));
    fas::rt::CutOutput out;
    out.nodes = nodes.data();
    out.capacity = uint32_t(nodes.size());
    fas::rt::ViewParams p;
    p.camera_position[0] = 5.f, p.camera_position[2] = 8.f;
    p.projection_scale = 500.f;
    REQUIRE(fas::rt::selectCut(out, v, p, select_scratch.data(), select_scratch.size()) == Status::Ok);
  }
  REQUIRE(rejected > 1000);
  REQUIRE(accepted > 10);  // mutations of unused bits (e.g. error mantissas) stay valid
}
