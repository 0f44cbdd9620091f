#pragma once
// Neighbor lists packed for the collapse loop. The initial lists are the simplifier's largest
// array (4 bytes per entry, 17-21 entries per surfel on meshes, 60 on a dense scan), and they
// are only ever read front to back. Each list is stored as LEB128 varints of the gaps between
// its ascending ids: the first id relative to the owner (zigzag-signed), then each id minus the
// previous one minus one. Neighbors are spatially close and so, on real models, mostly close in
// id: 1.07-1.74 bytes per entry instead of 4 (docs/algorithm.md "Performance and memory").

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fas/baker/neighbors.h"

namespace fas {

struct PackedNeighborLists {
  std::vector<uint64_t> begin;  // per owner: byte offset of its list in `bytes`
  std::vector<uint32_t> count;  // per owner: number of neighbors
  std::vector<uint8_t> bytes;   // the lists, in owner id order

  size_t size() const { return count.size(); }

  // Calls f(j) for every neighbor j of owner i, in ascending order.
  template <class F>
  void forEach(uint32_t i, F&& f) const;
};

// Packs `lists` (taken over: its arrays are reused or freed) with `threads` workers (0: hardware
// concurrency). The result is identical for any thread count.
void packNeighborLists(PackedNeighborLists& out, NeighborLists&& lists, uint32_t threads);

// The exact neighbor lists of the disks [0, count) among themselves (as queryAllNeighbors),
// built packed without the unpacked lists of the whole set (on a dense scan, 60 entries per disk:
// 240 B per disk unpacked, about 72 B packed): each disk's whole list is searched, sorted and
// encoded into its chunk's block at once; the blocks are then copied into `bytes` in owner id
// order, each freed once copied. Identical for any thread count.
void queryAllNeighborsPacked(PackedNeighborLists& out, const float* positions, const float* radii, size_t count,
                             uint32_t threads);

// Appends the encoding of one list (`ids` ascending, none equal to `owner`) to `bytes`.
void appendPackedList(std::vector<uint8_t>& bytes, uint32_t owner, const uint32_t* ids, uint32_t count);

// ---- implementation ------------------------------------------------------------------------

namespace detail {
inline uint64_t readVarint(const uint8_t*& p) {
  uint64_t v = *p++;
  if (v < 0x80) return v;  // 1 byte: most gaps on real models
  v &= 0x7f;
  for (int shift = 7;; shift += 7) {
    const uint64_t b = *p++;
    v |= (b & 0x7f) << shift;
    if (b < 0x80) return v;
  }
}
}  // namespace detail

template <class F>
void PackedNeighborLists::forEach(uint32_t i, F&& f) const {
  const uint32_t c = count[i];
  if (c == 0) return;
  const uint8_t* p = bytes.data() + begin[i];
  const uint64_t z = detail::readVarint(p);
  const int64_t first = (z & 1) ? -int64_t(z >> 1) - 1 : int64_t(z >> 1);
  uint32_t j = static_cast<uint32_t>(int64_t(i) + first);
  f(j);
  for (uint32_t k = 1; k < c; ++k) {
    j += static_cast<uint32_t>(detail::readVarint(p)) + 1;
    f(j);
  }
}

}  // namespace fas
