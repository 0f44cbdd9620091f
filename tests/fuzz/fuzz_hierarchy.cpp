// libFuzzer target: the runtime's hierarchy validation (validateHierarchy with array sizes, as
// an engine calls it on arrays read from a file) and, on every hierarchy it accepts, the
// selection functions. What is checked is the promise of runtime/hierarchy.h: after Status::Ok
// a traversal from the roots visits each node exactly once and stays in bounds, and the
// selection functions then never read or write out of bounds (ASan) and return a cut that is a
// set of disjoint subtrees.
//
// Input: byte 0 picks how the rest is read.
//  - even: raw. Five u32 header fields (version, node, leaf, root and level counts), then the
//    eight arrays, each a u16 element count followed by that many elements. Each array is
//    copied into a heap block of exactly its length, so any read past a short array is caught.
//  - odd: built. A valid breadth-first forest is generated from the bytes (shape, errors,
//    bounds, levels), then a few entries are overwritten with values from the bytes: the
//    validator sees near-valid hierarchies, which random bytes almost never give.
// The remaining bytes give view parameters for the selection.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "fas/runtime/cut_index.h"
#include "fas/runtime/hierarchy.h"
#include "fas/runtime/select.h"
#include "fuzz_common.h"

namespace {

using namespace fas::rt;
using fas::fuzz::broken;

class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : p_(data), n_(size) {}
  size_t left() const { return n_; }
  template <typename T>
  T get() {
    T v{};
    const size_t k = n_ < sizeof(T) ? n_ : sizeof(T);
    std::memcpy(&v, p_, k);
    p_ += k;
    n_ -= k;
    return v;
  }
  uint8_t byte() { return get<uint8_t>(); }

 private:
  const uint8_t* p_;
  size_t n_;
};

struct Arrays {
  std::vector<uint32_t> parent, first_child, child_count, step, level_size;
  std::vector<float> error, bounds, level_error;
};

template <typename T>
const T* ptr(const std::vector<T>& v) {
  return v.empty() ? nullptr : v.data();
}

void point(HierarchyView& view, HierarchyArraySizes& sizes, const Arrays& a) {
  view.parent = ptr(a.parent);
  view.first_child = ptr(a.first_child);
  view.child_count = ptr(a.child_count);
  view.step = ptr(a.step);
  view.error = ptr(a.error);
  view.bounds = ptr(a.bounds);
  view.level_error = ptr(a.level_error);
  view.level_size = ptr(a.level_size);
  sizes.parent = a.parent.size();
  sizes.first_child = a.first_child.size();
  sizes.child_count = a.child_count.size();
  sizes.step = a.step.size();
  sizes.error = a.error.size();
  sizes.bounds = a.bounds.size();
  sizes.level_error = a.level_error.size();
  sizes.level_size = a.level_size.size();
}

template <typename T>
void readArray(Bytes& in, std::vector<T>& out) {
  const size_t count = in.get<uint16_t>();
  out.clear();
  for (size_t i = 0; i < count && in.left() > 0; ++i) out.push_back(in.get<T>());
  out.shrink_to_fit();  // exactly sized: ASan sees one element past the end
}

void readRaw(Bytes& in, HierarchyView& view, Arrays& a) {
  view.version = in.get<uint32_t>();
  view.node_count = in.get<uint32_t>();
  view.leaf_count = in.get<uint32_t>();
  view.root_count = in.get<uint32_t>();
  view.level_count = in.get<uint32_t>();
  readArray(in, a.parent);
  readArray(in, a.first_child);
  readArray(in, a.child_count);
  readArray(in, a.step);
  readArray(in, a.error);
  readArray(in, a.bounds);
  readArray(in, a.level_error);
  readArray(in, a.level_size);
}

constexpr uint32_t kMaxBuiltNodes = 4096;

void build(Bytes& in, HierarchyView& view, Arrays& a) {
  const uint32_t roots = 1 + in.byte() % 4;
  a.parent.assign(roots, kNoNode);
  a.error.clear();
  a.bounds.clear();
  for (uint32_t r = 0; r < roots; ++r) {
    a.error.push_back(float(in.byte()) * 0.25f);
    for (int c = 0; c < 3; ++c) a.bounds.push_back(float(int(in.byte()) - 128));
    a.bounds.push_back(float(in.byte()) + 1.f);
  }
  a.first_child.clear();
  a.child_count.clear();
  // Breadth first: node i's children are appended at the end, so they follow every node
  // created before them, as the format requires.
  for (uint32_t i = 0; i < a.parent.size(); ++i) {
    uint32_t children = in.left() > 0 ? in.byte() % 5 : 0;
    if (a.parent.size() + children > kMaxBuiltNodes) children = 0;
    a.first_child.push_back(children ? uint32_t(a.parent.size()) : 0);
    a.child_count.push_back(children);
    for (uint32_t c = 0; c < children; ++c) {
      a.parent.push_back(i);
      a.error.push_back(a.error[i] * float(in.byte()) / 255.f);
      // Nested, as validateHierarchy requires (the overwrites below may break it): the center
      // moves by at most 0.87 r, the radius fits in what is left.
      const size_t child = a.bounds.size();
      for (int k = 0; k < 3; ++k) a.bounds.push_back(a.bounds[4 * i + k] + (float(in.byte()) - 128.f) / 256.f * a.bounds[4 * i + 3]);
      const float dx = a.bounds[child] - a.bounds[4 * i], dy = a.bounds[child + 1] - a.bounds[4 * i + 1],
                  dz = a.bounds[child + 2] - a.bounds[4 * i + 2];
      const float room = std::max(0.f, a.bounds[4 * i + 3] - std::sqrt(dx * dx + dy * dy + dz * dz));
      a.bounds.push_back(room * float(in.byte()) / 255.f);
      while (a.bounds[child + 3] > 0.f && !sphereContains(&a.bounds[4 * i], &a.bounds[child]))
        a.bounds[child + 3] = std::nextafter(a.bounds[child + 3], 0.f);
      if (!sphereContains(&a.bounds[4 * i], &a.bounds[child]))  // float center rounding
        for (int k = 0; k < 4; ++k) a.bounds[child + k] = a.bounds[4 * i + k];
    }
  }
  const uint32_t n = uint32_t(a.parent.size());
  uint32_t leaves = 0;
  a.step.assign(n, 0);
  for (uint32_t i = 0; i < n; ++i) {
    leaves += a.child_count[i] == 0;
    a.step[i] = a.child_count[i] ? n - i : 0;
  }
  const uint32_t levels = in.byte() % 4;
  a.level_error.clear();
  a.level_size.clear();
  for (uint32_t l = 0; l < levels; ++l) {
    a.level_error.push_back(float(l) * float(in.byte()));
    a.level_size.push_back(1 + in.get<uint16_t>() % leaves);
  }
  view.version = kHierarchyVersion;
  view.node_count = n;
  view.leaf_count = leaves;
  view.root_count = roots;
  view.level_count = levels;

  // A few targeted corruptions.
  const uint32_t edits = in.byte() % 4;
  for (uint32_t e = 0; e < edits; ++e) {
    const uint8_t which = in.byte();
    const uint32_t index = in.get<uint16_t>();
    const uint32_t value = in.get<uint32_t>();
    float fvalue;
    std::memcpy(&fvalue, &value, 4);
    switch (which % 12) {
      case 0: if (index < n) a.parent[index] = value % (n + 2) == n + 1 ? kNoNode : value % (n + 2); break;
      case 1: if (index < n) a.first_child[index] = value % (n + 2); break;
      case 2: if (index < n) a.child_count[index] = value % 6; break;
      case 3: if (index < n) a.error[index] = fvalue; break;
      case 4: if (index < 4 * n) a.bounds[index] = fvalue; break;
      case 5: view.node_count = value; break;
      case 6: view.leaf_count = value % (n + 2); break;
      case 7: view.root_count = value % (n + 2); break;
      case 8: view.level_count = value % 8; break;
      case 9: if (index < a.level_size.size()) a.level_size[index] = value; break;
      case 10: if (index < a.level_error.size()) a.level_error[index] = fvalue; break;
      case 11: {
        // Truncate one array (an accessor shorter than the counts).
        std::vector<uint32_t>* arrays[] = {&a.parent, &a.first_child, &a.child_count, &a.step};
        std::vector<uint32_t>& arr = *arrays[value % 4];
        if (index < arr.size()) arr.resize(index);
        break;
      }
    }
  }
  for (auto* v : {&a.parent, &a.first_child, &a.child_count, &a.step, &a.level_size}) v->shrink_to_fit();
  for (auto* v : {&a.error, &a.bounds, &a.level_error}) v->shrink_to_fit();
}

// The promise of Status::Ok: from the roots, each node is reached once, all in bounds.
void checkTraversal(const HierarchyView& v) {
  std::vector<uint8_t> seen(v.node_count, 0);
  std::vector<uint32_t> stack;
  for (uint32_t r = 0; r < v.root_count; ++r) stack.push_back(r);
  uint64_t visited = 0, leaves = 0;
  while (!stack.empty()) {
    const uint32_t i = stack.back();
    stack.pop_back();
    if (i >= v.node_count) broken("traversal left the node array");
    if (seen[i]) broken("traversal reached a node twice");
    seen[i] = 1;
    ++visited;
    if (v.child_count[i] == 0) ++leaves;
    for (uint32_t c = 0; c < v.child_count[i]; ++c) stack.push_back(v.first_child[i] + c);
  }
  if (visited != v.node_count) broken("traversal missed nodes");
  if (leaves != v.leaf_count) broken("leaf count differs from the leaves reached");
}

void checkCut(const HierarchyView& v, const CutOutput& out) {
  if (out.count > out.capacity) broken("cut larger than its capacity");
  std::vector<uint8_t> selected(v.node_count, 0);
  for (uint32_t k = 0; k < out.count; ++k) {
    const uint32_t n = out.nodes[k];
    if (n >= v.node_count) broken("cut node out of range");
    if (selected[n]) broken("cut lists a node twice");
    selected[n] = 1;
    if (out.parents && out.parents[k] != v.parent[n]) broken("cut parent differs from the hierarchy");
    if (out.morph && !(out.morph[k] >= 0.f && out.morph[k] <= 1.f)) broken("morph factor outside [0, 1]");
  }
  // Disjoint subtrees: no selected node has a selected ancestor.
  for (uint32_t k = 0; k < out.count; ++k)
    for (uint32_t p = v.parent[out.nodes[k]]; p != kNoNode; p = v.parent[p])
      if (selected[p]) broken("cut holds a node and its ancestor");
}

ViewParams readParams(Bytes& in, std::vector<float>& planes) {
  ViewParams p;
  const uint8_t flags = in.byte();
  for (float& c : p.camera_position) c = (flags & 1) ? in.get<float>() : float(int(in.byte()) - 128);
  if (flags & 2) {
    p.projection_scale = in.get<float>();
  } else {
    p.fov_y = (flags & 4) ? in.get<float>() : 1.f;
    p.viewport_height = (flags & 8) ? in.get<float>() : 1080.f;
  }
  p.pixel_error = (flags & 16) ? in.get<float>() : float(in.byte()) / 16.f;
  if (flags & 32) {
    planes.resize(24);
    for (float& q : planes) q = (flags & 1) ? in.get<float>() : float(int(in.byte()) - 128);
    p.frustum_planes = planes.data();
  }
  p.surfel_budget = (flags & 64) ? in.get<uint16_t>() : 0;
  return p;
}

// (node, parent, morph bits) of each selected node, sorted by node.
std::vector<std::array<uint32_t, 3>> sortedEntries(const CutOutput& out) {
  std::vector<std::array<uint32_t, 3>> entries(out.count);
  for (uint32_t i = 0; i < out.count; ++i) {
    uint32_t bits;
    std::memcpy(&bits, &out.morph[i], sizeof(bits));
    entries[i] = {out.nodes[i], out.parents[i], bits};
  }
  std::sort(entries.begin(), entries.end());
  return entries;
}

void select(Bytes& in, const HierarchyView& v) {
  const uint32_t bound = selectCutBound(v);
  std::vector<uint32_t> nodes(bound), parents(bound);
  std::vector<float> morph(bound);
  std::vector<uint8_t> scratch(selectScratchBound(v));
  std::vector<uint8_t> state_memory(cutStateBytes(v));
  CutState state;
  if (initCutState(state, state_memory.data(), state_memory.size(), v) != Status::Ok) broken("initCutState failed");
  LevelSelector levels;
  float sphere[4];
  modelBoundingSphere(sphere, v);
  std::vector<uint8_t> index_memory(cutIndexBytes(v));
  CutIndex index;
  const Status index_status = buildCutIndex(index, index_memory.data(), index_memory.size(), v);
  if (index_status != Status::Ok && index_status != Status::BadTopology) broken("buildCutIndex failed", statusString(index_status));
  const bool index_ok = index_status == Status::Ok;
  for (int frame = 0; frame < 3 && in.left() > 0; ++frame) {
    std::vector<float> planes;
    const ViewParams params = readParams(in, planes);
    CutOutput out;
    out.nodes = nodes.data();
    out.parents = parents.data();
    out.morph = morph.data();
    out.capacity = bound;
    const Status s = selectCut(out, v, params, scratch.data(), scratch.size());
    if (s == Status::Ok) {
      checkCut(v, out);
      if (params.surfel_budget && !out.budget_exceeded && out.count > params.surfel_budget)
        broken("a cut over its budget");
      // Every narrower kernel (AVX2, the scalar loops) gives the same cut, bit for bit; with a
      // budget that binds, the same nodes with the same parents and morph factors, in an order
      // and after a number of visits that depend on the kernel (select.h).
      const bool binding = out.budget_limited || out.budget_exceeded;
      for (const SelectKernel kernel : {SelectKernel::Avx2, SelectKernel::Scalar}) {
        setSelectKernelLimit(kernel);
        std::vector<uint32_t> other_nodes(bound), other_parents(bound);
        std::vector<float> other_morph(bound);
        CutOutput other = out;
        other.nodes = other_nodes.data();
        other.parents = other_parents.data();
        other.morph = other_morph.data();
        const Status o = selectCut(other, v, params, scratch.data(), scratch.size());
        setSelectKernelLimit(SelectKernel::Avx512);
        bool same = o == Status::Ok && other.count == out.count && other.budget_limited == out.budget_limited &&
                    other.budget_exceeded == out.budget_exceeded &&
                    std::memcmp(&other.threshold, &out.threshold, sizeof(float)) == 0;
        if (same && binding) {
          same = sortedEntries(other) == sortedEntries(out);
        } else if (same) {
          same = other.visited == out.visited &&
                 std::memcmp(other.nodes, out.nodes, sizeof(uint32_t) * out.count) == 0 &&
                 std::memcmp(other.parents, out.parents, sizeof(uint32_t) * out.count) == 0 &&
                 std::memcmp(other.morph, out.morph, sizeof(float) * out.count) == 0;
        }
        if (!same) broken("the selection kernels disagree", kernel == SelectKernel::Avx2 ? "(AVX2)" : "(scalar)");
      }
      if (!binding) {
        // Nodes only, where the AVX-512 kernel pairs short runs in one chunk: the same nodes,
        // order and visits from every kernel, and as with morph output.
        std::vector<uint32_t> plain_nodes(bound);
        for (const SelectKernel kernel : {SelectKernel::Avx512, SelectKernel::Avx2, SelectKernel::Scalar}) {
          setSelectKernelLimit(kernel);
          CutOutput plain = out;
          plain.nodes = plain_nodes.data();
          plain.parents = nullptr;
          plain.morph = nullptr;
          const Status o = selectCut(plain, v, params, scratch.data(), scratch.size());
          setSelectKernelLimit(SelectKernel::Avx512);
          if (o != Status::Ok || plain.count != out.count || plain.visited != out.visited ||
              std::memcmp(plain.nodes, out.nodes, sizeof(uint32_t) * out.count) != 0)
            broken("a nodes-only cut differs from the cut with morph output",
                   kernel == SelectKernel::Avx512 ? "(AVX-512)" : kernel == SelectKernel::Avx2 ? "(AVX2)" : "(scalar)");
        }
      }
    } else if (s != Status::BadParams) broken("selectCut failed with enough memory", statusString(s));
    // Through the inner-node index, where the sibling order allows one: selectCut's entries,
    // threshold, flags and visits, in another order; each kernel, with and without morph output.
    const bool binding = s == Status::Ok && (out.budget_limited || out.budget_exceeded);
    if (index_ok) {
      for (const SelectKernel kernel : {SelectKernel::Avx512, SelectKernel::Avx2, SelectKernel::Scalar}) {
        for (const bool extras : {true, false}) {
          setSelectKernelLimit(kernel);
          std::vector<uint32_t> ix_nodes(bound), ix_parents(bound);
          std::vector<float> ix_morph(bound);
          CutOutput ix = out;
          ix.nodes = ix_nodes.data();
          ix.parents = ix_parents.data();
          ix.morph = ix_morph.data();
          const Status o = selectCutIndexed(ix, v, index, params, scratch.data(), scratch.size());
          if (o == Status::Ok && !extras) {  // the nodes alone, compared with parents and morph zeroed
            CutOutput plain = ix;
            plain.parents = nullptr, plain.morph = nullptr;
            if (selectCutIndexed(plain, v, index, params, scratch.data(), scratch.size()) != Status::Ok)
              broken("an indexed cut failed without morph output");
            std::fill(ix_parents.begin(), ix_parents.end(), 0u);
            std::fill(ix_morph.begin(), ix_morph.end(), 0.f);
            ix.count = plain.count, ix.visited = plain.visited, ix.threshold = plain.threshold;
            ix.budget_limited = plain.budget_limited, ix.budget_exceeded = plain.budget_exceeded;
          }
          setSelectKernelLimit(SelectKernel::Avx512);
          bool same = o == s;
          if (same && s == Status::Ok) {
            auto want = sortedEntries(out);
            if (!extras)
              for (auto& e : want) e[1] = 0, e[2] = 0;
            std::sort(want.begin(), want.end());
            // (A binding budget is selectCut's, whose visits depend on the kernel, as above.)
            same = ix.count == out.count && (binding || ix.visited == out.visited) &&
                   ix.budget_limited == out.budget_limited &&
                   ix.budget_exceeded == out.budget_exceeded &&
                   std::memcmp(&ix.threshold, &out.threshold, sizeof(float)) == 0 && sortedEntries(ix) == want;
          }
          if (!same)
            broken("the indexed cut differs from selectCut",
                   kernel == SelectKernel::Avx512 ? "(AVX-512)" : kernel == SelectKernel::Avx2 ? "(AVX2)" : "(scalar)");
        }
      }
    }
    // A budget through the coherent call starts where the previous frame's stopped (when that
    // still holds): the same entries, threshold and flags as selectCut.
    const bool budgeted = s == Status::Ok && params.surfel_budget != 0;
    const auto expected = budgeted ? sortedEntries(out) : std::vector<std::array<uint32_t, 3>>{};
    const CutOutput plain_out = out;
    CutOutput coherent = out;
    coherent.count = 0;
    const Status c = selectCutCoherent(coherent, state, v, params, scratch.data(), scratch.size());
    if (c != s)
      broken("selectCutCoherent and selectCut disagree on the status:",
             std::string(statusString(c)) + " vs " + statusString(s) + " (frame " + std::to_string(frame) + ")");
    if (c == Status::Ok) checkCut(v, coherent);
    if (c == Status::Ok && budgeted &&
        (sortedEntries(coherent) != expected || coherent.budget_limited != plain_out.budget_limited ||
         coherent.budget_exceeded != plain_out.budget_exceeded ||
         std::memcmp(&coherent.threshold, &plain_out.threshold, sizeof(float)) != 0))
      broken("a budget through selectCutCoherent differs from selectCut's", "(frame " + std::to_string(frame) + ")");
    uint32_t level = 0;
    const Status l = selectLevel(&level, levels, v, params, sphere);
    if (l == Status::Ok && level >= v.level_count) broken("selectLevel picked a level that does not exist");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Bytes in(data, size);
  const uint8_t mode = in.byte();
  HierarchyView view;
  Arrays arrays;
  if (mode & 1) build(in, view, arrays);
  else readRaw(in, view, arrays);
  HierarchyArraySizes sizes;
  point(view, sizes, arrays);
  // Scratch as the validator asks for, but never more than the arrays could need: a view
  // claiming more nodes than its arrays hold must be refused as Truncated before scratch use.
  const uint32_t scratch_nodes = uint32_t(std::min<size_t>(view.node_count, sizes.parent));
  std::vector<uint8_t> scratch(validateScratchBound(scratch_nodes));
  const Status status = validateHierarchy(view, sizes, scratch.data(), scratch.size());
  if (status == Status::Ok) {
    checkTraversal(view);
    select(in, view);
  }
  return 0;
}
