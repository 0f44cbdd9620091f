#pragma once
// Chunked parallel loop of the baker's phases. Internal: not installed.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace fas {

// Runs body(worker, chunk, begin, end) for the chunks [c * chunk_size, min((c + 1) * chunk_size,
// count)) of [0, count), taken in turn by `workers` threads (the calling thread is one of
// them; `worker` in [0, workers) names the thread, for scratch memory of its own). Chunks are
// handed out as threads free up, so uneven chunks balance; which thread runs a chunk varies
// from run to run, so a chunk's result must depend on its range alone (for output that is the
// same for any thread count). An exception (std::bad_alloc) stops the handing out and is
// rethrown in the calling thread once every thread has stopped.
template <class Body>
void forEachChunk(size_t count, size_t chunk_size, uint32_t workers, Body&& body) {
  const size_t chunks = chunk_size ? (count + chunk_size - 1) / chunk_size : 0;
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&](uint32_t worker) {
    try {
      for (size_t c; (c = next.fetch_add(1, std::memory_order_relaxed)) < chunks;)
        body(worker, c, c * chunk_size, std::min(count, (c + 1) * chunk_size));
    } catch (...) {
      next.store(chunks, std::memory_order_relaxed);
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
    }
  };
  const size_t threads = std::min<size_t>(std::max<uint32_t>(workers, 1u), chunks);
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(work, uint32_t(t));
  work(0u);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace fas
