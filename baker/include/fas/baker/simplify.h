#pragma once
// Feature adaptive surfel set simplification (the paper, Sections 2-5): iterative collapse of
// local neighborhoods ordered by the cost of Eq. 1, recorded as the full collapse forest
// (fas::SurfelHierarchy, see fas/data/hierarchy.h for the numbering contract).
//
//   build exact neighbor lists B_i (Section 3), cost h_i for each (Section 4), heap H
//   repeat until H holds no neighborhood with a live member besides its owner (paper-notes 9):
//     pop the cheapest B_i (an indexed heap: removed owners leave it, re-costed ones move)
//     members = s_i + the *live* surfels listed in B_i (virtual copies cannot be removed again)
//     new node s = representative(members) (Section 5.1); children of s = members
//     B(s) = union of the members' lists - members, live entries only (Section 5.2); when that
//       is empty, B(s) is rebuilt from the current set (exact spatial query)
//     every surviving B_k that listed a member (found through reverse links) loses one live
//       member; when none is left (all virtual) B_k is rebuilt from the current set, re-costed
//       and re-queued; a rebuilt B_k without neighbors leaves the heap for good (paper-notes 10)
//   when H runs empty, every live surfel is checked once more against the current set, so the
//   final roots are pairwise non-overlapping (isolated surfels stay roots).
//
// Deterministic: identical output for identical input and options, for any thread count.

#include <cstddef>
#include <cstdint>

#include "fas/baker/context.h"
#include "fas/baker/cost.h"
#include "fas/data/hierarchy.h"
#include "fas/data/surfels.h"

namespace fas {

enum class CollapseOrder : uint8_t {
  Cost,    // the paper's FAS: cheapest neighborhood first (ties: lower node index)
  Random,  // the paper's RAND baseline: same machinery, seeded random order
};

struct SimplifyConfig {
  // [Limit] [0, 1]. Geometry (1) versus color (0) fidelity of Eq. 1. Ignored for the Robust
  // cost of geometry-only inputs (SurfelCloud::has_color == false).
  float alpha = 0.5f;
  // [Limit] any. Seed of the Eq. 9 sampling and of the Random order.
  uint64_t seed = 1;
  CollapseOrder order = CollapseOrder::Cost;
  // Robust (default, see cost.h) or Literal (Eq. 1-6 as printed, paper-notes 1-3).
  CostVariant cost = CostVariant::Robust;
  // [Limit] bool. false (default): the representative's plane is the area-weighted
  // least-squares plane of the member centers; true: of the member disks (their centers and
  // their extent, each weighted by its area). On noisy scans the disks' plane covers more and
  // renders better, on geometry-only meshes it is better at every level; on colored meshes it
  // trades per-surfel color error for image quality, and the guards were tuned with the
  // centers' plane. docs/algorithm.md "The plane of the disks".
  bool plane_of_disks = false;
  // [Limit] bool. true: the radius of Eq. 8 as printed (adds the minor semi-axis of a tilted
  // member); false (default): the covering radius (adds r_j). paper-notes 4.
  bool literal_radius = false;
  // [Limit] bool. true (default): a popped neighborhood holding virtual members is re-costed
  // over its live members and re-queued if it became dearer (a lazy check, as in edge-collapse
  // simplifiers); false: collapse at the stale cost, as the paper does.
  bool refresh_stale_costs = true;
  // [Limit] degrees, >= 0. Coverage guard (not in the paper; docs/algorithm.md "Coverage
  // guard"): a popped neighborhood whose representative's normal would differ from a
  // descendant's by more than this (the node's normal cone, accumulated up the forest) is put
  // back behind every neighborhood that stays within it, and collapsed only when none is left.
  // Such a disk cannot cover the surface it replaces (a sample whose normal is off by more than
  // 60 degrees is not covered, docs/metrics.md). 0 = off (with size_guard 0 as well: the
  // paper's order; Literal).
  float coverage_guard_deg = 60.f;
  // [Limit] >= 0, a factor. Size guard (not in the paper; docs/algorithm.md "Size guard"): a
  // popped neighborhood whose representative's radius would exceed this many times the rms
  // radius of the live surfels is put back like a coverage-guard deferral. Stops the runaway
  // where, with the curved regions deferred, flat representatives are merged again and again.
  // 0 = off (Literal).
  float size_guard = 4.f;
  // [Limit] >= 0, a factor. Guard release (not in the paper; docs/algorithm.md "Guard
  // release"): a neighborhood the coverage guard put back goes ahead again, at its cost, once
  // its representative's radius is at most this many times the rms radius of the live surfels,
  // so that a region of creases waits only until the surfels around it have grown past its
  // disk instead of until nothing else is left. 0 = off (Literal: the deferral lasts until
  // nothing else is left or the neighborhood's list changes).
  float guard_release = 0.5f;
  // [Limit] (0, 1], a fraction of the input count. The guard release acts only once the live
  // surfels are at most this many: finer levels keep the coverage guard's full deferral (it
  // keeps creases and the color edges along them), coarser ones stop running away (the Duck's
  // 5% level: 2.5x less geometric error). 1: from the first collapse.
  float guard_release_below = 0.1f;
  // [Limit] degrees, 0 or >= coverage_guard_deg (below it: as the guard's angle). Forced-merge
  // limit (not in the paper; docs/algorithm.md "Narrow forced merges"): a merge across the
  // coverage guard that no other merge is left to precede (at the coarsest levels, where every
  // neighborhood spans more than the guard's angle) and whose disk would differ from a
  // descendant's normal by more than this takes only the owner and the members most aligned
  // with it, as many as keep the disk within it (at least one); the others stay live. 90: no
  // disk faces a surfel it replaces from behind where a smaller merge avoids it. 0: the whole
  // neighborhood (Spot's 1% level then covers 98-99.6% of the surface). Changes nothing while
  // a merge within the guards is left.
  float forced_merge_deg = 90.f;
  // [Limit] [0, 1), a fraction of the input count. Forced merges are narrowed only while more
  // surfels than this are live: the levels down to 1% keep their coverage, and the top of the
  // forest above them keeps the whole merges' fan-out, which the runtime's small and budgeted
  // cuts walk (narrowed there, Igea's 10k cut took 1.5x as long). 0: down to the roots.
  float forced_merge_above = 0.01f;
  // [Limit] [0, 1], a fraction of the input count; 1: never. Early forced merges (not in the
  // paper; docs/algorithm.md "Early forced merges"): when the first forced merge comes while
  // more surfels than this are live, what stops the guard is the normals' noise (a scan whose
  // estimated normals scatter), not a shape run out of merges within it (a leg or an ear near
  // the coarsest levels), and from then on forced merges are narrowed to the coverage guard's
  // angle instead of forced_merge_deg. The office scan's levels cover 97.9-99.1% of its surface
  // instead of 96.2-97.6%, with 3-17% less geometric error (normals from 48 neighbors). On the other models the first
  // forced merge comes below 10% (sven's at 9%, the meshes' below 4%): nothing changes there.
  float early_forced_above = 0.2f;
  // [Limit] bool. true (default): representative color by Eq. 9; false: area-weighted mean.
  bool visibility_color = true;
  // [Limit] >= 0. Worker threads for the neighbor search and the initial costs; 0 = hardware
  // concurrency. The output is identical for any value.
  uint32_t threads = 0;
};

SimplifyConfig defaultSimplifyConfig();
// Everything as printed in the paper: Literal cost, Eq. 8 radius, stale costs.
SimplifyConfig literalSimplifyConfig();

struct SimplifyStats {
  double seconds_neighbors = 0.0;      // [Units] s, initial neighbor search
  double seconds_initial_costs = 0.0;  // [Units] s, initial costs + heap
  double seconds_collapse = 0.0;       // [Units] s, collapse loop
  double cpu_seconds_neighbors = 0.0;      // [Units] s of process CPU time (all threads), same phases
  double cpu_seconds_initial_costs = 0.0;
  double cpu_seconds_collapse = 0.0;
  uint64_t collapses = 0;
  uint64_t stale_pops = 0;             // popped entries that were not collapsible (0: the heap is indexed)
  uint64_t cost_refreshes = 0;         // re-queued after a re-cost (refresh_stale_costs)
  uint64_t guard_deferrals = 0;        // put back by the coverage guard (coverage_guard_deg)
  uint64_t size_deferrals = 0;         // put back by the size guard (size_guard)
  uint64_t guard_releases = 0;         // merges across the coverage guard let through, or deferrals
                                       // ended, by guard_release
  uint64_t forced_merges = 0;          // deferred neighborhoods collapsed for want of another
  uint64_t narrowed_merges = 0;        // ... of which forced_merge_deg left members live
  uint64_t first_forced_live = 0;      // live surfels at the first forced merge (0: none came)
  bool early_forced = false;           // it came above early_forced_above: narrowed to the guard's angle
  uint64_t collapses_with_virtual = 0; // collapsed neighborhoods that still listed virtual members
  uint64_t removed_members = 0;        // live surfels replaced, over all collapses
  uint64_t virtual_rebuilds = 0;       // B_k rebuilt because all its members became virtual
  uint64_t isolated_rebuilds = 0;      // ... of which found no neighbor (left the heap)
  uint64_t union_empty = 0;            // new surfels whose union-rule neighborhood had no live member
  uint64_t final_pass_requeues = 0;    // surfels re-queued by the final overlap check
  uint64_t degenerate_fits = 0;        // plane fits that used the fallback normal
  uint64_t eq9_samples = 0;
  uint64_t eq9_hits = 0;
  uint64_t zero_cost_remerges = 0;     // collapses at cost 0 that merged a representative again
  uint64_t roots = 0;                  // live surfels at the end
  float color_normalizer = 0.f;        // Eq. 5 normalizer used [OKLab units]
  size_t peak_working_bytes = 0;       // the simplifier's own structures at their peak
  size_t hierarchy_bytes = 0;          // the output hierarchy
};

// Simplifies `input` all the way (every level is a cut of the forest written to `out`).
// `input` must have unit normals and radii > 0. context: progress "neighbors" (the initial
// search), "costs" (the initial costs), then "simplify" (the collapses); may be null.
void simplify(SurfelHierarchy& out, const SurfelCloud& input, const SimplifyConfig& config,
              const Context* context = nullptr, SimplifyStats* stats = nullptr);
// The same, taking the input's arrays over as the hierarchy's leaves instead of copying them
// (no second copy of the input at the peak; `input` is left empty). Identical output.
void simplify(SurfelHierarchy& out, SurfelCloud&& input, const SimplifyConfig& config,
              const Context* context = nullptr, SimplifyStats* stats = nullptr);

}  // namespace fas
