// fas-bake and fas-eval: large allocations on transparent huge pages.
//
// A bake allocates a few large arrays (neighbor lists, the hierarchy, the asset's buffer) and
// touches each page of them once. On 4 KiB pages that is one page fault per 4 KiB: on a
// virtual machine a 1M-surfel bake spent a fifth of its time in the kernel, zero-filling and
// mapping pages. Blocks of 2 MiB and more are aligned to 2 MiB and advised to use huge pages
// (madvise MADV_HUGEPAGE; the kernel's transparent huge pages in "madvise" or "always" mode),
// much as glibc's malloc.hugetlb tunable would do. FAS_HUGE_PAGES=0 in the environment turns it
// off. The libraries leave the allocator alone: an engine's tool decides for its own process.
//
// Only operator new is replaced; it allocates with malloc or posix_memalign, both released by
// free, so the default operator delete matches it. Off under the sanitizers, which bring their own.

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define FAS_HUGE_PAGES 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define FAS_HUGE_PAGES 0
#endif
#endif
#if !defined(FAS_HUGE_PAGES) && defined(__linux__)
#define FAS_HUGE_PAGES 1
#endif

#if FAS_HUGE_PAGES
#include <sys/mman.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace {

constexpr std::size_t kHugePage = std::size_t(2) << 20;
// Smaller blocks cannot hold a huge page; they stay malloc's, mostly reused from its heap.
constexpr std::size_t kAdviseFrom = kHugePage;

bool enabled() {
  // -1: not read yet. A relaxed race only reads the environment twice.
  static std::atomic<int> state{-1};
  int s = state.load(std::memory_order_relaxed);
  if (s < 0) {
    const char* value = std::getenv("FAS_HUGE_PAGES");
    s = value && value[0] == '0' ? 0 : 1;
    state.store(s, std::memory_order_relaxed);
  }
  return s != 0;
}

void* allocate(std::size_t bytes) {
  if (bytes < kAdviseFrom || !enabled()) return std::malloc(bytes ? bytes : 1);
  // Aligned to a huge page, so that every whole 2 MiB of the block can be one; free()
  // releases memalign'd blocks as any other.
  void* p = nullptr;
  if (posix_memalign(&p, kHugePage, bytes) != 0) return nullptr;
  // An advice the kernel refuses (THP off) changes nothing.
  const std::size_t whole = bytes & ~(kHugePage - 1);
  if (whole) madvise(p, whole, MADV_HUGEPAGE);
  return p;
}

void* allocateOrThrow(std::size_t bytes) {
  for (;;) {
    if (void* p = allocate(bytes)) return p;
    const std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}

}  // namespace

void* operator new(std::size_t bytes) { return allocateOrThrow(bytes); }
void* operator new[](std::size_t bytes) { return allocateOrThrow(bytes); }
void* operator new(std::size_t bytes, const std::nothrow_t&) noexcept {
  try {
    return allocateOrThrow(bytes);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t bytes, const std::nothrow_t&) noexcept {
  try {
    return allocateOrThrow(bytes);
  } catch (...) {
    return nullptr;
  }
}
#endif
