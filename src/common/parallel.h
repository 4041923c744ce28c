// One worker pool for every parallel loop in travsim (features, campaigns, pose maps, training splits,
// validation pairs): items handed out one at a time, so slow items never idle the other threads.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>

namespace travsim {

/// Runs fn(worker, i) for every i in [0, n) on `threads` threads (worker 0 is the calling thread;
/// workers are 0..threads-1, so per-worker state such as an mjData can live in a vector). Results must
/// not depend on which worker ran an item. The first exception stops handing out items and is rethrown
/// once every worker has stopped; so does `stop` becoming true (may be null), without an exception.
void parallelFor(std::int64_t n, int threads, const std::function<void(int worker, std::int64_t i)>& fn,
                 const std::atomic<bool>* stop = nullptr);

/// The threads a loop gets by default: the machine's cores, at most `cap`.
int defaultThreads(int cap = 8);

}  // namespace travsim
