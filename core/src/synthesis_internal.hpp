// Private to core: pieces of the synthesis shared by its steps (synthesis_steps.cpp) and the CPU
// backend (synthesis_cpu.cpp): the spatial term of Eq. 3 and a small deterministic parallel-for.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "retarget/synthesis.hpp"

namespace retarget::detail {

// Σ over the site's part of ‖x_p' − x_q'‖² (Eq. 3's spatial term, before ω) for an exemplar
// patch centred at normalized coordinate (qx, qy); see PatchSite.
inline float spatial_term(const PatchSite& s, float qx, float qy) {
  const float dx = qx - s.cx, dy = qy - s.cy;
  return static_cast<float>(s.pixels()) * (dx * dx + dy * dy) + s.spread;
}

// Runs fn(begin, end) over [0, n) in chunks of `chunk` on `threads` threads (the caller is one of
// them). Chunks are handed out dynamically for load balance; callers make every item's result
// depend on that item alone, so the partition never shows in the output. Workers stop taking
// chunks once job.stop is triggered; the caller then throws Error(cancelled). An exception in a
// worker is rethrown on the caller.
template <class Fn>
void parallel_chunks(int n, int chunk, int threads, const JobControl& job, Fn&& fn) {
  if (n <= 0) return;
  chunk = std::max(chunk, 1);
  const int chunks = (n + chunk - 1) / chunk;
  threads = std::clamp(threads, 1, chunks);
  std::atomic<int> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    try {
      for (;;) {
        if (job.stop_requested()) return;
        const int c = next.fetch_add(1, std::memory_order_relaxed);
        if (c >= chunks) return;
        fn(c * chunk, std::min(n, (c + 1) * chunk));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next.store(chunks);  // the others stop at their next chunk
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads) - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  job.check_cancel();
}

}  // namespace retarget::detail
