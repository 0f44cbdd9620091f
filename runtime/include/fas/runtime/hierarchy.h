#pragma once
// fas runtime: a view of the surfel hierarchy stored in a baked asset (extension
// FAS_surfel_hierarchy, docs/format.md), and its validation. C++17, std only.
//
// The arrays are the extension's accessors, used in place; nothing is copied. Node order is
// breadth-first from the roots: nodes [0, root_count) are roots, the children of node n are
// [first_child[n], first_child[n] + child_count[n]), leaves have child_count 0. Every node's
// surfel (position, normal, radius, color) is entry n of the asset's node-pool vertex data,
// so a selection is a list of node indices into that pool.

#include <cstddef>
#include <cstdint>

namespace fas {
namespace rt {

inline constexpr uint32_t kHierarchyVersion = 1;
inline constexpr uint32_t kNoNode = 0xffffffffu;

enum class Status : uint32_t {
  Ok = 0,
  WrongVersion,      // version is not kHierarchyVersion
  MissingArray,      // a required pointer is null while its count is not zero
  BadCounts,         // counts are inconsistent (roots > nodes, leaves > nodes, no roots, ...)
  IndexOutOfRange,   // a parent or child index points outside the node array
  BadTopology,       // parent/child links disagree, a cycle, or a node reachable twice
  NotMonotone,       // a child's error exceeds its parent's
  NonFinite,         // NaN or Inf in error or bounds, or a negative error or radius
  BufferTooSmall,    // caller-provided output or scratch memory is too small
  Truncated,         // a count needs more elements than the array provided holds
  BadParams,         // view parameters are not finite or out of range (selection only)
  NotNested,         // a child's bounding sphere is not inside its parent's
};

// Nodes are limited to 2^31 so the selection can keep a flag in the top bit of an index.
inline constexpr uint32_t kMaxNodes = 0x80000000u;

const char* statusString(Status status);

struct HierarchyView {
  uint32_t version = 0;
  uint32_t node_count = 0;
  uint32_t leaf_count = 0;            // nodes with no children (the input surfels)
  uint32_t root_count = 0;            // nodes [0, root_count) have no parent
  const uint32_t* parent = nullptr;       // node_count; kNoNode for roots
  const uint32_t* first_child = nullptr;  // node_count
  const uint32_t* child_count = nullptr;  // node_count
  const uint32_t* step = nullptr;         // node_count: collapse step that made the node, 0 for leaves
  const float* error = nullptr;           // node_count, model units, never smaller than a child's
  const float* bounds = nullptr;          // 4 * node_count: sphere (x, y, z, radius) around all descendant disks,
                                          // containing each child's sphere (see sphereContains)

  uint32_t level_count = 0;               // discrete levels, finest first
  const float* level_error = nullptr;     // level_count: geometric error of each level, model units
  const uint32_t* level_size = nullptr;   // level_count: surfel count of each level
};

// Whether sphere `outer` (x, y, z, radius) contains sphere `inner`, evaluated in double exactly
// as validateHierarchy does: |c_outer - c_inner| + r_inner <= r_outer. A writer rounds each
// parent radius up until this holds for every child (the baker does).
bool sphereContains(const float outer[4], const float inner[4]);

// Element counts of the arrays behind a HierarchyView, as the file or blob provided them (for
// a glTF accessor: its count times its components). Passing them to validateHierarchy turns a
// truncated or lying file (counts larger than the arrays) into Status::Truncated instead of
// an out-of-bounds read.
struct HierarchyArraySizes {
  size_t parent = 0;       // elements of view.parent
  size_t first_child = 0;  // elements of view.first_child
  size_t child_count = 0;  // elements of view.child_count
  size_t step = 0;         // elements of view.step
  size_t error = 0;        // elements of view.error
  size_t bounds = 0;       // floats of view.bounds (4 per node)
  size_t level_error = 0;  // elements of view.level_error
  size_t level_size = 0;   // elements of view.level_size
};

// The sizes a well-formed view needs (what a writer must provide).
HierarchyArraySizes requiredArraySizes(const HierarchyView& view);

// Checks every count, index and link before use: after Status::Ok, any traversal of the view
// from the roots visits each node exactly once and stays in bounds, errors never grow from
// parent to child and bounding spheres are nested (what the selection's coherence relies on). O(node_count) time; uses
// `scratch` (at least validateScratchBound(node_count) bytes) and allocates nothing.
// The first overload trusts that each array holds the count the view claims; the second checks
// it against `sizes` first (use it for anything read from a file).
size_t validateScratchBound(uint32_t node_count);
Status validateHierarchy(const HierarchyView& view, void* scratch, size_t scratch_bytes);
Status validateHierarchy(const HierarchyView& view, const HierarchyArraySizes& sizes,
                         void* scratch, size_t scratch_bytes);

}  // namespace rt
}  // namespace fas
