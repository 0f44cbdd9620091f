// Feature adaptive surfel set simplification: the collapse loop of Sections 2 and 5.2 (see
// simplify.h for the pseudocode), recorded as a SurfelHierarchy.
//
// Data layout (flat arrays, no per-surfel containers):
//   - node attributes live directly in out.surfels (the input's arrays, taken over or copied);
//     every per-node array is reserved to the same capacity, grown in steps of N/8 between
//     collapses only (so pointers stay valid within one); OKLab colors for the cost in a
//     parallel array;
//   - neighbor lists: the initial lists (symmetric, packed as varint gaps: packed_neighbors.h)
//     and an append-only pool holding the lists of representatives and of rebuilt
//     neighborhoods, compacted when half of it is garbage;
//   - reverse links "who lists me": for an input surfel, its own initial list (the initial
//     relation is symmetric, and a B_k that was rebuilt no longer needs to hear about members
//     that were already dead when it was rebuilt), plus a free-listed chain of entries for every
//     list created later;
//   - an indexed heap of (cost, node), one entry per queued node: a node leaves it when it is
//     removed or its rebuilt list is empty, and moves in place when it is re-costed.
//
// Decisions on the paper's open points (paper-notes 8-10) are commented where they act.

#include "fas/baker/simplify.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <thread>
#include <utility>
#include <vector>

#include "fas/baker/neighbors.h"
#include "fas/baker/packed_neighbors.h"
#include "fas/baker/representative.h"

namespace fas {

SimplifyConfig defaultSimplifyConfig() { return SimplifyConfig{}; }

SimplifyConfig literalSimplifyConfig() {
  SimplifyConfig c;
  c.cost = CostVariant::Literal;
  c.literal_radius = true;
  c.refresh_stale_costs = false;
  c.coverage_guard_deg = 0.f;
  c.size_guard = 0.f;
  c.guard_release = 0.f;
  c.forced_merge_deg = 0.f;
  return c;
}

namespace {

constexpr uint32_t kNone = 0xffffffffu;

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
double cpuNow() { return double(std::clock()) / CLOCKS_PER_SEC; }

// rank: the bits of the key (a float >= 0, whose bits order as the values do) with bit 31 set
// for an entry the coverage guard put back, so that it follows every other one.
constexpr uint32_t kDeferredRank = 0x80000000u;
struct HeapEntry {
  uint32_t rank;
  uint32_t node;
  float key() const { return std::bit_cast<float>(rank & ~kDeferredRank); }
};
// Cheapest first, ties by lower node index.
inline bool heapBefore(const HeapEntry& a, const HeapEntry& b) {
  return a.rank != b.rank ? a.rank < b.rank : a.node < b.node;
}
inline uint32_t rankOf(float key, bool deferred) {
  if (!(key > 0.f)) key = 0.f;  // -0 (and NaN) as +0: the bit order needs a clear sign bit
  return std::bit_cast<uint32_t>(key) | (deferred ? kDeferredRank : 0u);
}

// std::nextafter(v, +inf), inline (the library call showed in the collapse profile); the
// same bits for every input.
inline float nextUp(float v) {
  if (std::isnan(v) || v == INFINITY) return v;
  if (v == 0.f) return std::numeric_limits<float>::denorm_min();
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  bits = v > 0.f ? bits + 1 : bits - 1;
  std::memcpy(&v, &bits, sizeof bits);
  return v;
}

template <class T>
size_t bytesOf(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

class Simplifier {
 public:
  // Exactly one of copy_from and take_from is set.
  Simplifier(SurfelHierarchy& out, const SurfelCloud* copy_from, SurfelCloud* take_from, const SimplifyConfig& config,
             const Context* context, SimplifyStats& stats)
      : out_(out), copy_from_(copy_from), take_from_(take_from), cfg_(config), ctx_(context), st_(stats) {}

  void run();

 private:
  SurfelArrays arrays() const {
    return {out_.surfels.positions.data(), out_.surfels.normals.data(), out_.surfels.radii.data(),
            out_.surfels.colors.data()};
  }
  static constexpr uint64_t kPoolBit = uint64_t(1) << 63;  // list_begin_ refers to pool_
  bool inPool(uint32_t n) const { return (list_begin_[n] & kPoolBit) != 0; }
  // Calls f(j) for every entry of n's list (the pool's, else its initial one), ascending.
  template <class F>
  void forEachListed(uint32_t n, F&& f) const {
    if (inPool(n)) {
      const uint32_t* l = pool_.data() + (list_begin_[n] & ~kPoolBit);
      for (uint32_t k = 0, c = list_size_[n]; k < c; ++k) f(l[k]);
    } else {
      initial_.forEach(n, f);
    }
  }
  float costOf(const std::vector<uint32_t>& members) const;
  float keyFor(uint32_t node, float cost);
  // Indexed binary heap: one entry per queued node (heap_pos_), so removed and re-costed
  // neighborhoods are taken out or moved in place instead of leaving stale entries behind.
  void push(uint32_t node, float cost);
  // The guards' test on collapsing i's live members (in members_): 0 when it may go, 1 when its
  // normal cone exceeds the coverage guard's limit, 2 when its disk exceeds the size guard's.
  int exceedsGuard(uint32_t i);
  // pending_'s geometry and cone for the members in members_ (the fit collapse() would make),
  // then, for a merge that goes ahead as node i, its Eq. 9 color (the step collapse() gives it).
  void fitPending();
  void colorPending(uint32_t i);
  // Whether guard_release lets a merge across the coverage guard's angle into a disk of
  // `radius` go ahead, with `rms` the rms radius of the live surfels. The same expression
  // decides in exceedsGuard and releaseDeferred, so a released neighborhood passes the test.
  bool releasable(float radius, double rms) const {
    return guard_release_ > 0.f && live_count_ <= release_below_ && !(double(radius) > guard_release_ * rms);
  }
  RepresentativeOptions representativeOptions() const;
  float coneOf(const float* normal) const;
  void heapRemove(uint32_t node);
  void siftUp(size_t k);
  void siftDown(size_t k);
  void heapPlace(size_t k, const HeapEntry& e) {
    heap_[k] = e;
    heap_pos_[e.node] = static_cast<uint32_t>(k);
  }
  // Gathers node n and the live members of its list.
  void gatherLive(std::vector<uint32_t>& members, uint32_t n) const;
  // Replaces n's list with `list` (ascending), adds reverse links, re-queues n if non-empty.
  void setList(uint32_t n, const std::vector<uint32_t>& list);
  void addReverse(uint32_t member, uint32_t owner);
  void rebuildFromGrid(uint32_t n);
  void collapse(uint32_t i);
  // Reserves every per-node array (output, lab_, the loop's state, the grid) for `capacity`.
  void reserveNodes(size_t capacity);
  void maybeCompact();
  void notePeak();

  SurfelHierarchy& out_;
  const SurfelCloud* copy_from_;
  SurfelCloud* take_from_;
  const SimplifyConfig& cfg_;
  const Context* ctx_;
  SimplifyStats& st_;

  uint32_t n0_ = 0;           // input count
  bool guard_ = false;        // a guard on (Cost order, coverage_guard_deg > 0 or size_guard > 0)
  float guard_cone_ = 0.f;    // the coverage guard's limit in radians (+inf: off)
  float size_guard_ = 0.f;    // the size guard's factor (0: off)
  double live_area_ = 0.0;    // sum of r^2 over the live surfels, for the size guard
  double live_count_ = 0.0;   // number of live surfels
  float guard_release_ = 0.f; // guard_release (0: off)
  double release_below_ = 0.0; // guard_release_below times the input count
  float forced_cone_ = 0.f;   // forced_merge_deg in radians, at least guard_cone_ (0: off)
  double forced_above_ = 0.0; // forced_merge_above times the input count
  double early_above_ = 0.0;  // early_forced_above times the input count
  // Coverage-guard deferrals that guard_release may end, as a heap: the representative's
  // radius, smallest first (ties by node). An entry whose node is no longer deferred is
  // dropped; one whose node was deferred again since only ends that deferral early, and the
  // guard's test at the next pop decides again.
  struct Released {
    float radius;
    uint32_t node;
  };
  static bool releasedLater(const Released& a, const Released& b) {
    return a.radius != b.radius ? a.radius > b.radius : a.node > b.node;
  }
  std::vector<Released> releases_;
  void releaseDeferred();
  // A forced merge (a popped neighborhood the guards put back: nothing within them is left):
  // with forced_merge_deg, the representative to make instead of the whole neighborhood's,
  // in members_ and pending_ (docs/algorithm.md "Narrow forced merges"). Returns whether it
  // dropped members; either way collapse(i) takes members_ and pending_.
  bool narrowForced(uint32_t i);
  std::vector<std::pair<float, uint32_t>> aligned_;  // narrowForced's (angle bound, member)
  size_t node_capacity_ = 0;  // what every per-node array is reserved for
  float color_norm_ = 0.f;
  bool has_color_ = true;

  std::vector<float> lab_;    // OKLab color per node (empty when !has_color)
  // Per node, with the guard only: the largest angle (radians, float-rounded up) between its
  // normal and any descendant's, bounded as max over children (angle to the child + its cone).
  std::vector<float> cone_;
  // Per node: kAlive, plus kCostStale once the list lost a live member after its cost in the
  // heap was computed (the lazy re-cost's trigger), plus kDeferred; 0 for a removed node.
  // kDeferred: put back by the coverage guard since its list last changed.
  static constexpr uint8_t kAlive = 1, kCostStale = 2, kDeferred = 4;
  std::vector<uint8_t> alive_;
  std::vector<uint32_t> heap_pos_;    // per node: index in heap_, kNone when not queued
  std::vector<uint32_t> mark_;        // per node: stamp of the collapse that touches it
  std::vector<uint64_t> list_begin_;  // per node: kPoolBit | offset into pool_, or its initial list
  std::vector<uint32_t> list_size_;
  std::vector<uint32_t> list_live_;   // live members in the list (virtual ones excluded)
  PackedNeighborLists initial_;       // the initial lists (also the reverse links of the leaves)
  std::vector<uint32_t> pool_;        // append-only pool of later lists, compacted
  uint64_t pool_live_ = 0;            // entries of the pool still referenced
  size_t peak_extra_ = 0;             // transient buffers alive during notePeak()
  std::vector<uint32_t> rev_head_;    // per node: chain of owners that listed it (beyond the CSR)
  std::vector<uint32_t> rev_owner_, rev_next_;
  uint32_t rev_free_ = kNone;
  std::vector<HeapEntry> heap_;
  SpatialHash grid_;
  uint64_t rng_ = 0;                  // Random order keys
  uint32_t stamp_ = 0;

  std::vector<uint32_t> members_, cost_members_, list_, rebuild_;
  std::vector<std::pair<uint64_t, uint32_t>> compact_order_;  // (pool offset, node), compaction only
  struct Pending {  // a representative computed for the guard's test, for collapse(node)
    uint32_t node = kNone;
    float p[3], nrm[3], r, c[3], cone;
    RepresentativeInfo info;
  } pending_;
};

float Simplifier::costOf(const std::vector<uint32_t>& members) const {
  const MemberView view{members.data(), members.size(), out_.surfels.radii.data(), out_.surfels.normals.data(),
                        has_color_ ? lab_.data() : nullptr};
  return combineCost(costTerms(view, color_norm_), cfg_.alpha, cfg_.cost, has_color_);
}

float Simplifier::keyFor(uint32_t, float cost) {
  if (cfg_.order == CollapseOrder::Random) return float(splitMix64(rng_) >> 40) * (1.f / 16777216.f);
  return cost;
}

void Simplifier::gatherLive(std::vector<uint32_t>& members, uint32_t n) const {
  members.clear();
  members.push_back(n);
  forEachListed(n, [&](uint32_t j) {
    if (alive_[j]) members.push_back(j);
  });
}

void Simplifier::addReverse(uint32_t member, uint32_t owner) {
  uint32_t e;
  if (rev_free_ != kNone) {
    e = rev_free_;
    rev_free_ = rev_next_[e];
    rev_owner_[e] = owner;
  } else {
    e = static_cast<uint32_t>(rev_owner_.size());
    rev_owner_.push_back(owner);
    rev_next_.push_back(kNone);
  }
  rev_next_[e] = rev_head_[member];
  rev_head_[member] = e;
}

void Simplifier::setList(uint32_t n, const std::vector<uint32_t>& list) {
  if (inPool(n)) pool_live_ -= list_size_[n];
  list_begin_[n] = kPoolBit | pool_.size();
  list_size_[n] = static_cast<uint32_t>(list.size());
  list_live_[n] = static_cast<uint32_t>(list.size());
  pool_.insert(pool_.end(), list.begin(), list.end());
  pool_live_ += list.size();
  for (uint32_t m : list) addReverse(m, n);
  if (!list.empty()) {
    gatherLive(cost_members_, n);
    alive_[n] = kAlive;
    push(n, costOf(cost_members_));
  } else {
    heapRemove(n);  // paper-notes 10: a neighborhood without neighbors is never popped
  }
}

// A 4-ary heap: half the levels of a binary one, and a node's four children share a cache
// line (8-byte entries), so a sift touches half as many lines of heap_ and of heap_pos_. Pops
// come in the same order as from any heap: the order (rank, then node) is total.
constexpr size_t kHeapArity = 4;

void Simplifier::siftUp(size_t k) {
  const HeapEntry e = heap_[k];
  while (k > 0) {
    const size_t parent = (k - 1) / kHeapArity;
    if (!heapBefore(e, heap_[parent])) break;
    heapPlace(k, heap_[parent]);
    k = parent;
  }
  heapPlace(k, e);
}

void Simplifier::siftDown(size_t k) {
  const HeapEntry e = heap_[k];
  const size_t n = heap_.size();
  for (;;) {
    const size_t first = kHeapArity * k + 1;
    if (first >= n) break;
    size_t c = first;
    const size_t end = std::min(first + kHeapArity, n);
    for (size_t j = first + 1; j < end; ++j)
      if (heapBefore(heap_[j], heap_[c])) c = j;
    if (!heapBefore(heap_[c], e)) break;
    heapPlace(k, heap_[c]);
    k = c;
  }
  heapPlace(k, e);
}

void Simplifier::push(uint32_t node, float cost) {
  const HeapEntry e{rankOf(keyFor(node, cost), (alive_[node] & kDeferred) != 0), node};
  const uint32_t k = heap_pos_[node];
  if (k == kNone) {
    heap_.push_back(e);
    heap_pos_[node] = static_cast<uint32_t>(heap_.size() - 1);
    siftUp(heap_.size() - 1);
  } else {
    heap_[k] = e;
    siftUp(k);
    siftDown(heap_pos_[node]);
  }
}

float Simplifier::coneOf(const float* normal) const {
  float cone = 0.f;
  const float* normals = out_.surfels.normals.data();
  for (uint32_t m : members_) {
    const float* q = normals + 3 * size_t(m);
    const float dot = std::clamp(q[0] * normal[0] + q[1] * normal[1] + q[2] * normal[2], -1.f, 1.f);
    cone = std::max(cone, nextUp(std::acos(dot) + cone_[m]));
  }
  return cone;
}

RepresentativeOptions Simplifier::representativeOptions() const {
  RepresentativeOptions ropt;
  ropt.literal_radius = cfg_.literal_radius;
  ropt.plane_of_disks = cfg_.plane_of_disks;
  ropt.visibility_color = cfg_.visibility_color && has_color_;
  ropt.seed = cfg_.seed;
  return ropt;
}

int Simplifier::exceedsGuard(uint32_t i) {
  // The representative collapse(i) would make now (same members, same step: the same bits),
  // kept for it when the guard lets it through. Its color only then: a deferred neighborhood
  // is judged again when it comes back, and most pops of a noisy scan are deferrals (the
  // office scan: 176,087 for 11,986 collapses, whose Eq. 9 samples were half the bake).
  gatherLive(members_, i);
  fitPending();
  const Pending& r = pending_;
  const double rms = std::sqrt(live_area_ / live_count_);
  int exceeds = 0;
  if (r.cone > guard_cone_) {
    if (releasable(r.r, rms)) ++st_.guard_releases;
    else exceeds = 1;
  }
  if (!exceeds && size_guard_ > 0.f && double(r.r) > size_guard_ * rms) exceeds = 2;
  if (exceeds) pending_.node = kNone;
  else colorPending(i);
  return exceeds;
}

void Simplifier::fitPending() {
  Pending& r = pending_;
  r.info = RepresentativeInfo{};
  representativeGeometry(r.p, r.nrm, &r.r, &r.info, arrays(), members_.data(), members_.size(),
                         representativeOptions());
  r.cone = coneOf(r.nrm);
}

void Simplifier::colorPending(uint32_t i) {
  Pending& r = pending_;
  r.node = i;
  representativeColor(r.c, &r.info, arrays(), members_.data(), members_.size(), r.p, r.nrm, r.r,
                      representativeOptions(), out_.nodeCount() - n0_ + 1);
}

void Simplifier::releaseDeferred() {
  // After a collapse, the live surfels' rms radius may have grown past some deferred disks:
  // those go back among the neighborhoods in cost order (their cost is unchanged, as their
  // list is, else they would no longer be deferred).
  const double rms = std::sqrt(live_area_ / live_count_);
  while (!releases_.empty() && releasable(releases_.front().radius, rms)) {
    const uint32_t n = releases_.front().node;
    std::pop_heap(releases_.begin(), releases_.end(), releasedLater);
    releases_.pop_back();
    if (!(alive_[n] & kDeferred) || heap_pos_[n] == kNone) continue;
    alive_[n] &= uint8_t(~kDeferred);
    const uint32_t k = heap_pos_[n];
    heap_[k].rank &= ~kDeferredRank;
    siftUp(k);
    ++st_.guard_releases;
  }
}

bool Simplifier::narrowForced(uint32_t i) {
  gatherLive(members_, i);
  const double rms = std::sqrt(live_area_ / live_count_);
  auto fit = [&] {
    fitPending();
    return !(pending_.cone > forced_cone_) || releasable(pending_.r, rms);
  };
  if (fit()) {  // within the limit (or put back by the size guard only, or released): whole
    colorPending(i);  // what collapse(i) uses, as after exceedsGuard
    return false;
  }
  // The members by their angle to the owner's normal plus their own cone: a bound on the cone
  // that each adds, without a fit.
  const float* normals = out_.surfels.normals.data();
  const float* ni = normals + 3 * size_t(i);
  aligned_.clear();
  for (size_t k = 1; k < members_.size(); ++k) {
    const uint32_t m = members_[k];
    const float* q = normals + 3 * size_t(m);
    const float dot = std::clamp(q[0] * ni[0] + q[1] * ni[1] + q[2] * ni[2], -1.f, 1.f);
    aligned_.push_back({std::acos(dot) + cone_[m], m});
  }
  std::sort(aligned_.begin(), aligned_.end());
  // Grow the prefix while its disk stays within the limit: the owner and the first member at
  // least.
  size_t k = 1;
  auto take = [&](size_t count) {
    members_.resize(1);
    for (size_t t = 0; t < count; ++t) members_.push_back(aligned_[t].second);
    std::sort(members_.begin() + 1, members_.end());  // owner first, then ascending, as gatherLive
    return fit();
  };
  if (take(1))
    while (k + 1 < aligned_.size() && take(k + 1)) ++k;
  if (members_.size() != k + 1) take(k);
  colorPending(i);
  return k < aligned_.size();  // false for a pair: nothing to drop
}

void Simplifier::heapRemove(uint32_t node) {
  const uint32_t k = heap_pos_[node];
  if (k == kNone) return;
  heap_pos_[node] = kNone;
  const HeapEntry last = heap_.back();
  heap_.pop_back();
  if (k == heap_.size()) return;
  heap_[k] = last;
  heap_pos_[last.node] = k;
  siftUp(k);
  siftDown(heap_pos_[last.node]);
}

void Simplifier::rebuildFromGrid(uint32_t n) {
  list_.clear();
  grid_.query(list_, out_.surfels.positions.data() + 3 * size_t(n), out_.surfels.radii[n], n,
              out_.surfels.positions.data(), out_.surfels.radii.data());
  setList(n, list_);
}

void Simplifier::maybeCompact() {
  if (pool_.size() < (size_t(1) << 16) || pool_.size() < 2 * pool_live_) return;
  // Slide the live lists down in place, in pool order (each moves to a lower offset, so a
  // forward copy never overwrites a list not yet moved): no second pool at the peak, only
  // one (offset, node) pair per live list. The pool keeps its capacity for the lists to come.
  compact_order_.clear();
  const uint32_t nodes = out_.nodeCount();
  for (uint32_t n = 0; n < nodes; ++n)
    if (alive_[n] && inPool(n)) compact_order_.emplace_back(list_begin_[n] & ~kPoolBit, n);
  std::sort(compact_order_.begin(), compact_order_.end());
  uint64_t to = 0;
  for (const auto& [from, n] : compact_order_) {
    std::copy(pool_.begin() + from, pool_.begin() + from + list_size_[n], pool_.begin() + to);
    list_begin_[n] = kPoolBit | to;
    to += list_size_[n];
  }
  peak_extra_ = bytesOf(compact_order_);
  notePeak();
  peak_extra_ = 0;
  std::vector<std::pair<uint64_t, uint32_t>>().swap(compact_order_);
  pool_.resize(to);
  pool_live_ = to;
}

void Simplifier::reserveNodes(size_t capacity) {
  node_capacity_ = capacity;
  SurfelCloud& sc = out_.surfels;
  sc.positions.reserve(3 * capacity);
  sc.normals.reserve(3 * capacity);
  sc.radii.reserve(capacity);
  sc.colors.reserve(3 * capacity);
  out_.parent.reserve(capacity);
  out_.error.reserve(capacity);
  out_.child_offset.reserve(capacity + 1);
  out_.children.reserve(capacity);
  if (has_color_) lab_.reserve(3 * capacity);
  if (guard_) cone_.reserve(capacity);
  alive_.reserve(capacity);
  heap_pos_.reserve(capacity);
  mark_.reserve(capacity);
  list_begin_.reserve(capacity);
  list_size_.reserve(capacity);
  list_live_.reserve(capacity);
  rev_head_.reserve(capacity);
  grid_.reserveIds(static_cast<uint32_t>(capacity));
}

void Simplifier::notePeak() {
  size_t b = bytesOf(lab_) + bytesOf(cone_) + bytesOf(alive_) + bytesOf(heap_pos_) + bytesOf(mark_) + bytesOf(list_begin_) +
             bytesOf(list_size_) + bytesOf(list_live_) + bytesOf(initial_.begin) + bytesOf(initial_.count) +
             bytesOf(initial_.bytes) + bytesOf(pool_) + peak_extra_ + bytesOf(rev_head_) + bytesOf(rev_owner_) + bytesOf(rev_next_) + bytesOf(heap_) +
             bytesOf(releases_) + bytesOf(aligned_) + grid_.memoryBytes() + bytesOf(members_) + bytesOf(cost_members_) + bytesOf(list_) + bytesOf(rebuild_);
  st_.peak_working_bytes = std::max(st_.peak_working_bytes, b);
}

void Simplifier::collapse(uint32_t i) {
  // paper-notes 8: only the live members of B_i can be removed; the virtual copies are already
  // represented by other live surfels, so they take no part in the fit either (they would count
  // their area twice). members_[0] = s_i, then ascending.
  // Room for node s first: a growth reallocates, and the pointers below must stay valid.
  if (out_.nodeCount() == node_capacity_) reserveNodes(node_capacity_ + std::max<size_t>(n0_ / 8, 64));
  // With a representative from the guard's test, members_ still holds what it was made of.
  const bool pending = pending_.node == i;
  if (!pending) gatherLive(members_, i);
  assert(members_.size() >= 2);
  const uint32_t s = out_.nodeCount();
  const uint32_t step = s - n0_ + 1;
  ++stamp_;
  const uint32_t mark_member = stamp_;

  if (list_live_[i] < list_size_[i]) ++st_.collapses_with_virtual;
  st_.removed_members += members_.size();

  float p[3], nrm[3], r, c[3];
  RepresentativeInfo info;
  float cone = 0.f;
  if (pending) {  // computed by the coverage guard's test just before
    cone = pending_.cone;
    std::memcpy(p, pending_.p, sizeof p);
    std::memcpy(nrm, pending_.nrm, sizeof nrm);
    std::memcpy(c, pending_.c, sizeof c);
    r = pending_.r;
    info = pending_.info;
    pending_.node = kNone;
  } else {
    computeRepresentative(p, nrm, &r, c, &info, arrays(), members_.data(), members_.size(), representativeOptions(),
                          step);
    if (guard_) cone = coneOf(nrm);
  }
  if (info.degenerate_fit) ++st_.degenerate_fits;
  st_.eq9_samples += info.eq9_samples;
  st_.eq9_hits += info.eq9_hits;

  // Append node s (capacity reserved above: no reallocation, pointers stay valid).
  SurfelCloud& sc = out_.surfels;
  sc.positions.insert(sc.positions.end(), p, p + 3);
  sc.normals.insert(sc.normals.end(), nrm, nrm + 3);
  sc.radii.push_back(r);
  sc.colors.insert(sc.colors.end(), c, c + 3);
  if (has_color_) {
    float lab[3];
    linearRgbToOklab(lab, c);
    lab_.insert(lab_.end(), lab, lab + 3);
  }
  float err = 0.f;
  for (uint32_t m : members_) {
    const float d = diskToDiskDistanceBound(sc.positions.data() + 3 * size_t(m), sc.normals.data() + 3 * size_t(m),
                                            sc.radii[m], p, nrm, r);
    err = std::max(err, nextUp(out_.error[m] + d));
  }
  out_.parent.push_back(kNoParent);
  out_.error.push_back(err);
  if (guard_) cone_.push_back(cone);
  for (uint32_t m : members_) {
    out_.parent[m] = s;
    out_.children.push_back(m);
  }
  out_.child_offset.push_back(static_cast<uint32_t>(out_.children.size()));
  alive_.push_back(kAlive);
  heap_pos_.push_back(kNone);
  mark_.push_back(0);
  list_begin_.push_back(kPoolBit | pool_.size());
  list_size_.push_back(0);
  list_live_.push_back(0);
  rev_head_.push_back(kNone);

  live_area_ += double(r) * r;
  live_count_ += 1.0 - double(members_.size());
  for (uint32_t m : members_) {
    live_area_ -= double(sc.radii[m]) * sc.radii[m];
    alive_[m] = 0;
    mark_[m] = mark_member;
    heapRemove(m);
    grid_.erase(m, sc.positions.data());
    if (inPool(m)) pool_live_ -= list_size_[m];
  }

  // Section 5.2: B = union of the members' B_j minus B_i. Live entries only: a surfel removed
  // before s existed is represented by a live one, which is either listed too or not a
  // neighbor of any member.
  ++stamp_;
  const uint32_t mark_listed = stamp_;
  list_.clear();
  for (uint32_t m : members_)
    forEachListed(m, [&](uint32_t j) {
      if (alive_[j] && mark_[j] != mark_member && mark_[j] != mark_listed) {
        mark_[j] = mark_listed;
        list_.push_back(j);
      }
    });
  std::sort(list_.begin(), list_.end());
  grid_.insert(s, sc.positions.data(), sc.radii.data());
  if (list_.empty()) {
    // paper-notes "Observed effects": the union rule can leave the new surfel without a live
    // neighbor although it overlaps some; rebuild from the current set as for an all-virtual B_k.
    ++st_.union_empty;
    rebuildFromGrid(s);
  } else {
    setList(s, list_);
  }

  // Reverse links: every live B_k that listed a member loses a live member.
  rebuild_.clear();
  auto lose = [&](uint32_t k) {
    if (!alive_[k] || mark_[k] == mark_member || k == s) return;
    assert(list_live_[k] > 0);
    alive_[k] = kAlive | kCostStale;
    if (--list_live_[k] == 0) rebuild_.push_back(k);
  };
  for (uint32_t m : members_) {
    if (m < n0_) initial_.forEach(m, lose);
    uint32_t e = rev_head_[m];
    while (e != kNone) {
      const uint32_t nx = rev_next_[e];
      lose(rev_owner_[e]);
      rev_next_[e] = rev_free_;  // m is gone for good: recycle its chain
      rev_free_ = e;
      e = nx;
    }
    rev_head_[m] = kNone;
  }
  // Section 5.2: only a B_k whose members all became virtual is rebuilt from the current set.
  std::sort(rebuild_.begin(), rebuild_.end());
  for (uint32_t k : rebuild_) {
    ++st_.virtual_rebuilds;
    rebuildFromGrid(k);
    if (list_size_[k] == 0) ++st_.isolated_rebuilds;  // paper-notes 10: leaves the heap for good
  }
  ++st_.collapses;
  maybeCompact();
}

void Simplifier::run() {
  const auto t0 = Clock::now();
  const double c0 = cpuNow();
  const SurfelCloud& input = copy_from_ ? *copy_from_ : *take_from_;
  n0_ = static_cast<uint32_t>(input.size());
  assert(input.size() < kNoParent / 2);
  has_color_ = input.has_color;
  guard_ = cfg_.order == CollapseOrder::Cost && (cfg_.coverage_guard_deg > 0.f || cfg_.size_guard > 0.f);
  guard_cone_ = cfg_.coverage_guard_deg > 0.f ? cfg_.coverage_guard_deg * float(std::numbers::pi / 180.0) : INFINITY;
  size_guard_ = cfg_.size_guard > 0.f ? cfg_.size_guard : 0.f;
  guard_release_ = cfg_.guard_release > 0.f && cfg_.coverage_guard_deg > 0.f ? cfg_.guard_release : 0.f;
  release_below_ = double(cfg_.guard_release_below) * double(n0_);
  forced_cone_ = cfg_.forced_merge_deg > 0.f && guard_cone_ < INFINITY
                     ? std::max(guard_cone_, cfg_.forced_merge_deg * float(std::numbers::pi / 180.0))
                     : 0.f;
  forced_above_ = double(cfg_.forced_merge_above) * double(n0_);
  early_above_ = double(cfg_.early_forced_above) * double(n0_);
  live_count_ = double(n0_);
  live_area_ = 0.0;
  for (size_t k = 0; k < input.size(); ++k) live_area_ += double(input.radii[k]) * input.radii[k];
  // Every collapse removes >= 2 live surfels and adds 1, so there are at most 2N - 1 nodes. The
  // forests of the real models have 1.05-1.15 N nodes (meshes and dense scans; a collapse
  // replaces 4-10) and up to 1.7 N (the sven scan: 2-3 per collapse). Reserve 7/6 N and grow
  // in steps of N/8 (reserveNodes), never by doubling.
  const size_t cap = n0_ == 0 ? 0 : size_t(n0_) + size_t(n0_) / 6 + 16;

  out_ = SurfelHierarchy{};
  out_.leaf_count = n0_;
  // The leaves: the input's arrays themselves, or a copy. Room for the interior nodes is made
  // after the neighbor search, whose lists and grid are the larger transient.
  if (take_from_) {
    out_.surfels = std::move(*take_from_);
    *take_from_ = SurfelCloud{};
  } else {
    out_.surfels = input;
  }
  if (n0_ == 0) {
    out_.child_offset.assign(1, 0);
    return;
  }

  // Section 3: exact initial neighbor lists (parallel, deterministic).
  if (ctx_) ctx_->report("neighbors", 0.f);
  queryAllNeighborsPacked(initial_, out_.surfels.positions.data(), out_.surfels.radii.data(), n0_, cfg_.threads);
  if (ctx_) ctx_->report("neighbors", 0.8f);
  // The dynamic grid of the collapse loop, built after the search's own static grid is gone.
  grid_.init(static_cast<uint32_t>(cap), suggestedBaseCell(out_.surfels.radii.data(), n0_), n0_);
  for (uint32_t i = 0; i < n0_; ++i) grid_.insert(i, out_.surfels.positions.data(), out_.surfels.radii.data());
  reserveNodes(cap);
  out_.parent.assign(n0_, kNoParent);
  out_.error.assign(n0_, 0.f);
  if (guard_) cone_.assign(n0_, 0.f);
  out_.child_offset.assign(size_t(n0_) + 1, 0);

  if (has_color_) {
    lab_.resize(3 * size_t(n0_));
    for (size_t i = 0; i < n0_; ++i) linearRgbToOklab(lab_.data() + 3 * i, out_.surfels.colors.data() + 3 * i);
    const float diameter = pointSetDiameter(lab_.data(), n0_);
    // paper-notes 3: the exact diameter; Robust bounds it below so that color noise on a
    // near-gray model is not amplified into feature-sized variations. 0 (all colors equal): g = 0.
    color_norm_ = diameter;
    if (cfg_.cost == CostVariant::Robust && diameter > 0.f) color_norm_ = std::max(diameter, kMinColorRange);
  }
  st_.color_normalizer = color_norm_;
  if (ctx_) ctx_->report("neighbors", 1.f);
  st_.seconds_neighbors = secondsSince(t0);
  st_.cpu_seconds_neighbors = cpuNow() - c0;
  const auto t1 = Clock::now();
  const double c1 = cpuNow();

  alive_.assign(n0_, kAlive);
  heap_pos_.assign(n0_, kNone);
  mark_.assign(n0_, 0);
  list_begin_.resize(n0_);
  list_size_.resize(n0_);
  for (uint32_t i = 0; i < n0_; ++i) {
    list_begin_[i] = 0;  // no kPoolBit: the initial list
    list_size_[i] = initial_.count[i];
  }
  list_live_.assign(list_size_.begin(), list_size_.end());
  rev_head_.assign(n0_, kNone);

  // Initial costs (parallel: each depends on its own neighborhood only).
  if (ctx_) ctx_->report("costs", 0.f);
  std::vector<float> cost0(n0_);
  {
    const uint32_t workers = std::max<uint32_t>(
        1, std::min<uint32_t>(resolveThreadCount(cfg_.threads), uint32_t((n0_ + 4095) / 4096)));
    auto work = [&](uint32_t w) {
      std::vector<uint32_t> m;
      const MemberView base{nullptr, 0, out_.surfels.radii.data(), out_.surfels.normals.data(),
                            has_color_ ? lab_.data() : nullptr};
      for (size_t i = size_t(n0_) * w / workers, e = size_t(n0_) * (w + 1) / workers; i < e; ++i) {
        m.clear();
        m.push_back(static_cast<uint32_t>(i));
        initial_.forEach(static_cast<uint32_t>(i), [&](uint32_t j) { m.push_back(j); });
        MemberView v = base;
        v.members = m.data();
        v.count = m.size();
        cost0[i] = combineCost(costTerms(v, color_norm_), cfg_.alpha, cfg_.cost, has_color_);
      }
    };
    if (workers == 1) {
      work(0);
    } else {
      std::vector<std::thread> pool;
      for (uint32_t w = 0; w < workers; ++w) pool.emplace_back(work, w);
      for (auto& t : pool) t.join();
    }
  }
  rng_ = cfg_.seed ^ 0x5851f42d4c957f2dull;
  heap_.reserve(n0_);
  for (uint32_t i = 0; i < n0_; ++i)
    if (list_size_[i] > 0) {
      heap_pos_[i] = static_cast<uint32_t>(heap_.size());
      heap_.push_back({rankOf(keyFor(i, cost0[i]), false), i});
    }
  for (size_t k = (heap_.size() + kHeapArity - 2) / kHeapArity; k-- > 0;) siftDown(k);
  std::vector<float>().swap(cost0);
  if (ctx_) ctx_->report("costs", 1.f);
  st_.seconds_initial_costs = secondsSince(t1);
  st_.cpu_seconds_initial_costs = cpuNow() - c1;
  const auto t2 = Clock::now();
  const double c2 = cpuNow();
  notePeak();

  uint64_t next_report = 0;
  const uint64_t report_every = std::max<uint64_t>(1, n0_ / 200);
  for (;;) {
    while (!heap_.empty()) {
      const HeapEntry top = heap_[0];
      const uint32_t i = top.node;
      heapRemove(i);
      // Dead owners leave the heap at once and all-virtual lists are rebuilt at once, so every
      // queued neighborhood is live; the check only guards the invariant.
      if (!alive_[i] || list_live_[i] == 0) {
        assert(false);
        ++st_.stale_pops;
        continue;
      }
      if (cfg_.refresh_stale_costs && cfg_.order == CollapseOrder::Cost && (alive_[i] & kCostStale)) {
        // Lazy re-cost: the neighborhood lost members since it was costed; collapse it only if
        // it is still the cheapest.
        gatherLive(members_, i);
        alive_[i] = kAlive;
        const float cnow = costOf(members_);
        if (cnow > top.key()) {
          ++st_.cost_refreshes;
          push(i, cnow);
          continue;
        }
      }
      if (const int guard = guard_ && !(alive_[i] & kDeferred) ? exceedsGuard(i) : 0) {
        // Coverage or size guard: behind every neighborhood that passes them; it comes back
        // when none is left, or earlier at its new cost if its list changes (which clears the flag).
        ++(guard == 1 ? st_.guard_deferrals : st_.size_deferrals);
        alive_[i] |= kDeferred;
        push(i, top.key());
        if (guard == 1 && guard_release_ > 0.f) {
          releases_.push_back(Released{pending_.r, i});
          std::push_heap(releases_.begin(), releases_.end(), releasedLater);
        }
        continue;
      }
      if (top.key() == 0.f && cfg_.order == CollapseOrder::Cost) {
        bool has_rep = i >= n0_;
        forEachListed(i, [&](uint32_t j) { has_rep = has_rep || (alive_[j] && j >= n0_); });
        if (has_rep) ++st_.zero_cost_remerges;
      }
      if (guard_ && (alive_[i] & kDeferred)) {
        if (st_.forced_merges++ == 0) {
          st_.first_forced_live = uint64_t(live_count_);
          if (forced_cone_ > 0.f && live_count_ > early_above_) {
            forced_cone_ = guard_cone_;  // noisy normals, not a shape: narrow to the guard's angle
            st_.early_forced = true;
          }
        }
        if (forced_cone_ > 0.f && live_count_ > forced_above_ && narrowForced(i)) ++st_.narrowed_merges;
      }
      collapse(i);
      if (!releases_.empty()) releaseDeferred();
      if ((st_.collapses & 4095) == 0) notePeak();
      if (ctx_ && st_.collapses >= next_report) {
        next_report += report_every;
        ctx_->report("simplify", float(st_.removed_members - st_.collapses) / float(n0_));
      }
    }
    // paper-notes 9: the heap is empty. Check every live surfel against the current set once
    // more (lazy lists can miss a late overlap); stop when none overlaps another.
    bool requeued = false;
    const uint32_t nodes = out_.nodeCount();
    for (uint32_t n = 0; n < nodes; ++n) {
      if (!alive_[n]) continue;
      list_.clear();
      grid_.query(list_, out_.surfels.positions.data() + 3 * size_t(n), out_.surfels.radii[n], n,
                  out_.surfels.positions.data(), out_.surfels.radii.data());
      if (!list_.empty()) {
        ++st_.final_pass_requeues;
        setList(n, list_);
        requeued = true;
      }
    }
    if (!requeued) break;
  }
  notePeak();
  for (uint32_t n = 0; n < out_.nodeCount(); ++n) st_.roots += alive_[n] != 0;
  st_.seconds_collapse = secondsSince(t2);
  st_.cpu_seconds_collapse = cpuNow() - c2;
  st_.hierarchy_bytes = bytesOf(out_.surfels.positions) + bytesOf(out_.surfels.normals) +
                        bytesOf(out_.surfels.radii) + bytesOf(out_.surfels.colors) + bytesOf(out_.parent) +
                        bytesOf(out_.error) + bytesOf(out_.child_offset) + bytesOf(out_.children);
  if (ctx_) ctx_->report("simplify", 1.f);
}

}  // namespace

void simplify(SurfelHierarchy& out, const SurfelCloud& input, const SimplifyConfig& config, const Context* context,
              SimplifyStats* stats) {
  assert(config.alpha >= 0.f && config.alpha <= 1.f);
  SimplifyStats local;
  SimplifyStats& st = stats ? *stats : local;
  st = SimplifyStats{};
  Simplifier(out, &input, nullptr, config, context, st).run();
}

void simplify(SurfelHierarchy& out, SurfelCloud&& input, const SimplifyConfig& config, const Context* context,
              SimplifyStats* stats) {
  assert(config.alpha >= 0.f && config.alpha <= 1.f);
  SimplifyStats local;
  SimplifyStats& st = stats ? *stats : local;
  st = SimplifyStats{};
  Simplifier(out, nullptr, &input, config, context, st).run();
}

}  // namespace fas
