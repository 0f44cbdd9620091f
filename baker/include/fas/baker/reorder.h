#pragma once
// Spatial reordering of a surfel cloud before the simplifier. The simplifier's memory and time
// depend on the input's order: its neighbor lists are stored as gaps between ids (1.1-1.7 bytes
// per entry on the data folder's models, 3-4 on shuffled input) and every collapse reads the
// records of its neighbors, which lie together in memory only when neighbors are near in id. A
// scan or a mesh comes in an order that keeps them near; a shuffled or sorted-by-one-axis file
// does not, and is put in Morton order here first (docs/cli.md "Millions of points").

#include <cstddef>

#include "fas/data/surfels.h"

namespace fas {

// When bake() reorders the surfels.
enum class SpatialReorder {
  Auto,    // when orderCoherence() < kIncoherentOrderBelow
  Always,  // every input
  Never,   // the input's order, whatever it is
};

// The fraction of consecutive surfels (i, i + 1) whose centers are less than
// 4 (r_i + r_{i+1}) apart: 0.62-1.0 on the data folder's models (0.62 on the sven scan), 0.001
// on a shuffled scan of a million points. 1 for fewer than two surfels.
double orderCoherence(const float* positions, const float* radii, size_t count);

// Below this coherence, SpatialReorder::Auto reorders.
inline constexpr double kIncoherentOrderBelow = 0.25;

// Puts the surfels in the Morton order of their positions (spatialOrder, ties by index), every
// attribute alike. Peak memory: 20 bytes per surfel beside the cloud (the sort's keys and the
// order).
void reorderSpatially(SurfelCloud& cloud);

}  // namespace fas
