#pragma once
// fas runtime: an optional index, built once at load time, that makes the from-roots cut read
// only the inner nodes. C++17, std only.
//
// A baked forest is mostly leaves (the baked 10M torus: 467,237 inner nodes of 10,467,237),
// and a leaf is never refined: without culling (or under a parent whose sphere is inside the
// frustum) it is selected whatever its record says. So the cut only has to evaluate inner
// nodes. The index copies their spheres, errors and child links into arrays of their own, in
// the view's order (44 bytes per inner node, 20.6 MB for that torus against its 377 MB of node
// arrays), and a refined node emits its leaf children as one range of indices without reading
// them. Leaves are read only to test them against the frustum under a parent that crosses it,
// or, for morph factors, when a leaf's error is not 0.
//
// It needs the sibling order fas-bake writes (docs/format.md "Node order"): in every sibling
// group, and among the roots, the inner nodes come before the leaves. buildCutIndex checks that.

#include <cstddef>
#include <cstdint>

#include "fas/runtime/hierarchy.h"
#include "fas/runtime/select.h"

namespace fas {
namespace rt {

// Pointers into the caller's memory, set by buildCutIndex; treat as read-only. Inner node i of
// the index (i < inner_count) is view node `node[i]`, in increasing order.
struct CutIndex {
  uint32_t node_count = 0;    // of the view it was built from (checked by selectCutIndexed)
  uint32_t leaf_count = 0;
  uint32_t inner_count = 0;   // nodes with children
  uint32_t inner_roots = 0;   // roots [0, inner_roots) have children; the other roots are leaves
  uint32_t root_count = 0;
  uint32_t leaf_errors_zero = 0;  // 1: every leaf's error is 0, so its projected error is 0
  const float* x = nullptr;   // inner_count each: the node's bounding sphere and error
  const float* y = nullptr;
  const float* z = nullptr;
  const float* radius = nullptr;
  const float* error = nullptr;
  const uint32_t* node = nullptr;         // view index of inner node i
  const uint32_t* parent = nullptr;       // view index of its parent, kNoNode for roots
  const uint32_t* first_inner = nullptr;  // index (in this index) of its first inner child
  const uint32_t* inner_children = nullptr;
  const uint32_t* first_leaf = nullptr;   // view index of its first leaf child
  const uint32_t* leaf_children = nullptr;
};

// Bytes of memory buildCutIndex needs for `view` (each array padded for whole-vector reads).
size_t cutIndexBytes(const HierarchyView& view);

// Builds the index in `memory` (at least cutIndexBytes(view) bytes, kept alive and unchanged as
// long as the index is used). `view` must have passed validateHierarchy. Status::BadTopology
// when a sibling group or the roots put a leaf before an inner node; BufferTooSmall when the
// memory is short. O(node_count), allocates nothing.
Status buildCutIndex(CutIndex& index, void* memory, size_t bytes, const HierarchyView& view);

// selectCut (select.h) through the index: the same nodes, parents, morph factors, threshold,
// flags and `visited`, in another order (leaves are written when their parent refines, not in
// the next level's pass). Same output, scratch and parameter rules as selectCut; the index must
// come from this view (Status::BadParams otherwise). A surfel budget, an output shorter than
// selectCutBound(view), or parents or morph factors on a CPU with AVX2 but not AVX-512, are
// passed on to selectCut.
Status selectCutIndexed(CutOutput& out, const HierarchyView& view, const CutIndex& index,
                        const ViewParams& params, void* scratch, size_t scratch_bytes);

}  // namespace rt
}  // namespace fas
