// Exact neighbor relation of Section 3 (|p_i - p_j| < r_i + r_j, strict) with a multi-level
// hashed grid (see neighbors.h for why the paper's 32^3 grid is not used, paper-notes 7).
//
// Level L has cells of size s_L = s_0 * 2^L; a disk lives on the first level with r <= s_L / 2.
// Query(p, r): for each non-empty level L, visit the cells overlapping the cube of half-size
// r + maxr_L around p (maxr_L: largest radius ever inserted there), walk their bucket chains and
// test the exact relation. Hash collisions only add candidates that the exact test rejects, and
// duplicates (two visited cells sharing a bucket) are removed by sort + unique, so the result
// equals brute force.
//
// The initial lists of a whole cloud use a static column grid instead (StaticDiskGrid below):
// the same levels and the same exact test, but sorted once into contiguous runs.

#include "fas/baker/neighbors.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <thread>

#include "fas/baker/packed_neighbors.h"
#include "overlap.h"
#include "parallel.h"
#include "sort_ids.h"

namespace fas {

namespace {
constexpr uint32_t kNone = 0xffffffffu;

}  // namespace

uint32_t resolveThreadCount(uint32_t threads) {
  if (threads != 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1u : hw;
}

namespace {
constexpr uint8_t kNotInserted = 0xff;
}

void SpatialHash::init(uint32_t capacity_ids, float base_cell, size_t bucket_count_hint) {
  assert(base_cell > 0.f);
  base_cell_ = base_cell;
  size_t buckets = 64;
  while (buckets < bucket_count_hint + bucket_count_hint / 2) buckets *= 2;
  bucket_mask_ = static_cast<uint32_t>(buckets - 1);
  head_.assign(buckets, kNone);
  next_.assign(capacity_ids, kNone);
  level_.assign(capacity_ids, kNotInserted);
  inserted_ = 0;
  for (int l = 0; l < kMaxLevels; ++l) {
    level_count_[l] = 0;
    max_radius_[l] = 0.f;
  }
}

void SpatialHash::reserveIds(uint32_t capacity_ids) {
  if (capacity_ids <= level_.size()) return;
  // reserve first: resize alone may round the capacity up.
  next_.reserve(capacity_ids);
  next_.resize(capacity_ids, kNone);
  level_.reserve(capacity_ids);
  level_.resize(capacity_ids, kNotInserted);
}

int SpatialHash::levelFor(float r) const {
  int level = 0;
  float half_cell = 0.5f * base_cell_;
  while (r > half_cell && level < kMaxLevels - 1) {
    half_cell *= 2.f;
    ++level;
  }
  return level;
}

uint64_t SpatialHash::cellKey(int level, int64_t ix, int64_t iy, int64_t iz) const {
  // Cells adjacent in x map to adjacent buckets (a query's row of cells is one or two cache
  // lines); y, z and the level are spread by large odd multipliers. Collisions only add
  // candidates that the exact test rejects.
  return static_cast<uint64_t>(ix) + static_cast<uint64_t>(iy) * 0x9e3779b97f4a7c15ull +
         static_cast<uint64_t>(iz) * 0xc2b2ae3d27d4eb4full + static_cast<uint64_t>(level) * 0x165667b19e3779f9ull;
}

uint32_t SpatialHash::bucketOf(uint64_t key) const { return static_cast<uint32_t>(key) & bucket_mask_; }

// floor(v) as an integer, inline: std::floor is a library call without SSE4.1 code
// generation, and a query takes six per level. Equal to the cast of std::floor(v) wherever
// that cast is defined (|v| < 2^63).
static inline int64_t floorToInt(double v) {
  const int64_t t = static_cast<int64_t>(v);
  return t - (v < static_cast<double>(t) ? 1 : 0);
}

static inline int64_t cellCoord(float x, float cell) {
  return floorToInt(static_cast<double>(x) / static_cast<double>(cell));
}

uint32_t SpatialHash::bucketOfId(uint32_t id, int level, const float* positions) const {
  const float cell = base_cell_ * std::ldexp(1.f, level);
  const float* p = positions + 3 * size_t(id);
  return bucketOf(cellKey(level, cellCoord(p[0], cell), cellCoord(p[1], cell), cellCoord(p[2], cell)));
}

void SpatialHash::insert(uint32_t id, const float* positions, const float* radii) {
  if (id >= level_.size()) {
    const size_t grown = std::max<size_t>(size_t(id) + 1, level_.size() + level_.size() / 2);
    next_.resize(grown, kNone);
    level_.resize(grown, kNotInserted);
  }
  assert(level_[id] == kNotInserted);
  const float r = radii[id];
  const int level = levelFor(r);
  const uint32_t b = bucketOfId(id, level, positions);
  level_[id] = static_cast<uint8_t>(level);
  next_[id] = head_[b];
  head_[b] = id;
  ++level_count_[level];
  ++inserted_;
  max_radius_[level] = std::max(max_radius_[level], r);
}

void SpatialHash::erase(uint32_t id, const float* positions) {
  assert(id < level_.size() && level_[id] != kNotInserted);
  // Singly linked: find the link that points at id. Chains hold about one id (the table has
  // at least 1.5 buckets per id), so the walk is cheaper than a per-id back link's memory.
  uint32_t* link = &head_[bucketOfId(id, level_[id], positions)];
  while (*link != id) link = &next_[*link];
  *link = next_[id];
  --level_count_[level_[id]];
  --inserted_;
  level_[id] = kNotInserted;
}

size_t SpatialHash::query(std::vector<uint32_t>& out, const float p[3], float r, uint32_t exclude,
                          const float* positions, const float* radii) const {
  const size_t base = out.size();
  for (int level = 0; level < kMaxLevels; ++level) {
    if (level_count_[level] == 0) continue;
    const float cell = base_cell_ * std::ldexp(1.f, level);
    const float reach = r + max_radius_[level];
    int64_t lo[3], hi[3];
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) {
      lo[a] = cellCoord(p[a] - reach, cell);
      hi[a] = cellCoord(p[a] + reach, cell);
      cells *= static_cast<double>(hi[a] - lo[a] + 1);
    }
    // A disk much larger than this level's cells would visit more cells than there are ids: scan
    // the ids instead (same exact test, so the same result).
    if (cells > static_cast<double>(level_.size())) {
      for (uint32_t j = 0; j < level_.size(); ++j)
        if (level_[j] == level && j != exclude && disksOverlap(p, r, positions + 3 * size_t(j), radii[j]))
          out.push_back(j);
      continue;
    }
    for (int64_t iz = lo[2]; iz <= hi[2]; ++iz)
      for (int64_t iy = lo[1]; iy <= hi[1]; ++iy) {
        const uint64_t row = cellKey(level, 0, iy, iz);
        for (int64_t ix = lo[0]; ix <= hi[0]; ++ix) {
          const uint32_t b = bucketOf(row + static_cast<uint64_t>(ix));
          for (uint32_t j = head_[b]; j != kNone; j = next_[j])
            if (j != exclude && disksOverlap(p, r, positions + 3 * size_t(j), radii[j])) out.push_back(j);
        }
      }
  }
  // Two visited cells can share a bucket: sort and drop the duplicates.
  std::sort(out.begin() + base, out.end());
  out.erase(std::unique(out.begin() + base, out.end()), out.end());
  return out.size() - base;
}

size_t SpatialHash::memoryBytes() const {
  return head_.capacity() * 4 + next_.capacity() * 4 + level_.capacity();
}

float suggestedBaseCell(const float* radii, size_t count) {
  if (count == 0) return 1.f;
  std::vector<float> tmp(radii, radii + count);
  std::nth_element(tmp.begin(), tmp.begin() + count / 2, tmp.end());
  float median = tmp[count / 2];
  if (!(median > 0.f)) {
    median = *std::max_element(radii, radii + count);
    if (!(median > 0.f)) median = 1.f;
  }
  return 2.f * median;
}

void spatialOrder(std::vector<uint32_t>& out, const float* positions, size_t n) {
  out.resize(n);
  if (n == 0) return;
  float lo[3] = {positions[0], positions[1], positions[2]}, hi[3] = {lo[0], lo[1], lo[2]};
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], positions[3 * i + a]), hi[a] = std::max(hi[a], positions[3 * i + a]);
  const double extent = std::max({double(hi[0]) - lo[0], double(hi[1]) - lo[1], double(hi[2]) - lo[2], 1e-30});
  auto spread = [](uint64_t v) {  // 21 bits -> every third bit
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffull;
    v = (v | v << 16) & 0x1f0000ff0000ffull;
    v = (v | v << 8) & 0x100f00f00f00f00full;
    v = (v | v << 4) & 0x10c30c30c30c30c3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
  };
  // (code, id) pairs sorted directly: an index sort reading the codes through the ids misses
  // the cache on every comparison once the set outgrows it (a million points on a sphere in
  // random order: 0.25 s against 0.13 s).
  struct Keyed {
    uint64_t code;
    uint32_t id;
  };
  std::vector<Keyed> keyed(n);
  for (size_t i = 0; i < n; ++i) {
    uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const double t = (double(positions[3 * i + a]) - lo[a]) / extent;
      code |= spread(static_cast<uint64_t>(std::min(t, 1.0) * 2097151.0)) << a;
    }
    keyed[i] = {code, static_cast<uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end(),
            [](const Keyed& x, const Keyed& y) { return x.code != y.code ? x.code < y.code : x.id < y.id; });
  for (size_t i = 0; i < n; ++i) out[i] = keyed[i].id;
}

namespace {

// The static grid of the initial all-pairs search. The dynamic SpatialHash (O(1) insert /
// erase) walks a hash chain per visited cell (random memory, up to 27 cells per level); a
// cloud that does not change can instead be sorted once: per level (the SpatialHash levels), disks
// are grouped into columns along x over a (y, z) grid of that level's cell size and sorted by x
// inside a column. A query then visits each overlapping column once, binary-searches its x
// window and scans a contiguous run of packed {x, y, z, r} records.
struct PackedDisk {
  float x, y, z, r;
};

struct ColumnLevel {
  double y0 = 0, z0 = 0;  // lower corner of the level's (y, z) bounding box
  double column = 1;      // column width in y and z
  uint32_t ny = 0, nz = 0;
  float max_radius = 0.f;
  size_t first_column = 0;  // index of the level's first column in StaticDiskGrid::column_begin_
};

// floor((v - origin) / width) clamped to [0, count - 1]; monotone in v, so a window
// [lo, hi] maps onto every column that can hold a coordinate inside it.
uint32_t columnOf(double v, double origin, double width, uint32_t count) {
  const double c = (v - origin) / width;  // floor below, once the range is known to fit
  if (!(c >= 1.0)) return 0;
  return c >= double(count - 1) ? count - 1 : static_cast<uint32_t>(c);
}

// |d| < r + s for a pair that passes disksOverlap, with margin for the double rounding of the
// test and of the window bounds (a wider window only adds candidates the exact test rejects).
double windowReach(float r, float max_radius, float coordinate) {
  return (double(r) + double(max_radius)) * (1.0 + 1e-9) + 1e-12 * std::fabs(double(coordinate));
}

// The largest float <= v, so that `x >= bound` in float keeps every x >= v.
float floatAtMost(double v) {
  float f = static_cast<float>(v);
  if (double(f) > v) f = std::nextafter(f, -INFINITY);
  return f;
}
float floatAtLeast(double v) {
  float f = static_cast<float>(v);
  if (double(f) < v) f = std::nextafter(f, INFINITY);
  return f;
}

// std::lower_bound by x, branch-free (the comparison outcome is a coin toss, so a branchy
// search mispredicts at every step).
const PackedDisk* firstAtLeast(const PackedDisk* first, const PackedDisk* last, float x) {
  size_t len = size_t(last - first);
  if (len == 0) return last;
  while (len > 1) {
    const size_t half = len / 2;
    first = first[half - 1].x < x ? first + half : first;
    len -= half;
  }
  return first->x < x ? first + 1 : first;
}

int levelForRadius(float r, float base_cell, int max_levels) {
  int level = 0;
  float half_cell = 0.5f * base_cell;
  while (r > half_cell && level < max_levels - 1) {
    half_cell *= 2.f;
    ++level;
  }
  return level;
}

class StaticDiskGrid {
 public:
  void build(const float* positions, const float* radii, size_t n);
  size_t size() const { return id_.size(); }
  // The id stored at index k (storage order: level, column, x; spatially coherent).
  uint32_t idAt(size_t k) const { return id_[k]; }
  // Calls emit(m) for every stored index m != k outside [skip_begin, skip_end) whose disk
  // overlaps disk k (any order).
  template <class Emit>
  void scan(size_t k, size_t skip_begin, size_t skip_end, Emit&& emit) const;
  // Keeps only the id mapping (the search is done).
  void releaseDisks() {
    std::vector<PackedDisk>().swap(disk_);
    std::vector<uint32_t>().swap(column_begin_);
  }

 private:
  static constexpr int kMaxLevels = 32;
  std::vector<ColumnLevel> levels_;
  std::vector<uint32_t> column_begin_;  // per column of every level: first record, then the end
  std::vector<PackedDisk> disk_;
  std::vector<uint32_t> id_;
};

void StaticDiskGrid::build(const float* positions, const float* radii, size_t n) {
  const float base = suggestedBaseCell(radii, n);
  std::vector<uint8_t> level(n);
  float lo_y[kMaxLevels], hi_y[kMaxLevels], lo_z[kMaxLevels], hi_z[kMaxLevels], max_r[kMaxLevels];
  size_t count[kMaxLevels] = {};
  for (size_t i = 0; i < n; ++i) {
    const int l = levelForRadius(radii[i], base, kMaxLevels);
    level[i] = static_cast<uint8_t>(l);
    const float y = positions[3 * i + 1], z = positions[3 * i + 2];
    if (count[l]++ == 0) {
      lo_y[l] = hi_y[l] = y, lo_z[l] = hi_z[l] = z, max_r[l] = radii[i];
      continue;
    }
    lo_y[l] = std::min(lo_y[l], y), hi_y[l] = std::max(hi_y[l], y);
    lo_z[l] = std::min(lo_z[l], z), hi_z[l] = std::max(hi_z[l], z);
    max_r[l] = std::max(max_r[l], radii[i]);
  }
  // Column grids: the level's cell size, widened until a level has at most about two columns
  // per disk (a tiny base cell over a huge extent must not allocate an unbounded table).
  int level_index[kMaxLevels];
  size_t columns = 0;
  levels_.clear();
  for (int l = 0; l < kMaxLevels; ++l) {
    level_index[l] = -1;
    if (count[l] == 0) continue;
    ColumnLevel c;
    c.y0 = lo_y[l], c.z0 = lo_z[l], c.max_radius = max_r[l];
    c.column = double(base) * std::ldexp(1.0, l);
    const double limit = std::min(2.0 * double(count[l]) + 64.0, 2147483648.0);  // fits uint32
    for (;;) {
      const double ny = std::floor((double(hi_y[l]) - c.y0) / c.column) + 1.0;
      const double nz = std::floor((double(hi_z[l]) - c.z0) / c.column) + 1.0;
      // Written so that a non-finite extent ends the loop too (one column: still exact).
      if (!(ny * nz > limit)) {
        c.ny = ny >= 1.0 ? static_cast<uint32_t>(ny) : 1u, c.nz = nz >= 1.0 ? static_cast<uint32_t>(nz) : 1u;
        break;
      }
      c.column *= 2.0;
    }
    c.first_column = columns;
    columns += size_t(c.ny) * c.nz;
    level_index[l] = static_cast<int>(levels_.size());
    levels_.push_back(c);
  }
  // Counting sort of the ids by (level, column); ids ascend inside a column.
  auto columnIndex = [&](size_t i) {
    const ColumnLevel& c = levels_[size_t(level_index[level[i]])];
    const uint32_t cy = columnOf(positions[3 * i + 1], c.y0, c.column, c.ny);
    const uint32_t cz = columnOf(positions[3 * i + 2], c.z0, c.column, c.nz);
    return c.first_column + size_t(cz) * c.ny + cy;
  };
  column_begin_.assign(columns + 1, 0);
  for (size_t i = 0; i < n; ++i) ++column_begin_[columnIndex(i) + 1];
  for (size_t k = 0; k < columns; ++k) column_begin_[k + 1] += column_begin_[k];
  id_.resize(n);
  {
    std::vector<uint32_t> fill(column_begin_.begin(), column_begin_.end() - 1);
    for (size_t i = 0; i < n; ++i) id_[fill[columnIndex(i)]++] = static_cast<uint32_t>(i);
  }
  std::vector<uint8_t>().swap(level);
  // Inside a column by x (ties by id), so that a query's x window is one contiguous run.
  for (size_t k = 0; k < columns; ++k)
    std::sort(id_.begin() + column_begin_[k], id_.begin() + column_begin_[k + 1], [&](uint32_t a, uint32_t b) {
      const float xa = positions[3 * size_t(a)], xb = positions[3 * size_t(b)];
      return xa != xb ? xa < xb : a < b;
    });
  disk_.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const float* p = positions + 3 * size_t(id_[k]);
    disk_[k] = {p[0], p[1], p[2], radii[id_[k]]};
  }
}

template <class Emit>
void StaticDiskGrid::scan(size_t k, size_t skip_begin, size_t skip_end, Emit&& emit) const {
  const PackedDisk& me = disk_[k];
  const float p[3] = {me.x, me.y, me.z};
  const float r = me.r;
  // The run [from, to) of a column, from its first x inside the window.
  auto run = [&](size_t from, size_t to, float x_lo, float x_hi) {
    if (from >= to) return;
    const PackedDisk* last = disk_.data() + to;
    for (const PackedDisk* d = firstAtLeast(disk_.data() + from, last, x_lo); d != last && d->x <= x_hi; ++d) {
      const float q[3] = {d->x, d->y, d->z};
      const size_t m = size_t(d - disk_.data());
      if (m != k && disksOverlap(p, r, q, d->r)) emit(m);
    }
  };
  for (const ColumnLevel& c : levels_) {
    const double reach_y = windowReach(r, c.max_radius, p[1]), reach_z = windowReach(r, c.max_radius, p[2]);
    const double reach_x = windowReach(r, c.max_radius, p[0]);
    const float x_lo = floatAtMost(double(p[0]) - reach_x), x_hi = floatAtLeast(double(p[0]) + reach_x);
    const uint32_t y_lo = columnOf(double(p[1]) - reach_y, c.y0, c.column, c.ny);
    const uint32_t y_hi = columnOf(double(p[1]) + reach_y, c.y0, c.column, c.ny);
    const uint32_t z_lo = columnOf(double(p[2]) - reach_z, c.z0, c.column, c.nz);
    const uint32_t z_hi = columnOf(double(p[2]) + reach_z, c.z0, c.column, c.nz);
    for (uint32_t cz = z_lo; cz <= z_hi; ++cz) {
      const size_t row = c.first_column + size_t(cz) * c.ny;
      for (uint32_t cy = y_lo; cy <= y_hi; ++cy) {
        const size_t begin = column_begin_[row + cy], end = column_begin_[row + cy + 1];
        if (end <= skip_begin || begin >= skip_end) {
          run(begin, end, x_lo, x_hi);
        } else {  // the skipped range cuts the column: the parts before and after it
          run(begin, skip_begin, x_lo, x_hi);
          run(skip_end, end, x_lo, x_hi);
        }
      }
    }
  }
}

}  // namespace

// The lists are built chunk by chunk of the grid's storage order (consecutive queries touch the
// same columns: the search is memory-bound). A pair inside a chunk is tested once, from its
// earlier disk, and written into both lists; a pair across chunks is tested from both sides, once
// in each chunk. So no unpacked list of the whole set is ever held (the pair-once scatter into
// whole-set lists needed 4 bytes per entry; docs/algorithm.md "Performance and memory"). Each
// chunk's lists are sorted and encoded into its block; the blocks are then copied into owner id
// order, which the initial costs and the collapse loop read in. A chunk's block depends on its
// range alone: the result is the same for any worker count.
void queryAllNeighborsPacked(PackedNeighborLists& out, const float* positions, const float* radii, size_t n,
                             uint32_t threads) {
  out.begin.assign(n, 0);
  out.count.assign(n, 0);
  out.bytes.clear();
  if (n == 0) return;
  StaticDiskGrid grid;
  grid.build(positions, radii, n);
  constexpr size_t kChunk = 4096;
  const size_t chunks = (n + kChunk - 1) / kChunk;
  const uint32_t workers = std::max<uint32_t>(1, std::min<uint32_t>(resolveThreadCount(threads), uint32_t(chunks)));
  std::vector<std::vector<uint8_t>> blocks(chunks);  // lists in storage order, chunk by chunk
  // Per-thread scratch, reused from chunk to chunk: only the exact-sized blocks stay allocated,
  // so they lie packed in the allocator's heap. (Scratch grown afresh in every chunk left holes
  // between them: a 10M-point bake then kept 0.9 GB more resident after the search.)
  struct Scratch {
    std::vector<uint32_t> owner, partner;  // found entries: (owner - begin, partner's storage index)
    std::vector<size_t> first, fill;       // per owner: its entries in `ids`
    std::vector<uint32_t> ids;             // the entries grouped by owner, as ids
    std::vector<uint8_t> encoded;          // the chunk's lists, encoded
    std::vector<uint32_t> sort_scratch;    // sortIds' merge buffer
  };
  std::vector<Scratch> scratch(workers);
  // out.begin holds each list's length in bytes until the copy.
  forEachChunk(n, kChunk, workers, [&](uint32_t worker, size_t c, size_t begin, size_t end) {
    Scratch& s = scratch[worker];
    s.owner.clear();
    s.partner.clear();
    for (size_t k = begin; k < end; ++k)
      grid.scan(k, begin, k + 1, [&](size_t m) {
        s.owner.push_back(uint32_t(k - begin));
        s.partner.push_back(uint32_t(m));
        if (m > k && m < end) {  // inside the chunk: m's entry too
          s.owner.push_back(uint32_t(m - begin));
          s.partner.push_back(uint32_t(k));
        }
      });
    s.first.assign(end - begin + 1, 0);
    for (const uint32_t o : s.owner) ++s.first[o + 1];
    for (size_t o = 0; o < end - begin; ++o) s.first[o + 1] += s.first[o];
    s.fill.assign(s.first.begin(), s.first.end() - 1);
    s.ids.resize(s.owner.size());
    for (size_t e = 0; e < s.owner.size(); ++e) s.ids[s.fill[s.owner[e]]++] = grid.idAt(s.partner[e]);
    s.encoded.clear();
    for (size_t k = begin; k < end; ++k) {
      uint32_t* const list = s.ids.data() + s.first[k - begin];
      const uint32_t count = static_cast<uint32_t>(s.first[k - begin + 1] - s.first[k - begin]);
      sortIds(list, count, s.sort_scratch);
      const uint32_t i = grid.idAt(k);
      const size_t before = s.encoded.size();
      out.count[i] = count;
      appendPackedList(s.encoded, i, list, count);
      out.begin[i] = s.encoded.size() - before;
    }
    blocks[c].assign(s.encoded.begin(), s.encoded.end());
  });
  std::vector<Scratch>().swap(scratch);
  grid.releaseDisks();
  uint64_t total = 0;
  for (size_t i = 0; i < n; ++i) {
    const uint64_t length = out.begin[i];
    out.begin[i] = total;
    total += length;
  }
  out.bytes.resize(total);
  auto lengthOf = [&](uint32_t i) { return (size_t(i) + 1 < n ? out.begin[i + 1] : total) - out.begin[i]; };
  for (size_t c = 0, k = 0; c < chunks; ++c) {
    const uint8_t* from = blocks[c].data();
    for (const size_t end = std::min(n, (c + 1) * kChunk); k < end; ++k) {
      const uint32_t i = grid.idAt(k);
      const size_t length = lengthOf(i);
      std::copy(from, from + length, out.bytes.data() + out.begin[i]);
      from += length;
    }
    std::vector<uint8_t>().swap(blocks[c]);
  }
}

void queryAllNeighbors(NeighborLists& out, const float* positions, const float* radii, size_t n, uint32_t threads) {
  PackedNeighborLists packed;
  queryAllNeighborsPacked(packed, positions, radii, n, threads);
  out.begin.assign(n, 0);
  uint64_t total = 0;
  for (size_t i = 0; i < n; ++i) {
    out.begin[i] = total;
    total += packed.count[i];
  }
  out.list.resize(total);
  for (size_t i = 0; i < n; ++i) {
    uint32_t* l = out.list.data() + out.begin[i];
    packed.forEach(static_cast<uint32_t>(i), [&](uint32_t j) { *l++ = j; });
  }
  out.count = std::move(packed.count);
}

void buildNeighborLists(NeighborLists& out, const SurfelCloud& cloud, uint32_t threads) {
  queryAllNeighbors(out, cloud.positions.data(), cloud.radii.data(), cloud.size(), threads);
}

void buildNeighborListsBruteForce(NeighborLists& out, const SurfelCloud& cloud) {
  const size_t n = cloud.size();
  out.begin.assign(n, 0);
  out.count.assign(n, 0);
  out.list.clear();
  for (size_t i = 0; i < n; ++i) {
    out.begin[i] = out.list.size();
    for (size_t j = 0; j < n; ++j)
      if (j != i && disksOverlap(cloud.positions.data() + 3 * i, cloud.radii[i], cloud.positions.data() + 3 * j,
                                 cloud.radii[j]))
        out.list.push_back(static_cast<uint32_t>(j));
    out.count[i] = static_cast<uint32_t>(out.list.size() - out.begin[i]);
  }
}

}  // namespace fas
