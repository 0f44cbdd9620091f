#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "cut_checks.h"
#include "random_views.h"
#include "fas/runtime/select.h"
#include "synthetic_hierarchy.h"

using fas::rt::CutOutput;
using fas::rt::CutState;
using fas::rt::HierarchyView;
using fas::rt::kNoNode;
using fas::rt::SelectKernel;
using fas::rt::Status;
using fas::rt::ViewParams;
using fas::test::checkPartition;
using fas::test::makeGridHierarchy;
using fas::test::randomFrustum;
using fas::test::Rng;

namespace {

// Owns every buffer a selection needs, sized by the bound functions.
struct Buffers {
  std::vector<uint32_t> nodes, parents;
  std::vector<float> morph;
  std::vector<uint8_t> scratch;
  std::vector<uint32_t> state_memory;
  CutState state;

  explicit Buffers(const HierarchyView& v)
      : nodes(fas::rt::selectCutBound(v)),
        parents(nodes.size()),
        morph(nodes.size()),
        scratch(fas::rt::selectScratchBound(v)),
        state_memory(fas::rt::cutStateBytes(v) / 4) {
    REQUIRE(fas::rt::initCutState(state, state_memory.data(), state_memory.size() * 4, v) == Status::Ok);
  }
  CutOutput output(bool extras = false) {
    CutOutput o;
    o.nodes = nodes.data();
    o.capacity = uint32_t(nodes.size());
    if (extras) o.parents = parents.data(), o.morph = morph.data();
    return o;
  }
  CutOutput cut(const HierarchyView& v, const ViewParams& p, bool extras = false) {
    CutOutput o = output(extras);
    REQUIRE(fas::rt::selectCut(o, v, p, scratch.data(), scratch.size()) == Status::Ok);
    return o;
  }
  CutOutput coherent(const HierarchyView& v, const ViewParams& p, bool extras = false) {
    CutOutput o = output(extras);
    REQUIRE(fas::rt::selectCutCoherent(o, state, v, p, scratch.data(), scratch.size()) == Status::Ok);
    return o;
  }
  std::vector<uint32_t> sorted(const CutOutput& o) const {
    std::vector<uint32_t> s(nodes.begin(), nodes.begin() + o.count);
    std::sort(s.begin(), s.end());
    return s;
  }
};

ViewParams params(float x, float y, float z, float pixel_error = 1.f) {
  ViewParams p;
  p.camera_position[0] = x, p.camera_position[1] = y, p.camera_position[2] = z;
  p.fov_y = 1.0f;
  p.viewport_height = 720.f;
  p.pixel_error = pixel_error;
  return p;
}

float projectedError(const HierarchyView& v, const ViewParams& p, uint32_t n) {
  const float* b = v.bounds + 4 * size_t(n);
  const float dx = b[0] - p.camera_position[0], dy = b[1] - p.camera_position[1],
              dz = b[2] - p.camera_position[2];
  const float d = std::max(std::sqrt(dx * dx + dy * dy + dz * dz) - b[3], fas::rt::kMinDistance);
  return v.error[n] * fas::rt::projectionScale(p.fov_y, p.viewport_height) / d;
}

// The budget rule of select.h written the plain way: the threshold cut if it fits the budget,
// else one max-heap over every pending node. The same float formulas as the library (the test
// is built without FMA contraction too).
struct ReferenceBudgetCut {
  std::vector<uint32_t> nodes;  // sorted
  float threshold = 0.f;
  bool limited = false, exceeded = false;
};

ReferenceBudgetCut referenceBudgetCut(const HierarchyView& v, const ViewParams& params) {
  const float* eye = params.camera_position;
  const float s = params.projection_scale != 0.f ? params.projection_scale
                                                 : fas::rt::projectionScale(params.fov_y, params.viewport_height);
  const float tau = params.pixel_error;
  const float s_over_tau = tau > 0.f ? s / tau : INFINITY;
  float planes[24];
  if (params.frustum_planes)
    for (int i = 0; i < 6; ++i) {
      const float* q = params.frustum_planes + 4 * i;
      const float len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
      for (int k = 0; k < 4; ++k) planes[4 * i + k] = q[k] / len;
    }
  auto visible = [&](uint32_t n) {
    if (!params.frustum_planes) return true;
    const float* b = v.bounds + 4 * size_t(n);
    for (int i = 0; i < 6; ++i) {
      const float* q = planes + 4 * i;
      if (q[0] * b[0] + q[1] * b[1] + q[2] * b[2] + q[3] < -b[3]) return false;
    }
    return true;
  };
  auto refines = [&](uint32_t n) {
    const float e = v.error[n];
    if (!(e > 0.f)) return false;
    const float q = e * s_over_tau;
    if (!(q > fas::rt::kMinDistance)) return false;
    const float* b = v.bounds + 4 * size_t(n);
    const float dx = b[0] - eye[0], dy = b[1] - eye[1], dz = b[2] - eye[2];
    const float k = q + b[3];
    return dx * dx + dy * dy + dz * dz < k * k && v.child_count[n] != 0;
  };
  auto key = [&](uint32_t n) {
    const float* b = v.bounds + 4 * size_t(n);
    const float dx = b[0] - eye[0], dy = b[1] - eye[1], dz = b[2] - eye[2];
    const float d = std::max(std::sqrt(dx * dx + dy * dy + dz * dz) - b[3], fas::rt::kMinDistance);
    return v.error[n] * s / d;
  };
  ReferenceBudgetCut r;
  r.threshold = tau;
  std::vector<uint32_t> stack;
  for (uint32_t root = v.root_count; root-- > 0;) stack.push_back(root);
  while (!stack.empty()) {
    const uint32_t n = stack.back();
    stack.pop_back();
    if (!visible(n)) continue;
    if (!refines(n)) {
      r.nodes.push_back(n);
      continue;
    }
    for (uint32_t c = v.first_child[n]; c < v.first_child[n] + v.child_count[n]; ++c) stack.push_back(c);
  }
  if (r.nodes.size() <= params.surfel_budget) {
    std::sort(r.nodes.begin(), r.nodes.end());
    return r;
  }
  r.nodes.clear();
  using Entry = std::pair<float, uint32_t>;
  auto lower = [](const Entry& a, const Entry& b) {  // std heap: the largest comes first
    return a.first < b.first || (a.first == b.first && a.second > b.second);
  };
  std::vector<Entry> heap;
  auto place = [&](uint32_t n) {
    if (!visible(n)) return;
    if (!refines(n)) {
      r.nodes.push_back(n);
    } else {
      heap.push_back({key(n), n});
      std::push_heap(heap.begin(), heap.end(), lower);
    }
  };
  for (uint32_t root = 0; root < v.root_count; ++root) place(root);
  const uint64_t budget = params.surfel_budget;
  r.exceeded = r.nodes.size() + heap.size() > budget;
  while (!r.exceeded && !heap.empty()) {
    const Entry top = heap.front();
    const uint32_t first = v.first_child[top.second], end = first + v.child_count[top.second];
    uint64_t shown = 0;
    for (uint32_t c = first; c < end; ++c) shown += visible(c) ? 1 : 0;
    if (r.nodes.size() + heap.size() - 1 + shown > budget) {
      r.limited = true;
      r.threshold = std::max(tau, top.first);
      break;
    }
    std::pop_heap(heap.begin(), heap.end(), lower);
    heap.pop_back();
    for (uint32_t c = first; c < end; ++c) place(c);
  }
  for (const Entry& e : heap) r.nodes.push_back(e.second);
  std::sort(r.nodes.begin(), r.nodes.end());
  return r;
}

// Random disks in [0, extent]^3, radii 0.1 to 2, for kd hierarchies.
struct RandomDisks {
  std::vector<float> positions, radii;
};
RandomDisks randomDisks(Rng& rng, uint32_t count, float extent) {
  RandomDisks d{std::vector<float>(3 * size_t(count)), std::vector<float>(count)};
  for (uint32_t i = 0; i < count; ++i) {
    for (int k = 0; k < 3; ++k) d.positions[3 * size_t(i) + k] = rng.uniform(0.f, extent);
    d.radii[i] = rng.uniform(0.1f, 2.f);
  }
  return d;
}


}  // namespace

TEST_CASE("selectCut") {
  // 64 x 48 leaves in 16 x 16 root tiles on a wavy height field.
  const auto h = makeGridHierarchy(64, 48, 16, 3.f);
  const HierarchyView v = h.view();
  std::vector<uint8_t> vs(fas::rt::validateScratchBound(v.node_count));
  REQUIRE(fas::rt::validateHierarchy(v, vs.data(), vs.size()) == Status::Ok);
  Buffers buf(v);

  SECTION("every cut is a partition of the visible leaves") {
    Rng rng{1};
    const float lo[3] = {10.f, 5.f, -10.f}, hi[3] = {40.f, 30.f, 10.f};
    const std::vector<float> box = fas::test::boxPlanes(lo, hi);
    for (int i = 0; i < 60; ++i) {
      ViewParams p = params(rng.uniform(-50, 110), rng.uniform(-50, 100), rng.uniform(1, 150),
                            rng.uniform(0.2f, 8.f));
      if (i % 2) p.frustum_planes = box.data();
      const CutOutput o = buf.cut(v, p);
      const auto report = checkPartition(v, buf.nodes.data(), o.count, p.frustum_planes);
      INFO("camera " << i << ": " << report.problem);
      REQUIRE(report.ok);
      if (!p.frustum_planes) REQUIRE(report.visible_leaves_covered == v.leaf_count);
    }
  }
  SECTION("selected nodes are within the threshold and their parents are not") {
    const ViewParams p = params(20, 10, 30, 2.f);
    const CutOutput o = buf.cut(v, p);
    REQUIRE(o.count > v.root_count);
    REQUIRE(o.count < v.leaf_count);
    for (uint32_t i = 0; i < o.count; ++i) {
      const uint32_t n = buf.nodes[i];
      if (v.child_count[n]) REQUIRE(projectedError(v, p, n) <= p.pixel_error * 1.0001f);
      if (v.parent[n] != kNoNode) REQUIRE(projectedError(v, p, v.parent[n]) > p.pixel_error * 0.9999f);
    }
  }
  SECTION("moving the camera closer never selects fewer surfels") {
    uint32_t previous = 0;
    for (float z = 400.f; z > 0.5f; z *= 0.93f) {
      const CutOutput o = buf.cut(v, params(30, 20, z));
      REQUIRE(o.count >= previous);
      previous = o.count;
    }
    REQUIRE(previous > v.leaf_count / 2);
  }
  SECTION("a threshold near zero selects the leaves") {
    const CutOutput o = buf.cut(v, params(30, 20, 100, 1e-6f));
    REQUIRE(o.count == v.leaf_count);
    for (uint32_t i = 0; i < o.count; ++i) REQUIRE(v.child_count[buf.nodes[i]] == 0);
    const CutOutput zero = buf.cut(v, params(30, 20, 100, 0.f));
    REQUIRE(zero.count == v.leaf_count);
  }
  SECTION("a huge threshold selects the roots") {
    const CutOutput o = buf.cut(v, params(30, 20, 100, 1e9f));
    REQUIRE(o.count == v.root_count);
    for (uint32_t i = 0; i < o.count; ++i) REQUIRE(buf.nodes[i] < v.root_count);
  }
  SECTION("a camera inside a node's sphere refines it") {
    const CutOutput o = buf.cut(v, params(8, 8, 0.f, 1e6f));
    // Huge threshold, but the camera sits inside the spheres above leaf (8, 8).
    REQUIRE(o.count > v.root_count);
  }
  SECTION("a culled subtree contributes nothing") {
    const float lo[3] = {1000, 1000, 1000}, hi[3] = {1001, 1001, 1001};
    const auto far_box = fas::test::boxPlanes(lo, hi);
    ViewParams p = params(30, 20, 50);
    p.frustum_planes = far_box.data();
    REQUIRE(buf.cut(v, p).count == 0);
  }
  SECTION("the budget is never exceeded and the cut stays a partition") {
    Rng rng{7};
    for (int i = 0; i < 40; ++i) {
      ViewParams p = params(rng.uniform(-20, 80), rng.uniform(-20, 70), rng.uniform(1, 60), 0.5f);
      p.surfel_budget = uint32_t(rng.uniform(float(v.root_count), 1500.f));
      const CutOutput o = buf.cut(v, p, true);
      REQUIRE(o.count <= p.surfel_budget);
      REQUIRE_FALSE(o.budget_exceeded);
      REQUIRE(checkPartition(v, buf.nodes.data(), o.count, nullptr).ok);
      const std::vector<uint32_t> budget_nodes = buf.sorted(o);
      const CutOutput free_cut = buf.cut(v, [&] { ViewParams q = p; q.surfel_budget = 0; return q; }());
      if (free_cut.count <= p.surfel_budget) {
        // Not binding: the same cut as without a budget, at the same threshold.
        REQUIRE_FALSE(o.budget_limited);
        REQUIRE(o.threshold == p.pixel_error);
        REQUIRE(budget_nodes == buf.sorted(free_cut));
      } else {
        REQUIRE(o.budget_limited);
        REQUIRE(o.threshold > p.pixel_error);
        // The budgeted cut is the threshold cut at the raised threshold (up to ties).
        ViewParams q = p;
        q.surfel_budget = 0;
        q.pixel_error = o.threshold * 1.0001f;
        REQUIRE(buf.cut(v, q).count <= o.count);
      }
    }
  }
  SECTION("a binding budget with a fine threshold does not pay for the whole fine cut") {
    // Threshold 0 would select all leaves; the plain cut tried first stops once the pending
    // nodes alone exceed the budget, so only the top levels and the refinements down to the
    // budget's threshold count. Measured against the plain cut at that threshold (what any
    // method visits to produce the same nodes): the bucket loop (scalar kernel) visits about
    // 2x that, the SIMD kernels' fast start about 3x (two passes in memory order).
    ViewParams p = params(48, 40, 30, 0.f);
    p.surfel_budget = 200;
    for (const SelectKernel kernel : {SelectKernel::Avx512, SelectKernel::Avx2, SelectKernel::Scalar}) {
      fas::rt::setSelectKernelLimit(kernel);
      const CutOutput o = buf.cut(v, p);
      ViewParams q = p;
      q.surfel_budget = 0;
      q.pixel_error = o.threshold;
      const CutOutput plain = buf.cut(v, q);
      fas::rt::setSelectKernelLimit(SelectKernel::Avx512);
      INFO("kernel limit " << int(kernel) << ": visited " << o.visited << " of " << v.node_count
                           << "; the plain cut at its threshold " << plain.visited);
      REQUIRE(o.budget_limited);
      REQUIRE(o.count <= 200);
      REQUIRE(o.visited <= 4 * plain.visited);
      if (kernel == SelectKernel::Scalar) REQUIRE(o.visited < v.node_count / 8);
    }
  }
  SECTION("a budget below the visible roots returns the roots and says so") {
    ViewParams p = params(30, 20, 50);
    p.surfel_budget = 2;
    const CutOutput o = buf.cut(v, p);
    REQUIRE(o.budget_exceeded);
    REQUIRE(o.count == v.root_count);
  }
  SECTION("buffers that are too small are reported") {
    CutOutput o = buf.output();
    o.capacity = 3;
    REQUIRE(fas::rt::selectCut(o, v, params(30, 20, 5), buf.scratch.data(), buf.scratch.size()) ==
            Status::BufferTooSmall);
    REQUIRE(o.count == 0);
    o = buf.output();
    REQUIRE(fas::rt::selectCut(o, v, params(30, 20, 5), buf.scratch.data(), 16) == Status::BufferTooSmall);
  }
  SECTION("invalid view parameters are reported") {
    CutOutput o = buf.output();
    ViewParams p = params(30, 20, 5);
    p.camera_position[1] = NAN;
    REQUIRE(fas::rt::selectCut(o, v, p, buf.scratch.data(), buf.scratch.size()) == Status::BadParams);
    p = params(30, 20, 5);
    p.fov_y = 0.f;
    REQUIRE(fas::rt::selectCut(o, v, p, buf.scratch.data(), buf.scratch.size()) == Status::BadParams);
    p = params(30, 20, 5, -1.f);
    REQUIRE(fas::rt::selectCut(o, v, p, buf.scratch.data(), buf.scratch.size()) == Status::BadParams);
    p = params(30, 20, 5);
    const float zero_planes[24] = {};
    p.frustum_planes = zero_planes;
    REQUIRE(fas::rt::selectCut(o, v, p, buf.scratch.data(), buf.scratch.size()) == Status::BadParams);
  }
  SECTION("a projection scale can be given instead of a field of view") {
    ViewParams a = params(30, 20, 40);
    ViewParams b = a;
    b.fov_y = 0.f, b.viewport_height = 0.f;
    b.projection_scale = fas::rt::projectionScale(a.fov_y, a.viewport_height);
    const auto first = buf.sorted(buf.cut(v, a));
    REQUIRE(buf.sorted(buf.cut(v, b)) == first);
  }
}

TEST_CASE("selectCut morph factors") {
  const auto h = makeGridHierarchy(64, 64, 32, 2.f);
  const HierarchyView v = h.view();
  Buffers buf(v);

  SECTION("morph factors are in [0, 1] and parents are correct") {
    Rng rng{3};
    for (int i = 0; i < 30; ++i) {
      ViewParams p = params(rng.uniform(-20, 80), rng.uniform(-20, 80), rng.uniform(2, 100), 1.5f);
      if (i % 3 == 0) p.surfel_budget = 500;
      const CutOutput o = buf.cut(v, p, true);
      for (uint32_t k = 0; k < o.count; ++k) {
        REQUIRE(buf.parents[k] == v.parent[buf.nodes[k]]);
        REQUIRE(buf.morph[k] >= 0.f);
        REQUIRE(buf.morph[k] <= 1.f);
        if (buf.parents[k] == kNoNode) REQUIRE(buf.morph[k] == 1.f);
      }
    }
  }
  SECTION("a node appearing as the camera approaches in small steps starts at t near 0") {
    std::vector<float> previous_t(v.node_count, -1.f);
    std::vector<uint8_t> was_selected(v.node_count, 0);
    uint32_t appeared = 0;
    bool first = true;
    for (float z = 300.f; z > 3.f; z *= 0.998f) {
      const CutOutput o = buf.cut(v, params(20, 30, z, 1.f), true);
      std::vector<uint8_t> now(v.node_count, 0);
      for (uint32_t k = 0; k < o.count; ++k) {
        const uint32_t n = buf.nodes[k];
        now[n] = 1;
        if (!first && !was_selected[n] && v.parent[n] != kNoNode) {
          ++appeared;
          INFO("node " << n << " appeared at t = " << buf.morph[k]);
          REQUIRE(buf.morph[k] < 0.02f);
        }
        if (!first && was_selected[n]) {
          // A node that stays selected changes t by a small amount per step (continuity).
          REQUIRE(std::fabs(buf.morph[k] - previous_t[n]) < 0.05f);
        }
        previous_t[n] = buf.morph[k];
      }
      was_selected.swap(now);
      first = false;
    }
    REQUIRE(appeared > 1000);
  }
  SECTION("t is 1 when the node is about to split and 0 when it just appeared") {
    // Walk the camera down until node 0's children appear; their t must be tiny, and node 0's
    // t just before the split close to 1.
    float last_root_t = -1.f;
    for (float z = 2000.f; z > 1.f; z *= 0.999f) {
      const CutOutput o = buf.cut(v, params(32, 32, z, 1.f), true);
      const bool root_selected = std::find(buf.nodes.begin(), buf.nodes.begin() + o.count, 0u) !=
                                 buf.nodes.begin() + o.count;
      if (!root_selected) {
        REQUIRE(last_root_t > 0.98f);
        break;
      }
      for (uint32_t k = 0; k < o.count; ++k)
        if (buf.nodes[k] == 0) last_root_t = buf.morph[k];
    }
    REQUIRE(last_root_t > 0.f);
  }
}

TEST_CASE("selectCutCoherent") {
  const auto h = makeGridHierarchy(96, 80, 16, 4.f);
  const HierarchyView v = h.view();
  Buffers coherent(v), roots(v);

  SECTION("the frame-coherent cut equals the from-roots cut for the same view") {
    Rng rng{11};
    const float lo[3] = {0.f, 10.f, -20.f}, hi[3] = {60.f, 50.f, 20.f};
    const auto box = fas::test::boxPlanes(lo, hi);
    float x = 48, y = 40, z = 200;
    for (int frame = 0; frame < 300; ++frame) {
      // Mostly small moves, sometimes a jump; culling on for a stretch of frames.
      if (frame % 50 == 49) x = rng.uniform(-50, 150), y = rng.uniform(-50, 130), z = rng.uniform(1, 200);
      x += rng.uniform(-1, 1), y += rng.uniform(-1, 1), z = std::max(0.5f, z * rng.uniform(0.95f, 1.02f));
      ViewParams p = params(x, y, z, frame % 7 == 3 ? 3.f : 1.f);
      if (frame >= 100 && frame < 200) p.frustum_planes = box.data();
      const CutOutput a = coherent.coherent(v, p, true);
      const CutOutput b = roots.cut(v, p);
      INFO("frame " << frame);
      REQUIRE(coherent.sorted(a) == roots.sorted(b));
      // The extras match the node they sit next to.
      for (uint32_t k = 0; k < a.count; ++k) REQUIRE(coherent.parents[k] == v.parent[coherent.nodes[k]]);
    }
  }
  SECTION("small camera moves visit fewer nodes than the from-roots cut") {
    coherent.coherent(v, params(48, 40, 30));
    const CutOutput a = coherent.coherent(v, params(48.1f, 40, 30));
    const CutOutput b = roots.cut(v, params(48.1f, 40, 30));
    REQUIRE(a.count == b.count);
    REQUIRE(a.visited < b.visited);
    // Once slacks are known, a tiny move re-evaluates only entries near a decision boundary.
    const CutOutput c = coherent.coherent(v, params(48.12f, 40, 30));
    REQUIRE(coherent.sorted(c) == roots.sorted(roots.cut(v, params(48.12f, 40, 30))));
    REQUIRE(c.visited * 10 < c.count);
  }
  SECTION("a translating frustum at a fixed orientation keeps the cut exact") {
    Rng rng{21};
    const glm::mat4 proj = glm::perspective(0.9f, 1.5f, 0.5f, 500.f);
    glm::vec3 eye(40, -30, 60);
    for (int frame = 0; frame < 200; ++frame) {
      eye += glm::vec3(rng.uniform(-0.3f, 0.5f), rng.uniform(-0.2f, 0.6f), rng.uniform(-0.4f, 0.2f));
      if (frame == 120) eye = glm::vec3(10, 10, 20);  // a jump
      const glm::mat4 vp = proj * glm::lookAt(eye, eye + glm::vec3(0.1f, 0.6f, -0.8f), glm::vec3(0, 0, 1));
      float planes[24];
      fas::rt::frustumPlanesFromMatrix(planes, glm::value_ptr(vp));
      ViewParams p = params(eye.x, eye.y, eye.z, 1.f);
      p.frustum_planes = planes;
      const CutOutput a = coherent.coherent(v, p);
      const CutOutput b = roots.cut(v, p);
      INFO("frame " << frame);
      REQUIRE(coherent.sorted(a) == roots.sorted(b));
    }
  }
  SECTION("a turning camera gets the from-roots cut each frame; the update resumes once it holds still") {
    const glm::mat4 proj = glm::perspective(0.9f, 1.5f, 0.5f, 500.f);
    glm::vec3 eye(40, -30, 60);
    auto view = [&](float yaw, float planes[24]) {
      const glm::vec3 dir(std::sin(yaw) * 0.6f, std::cos(yaw) * 0.6f, -0.8f);
      const glm::mat4 vp = proj * glm::lookAt(eye, eye + dir, glm::vec3(0, 0, 1));
      fas::rt::frustumPlanesFromMatrix(planes, glm::value_ptr(vp));
      ViewParams p = params(eye.x, eye.y, eye.z, 1.f);
      p.frustum_planes = planes;
      return p;
    };
    float planes[24];
    coherent.coherent(v, view(0.f, planes));
    coherent.coherent(v, view(0.f, planes));  // a front with slacks
    REQUIRE(coherent.state.slack_valid == 1);
    for (int frame = 1; frame <= 30; ++frame) {  // turning: every plane's orientation changes
      eye += glm::vec3(0.1f, 0.2f, -0.1f);
      const ViewParams p = view(0.01f * float(frame), planes);
      const CutOutput a = coherent.coherent(v, p);
      const CutOutput b = roots.cut(v, p);
      INFO("turning frame " << frame);
      REQUIRE(coherent.sorted(a) == roots.sorted(b));
      REQUIRE(a.visited == b.visited);  // the cut from the roots, not the front re-evaluated
      REQUIRE(coherent.state.count == 0);
    }
    // Held still (only translating): a front, then its slacks, then incremental frames.
    std::vector<uint32_t> visits;
    for (int frame = 0; frame < 6; ++frame) {
      eye += glm::vec3(0.002f, 0.f, 0.f);
      const ViewParams p = view(0.3f, planes);
      const CutOutput a = coherent.coherent(v, p);
      const CutOutput b = roots.cut(v, p);
      INFO("still frame " << frame);
      REQUIRE(coherent.sorted(a) == roots.sorted(b));
      visits.push_back(a.visited);
    }
    REQUIRE(coherent.state.slack_valid == 1);
    for (size_t f = 3; f < visits.size(); ++f) REQUIRE(visits[f] * 10 < visits[0]);
  }
  SECTION("slacks marked invalid from outside are not trusted: every entry is re-evaluated") {
    coherent.coherent(v, params(48, 40, 30));
    coherent.coherent(v, params(48.01f, 40, 30));
    const uint32_t entries = coherent.state.count;
    coherent.state.slack_valid = 0;
    const CutOutput a = coherent.coherent(v, params(48.02f, 40, 30));
    REQUIRE(coherent.sorted(a) == roots.sorted(roots.cut(v, params(48.02f, 40, 30))));
    REQUIRE(a.visited >= entries);
    REQUIRE(coherent.state.slack_valid == 1);
  }
  SECTION("a budget falls back to the from-roots cut and resets the state") {
    coherent.coherent(v, params(48, 40, 30));
    ViewParams p = params(48, 40, 30);
    p.surfel_budget = 200;
    const CutOutput a = coherent.coherent(v, p);
    REQUIRE(a.count <= 200);
    REQUIRE(coherent.state.count == 0);
    REQUIRE(coherent.sorted(coherent.coherent(v, params(48, 40, 31))) == roots.sorted(roots.cut(v, params(48, 40, 31))));
  }
  SECTION("a corrupted state gives a status or a valid cut, never a crash") {
    Rng rng{5};
    for (int trial = 0; trial < 50; ++trial) {
      coherent.coherent(v, params(48, 40, 30));
      // Overwrite part of the front with random entries (duplicates, ancestors, bad indices).
      for (uint32_t k = 0; k < coherent.state.count; k += 1 + uint32_t(rng.uniform(0, 8)))
        coherent.state.front[k] = uint32_t(rng.uniform(0, float(v.node_count) * 1.1f)) | (trial % 2 ? 0x80000000u : 0u);
      CutOutput o = coherent.output(true);
      const Status s = fas::rt::selectCutCoherent(o, coherent.state, v, params(48, 40, 29), coherent.scratch.data(),
                                                  coherent.scratch.size());
      REQUIRE((s == Status::Ok || s == Status::BufferTooSmall || s == Status::BadParams));
      REQUIRE(o.count <= o.capacity);
      coherent.state.count = 0;  // the documented way to restart
      REQUIRE(coherent.sorted(coherent.coherent(v, params(48, 40, 29))) == roots.sorted(roots.cut(v, params(48, 40, 29))));
    }
  }
  SECTION("with valid slacks, kept entries are checked too: corrupted fronts and short outputs") {
    // Two calls give a state with slacks, so the next small move copies most entries without
    // evaluating them (the fast path): corruption must still be caught there.
    Rng rng{8};
    for (int trial = 0; trial < 40; ++trial) {
      coherent.state.count = 0;
      coherent.coherent(v, params(48, 40, 30));
      coherent.coherent(v, params(48.01f, 40, 30));
      REQUIRE(coherent.state.slack_valid == 1);
      const uint32_t count = coherent.state.count;
      if (trial % 2 == 0) {
        // An index past the node array, somewhere in a run of kept entries.
        coherent.state.front[uint32_t(rng.uniform(0, float(count - 1)))] = v.node_count + uint32_t(rng.uniform(0, 9));
        CutOutput o = coherent.output();
        REQUIRE(fas::rt::selectCutCoherent(o, coherent.state, v, params(48.02f, 40, 30), coherent.scratch.data(),
                                           coherent.scratch.size()) == Status::BadParams);
        REQUIRE(o.count == 0);
        REQUIRE(coherent.state.count == 0);
      } else {
        // An output buffer shorter than the cut: reported, nothing written past it.
        const uint32_t capacity = uint32_t(rng.uniform(1, float(count - 1)));
        const uint32_t guard = 0xdeadbeefu;
        std::fill(coherent.nodes.begin(), coherent.nodes.end(), guard);
        CutOutput o = coherent.output();
        o.capacity = capacity;
        REQUIRE(fas::rt::selectCutCoherent(o, coherent.state, v, params(48.02f, 40, 30), coherent.scratch.data(),
                                           coherent.scratch.size()) == Status::BufferTooSmall);
        REQUIRE(o.count == 0);
        for (uint32_t k = capacity; k < coherent.nodes.size(); ++k) REQUIRE(coherent.nodes[k] == guard);
      }
      coherent.state.count = 0;
      REQUIRE(coherent.sorted(coherent.coherent(v, params(48, 40, 29))) == roots.sorted(roots.cut(v, params(48, 40, 29))));
    }
  }
  SECTION("a state too small for the hierarchy is reported") {
    CutState small;
    std::vector<uint32_t> memory(4);
    REQUIRE(fas::rt::initCutState(small, memory.data(), memory.size() * 4, v) == Status::BufferTooSmall);
  }
}

TEST_CASE("selectCutCoherent: the SIMD copy of kept entries gives the scalar loop's output and state") {
  struct RestoreSimd {
    ~RestoreSimd() { fas::rt::setSelectSimd(true); }
  } restore;
  std::vector<SelectKernel> kernels{SelectKernel::Scalar};
  for (const SelectKernel k : {SelectKernel::Avx512, SelectKernel::Avx2}) {
    fas::rt::setSelectKernelLimit(k);
    if (fas::rt::selectKernel() == k) kernels.push_back(k);
  }
  if (kernels.size() == 1) WARN("no SIMD kernel on this CPU or build: only the scalar loop runs");
  // The grid's fronts hold long runs of consecutive siblings; the kd tree's (fan-outs 2 to
  // 12 over random disks) change parent every few entries.
  Rng disk_rng{5};
  const RandomDisks disks = randomDisks(disk_rng, 6000, 100.f);
  const bool kd = GENERATE(false, true);
  const auto h = kd ? fas::test::makeKdHierarchy(disks.positions.data(), disks.radii.data(), 6000, 5, 12)
                    : makeGridHierarchy(96, 80, 16, 4.f);
  INFO((kd ? "kd hierarchy" : "grid hierarchy"));
  const HierarchyView v = h.view();
  const float lo[3] = {0.f, 10.f, -20.f}, hi[3] = {60.f, 50.f, 20.f};
  const auto box = fas::test::boxPlanes(lo, hi);
  // Everything a frame leaves: status, output (with parents and morph factors where asked
  // for), visits, and the state's front and slacks.
  struct Frame {
    Status status;
    uint32_t count, visited;
    std::vector<uint32_t> nodes, parents, front;
    std::vector<float> morph, slack;
    bool guard_intact;
  };
  auto trace = [&](SelectKernel kernel) {
    fas::rt::setSelectKernelLimit(kernel);
    REQUIRE(fas::rt::selectKernel() == kernel);
    Buffers b(v);
    Rng rng{31};
    float x = 48, y = 40, z = 40;
    std::vector<Frame> frames;
    for (int frame = 0; frame < 240; ++frame) {
      // Small moves (most entries keep their slack, in runs longer than a vector), sometimes a
      // jump; culling for a stretch (culled entries among the kept ones).
      if (frame % 60 == 59) x = rng.uniform(0, 100), y = rng.uniform(0, 80), z = rng.uniform(5, 80);
      x += rng.uniform(-0.05f, 0.05f), y += rng.uniform(-0.05f, 0.05f), z *= rng.uniform(0.995f, 1.003f);
      // Far away for a stretch: the grid's 30 roots fill whole vectors of the output.
      ViewParams p = params(x, y, frame >= 200 && frame < 212 ? z * 200.f : z);
      if (frame >= 80 && frame < 160) p.frustum_planes = box.data();
      // Parents and morph factors, each alone, both or neither (writeMorph's SIMD passes).
      CutOutput o = b.output(frame % 4 != 0);
      if (frame % 4 == 2) o.parents = nullptr;
      if (frame % 4 == 3) o.morph = nullptr;
      const uint32_t guard = 0xdeadbeefu;
      const bool corrupt = frame % 17 == 16 && b.state.count > 1, short_output = frame % 13 == 12;
      if (corrupt)  // an index past the node array inside a run of kept entries
        b.state.front[uint32_t(rng.uniform(0, float(b.state.count - 1)))] = v.node_count + uint32_t(rng.uniform(0, 9));
      if (short_output) {  // an output shorter than the cut: the copy must stop at its end
        o.capacity = uint32_t(rng.uniform(1, float(std::max(2u, b.state.count))));
        std::fill(b.nodes.begin(), b.nodes.end(), guard);
      }
      Frame f;
      f.status = fas::rt::selectCutCoherent(o, b.state, v, p, b.scratch.data(), b.scratch.size());
      f.count = o.count, f.visited = o.visited;
      f.nodes.assign(b.nodes.begin(), b.nodes.begin() + o.count);
      if (o.parents) f.parents.assign(b.parents.begin(), b.parents.begin() + o.count);
      if (o.morph) f.morph.assign(b.morph.begin(), b.morph.begin() + o.count);
      f.front.assign(b.state.front, b.state.front + b.state.count);
      if (b.state.slack_valid) f.slack.assign(b.state.slack, b.state.slack + b.state.count);  // else not computed yet
      f.guard_intact = !short_output || std::all_of(b.nodes.begin() + o.capacity, b.nodes.end(),
                                                    [&](uint32_t n) { return n == guard; });
      if (f.status != Status::Ok) b.state.count = 0;
      frames.push_back(std::move(f));
    }
    return frames;
  };
  const std::vector<Frame> reference = trace(SelectKernel::Scalar);
  int bad_params = 0, too_small = 0, mostly_kept = 0;
  for (const Frame& f : reference) {
    bad_params += f.status == Status::BadParams;
    too_small += f.status == Status::BufferTooSmall;
    mostly_kept += f.status == Status::Ok && f.visited * 10 < f.count;
  }
  // The trace takes every branch of the copy: corrupted entries, short outputs, long kept runs.
  CHECK(bad_params >= 5);
  CHECK(too_small >= 5);
  CHECK(mostly_kept >= 100);
  for (size_t k = 1; k < kernels.size(); ++k) {
    const std::vector<Frame> frames = trace(kernels[k]);
    for (size_t i = 0; i < frames.size(); ++i) {
      INFO("kernel " << uint32_t(kernels[k]) << ", frame " << i);
      REQUIRE(frames[i].status == reference[i].status);
      REQUIRE(frames[i].count == reference[i].count);
      REQUIRE(frames[i].visited == reference[i].visited);
      REQUIRE(frames[i].nodes == reference[i].nodes);
      REQUIRE(frames[i].parents == reference[i].parents);
      REQUIRE(frames[i].morph.size() == reference[i].morph.size());
      REQUIRE((frames[i].morph.empty() ||
               std::memcmp(frames[i].morph.data(), reference[i].morph.data(), 4 * frames[i].morph.size()) == 0));
      REQUIRE(frames[i].front == reference[i].front);
      REQUIRE(frames[i].slack.size() == reference[i].slack.size());
      REQUIRE((frames[i].slack.empty() ||
               std::memcmp(frames[i].slack.data(), reference[i].slack.data(), 4 * frames[i].slack.size()) == 0));
      REQUIRE(frames[i].guard_intact);
    }
  }
}

TEST_CASE("selectLevel") {
  const auto h = makeGridHierarchy(64, 64, 64, 0.f, false, 6);
  const HierarchyView v = h.view();
  float sphere[4];
  fas::rt::modelBoundingSphere(sphere, v);
  const float s = fas::rt::projectionScale(1.f, 720.f);
  auto distanceFor = [&](float eye_z) {
    return std::max(std::fabs(eye_z - sphere[2]) - sphere[3], fas::rt::kMinDistance);
  };
  // Camera above the sphere center, so the distance is simply |z - cz| - r.
  auto at = [&](float z) { return params(sphere[0], sphere[1], z); };

  SECTION("the coarsest level within the threshold is chosen") {
    for (float z = sphere[2] + sphere[3] + 1.f; z < 50000.f; z *= 1.1f) {
      fas::rt::LevelSelector sel;
      uint32_t level = 99;
      REQUIRE(fas::rt::selectLevel(&level, sel, v, at(z), sphere) == Status::Ok);
      uint32_t expected = 0;
      for (uint32_t l = 0; l < v.level_count; ++l)
        if (v.level_error[l] * s / distanceFor(z) <= 1.f) expected = l;
      REQUIRE(level == expected);
    }
  }
  SECTION("a camera oscillating around a switching distance does not flip every frame") {
    // Distance where level 3 becomes acceptable: error * s / d = 1.
    const float d_switch = v.level_error[3] * s;
    const float z_switch = sphere[2] + sphere[3] + d_switch;
    fas::rt::LevelSelector sel;
    uint32_t level = 0, switches = 0, last = kNoNode;
    for (int frame = 0; frame < 100; ++frame) {
      const float z = z_switch * (frame % 2 ? 1.03f : 0.97f);
      REQUIRE(fas::rt::selectLevel(&level, sel, v, at(z), sphere) == Status::Ok);
      if (last != kNoNode && level != last) ++switches;
      last = level;
    }
    REQUIRE(switches <= 1);
    // Without hysteresis the same path flips every frame.
    fas::rt::LevelSelector plain;
    plain.hysteresis = 0.f;
    switches = 0, last = kNoNode;
    for (int frame = 0; frame < 100; ++frame) {
      const float z = z_switch * (frame % 2 ? 1.03f : 0.97f);
      REQUIRE(fas::rt::selectLevel(&level, plain, v, at(z), sphere) == Status::Ok);
      if (last != kNoNode && level != last) ++switches;
      last = level;
    }
    REQUIRE(switches == 99);
  }
  SECTION("moving in always switches to a finer level at once") {
    fas::rt::LevelSelector sel;
    uint32_t level = 0;
    REQUIRE(fas::rt::selectLevel(&level, sel, v, at(1e5f), sphere) == Status::Ok);
    REQUIRE(level == v.level_count - 1);
    REQUIRE(fas::rt::selectLevel(&level, sel, v, at(sphere[2] + sphere[3] + 1.f), sphere) == Status::Ok);
    REQUIRE(level == 0);
  }
  SECTION("a view without levels is reported") {
    HierarchyView none = v;
    none.level_count = 0;
    fas::rt::LevelSelector sel;
    uint32_t level = 0;
    REQUIRE(fas::rt::selectLevel(&level, sel, none, at(100), sphere) == Status::BadCounts);
  }
}

TEST_CASE("modelBoundingSphere") {
  const auto h = makeGridHierarchy(50, 30, 8, 5.f);
  const HierarchyView v = h.view();
  float sphere[4];
  fas::rt::modelBoundingSphere(sphere, v);
  SECTION("the sphere contains every root's sphere") {
    for (uint32_t r = 0; r < v.root_count; ++r) {
      const float* b = v.bounds + 4 * r;
      const float d = std::sqrt((b[0] - sphere[0]) * (b[0] - sphere[0]) + (b[1] - sphere[1]) * (b[1] - sphere[1]) +
                                (b[2] - sphere[2]) * (b[2] - sphere[2]));
      REQUIRE(d + b[3] <= sphere[3]);
    }
    REQUIRE(sphere[3] < 40.f);  // not absurdly loose: the grid's half-diagonal is ~29
  }
}

TEST_CASE("frustumPlanesFromMatrix") {
  // A camera at (0, 0, 10) looking at the origin, 60 degrees vertical, square viewport.
  const glm::mat4 vp = glm::perspective(1.0472f, 1.f, 0.5f, 100.f) *
                       glm::lookAt(glm::vec3(0, 0, 10), glm::vec3(0), glm::vec3(0, 1, 0));
  float planes[24];
  fas::rt::frustumPlanesFromMatrix(planes, glm::value_ptr(vp));
  auto inside = [&](float x, float y, float z, float r) {
    const float b[4] = {x, y, z, r};
    return fas::test::sphereVisible(planes, b);
  };
  SECTION("points in view are inside and points behind or beside are outside") {
    REQUIRE(inside(0, 0, 0, 0));
    REQUIRE(inside(3, -3, 0, 0));     // tan(30 deg) * 10 = 5.77 at the origin's depth
    REQUIRE_FALSE(inside(0, 0, 20, 0.1f));   // behind the camera
    REQUIRE_FALSE(inside(8, 0, 0, 0.1f));    // right of the view
    REQUIRE_FALSE(inside(0, 0, -200, 1.f));  // beyond the far plane
    REQUIRE(inside(8, 0, 0, 3.f));           // a sphere reaching into the view
  }
}

TEST_CASE("selectCut: the SIMD kernels select and morph exactly as the scalar loops") {
  if (!fas::rt::selectSimdActive()) {
    WARN("no SIMD kernel on this CPU or build: only the scalar loop runs, nothing to compare");
    return;
  }
  struct RestoreSimd {
    ~RestoreSimd() { fas::rt::setSelectSimd(true); }
  } restore;
  // Every kernel this CPU runs: AVX-512 (where present) and AVX2, each against the scalar loop.
  std::vector<SelectKernel> kernels;
  for (const SelectKernel k : {SelectKernel::Avx512, SelectKernel::Avx2}) {
    fas::rt::setSelectKernelLimit(k);
    if (fas::rt::selectKernel() == k) kernels.push_back(k);
  }
  if (std::find(kernels.begin(), kernels.end(), SelectKernel::Avx512) == kernels.end())
    WARN("no AVX-512 on this CPU: only the AVX2 kernel is compared");
  // Random surfels for kd hierarchies: binary, and fan-outs of 2 to 12 and 2 to 40 (wider than
  // a vector, as the baker's neighborhoods can be).
  Rng rng{77};
  const uint32_t count = 3000;
  const RandomDisks disks = randomDisks(rng, count, 100.f);
  const float* positions = disks.positions.data();
  const float* radii = disks.radii.data();
  std::vector<fas::test::SyntheticHierarchy> hierarchies;
  hierarchies.push_back(makeGridHierarchy(96, 80, 16, 4.f));
  hierarchies.push_back(makeGridHierarchy(2, 2, 2, 1.f));  // 7 nodes: every vector runs past the arrays
  hierarchies.push_back(makeGridHierarchy(5, 3, 4, 1.f));
  hierarchies.push_back(fas::test::makeKdHierarchy(positions, radii, count));
  hierarchies.push_back(fas::test::makeKdHierarchy(positions, radii, count, 5, 12));
  hierarchies.push_back(fas::test::makeKdHierarchy(positions, radii, count, 5, 40));
  hierarchies.push_back(fas::test::makeKdHierarchy(positions, radii, 11, 3, 5));
  // Single-child chains: every lane of a chunk has another parent (found by fuzzing).
  hierarchies.push_back(fas::test::makeCombHierarchy(positions, radii, 100, 4));
  for (size_t h = 0; h < hierarchies.size(); ++h) {
    const HierarchyView v = hierarchies[h].view();
    std::vector<uint8_t> vscratch(fas::rt::validateScratchBound(v.node_count));
    REQUIRE(fas::rt::validateHierarchy(v, vscratch.data(), vscratch.size()) == Status::Ok);
    Buffers simd(v), scalar(v);
    float sphere[4];
    fas::rt::modelBoundingSphere(sphere, v);
    for (int view = 0; view < 400; ++view) {
      // Cameras inside, near and far; thresholds from 0 to huge; some views culled.
      const float spread = sphere[3] * (view % 3 == 0 ? 0.5f : view % 3 == 1 ? 2.f : 8.f);
      const glm::vec3 eye(sphere[0] + rng.uniform(-spread, spread), sphere[1] + rng.uniform(-spread, spread),
                          sphere[2] + rng.uniform(-spread, spread));
      const float pixel_error = view % 17 == 0 ? 0.f : view % 19 == 0 ? 1e30f : std::exp(rng.uniform(-3.f, 4.f));
      ViewParams p = params(eye.x, eye.y, eye.z, pixel_error);
      float planes[24];
      if (view % 2) {
        randomFrustum(rng, planes, eye, sphere);
        p.frustum_planes = planes;
      }
      INFO("hierarchy " << h << ", view " << view);
      fas::rt::setSelectSimd(false);
      const CutOutput b = scalar.cut(v, p, true);
      for (const SelectKernel kernel : kernels) {
        INFO("kernel " << (kernel == SelectKernel::Avx512 ? "AVX-512" : "AVX2"));
        fas::rt::setSelectKernelLimit(kernel);
        const CutOutput a = simd.cut(v, p, true);
        REQUIRE(a.count == b.count);
        REQUIRE(a.visited == b.visited);
        REQUIRE(std::equal(simd.nodes.begin(), simd.nodes.begin() + a.count, scalar.nodes.begin()));
        REQUIRE(std::equal(simd.parents.begin(), simd.parents.begin() + a.count, scalar.parents.begin()));
        // Morph factors bit for bit (memcmp: the same floats, not merely equal ones).
        REQUIRE(std::memcmp(simd.morph.data(), scalar.morph.data(), sizeof(float) * a.count) == 0);
        // Partition of all leaves (culled views are compared above only: this checker's double
        // plane test and the selection's float one may disagree on a sphere touching a plane
        // within float rounding, as they did on one view of the 12-ary hierarchy).
        if (!p.frustum_planes) {
          const auto report = checkPartition(v, simd.nodes.data(), a.count, nullptr);
          INFO(report.problem);
          REQUIRE(report.ok);
        }
        // The kernels write parents and morph factors beside the nodes: each output alone, and
        // a budget that does not bind (its plain cut is the result), give the same bits.
        CutOutput only_morph = simd.output(true);
        only_morph.parents = nullptr;
        std::fill(simd.morph.begin(), simd.morph.end(), -1.f);
        REQUIRE(fas::rt::selectCut(only_morph, v, p, simd.scratch.data(), simd.scratch.size()) == Status::Ok);
        REQUIRE(only_morph.count == b.count);
        REQUIRE(std::memcmp(simd.morph.data(), scalar.morph.data(), sizeof(float) * b.count) == 0);
        CutOutput only_parents = simd.output(true);
        only_parents.morph = nullptr;
        std::fill(simd.parents.begin(), simd.parents.end(), 0u);
        REQUIRE(fas::rt::selectCut(only_parents, v, p, simd.scratch.data(), simd.scratch.size()) == Status::Ok);
        REQUIRE(std::equal(simd.parents.begin(), simd.parents.begin() + b.count, scalar.parents.begin()));
        ViewParams loose = p;
        loose.surfel_budget = std::max(b.count, 1u);
        std::fill(simd.morph.begin(), simd.morph.end(), -1.f);
        const CutOutput c = simd.cut(v, loose, true);
        REQUIRE(c.count == b.count);
        REQUIRE_FALSE(c.budget_limited);
        REQUIRE(std::equal(simd.nodes.begin(), simd.nodes.begin() + c.count, scalar.nodes.begin()));
        REQUIRE(std::equal(simd.parents.begin(), simd.parents.begin() + c.count, scalar.parents.begin()));
        REQUIRE(std::memcmp(simd.morph.data(), scalar.morph.data(), sizeof(float) * c.count) == 0);
      }
    }
  }
}

TEST_CASE("selectCut: a budget gives exactly the cut of one max-heap over all pending nodes") {
  // The library refines bucket by bucket and uses a heap only where the budget stops; this
  // compares it with the rule stated plainly, on hierarchies with ties (symmetric grids, equal
  // errors per level), wide fan-outs, many roots, and buckets larger than the trial's room.
  Rng rng{91};
  const uint32_t count = 4000;
  const RandomDisks disks = randomDisks(rng, count, 100.f);
  const float* positions = disks.positions.data();
  const float* radii = disks.radii.data();
  std::vector<fas::test::SyntheticHierarchy> hierarchies;
  hierarchies.push_back(makeGridHierarchy(96, 80, 16, 4.f));
  hierarchies.push_back(makeGridHierarchy(64, 64, 64, 0.f, false, 6));  // flat, one root: big buckets
  hierarchies.push_back(makeGridHierarchy(64, 48, 4, 0.f));              // 192 roots
  hierarchies.push_back(makeGridHierarchy(2, 2, 2, 1.f));
  hierarchies.push_back(fas::test::makeKdHierarchy(positions, radii, count));
  hierarchies.push_back(fas::test::makeKdHierarchy(positions, radii, count, 5, 12));
  hierarchies.push_back(fas::test::makeKdHierarchy(positions, radii, count, 5, 40));
  // Enough leaves for the full bucket range (smaller hierarchies get fewer buckets, or a heap).
  const uint32_t large = 40000;
  const RandomDisks large_disks = randomDisks(rng, large, 300.f);
  hierarchies.push_back(
      fas::test::makeKdHierarchy(large_disks.positions.data(), large_disks.radii.data(), large, 5, 6));
  uint64_t limited_views = 0, compared = 0;
  for (size_t h = 0; h < hierarchies.size(); ++h) {
    const HierarchyView v = hierarchies[h].view();
    std::vector<uint8_t> vscratch(fas::rt::validateScratchBound(v.node_count));
    REQUIRE(fas::rt::validateHierarchy(v, vscratch.data(), vscratch.size()) == Status::Ok);
    Buffers buf(v);
    float sphere[4];
    fas::rt::modelBoundingSphere(sphere, v);
    for (int view = 0; view < 300; ++view) {
      const float spread = sphere[3] * (view % 3 == 0 ? 0.5f : view % 3 == 1 ? 2.f : 8.f);
      glm::vec3 eye(sphere[0] + rng.uniform(-spread, spread), sphere[1] + rng.uniform(-spread, spread),
                    sphere[2] + rng.uniform(-spread, spread));
      if (view % 11 == 0) eye = glm::vec3(sphere[0], sphere[1], sphere[2] + spread);  // symmetric: ties
      const float pixel_error = view % 7 == 0 ? 0.f : std::exp(rng.uniform(-4.f, 2.f));
      ViewParams p = params(eye.x, eye.y, eye.z, pixel_error);
      p.surfel_budget = uint32_t(std::exp(rng.uniform(0.f, std::log(float(v.leaf_count) * 1.2f))));
      if (p.surfel_budget == 0) p.surfel_budget = 1;
      float planes[24];
      if (view % 2) {
        randomFrustum(rng, planes, eye, sphere);
        p.frustum_planes = planes;
      }
      INFO("hierarchy " << h << ", view " << view << ", budget " << p.surfel_budget);
      const ReferenceBudgetCut r = referenceBudgetCut(v, p);
      // The SIMD kernels take the fast start (two passes in memory order), the scalar loops
      // the bucket loop from the first bucket.
      for (const SelectKernel kernel : {SelectKernel::Avx512, SelectKernel::Avx2, SelectKernel::Scalar}) {
        INFO("kernel limit " << int(kernel));
        fas::rt::setSelectKernelLimit(kernel);
        const CutOutput o = buf.cut(v, p, true);
        fas::rt::setSelectKernelLimit(SelectKernel::Avx512);
        REQUIRE(buf.sorted(o) == r.nodes);
        REQUIRE(o.budget_limited == r.limited);
        REQUIRE(o.budget_exceeded == r.exceeded);
        REQUIRE(o.threshold == r.threshold);
      }
      limited_views += r.limited ? 1 : 0;
      ++compared;
    }
  }
  // Most views bind (the budgets are drawn below the leaf count on a log scale).
  REQUIRE(limited_views > compared / 2);
}

TEST_CASE("selectCutCoherent: a budget starts at the previous frame's stop and still gives the heap's cut") {
  // The coherent call keeps the bucket where the budget stopped (CutState::budget_bucket) and
  // the next frame tries it first, skipping the counting pass when its output pass confirms
  // that every earlier bucket fits. Paths of small steps (the stop stays or moves a bucket),
  // jumps, budgets that shrink (the kept bucket is then past the stop: the check must fail)
  // or grow, thresholds that change and frustums: every frame the heap's cut.
  Rng rng{123};
  const uint32_t count = 4000, large = 40000;
  const RandomDisks disks = randomDisks(rng, count, 100.f);
  const RandomDisks large_disks = randomDisks(rng, large, 300.f);
  std::vector<fas::test::SyntheticHierarchy> hierarchies;
  hierarchies.push_back(makeGridHierarchy(96, 80, 16, 4.f));
  hierarchies.push_back(makeGridHierarchy(64, 64, 64, 0.f, false, 6));  // flat, one root: big buckets
  hierarchies.push_back(makeGridHierarchy(64, 48, 4, 0.f));              // 192 roots
  hierarchies.push_back(fas::test::makeKdHierarchy(disks.positions.data(), disks.radii.data(), count, 5, 12));
  hierarchies.push_back(
      fas::test::makeKdHierarchy(large_disks.positions.data(), large_disks.radii.data(), large, 5, 6));
  std::vector<SelectKernel> kernels;
  fas::rt::setSelectKernelLimit(SelectKernel::Avx512);
  if (fas::rt::selectKernel() == SelectKernel::Avx512) kernels.push_back(SelectKernel::Avx512);
  fas::rt::setSelectKernelLimit(SelectKernel::Avx2);
  if (fas::rt::selectKernel() == SelectKernel::Avx2) kernels.push_back(SelectKernel::Avx2);
  fas::rt::setSelectKernelLimit(SelectKernel::Avx512);
  if (kernels.empty()) WARN("no AVX2 on this CPU: the budget has no fast start, the hint is not used");
  kernels.push_back(SelectKernel::Scalar);
  for (size_t h = 0; h < hierarchies.size(); ++h) {
    const HierarchyView v = hierarchies[h].view();
    std::vector<uint8_t> vscratch(fas::rt::validateScratchBound(v.node_count));
    REQUIRE(fas::rt::validateHierarchy(v, vscratch.data(), vscratch.size()) == Status::Ok);
    float sphere[4];
    fas::rt::modelBoundingSphere(sphere, v);
    for (const SelectKernel kernel : kernels) {
      fas::rt::setSelectKernelLimit(kernel);
      Buffers coherent(v), plain(v);
      uint32_t frames = 0, hinted_frames = 0, fewer_visits = 0;
      for (int path = 0; path < 6; ++path) {
        const glm::vec3 dir = glm::normalize(glm::vec3(rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f), 0.7f));
        float distance = sphere[3] * rng.uniform(1.5f, 6.f);
        uint32_t budget = uint32_t(float(v.leaf_count) * rng.uniform(0.01f, 0.3f)) + 1;
        float pixel_error = std::exp(rng.uniform(-4.f, -1.f));
        for (int f = 0; f < 40; ++f) {
          distance *= f == 25 ? 0.6f : 0.996f;  // small steps towards the model, one jump
          if (f == 15) budget = budget / 2 + 1;  // the kept bucket is past the new stop
          if (f == 20) budget = budget * 3;
          if (f == 30) pixel_error *= 0.5f;
          const glm::vec3 eye = glm::vec3(sphere[0], sphere[1], sphere[2]) + dir * distance;
          ViewParams p = params(eye.x, eye.y, eye.z, pixel_error);
          p.surfel_budget = budget;
          float planes[24];
          if (path % 3 == 2) {
            randomFrustum(rng, planes, eye, sphere);
            p.frustum_planes = planes;
          }
          INFO("hierarchy " << h << ", kernel " << int(kernel) << ", path " << path << ", frame " << f
                            << ", budget " << budget);
          const uint32_t hint = coherent.state.budget_bucket;
          const CutOutput c = coherent.coherent(v, p);
          const CutOutput o = plain.cut(v, p);
          const ReferenceBudgetCut r = referenceBudgetCut(v, p);
          REQUIRE(coherent.sorted(c) == r.nodes);
          REQUIRE(c.budget_limited == r.limited);
          REQUIRE(c.budget_exceeded == r.exceeded);
          REQUIRE(c.threshold == r.threshold);
          REQUIRE(coherent.state.count == 0);  // a budget keeps no front
          if (kernel == SelectKernel::Scalar) REQUIRE(coherent.state.budget_bucket == 0xffffffffu);
          ++frames;
          if (hint != 0xffffffffu && r.limited) {
            ++hinted_frames;
            if (c.visited < o.visited) ++fewer_visits;
          }
        }
      }
      INFO("hierarchy " << h << ", kernel " << int(kernel) << ": " << fewer_visits << " of " << hinted_frames
                        << " hinted frames visited fewer nodes than selectCut, of " << frames);
      // With a SIMD kernel most frames follow a binding one and start at its stop, visiting
      // fewer nodes than the two passes from scratch.
      if (kernel != SelectKernel::Scalar) {
        REQUIRE(hinted_frames > frames / 2);
        REQUIRE(fewer_visits > hinted_frames / 2);
      }
    }
  }
  fas::rt::setSelectKernelLimit(SelectKernel::Avx512);
}

TEST_CASE("selectCut: a budget keeps a child whose rounded proj exceeds its parent's") {
  // R (root) -> P, Q;  P -> C, D;  C -> two leaves. R's sphere is P's and its error twice P's,
  // so proj(P) is exactly proj(R) / 2, on a bucket boundary of the budgeted cut. C touches P's
  // sphere on the camera's side with P's error, so proj(C) equals proj(P) but for rounding; a
  // camera is searched where rounding makes it larger. The heap then takes C right after P;
  // the bucketed cut must not file C in a bucket it has already passed.
  Rng rng{5};
  const float s = fas::rt::projectionScale(1.0f, 720.f);
  fas::test::SyntheticHierarchy h;
  bool found = false;
  for (int attempt = 0; attempt < 100000 && !found; ++attempt) {
    const float delta = rng.uniform(0.01f, 0.5f);
    float rc = 1.f - delta;
    while (double(delta) + double(rc) > 1.0) rc = std::nextafter(rc, 0.f);
    const float eye[3] = {rng.uniform(2.f, 50.f), rng.uniform(-0.3f, 0.3f), rng.uniform(-0.3f, 0.3f)};
    auto d = [&](float cx, float r) {
      const float dx = cx - eye[0], dy = -eye[1], dz = -eye[2];
      return std::max(std::sqrt(dx * dx + dy * dy + dz * dz) - r, fas::rt::kMinDistance);
    };
    if (!(1.f * s / d(delta, rc) > 1.f * s / d(0.f, 1.f))) continue;
    found = true;
    h.leaf_count = 4;
    h.root_count = 1;
    h.parent = {kNoNode, 0, 0, 1, 1, 3, 3};
    h.first_child = {1, 3, 0, 5, 0, 0, 0};
    h.child_count = {2, 2, 0, 2, 0, 0, 0};
    h.step = {4, 3, 0, 2, 0, 0, 0};
    h.error = {2.f, 1.f, 0.f, 1.f, 0.f, 0.f, 0.f};
    h.bounds = {0, 0, 0, 1,  0, 0, 0, 1,  -0.5f, 0, 0, 0.4f,  delta, 0, 0, rc,  -0.5f, 0, 0, 0.4f,
                delta - 0.05f * rc, 0, 0, 0.1f * rc,  delta + 0.05f * rc, 0, 0, 0.1f * rc};
    const HierarchyView v = h.view();
    std::vector<uint8_t> vscratch(fas::rt::validateScratchBound(v.node_count));
    REQUIRE(fas::rt::validateHierarchy(v, vscratch.data(), vscratch.size()) == Status::Ok);
    Buffers buf(v);
    ViewParams p = params(eye[0], eye[1], eye[2], 0.f);
    p.surfel_budget = 3;
    const CutOutput o = buf.cut(v, p);
    const ReferenceBudgetCut r = referenceBudgetCut(v, p);
    REQUIRE(r.nodes == std::vector<uint32_t>{2, 3, 4});  // Q, C, D: C is left unrefined
    REQUIRE(buf.sorted(o) == r.nodes);
    REQUIRE(o.threshold == r.threshold);
  }
  REQUIRE(found);
}

TEST_CASE("selectCut: a budget on chains of single children, all in one bucket") {
  // A chain of single children above a binary tree, every interior node with the same sphere
  // and error: from far away all of them have the same proj (ties by index decide), and the
  // trial over that one bucket runs out of room (a chain adds nodes to walk but none to the
  // cut), so the heap decides.
  fas::test::SyntheticHierarchy h;
  const uint32_t chain = 3000, tree_leaves = 1024;  // chain > 2 leaves: more than the trial's room
  // Nodes: chain 0..chain-1, then a complete binary tree of 2 * tree_leaves - 1 nodes.
  const uint32_t tree_root = chain - 1, total = chain - 1 + 2 * tree_leaves - 1;
  h.leaf_count = tree_leaves;
  h.root_count = 1;
  h.parent.assign(total, kNoNode);
  h.first_child.assign(total, 0);
  h.child_count.assign(total, 0);
  h.step.assign(total, 0);
  h.error.assign(total, 0.f);
  h.bounds.assign(4 * size_t(total), 0.f);
  for (uint32_t i = 0; i + 1 < chain; ++i) {
    h.first_child[i] = i + 1, h.child_count[i] = 1, h.parent[i + 1] = i;
  }
  for (uint32_t t = 0; t + 1 < tree_leaves; ++t) {  // heap layout below tree_root
    const uint32_t n = tree_root + t;
    h.first_child[n] = tree_root + 2 * t + 1, h.child_count[n] = 2;
    h.parent[tree_root + 2 * t + 1] = h.parent[tree_root + 2 * t + 2] = n;
  }
  for (uint32_t n = 0; n < total; ++n) {
    h.step[n] = total - n;
    h.bounds[4 * size_t(n) + 3] = 1.f;  // one sphere for all: nested, equal proj
    if (h.child_count[n]) h.error[n] = 1.f;
  }
  const HierarchyView v = h.view();
  std::vector<uint8_t> vscratch(fas::rt::validateScratchBound(v.node_count));
  REQUIRE(fas::rt::validateHierarchy(v, vscratch.data(), vscratch.size()) == Status::Ok);
  Buffers buf(v);
  for (uint32_t budget : {1u, 2u, 3u, 100u, 777u, 1023u, 1024u, 5000u}) {
    INFO("budget " << budget);
    ViewParams p = params(1000.f, 0.f, 0.f, 1e-4f);
    p.surfel_budget = budget;
    const CutOutput o = buf.cut(v, p);
    const ReferenceBudgetCut r = referenceBudgetCut(v, p);
    REQUIRE(buf.sorted(o) == r.nodes);
    REQUIRE(o.budget_limited == r.limited);
    REQUIRE(o.threshold == r.threshold);
    REQUIRE(o.count == std::min(budget, tree_leaves));
  }
}
