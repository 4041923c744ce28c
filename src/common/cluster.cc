#include "common/cluster.h"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

namespace travsim::cluster {
namespace {

using Clock = std::chrono::steady_clock;

bool g_launched = false;
int g_rank = 0, g_size = 1;
std::thread::id g_main_thread;  // MPI_THREAD_FUNNELED: the only thread that may call MPI

// Rank 0 -> worker: a job text; an empty one ends the session.
constexpr int kTagJob = 1;
// Worker -> rank 0: [i32 kind][i32 want][i32 count] then count x [i64 key][i32 size][bytes].
constexpr int kTagWork = 2;
// Rank 0 -> worker: [i32 count] then count x [i64 key]; count 0: nothing more for this job.
constexpr int kTagBatch = 3;
enum WorkKind : std::int32_t { kResults = 0, kDone = 1, kFailed = 2 };

// Idle ranks sleep between polls instead of MPI's busy wait (on a machine with as many ranks as cores
// a spinning coordinator would take a core from the workers): 50 us after a message, doubling while
// nothing comes, up to 2 ms.
class Backoff {
 public:
  void idle() {
    std::this_thread::sleep_for(sleep_);
    sleep_ = std::min(sleep_ * 2, std::chrono::microseconds(2000));
  }
  void busy() { sleep_ = std::chrono::microseconds(50); }

 private:
  std::chrono::microseconds sleep_{50};
};

bool launchedByEnvironment() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) {
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, text, &len);
    throw ClusterError(std::string("MPI: ") + what + " failed: " + std::string(text, static_cast<size_t>(len)));
  }
}

void sendBytes(const std::string& bytes, int to, int tag) {
  check(MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD), "MPI_Send");
}

// A message if one with `tag` from `from` is waiting (MPI_ANY_SOURCE for any), without blocking.
bool tryReceive(int from, int tag, std::string* bytes, int* source) {
  int flag = 0;
  MPI_Status st;
  check(MPI_Iprobe(from, tag, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
  if (!flag) return false;
  int count = 0;
  MPI_Get_count(&st, MPI_BYTE, &count);
  bytes->resize(static_cast<size_t>(count));
  check(MPI_Recv(bytes->data(), count, MPI_BYTE, st.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
  if (source) *source = st.MPI_SOURCE;
  return true;
}

std::string receive(int from, int tag) {
  std::string bytes;
  Backoff backoff;
  while (!tryReceive(from, tag, &bytes, nullptr)) backoff.idle();
  return bytes;
}

std::string workMessage(WorkKind kind, std::int32_t want, std::vector<Item>& items) {
  ByteWriter w;
  w.put<std::int32_t>(kind).put<std::int32_t>(want).put<std::int32_t>(static_cast<std::int32_t>(items.size()));
  for (const Item& it : items) w.put(it.key).put(it.bytes);
  items.clear();
  return w.take();
}

}  // namespace

ByteWriter& ByteWriter::put(const std::string& s) {
  put<std::int32_t>(static_cast<std::int32_t>(s.size()));
  out_.append(s);
  return *this;
}

ByteWriter& ByteWriter::put(const std::vector<double>& v) {
  put<std::int32_t>(static_cast<std::int32_t>(v.size()));
  out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  return *this;
}

void ByteReader::need(std::size_t n) const {
  if (at_ + n > in_.size()) throw ClusterError("cluster: a message is shorter than its contents say (truncated or corrupt)");
}

std::string ByteReader::getString() {
  const auto n = get<std::int32_t>();
  if (n < 0) throw ClusterError("cluster: negative length in a message");
  need(static_cast<size_t>(n));
  std::string s = in_.substr(at_, static_cast<size_t>(n));
  at_ += static_cast<size_t>(n);
  return s;
}

std::vector<double> ByteReader::getDoubles() {
  const auto n = get<std::int32_t>();
  if (n < 0) throw ClusterError("cluster: negative length in a message");
  need(static_cast<size_t>(n) * sizeof(double));
  std::vector<double> v(static_cast<size_t>(n));
  std::memcpy(v.data(), in_.data() + at_, v.size() * sizeof(double));
  at_ += v.size() * sizeof(double);
  return v;
}

Session::Session(int* argc, char*** argv) {
  if (!launchedByEnvironment()) return;
  int provided = 0;
  check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  g_main_thread = std::this_thread::get_id();
  g_launched = true;
}

Session::~Session() {
  if (!g_launched) return;
  if (g_rank == 0)
    for (int w = 1; w < g_size; ++w) MPI_Send(nullptr, 0, MPI_BYTE, w, kTagJob, MPI_COMM_WORLD);
  MPI_Finalize();
  g_launched = false;
}

bool launched() { return g_launched; }
int rank() { return g_rank; }
int size() { return g_size; }

void requireWorkers(const std::string& what) {
  if (g_launched && g_size < 2)
    throw ClusterUsageError(what + ": started by mpirun with one rank, which leaves no worker (rank 0 only coordinates): "
                            "use mpirun -n 2 or more, or run without mpirun");
}

bool distribute(const std::string& what) {
  requireWorkers(what);
  // Other threads (the service's jobs) run locally: only the main thread may talk MPI.
  return g_launched && g_size >= 2 && g_rank == 0 && std::this_thread::get_id() == g_main_thread;
}

CoordinatorStats coordinate(const std::string& job, const std::vector<std::int64_t>& keys,
                            const std::function<void(std::vector<Item>&&)>& on_results, const std::function<void()>& tick,
                            const CoordinateOptions& options) {
  if (!g_launched || g_rank != 0 || g_size < 2) throw ClusterError("cluster: coordinate runs on rank 0 of two or more ranks");
  const auto t0 = Clock::now();
  CoordinatorStats stats;
  for (int w = 1; w < g_size; ++w) sendBytes(job, w, kTagJob);
  std::size_t next = 0;
  int active = g_size - 1;
  std::exception_ptr callback_failure;
  std::string worker_failure;
  auto stopped = [&] { return callback_failure || !worker_failure.empty() || (options.stop && options.stop->load()); };
  auto guarded = [&](const auto& fn) {
    if (callback_failure) return;
    try {
      fn();
    } catch (...) {
      callback_failure = std::current_exception();
    }
  };
  auto last_tick = Clock::now();
  std::string msg;
  int source = 0;
  Backoff backoff;
  while (active > 0) {
    if (!tryReceive(MPI_ANY_SOURCE, kTagWork, &msg, &source)) {
      backoff.idle();
    } else {
      backoff.busy();
      const auto t_msg = Clock::now();
      struct Busy {  // counts this message's handling, whichever way the block is left
        Clock::time_point t;
        double& total;
        ~Busy() { total += std::chrono::duration<double>(Clock::now() - t).count(); }
      } busy{t_msg, stats.busy_s};
      ++stats.messages_in;
      stats.bytes_in += static_cast<std::int64_t>(msg.size());
      ByteReader r(msg);
      const auto kind = r.get<std::int32_t>();
      const auto want = r.get<std::int32_t>();
      const auto count = r.get<std::int32_t>();
      if (kind == kFailed) {
        const std::string why = r.getString();
        if (worker_failure.empty()) worker_failure = "worker rank " + std::to_string(source) + ": " + why;
        --active;
        continue;
      }
      std::vector<Item> items(static_cast<size_t>(std::max(count, 0)));
      for (Item& it : items) it.key = r.get<std::int64_t>(), it.bytes = r.getString();
      stats.items += count;
      if (!items.empty()) guarded([&] { on_results(std::move(items)); });
      if (kind == kDone) {
        --active;
      } else if (want > 0) {
        ++stats.requests;
        const std::size_t n = stopped() ? 0 : std::min<std::size_t>(static_cast<size_t>(want), keys.size() - next);
        ByteWriter w;
        w.put<std::int32_t>(static_cast<std::int32_t>(n));
        for (std::size_t i = 0; i < n; ++i) w.put(keys[next + i]);
        next += n;
        const std::string batch = w.take();
        stats.bytes_out += static_cast<std::int64_t>(batch.size());
        sendBytes(batch, source, kTagBatch);
      }
    }
    if (Clock::now() - last_tick >= std::chrono::duration<double>(options.tick_s)) {
      const auto t_tick = Clock::now();
      guarded(tick);
      last_tick = Clock::now();
      stats.busy_s += std::chrono::duration<double>(last_tick - t_tick).count();
    }
  }
  const auto t_tick = Clock::now();
  guarded(tick);
  stats.busy_s += std::chrono::duration<double>(Clock::now() - t_tick).count();
  stats.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (callback_failure) std::rethrow_exception(callback_failure);
  if (!worker_failure.empty()) throw ClusterError(worker_failure);
  return stats;
}

namespace {

// One job on a worker: threads take keys from a local queue; the main thread (the only one that
// calls MPI) asks rank 0 for more before the queue runs dry and sends results back.
// Returns false when rank 0 ended the session meanwhile.
bool runJob(const WorkerJob& job) {
  const int threads = std::max(1, job.threads);
  std::mutex mutex;
  std::condition_variable wake;
  std::deque<std::int64_t> queue;
  std::vector<Item> results;
  bool no_more = false, failed = false, quit = false;
  std::string failure;
  int busy = 0;
  double item_s = 0;  // mean wall time per item on one thread, for the batch size
  std::int64_t timed = 0;
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (;;) {
        std::int64_t key = 0;
        {
          std::unique_lock<std::mutex> lock(mutex);
          wake.wait(lock, [&] { return !queue.empty() || no_more || failed || quit; });
          if (failed || quit || queue.empty()) return;
          key = queue.front();
          queue.pop_front();
          ++busy;
        }
        const auto t0 = Clock::now();
        std::string bytes;
        std::string error;
        try {
          bytes = job.work(t, key);
        } catch (const std::exception& e) {
          error = e.what();
        } catch (...) {
          error = "unknown error";
        }
        const double s = std::chrono::duration<double>(Clock::now() - t0).count();
        std::lock_guard<std::mutex> lock(mutex);
        --busy;
        if (!error.empty()) {
          if (!failed) failed = true, failure = error;
          wake.notify_all();
          return;
        }
        item_s += (s - item_s) / static_cast<double>(++timed);
        results.push_back({key, std::move(bytes)});
      }
    });
  bool asked = false;
  Backoff backoff;
  auto last_send = Clock::now();
  std::string msg;
  for (;;) {
    // Rank 0 may end the session in the middle of a job (it failed): stop at once.
    if (tryReceive(0, kTagJob, &msg, nullptr) && msg.empty()) {
      std::lock_guard<std::mutex> lock(mutex);
      quit = true;
      break;
    }
    std::string out;
    bool finished = false;
    {
      std::lock_guard<std::mutex> lock(mutex);
      const bool drained = queue.empty() && busy == 0;
      if (failed && !asked) {
        finished = true;
      } else if (no_more && drained) {
        out = workMessage(kDone, 0, results);
        finished = true;
      } else if (!no_more && !asked && static_cast<int>(queue.size()) < threads) {
        // Enough for about a quarter of a second on every thread, at least two items each.
        const double per_thread = item_s > 0 ? 0.25 / item_s : 2.0;
        const int want = job.batch > 0 ? job.batch
                                       : static_cast<int>(std::clamp(per_thread * threads, 2.0 * threads, 65536.0)) - static_cast<int>(queue.size());
        out = workMessage(kResults, want, results);
        asked = true;
      } else if (!results.empty() && (results.size() >= 4096 || Clock::now() - last_send > std::chrono::milliseconds(500))) {
        out = workMessage(kResults, 0, results);
      }
    }
    if (!out.empty()) sendBytes(out, 0, kTagWork), last_send = Clock::now();
    if (finished) break;
    if (asked && tryReceive(0, kTagBatch, &msg, nullptr)) {
      ByteReader r(msg);
      const auto n = r.get<std::int32_t>();
      std::lock_guard<std::mutex> lock(mutex);
      for (std::int32_t i = 0; i < n; ++i) queue.push_back(r.get<std::int64_t>());
      if (n == 0) no_more = true;
      asked = false;
      wake.notify_all();
      backoff.busy();
      continue;
    }
    // Waiting on rank 0's answer: poll fast; waiting on the threads: the full backoff.
    if (asked) backoff.busy();
    backoff.idle();
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (!quit) no_more = true;
    wake.notify_all();
  }
  for (std::thread& t : pool) t.join();
  if (failed && !quit) {
    ByteWriter w;
    w.put<std::int32_t>(kFailed).put<std::int32_t>(0).put<std::int32_t>(0).put(failure);
    sendBytes(w.take(), 0, kTagWork);
  }
  return !quit;
}

}  // namespace

void serve(const std::function<WorkerJob(const std::string& job)>& start) {
  if (!g_launched || g_rank == 0) throw ClusterError("cluster: serve runs on ranks other than 0");
  for (;;) {
    const std::string job = receive(0, kTagJob);
    if (job.empty()) return;
    WorkerJob work;
    try {
      work = start(job);
    } catch (const std::exception& e) {
      ByteWriter w;
      w.put<std::int32_t>(kFailed).put<std::int32_t>(0).put<std::int32_t>(0).put(std::string(e.what()));
      sendBytes(w.take(), 0, kTagWork);
      continue;
    }
    if (!runJob(work)) return;
  }
}

}  // namespace travsim::cluster
