// The inner-node index (cut_index.h): selectCutIndexed gives selectCut's cut, node for node,
// with every kernel, with and without culling, parents and morph factors; and buildCutIndex
// refuses what the index cannot represent.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <tuple>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "fas/runtime/cut_index.h"
#include "fas/runtime/select.h"
#include "random_views.h"
#include "synthetic_hierarchy.h"

using fas::rt::CutIndex;
using fas::rt::CutOutput;
using fas::rt::HierarchyView;
using fas::rt::SelectKernel;
using fas::rt::Status;
using fas::rt::ViewParams;
using fas::test::randomFrustum;
using fas::test::Rng;
using fas::test::SyntheticHierarchy;

namespace {

// The same tree renumbered breadth-first with inner nodes before leaves among the roots and in
// every sibling group, as fas-bake orders them (the synthetic kd trees mix them).
SyntheticHierarchy innerFirst(const SyntheticHierarchy& s) {
  const uint32_t n = s.nodeCount();
  std::vector<uint32_t> order;
  order.reserve(n);
  auto pushGroup = [&](uint32_t first, uint32_t count) {
    for (uint32_t k = 0; k < count; ++k)
      if (s.child_count[first + k]) order.push_back(first + k);
    for (uint32_t k = 0; k < count; ++k)
      if (!s.child_count[first + k]) order.push_back(first + k);
  };
  pushGroup(0, s.root_count);
  for (size_t h = 0; h < order.size(); ++h) pushGroup(s.first_child[order[h]], s.child_count[order[h]]);
  std::vector<uint32_t> position(n);
  for (uint32_t h = 0; h < n; ++h) position[order[h]] = h;
  SyntheticHierarchy r = s;
  for (uint32_t h = 0; h < n; ++h) {
    const uint32_t old = order[h];
    r.parent[h] = s.parent[old] == fas::rt::kNoNode ? fas::rt::kNoNode : position[s.parent[old]];
    r.child_count[h] = s.child_count[old];
    r.first_child[h] = 0;
    if (s.child_count[old]) {  // the group's first in the new order
      uint32_t first = n;
      for (uint32_t k = 0; k < s.child_count[old]; ++k) first = std::min(first, position[s.first_child[old] + k]);
      r.first_child[h] = first;
    }
    r.step[h] = s.step[old];
    r.error[h] = s.error[old];
    for (int k = 0; k < 4; ++k) r.bounds[4 * size_t(h) + k] = s.bounds[4 * size_t(old) + k];
  }
  return r;
}

struct Entry {
  uint32_t node, parent, morph_bits;
  bool operator<(const Entry& o) const { return std::tie(node, parent, morph_bits) < std::tie(o.node, o.parent, o.morph_bits); }
  bool operator==(const Entry& o) const { return node == o.node && parent == o.parent && morph_bits == o.morph_bits; }
};

struct Buffers {
  std::vector<uint32_t> nodes, parents;
  std::vector<float> morph;
  std::vector<uint8_t> scratch;
  explicit Buffers(const HierarchyView& v)
      : nodes(fas::rt::selectCutBound(v)), parents(nodes.size()), morph(nodes.size()),
        scratch(fas::rt::selectScratchBound(v)) {}
  CutOutput output(bool parents_out, bool morph_out) {
    CutOutput o;
    o.nodes = nodes.data();
    o.capacity = uint32_t(nodes.size());
    if (parents_out) o.parents = parents.data();
    if (morph_out) o.morph = morph.data();
    return o;
  }
  // The output as sorted entries (absent outputs as 0).
  std::vector<Entry> entries(const CutOutput& o) const {
    std::vector<Entry> e(o.count);
    for (uint32_t i = 0; i < o.count; ++i) {
      e[i].node = nodes[i];
      e[i].parent = o.parents ? parents[i] : 0;
      e[i].morph_bits = 0;
      if (o.morph) std::memcpy(&e[i].morph_bits, &morph[i], 4);
    }
    std::sort(e.begin(), e.end());
    return e;
  }
};

struct Index {
  std::vector<uint8_t> memory;
  CutIndex index;
  Status status;
  explicit Index(const HierarchyView& v) : memory(fas::rt::cutIndexBytes(v)) {
    status = fas::rt::buildCutIndex(index, memory.data(), memory.size(), v);
  }
};

ViewParams params(const glm::vec3& eye, float pixel_error) {
  ViewParams p;
  p.camera_position[0] = eye.x, p.camera_position[1] = eye.y, p.camera_position[2] = eye.z;
  p.fov_y = 1.0f;
  p.viewport_height = 1080.f;
  p.pixel_error = pixel_error;
  return p;
}


}  // namespace

TEST_CASE("selectCutIndexed gives selectCut's nodes, parents, morph factors and visits with every kernel") {
  struct RestoreSimd {
    ~RestoreSimd() { fas::rt::setSelectSimd(true); }
  } restore;
  std::vector<SelectKernel> kernels{SelectKernel::Scalar};
  for (const SelectKernel k : {SelectKernel::Avx2, SelectKernel::Avx512}) {
    fas::rt::setSelectKernelLimit(k);
    if (fas::rt::selectKernel() == k) kernels.push_back(k);
  }
  if (kernels.size() < 3) WARN("this CPU lacks AVX2 or AVX-512: fewer indexed kernels are compared");

  Rng rng{91};
  const uint32_t count = 3000;
  std::vector<float> positions(3 * count), radii(count);
  for (uint32_t i = 0; i < count; ++i) {
    for (int k = 0; k < 3; ++k) positions[3 * i + k] = rng.uniform(0.f, 100.f);
    radii[i] = rng.uniform(0.1f, 2.f);
  }
  std::vector<SyntheticHierarchy> hierarchies;
  hierarchies.push_back(fas::test::makeGridHierarchy(96, 80, 16, 4.f));
  hierarchies.push_back(fas::test::makeGridHierarchy(2, 2, 2, 1.f));  // 7 nodes: every vector runs past
  hierarchies.push_back(innerFirst(fas::test::makeGridHierarchy(9, 9, 4, 1.f)));  // 1x1 tiles: leaf roots
  hierarchies.push_back(innerFirst(fas::test::makeKdHierarchy(positions.data(), radii.data(), count)));
  hierarchies.push_back(innerFirst(fas::test::makeKdHierarchy(positions.data(), radii.data(), count, 5, 12)));
  hierarchies.push_back(innerFirst(fas::test::makeKdHierarchy(positions.data(), radii.data(), count, 5, 40)));
  hierarchies.push_back(innerFirst(fas::test::makeKdHierarchy(positions.data(), radii.data(), 11, 3, 5)));
  hierarchies.push_back(fas::test::makeCombHierarchy(positions.data(), radii.data(), 100, 4));
  for (size_t h = 0; h < hierarchies.size(); ++h) {
    const HierarchyView v = hierarchies[h].view();
    std::vector<uint8_t> vscratch(fas::rt::validateScratchBound(v.node_count));
    REQUIRE(fas::rt::validateHierarchy(v, vscratch.data(), vscratch.size()) == Status::Ok);
    const Index ix(v);
    INFO("hierarchy " << h);
    REQUIRE(ix.status == Status::Ok);
    REQUIRE(ix.index.inner_count == v.node_count - v.leaf_count);
    if (h == 2) REQUIRE(ix.index.inner_roots < v.root_count);  // the 1x1 tile roots are leaves
    Buffers ref(v), got(v);
    float sphere[4];
    fas::rt::modelBoundingSphere(sphere, v);
    for (int view = 0; view < 200; ++view) {
      const float spread = sphere[3] * (view % 3 == 0 ? 0.5f : view % 3 == 1 ? 2.f : 8.f);
      const glm::vec3 eye(sphere[0] + rng.uniform(-spread, spread), sphere[1] + rng.uniform(-spread, spread),
                          sphere[2] + rng.uniform(-spread, spread));
      const float pixel_error = view % 17 == 0 ? 0.f : view % 19 == 0 ? 1e30f : std::exp(rng.uniform(-3.f, 4.f));
      ViewParams p = params(eye, pixel_error);
      float planes[24];
      if (view % 2) {
        randomFrustum(rng, planes, eye, sphere);
        p.frustum_planes = planes;
      }
      INFO("view " << view);
      fas::rt::setSelectSimd(false);
      CutOutput a = ref.output(true, true);
      REQUIRE(fas::rt::selectCut(a, v, p, ref.scratch.data(), ref.scratch.size()) == Status::Ok);
      const std::vector<Entry> expected = ref.entries(a);
      for (const SelectKernel kernel : kernels) {
        INFO((kernel == SelectKernel::Avx512 ? "AVX-512" : kernel == SelectKernel::Avx2 ? "AVX2" : "scalar"));
        fas::rt::setSelectKernelLimit(kernel);
        for (int outputs = 0; outputs < 3; ++outputs) {  // nodes only, + parents, + morph factors
          CutOutput b = got.output(outputs >= 1, outputs >= 2);
          REQUIRE(fas::rt::selectCutIndexed(b, v, ix.index, p, got.scratch.data(), got.scratch.size()) == Status::Ok);
          REQUIRE(b.count == a.count);
          REQUIRE(b.visited == a.visited);
          REQUIRE(b.threshold == a.threshold);
          std::vector<Entry> want = expected;
          for (Entry& e : want) {
            if (outputs < 1) e.parent = 0;
            if (outputs < 2) e.morph_bits = 0;
          }
          std::sort(want.begin(), want.end());
          REQUIRE(got.entries(b) == want);
        }
      }
    }
  }
}

TEST_CASE("selectCutIndexed: budgets and short outputs are selectCut's; a foreign index is refused") {
  const SyntheticHierarchy g = fas::test::makeGridHierarchy(40, 30, 8, 2.f);
  const HierarchyView v = g.view();
  const Index ix(v);
  REQUIRE(ix.status == Status::Ok);
  Buffers ref(v), got(v);
  ViewParams p = params(glm::vec3(20.f, 15.f, 30.f), 0.5f);
  p.surfel_budget = 100;
  CutOutput a = ref.output(true, true), b = got.output(true, true);
  REQUIRE(fas::rt::selectCut(a, v, p, ref.scratch.data(), ref.scratch.size()) == Status::Ok);
  REQUIRE(a.budget_limited);
  REQUIRE(fas::rt::selectCutIndexed(b, v, ix.index, p, got.scratch.data(), got.scratch.size()) == Status::Ok);
  REQUIRE(b.budget_limited);
  REQUIRE(b.count == a.count);
  REQUIRE(b.threshold == a.threshold);
  REQUIRE(got.entries(b) == ref.entries(a));

  // An output shorter than selectCutBound: selectCut's rule (here the cut does not fit).
  p.surfel_budget = 0;
  p.pixel_error = 0.f;
  CutOutput shorter = got.output(false, false);
  shorter.capacity = 10;
  REQUIRE(fas::rt::selectCutIndexed(shorter, v, ix.index, p, got.scratch.data(), got.scratch.size()) ==
          Status::BufferTooSmall);

  // Too little scratch, and an index of another hierarchy.
  CutOutput o = got.output(false, false);
  REQUIRE(fas::rt::selectCutIndexed(o, v, ix.index, p, got.scratch.data(), 16) == Status::BufferTooSmall);
  const SyntheticHierarchy other = fas::test::makeGridHierarchy(20, 20, 8, 2.f);
  const Index foreign(other.view());
  REQUIRE(foreign.status == Status::Ok);
  REQUIRE(fas::rt::selectCutIndexed(o, v, foreign.index, p, got.scratch.data(), got.scratch.size()) ==
          Status::BadParams);
}

TEST_CASE("buildCutIndex refuses leaves before inner nodes, and short memory") {
  // Root 0 with children 1 (a leaf) and 2 (inner, with leaves 3 and 4).
  std::vector<uint32_t> parent{fas::rt::kNoNode, 0, 0, 2, 2}, first_child{1, 0, 3, 0, 0}, child_count{2, 0, 2, 0, 0},
      step{2, 0, 1, 0, 0};
  std::vector<float> error{2.f, 0.f, 1.f, 0.f, 0.f};
  std::vector<float> bounds{0, 0, 0, 10, -1, 0, 0, 1, 1, 0, 0, 3, 0, 0, 0, 1, 2, 0, 0, 1};
  HierarchyView v;
  v.version = fas::rt::kHierarchyVersion;
  v.node_count = 5, v.leaf_count = 3, v.root_count = 1;
  v.parent = parent.data(), v.first_child = first_child.data(), v.child_count = child_count.data();
  v.step = step.data(), v.error = error.data(), v.bounds = bounds.data();
  std::vector<uint8_t> vscratch(fas::rt::validateScratchBound(v.node_count));
  REQUIRE(fas::rt::validateHierarchy(v, vscratch.data(), vscratch.size()) == Status::Ok);
  std::vector<uint8_t> memory(fas::rt::cutIndexBytes(v));
  CutIndex index;
  REQUIRE(fas::rt::buildCutIndex(index, memory.data(), memory.size(), v) == Status::BadTopology);
  REQUIRE(index.node == nullptr);

  // The same tree with the inner child first is accepted: node 1 inner (leaves 3, 4), node 2 a leaf.
  parent = {fas::rt::kNoNode, 0, 0, 1, 1}, first_child = {1, 3, 0, 0, 0}, child_count = {2, 2, 0, 0, 0};
  error = {2.f, 1.f, 0.f, 0.f, 0.f};
  bounds = {0, 0, 0, 10, 1, 0, 0, 3, -1, 0, 0, 1, 0, 0, 0, 1, 2, 0, 0, 1};
  v.parent = parent.data(), v.first_child = first_child.data(), v.child_count = child_count.data();
  v.error = error.data(), v.bounds = bounds.data();
  REQUIRE(fas::rt::validateHierarchy(v, vscratch.data(), vscratch.size()) == Status::Ok);
  REQUIRE(fas::rt::buildCutIndex(index, memory.data(), memory.size(), v) == Status::Ok);
  CHECK(index.inner_count == 2);
  CHECK(index.inner_roots == 1);
  CHECK(index.first_leaf[0] == 2);
  CHECK(index.leaf_children[0] == 1);
  CHECK(index.first_inner[0] == 1);
  CHECK(index.node[1] == 1);
  CHECK(index.first_leaf[1] == 3);
  CHECK(index.leaf_children[1] == 2);
  CHECK(index.inner_children[1] == 0);
  CHECK(index.leaf_errors_zero == 1);
  REQUIRE(fas::rt::buildCutIndex(index, memory.data(), memory.size() - 1, v) == Status::BufferTooSmall);

  // A leaf root before an inner root.
  const SyntheticHierarchy tiles = fas::test::makeGridHierarchy(9, 9, 4, 1.f);  // tiles 4x4 ... 1x1 last
  SyntheticHierarchy swapped = innerFirst(tiles);
  std::vector<uint8_t> m2(fas::rt::cutIndexBytes(swapped.view()));
  REQUIRE(fas::rt::buildCutIndex(index, m2.data(), m2.size(), swapped.view()) == Status::Ok);
  REQUIRE(index.inner_roots < swapped.root_count);
  // Exchange the last root (a leaf) with the first (inner): the index must refuse it.
  const uint32_t leaf_root = swapped.root_count - 1;
  std::swap(swapped.child_count[0], swapped.child_count[leaf_root]);
  std::swap(swapped.first_child[0], swapped.first_child[leaf_root]);
  REQUIRE(fas::rt::buildCutIndex(index, m2.data(), m2.size(), swapped.view()) == Status::BadTopology);
}
