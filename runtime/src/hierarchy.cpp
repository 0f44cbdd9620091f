#include "fas/runtime/hierarchy.h"

#include <cmath>
#include <cstring>

namespace fas {
namespace rt {

const char* statusString(Status status) {
  switch (status) {
    case Status::Ok: return "ok";
    case Status::WrongVersion: return "unsupported hierarchy version";
    case Status::MissingArray: return "a hierarchy array is missing";
    case Status::BadCounts: return "inconsistent hierarchy counts";
    case Status::IndexOutOfRange: return "a hierarchy index is out of range";
    case Status::BadTopology: return "parent and child links disagree";
    case Status::NotMonotone: return "a child's error exceeds its parent's";
    case Status::NonFinite: return "non-finite or negative error or bounds";
    case Status::BufferTooSmall: return "buffer too small";
    case Status::Truncated: return "a hierarchy array is shorter than its count";
    case Status::BadParams: return "invalid view parameters";
    case Status::NotNested: return "a child's bounding sphere is not inside its parent's";
  }
  return "unknown status";
}

bool sphereContains(const float outer[4], const float inner[4]) {
  const double dx = double(inner[0]) - outer[0], dy = double(inner[1]) - outer[1], dz = double(inner[2]) - outer[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz) + double(inner[3]) <= double(outer[3]);
}

size_t validateScratchBound(uint32_t node_count) { return size_t(node_count) * sizeof(uint8_t); }

Status validateHierarchy(const HierarchyView& v, void* scratch, size_t scratch_bytes) {
  if (v.version != kHierarchyVersion) return Status::WrongVersion;
  if (v.node_count == 0) return Status::BadCounts;
  if (!v.parent || !v.first_child || !v.child_count || !v.step || !v.error || !v.bounds)
    return Status::MissingArray;
  if (v.level_count && (!v.level_error || !v.level_size)) return Status::MissingArray;
  if (v.node_count > kMaxNodes || v.root_count == 0 || v.root_count > v.node_count ||
      v.leaf_count == 0 || v.leaf_count > v.node_count || v.root_count > v.leaf_count)
    return Status::BadCounts;
  if (scratch_bytes < validateScratchBound(v.node_count) || (!scratch && v.node_count))
    return Status::BufferTooSmall;

  const uint32_t n = v.node_count;
  uint8_t* seen = static_cast<uint8_t*>(scratch);
  std::memset(seen, 0, n);

  // Pass 1: values and index ranges, so a bad index is reported as such.
  for (uint32_t i = 0; i < n; ++i) {
    const float* b = v.bounds + 4 * size_t(i);
    if (!std::isfinite(v.error[i]) || v.error[i] < 0.f) return Status::NonFinite;
    if (!std::isfinite(b[0]) || !std::isfinite(b[1]) || !std::isfinite(b[2]) ||
        !std::isfinite(b[3]) || b[3] < 0.f)
      return Status::NonFinite;
    if (v.parent[i] != kNoNode && v.parent[i] >= n) return Status::IndexOutOfRange;
    const uint32_t first = v.first_child[i], count = v.child_count[i];
    if (count && (first > n || count > n - first)) return Status::IndexOutOfRange;
  }
  // Pass 2: links.
  uint32_t leaves = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const bool is_root = i < v.root_count;
    if (is_root != (v.parent[i] == kNoNode)) return Status::BadTopology;

    const uint32_t first = v.first_child[i], count = v.child_count[i];
    if (count == 0) {
      ++leaves;
      continue;
    }
    // Breadth-first order puts children after their parent, which also rules out cycles.
    if (first <= i) return Status::BadTopology;
    for (uint32_t c = first; c < first + count; ++c) {
      if (seen[c] || v.parent[c] != i) return Status::BadTopology;
      seen[c] = 1;
      if (v.error[c] > v.error[i]) return Status::NotMonotone;
      if (!sphereContains(v.bounds + 4 * size_t(i), v.bounds + 4 * size_t(c))) return Status::NotNested;
    }
  }
  // Each non-root node must be listed as a child exactly once.
  for (uint32_t i = v.root_count; i < n; ++i)
    if (!seen[i]) return Status::BadTopology;
  if (leaves != v.leaf_count) return Status::BadCounts;

  for (uint32_t l = 0; l < v.level_count; ++l) {
    if (!std::isfinite(v.level_error[l]) || v.level_error[l] < 0.f) return Status::NonFinite;
    if (v.level_size[l] == 0 || v.level_size[l] > v.leaf_count) return Status::BadCounts;
  }
  return Status::Ok;
}

HierarchyArraySizes requiredArraySizes(const HierarchyView& v) {
  HierarchyArraySizes s;
  s.parent = s.first_child = s.child_count = s.step = s.error = v.node_count;
  s.bounds = 4 * size_t(v.node_count);
  s.level_error = s.level_size = v.level_count;
  return s;
}

Status validateHierarchy(const HierarchyView& v, const HierarchyArraySizes& sizes, void* scratch,
                         size_t scratch_bytes) {
  if (v.version != kHierarchyVersion) return Status::WrongVersion;
  const HierarchyArraySizes need = requiredArraySizes(v);
  if (sizes.parent < need.parent || sizes.first_child < need.first_child ||
      sizes.child_count < need.child_count || sizes.step < need.step ||
      sizes.error < need.error || sizes.bounds < need.bounds ||
      sizes.level_error < need.level_error || sizes.level_size < need.level_size)
    return Status::Truncated;
  return validateHierarchy(v, scratch, scratch_bytes);
}

}  // namespace rt
}  // namespace fas
