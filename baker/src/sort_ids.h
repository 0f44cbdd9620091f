#pragma once
// Sorts for the baker's hot paths, each giving std::sort's result. Internal: not installed.
//
// sortIds: small arrays of 32-bit ids (neighbor lists) without data-dependent branches. Which
// of two neighbor ids is smaller is a coin toss, so std::sort mispredicts about every other
// comparison: on random lists of 17 / 62 / 200 ids it took 212 / 1,202 / 5,068 ns on this
// machine, this sort 88 / 505 / 2,287 (blocks of eight by a sorting network of
// compare-exchanges, which compile to conditional moves, then merges that advance by the
// comparison's value instead of branching on it).
//
// sortKeys: large arrays of 64-bit keys (the normal orientation's edge keys) by radix, in place.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace fas {
namespace detail {

inline void compareExchange(uint32_t& a, uint32_t& b) {
  const uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
  a = lo;
  b = hi;
}

// Batcher's odd-even merge network for eight: 19 compare-exchanges.
inline void sortBlock8(uint32_t* v) {
  compareExchange(v[0], v[1]), compareExchange(v[2], v[3]), compareExchange(v[4], v[5]), compareExchange(v[6], v[7]);
  compareExchange(v[0], v[2]), compareExchange(v[1], v[3]), compareExchange(v[4], v[6]), compareExchange(v[5], v[7]);
  compareExchange(v[1], v[2]), compareExchange(v[5], v[6]), compareExchange(v[0], v[4]), compareExchange(v[3], v[7]);
  compareExchange(v[1], v[5]), compareExchange(v[2], v[6]), compareExchange(v[1], v[4]), compareExchange(v[3], v[6]);
  compareExchange(v[2], v[4]), compareExchange(v[3], v[5]), compareExchange(v[3], v[4]);
}

inline void mergeRuns(const uint32_t* a, size_t na, const uint32_t* b, size_t nb, uint32_t* out) {
  size_t i = 0, j = 0, k = 0;
  while (i < na && j < nb) {
    const uint32_t x = a[i], y = b[j];
    const bool take_b = y < x;
    out[k++] = take_b ? y : x;
    j += take_b;
    i += !take_b;
  }
  while (i < na) out[k++] = a[i++];
  while (j < nb) out[k++] = b[j++];
}

}  // namespace detail

// Sorts v[0, n) ascending; `scratch` holds n entries (the merges' second buffer).
inline void sortIds(uint32_t* v, size_t n, uint32_t* scratch) {
  const size_t blocks_end = n & ~size_t(7);
  for (size_t b = 0; b < blocks_end; b += 8) detail::sortBlock8(v + b);
  // The last n % 8 ids as one more run, by insertion.
  for (size_t i = blocks_end + 1; i < n; ++i) {
    const uint32_t x = v[i];
    size_t p = i;
    while (p > blocks_end && v[p - 1] > x) {
      v[p] = v[p - 1];
      --p;
    }
    v[p] = x;
  }
  uint32_t* from = v;
  uint32_t* to = scratch;
  for (size_t width = 8; width < n; width *= 2) {
    for (size_t lo = 0; lo < n; lo += 2 * width) {
      const size_t mid = lo + width < n ? lo + width : n, hi = lo + 2 * width < n ? lo + 2 * width : n;
      detail::mergeRuns(from + lo, mid - lo, from + mid, hi - mid, to + lo);
    }
    std::swap(from, to);
  }
  if (from != v)
    for (size_t i = 0; i < n; ++i) v[i] = from[i];
}

// The same with a reusable scratch vector, grown to n entries when smaller.
inline void sortIds(uint32_t* v, size_t n, std::vector<uint32_t>& scratch) {
  if (n > 8 && scratch.size() < n) scratch.resize(n);
  sortIds(v, n, scratch.data());
}

// Ascending sort of 64-bit keys in place: a most-significant-digit radix sort (American flag
// sort: a count of the byte at `shift`, then each key swapped into its bucket, then every
// bucket on the next byte; buckets under 384 keys by std::sort). A byte that every key shares
// costs one counting pass. On 19M keys like the orientation's (a small weight's float bits
// above an increasing id) it took 0.70 s against std::sort's 1.49 s, with no memory beyond the
// keys and 6 KB of stack per byte.
inline void sortKeys(uint64_t* first, uint64_t* last, int shift = 56) {
  const size_t n = size_t(last - first);
  if (n < 384 || shift < 0) {
    std::sort(first, last);
    return;
  }
  size_t count[256] = {};
  for (const uint64_t* p = first; p != last; ++p) ++count[(*p >> shift) & 255];
  if (count[(*first >> shift) & 255] == n) return sortKeys(first, last, shift - 8);
  size_t next[256], end[256];
  for (size_t b = 0, sum = 0; b < 256; ++b) {
    next[b] = sum;
    sum += count[b];
    end[b] = sum;
  }
  for (size_t b = 0; b < 256; ++b)
    while (next[b] < end[b]) {  // follow the cycle of displaced keys until one belongs in b
      uint64_t key = first[next[b]];
      size_t digit = (key >> shift) & 255;
      while (digit != b) {
        std::swap(key, first[next[digit]++]);
        digit = (key >> shift) & 255;
      }
      first[next[b]++] = key;
    }
  for (size_t b = 0, begin = 0; b < 256; begin += count[b], ++b)
    if (count[b] > 1) sortKeys(first + begin, first + begin + count[b], shift - 8);
}

}  // namespace fas
