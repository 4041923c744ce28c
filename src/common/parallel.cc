#include "common/parallel.h"

#include <algorithm>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace travsim {

void parallelFor(std::int64_t n, int threads, const std::function<void(int, std::int64_t)>& fn, const std::atomic<bool>* stop) {
  if (n <= 0) return;
  const int workers = static_cast<int>(std::clamp<std::int64_t>(threads, 1, n));
  std::atomic<std::int64_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&](int worker) {
    try {
      for (std::int64_t i; (i = next.fetch_add(1)) < n;) {
        if (stop && stop->load()) break;
        fn(worker, i);
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

int defaultThreads(int cap) {
  return std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, std::max(1, cap));
}

}  // namespace travsim
