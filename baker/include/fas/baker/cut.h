#pragma once
// Cuts of the collapse forest (fas::SurfelHierarchy). A cut is a set of nodes that together
// represent every leaf exactly once; "the live set after k collapses" is the cut the simplifier
// held after its k-th step. Every level of detail is such a cut, read off the recorded forest
// without re-running the simplifier.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fas/data/hierarchy.h"

namespace fas {

// Number of live surfels after `collapses` steps (0 <= collapses <= h.collapseCount()).
size_t liveCountAfter(const SurfelHierarchy& h, uint32_t collapses);

// The live set after `collapses` steps, ascending node order. Returns its size.
size_t cutAfterCollapses(std::vector<uint32_t>& out_nodes, const SurfelHierarchy& h, uint32_t collapses);

// The number of steps whose live count is closest to `target` (ties: the finer cut). The live
// count never goes below the forest's root count: isolated surfels and final roots stay.
uint32_t collapsesForCount(const SurfelHierarchy& h, size_t target);

}  // namespace fas
