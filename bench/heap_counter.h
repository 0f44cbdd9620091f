#pragma once
// A counting allocator for the benchmarks: the process's operator new/delete keep the current
// and the peak live heap bytes (g_live, g_peak), so a bench can measure the heap growth over a
// call. Include it in exactly one file of a benchmark executable (it defines operator new).
// Aligned allocations (operator new with std::align_val_t) are not counted.

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
std::atomic<size_t> g_live{0}, g_peak{0};
void* countedAlloc(size_t n) {
  void* p = std::malloc(n + 16);
  if (!p) throw std::bad_alloc();
  *static_cast<size_t*>(p) = n;
  const size_t now = g_live.fetch_add(n) + n;
  size_t peak = g_peak.load();
  while (now > peak && !g_peak.compare_exchange_weak(peak, now)) {
  }
  return static_cast<char*>(p) + 16;
}
void countedFree(void* q) {
  if (!q) return;
  void* p = static_cast<char*>(q) - 16;
  g_live.fetch_sub(*static_cast<size_t*>(p));
  std::free(p);
}
}  // namespace
void* operator new(size_t n) { return countedAlloc(n); }
void* operator new[](size_t n) { return countedAlloc(n); }
void operator delete(void* p) noexcept { countedFree(p); }
void operator delete[](void* p) noexcept { countedFree(p); }
void operator delete(void* p, size_t) noexcept { countedFree(p); }
void operator delete[](void* p, size_t) noexcept { countedFree(p); }
