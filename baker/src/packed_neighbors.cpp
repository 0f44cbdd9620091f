#include "fas/baker/packed_neighbors.h"

#include <algorithm>
#include <cassert>
#include <thread>
#include <utility>

namespace fas {
namespace {

inline size_t varintSize(uint64_t v) {
  size_t n = 1;
  while (v >= 0x80) {
    v >>= 7;
    ++n;
  }
  return n;
}

inline uint8_t* writeVarint(uint8_t* p, uint64_t v) {
  while (v >= 0x80) {
    *p++ = static_cast<uint8_t>(v) | 0x80;
    v >>= 7;
  }
  *p++ = static_cast<uint8_t>(v);
  return p;
}

inline uint64_t zigzag(int64_t d) { return d < 0 ? (uint64_t(-d) << 1) - 1 : uint64_t(d) << 1; }

// Calls f(value) for the varints of a list: the first entry relative to the owner, then the gaps.
template <class F>
void forEachCode(uint32_t owner, const uint32_t* ids, uint32_t count, F&& f) {
  if (count == 0) return;
  f(zigzag(int64_t(ids[0]) - int64_t(owner)));
  for (uint32_t k = 1; k < count; ++k) {
    assert(ids[k] > ids[k - 1]);
    f(uint64_t(ids[k] - ids[k - 1] - 1));
  }
}

}  // namespace

void appendPackedList(std::vector<uint8_t>& bytes, uint32_t owner, const uint32_t* ids, uint32_t count) {
  const size_t at = bytes.size();
  bytes.resize(at + 5 * size_t(count));  // room for the longest codes: 33 bits take 5 bytes
  uint8_t* p = bytes.data() + at;
  forEachCode(owner, ids, count, [&](uint64_t v) { p = writeVarint(p, v); });
  bytes.resize(size_t(p - bytes.data()));
}

void packNeighborLists(PackedNeighborLists& out, NeighborLists&& lists, uint32_t threads) {
  const size_t n = lists.count.size();
  auto codes = [&](size_t i, auto&& f) { forEachCode(uint32_t(i), lists.of(i), lists.count[i], f); };
  // Contiguous owner ranges, one per worker. Pass 1 sizes each range, pass 2 writes each at its
  // offset; the bytes are in owner order whatever the ranges, so any worker count gives the same.
  const size_t workers = std::max<size_t>(1, std::min<size_t>(resolveThreadCount(threads), (n + 65535) / 65536));
  std::vector<uint64_t> range_bytes(workers + 1, 0);
  auto run = [&](auto&& work) {
    if (workers == 1) {
      work(size_t(0));
      return;
    }
    std::vector<std::thread> pool;
    for (size_t w = 0; w < workers; ++w) pool.emplace_back(work, w);
    for (auto& t : pool) t.join();
  };
  auto rangeBegin = [&](size_t w) { return n * w / workers; };
  run([&](size_t w) {
    uint64_t bytes = 0;
    for (size_t i = rangeBegin(w), e = rangeBegin(w + 1); i < e; ++i)
      codes(i, [&](uint64_t v) { bytes += varintSize(v); });
    range_bytes[w + 1] = bytes;
  });
  for (size_t w = 0; w < workers; ++w) range_bytes[w + 1] += range_bytes[w];

  out.bytes.clear();
  out.bytes.shrink_to_fit();
  out.bytes.resize(range_bytes[workers]);
  // begin[i] is rewritten in place once list i has been read: no second offset array.
  run([&](size_t w) {
    uint8_t* p = out.bytes.data() + range_bytes[w];
    for (size_t i = rangeBegin(w), e = rangeBegin(w + 1); i < e; ++i) {
      uint8_t* const start = p;
      codes(i, [&](uint64_t v) { p = writeVarint(p, v); });
      lists.begin[i] = uint64_t(start - out.bytes.data());
    }
  });
  std::vector<uint32_t>().swap(lists.list);
  out.begin = std::move(lists.begin);
  out.count = std::move(lists.count);
  lists = NeighborLists{};
}

}  // namespace fas
