// One job across MPI ranks (Open MPI): rank 0 coordinates, ranks 1..N-1 work.
//
// The same executable runs with and without mpirun: a Session starts MPI only when an MPI launcher
// started the process (its environment says so), so a plain run never touches MPI. Under MPI, rank 0
// runs the program; every other rank only serves jobs (serve) until rank 0's Session ends.
//
// A job is a text (its kind and config, e.g. JSON) that every worker turns into a function of an item
// key; rank 0 hands out keys in batches on demand (a worker asks for more before it runs dry, sized to
// about a quarter of a second of its work), so slow items never idle other ranks, and receives each
// item's result bytes. Only rank 0 writes files. Results must depend on the key alone, never on the
// rank or thread that computed it.
#pragma once

#include "common/errors.h"

#include <atomic>
#include <cstdint>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace travsim::cluster {

/// A worker failed (its message, with its rank) or MPI did.
class ClusterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
/// MPI used in a way that cannot work (one rank, shards under MPI): exit 2.
class ClusterUsageError : public InputError {
 public:
  using InputError::InputError;
};

/// Starts MPI (MPI_THREAD_FUNNELED: only the main thread calls MPI) when an MPI launcher started this
/// process; otherwise does nothing. Ends MPI when destroyed; rank 0 first tells the workers to stop.
class Session {
 public:
  Session(int* argc, char*** argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

bool launched();  ///< this process runs under an MPI launcher (mpirun, srun), with a Session
int rank();       ///< 0 when not launched
int size();       ///< 1 when not launched
/// Throws ClusterUsageError when launched with no worker rank (mpirun -n 1): `what` names the command.
void requireWorkers(const std::string& what);
/// Whether `what` should run its items on worker ranks: rank 0 of a launch with workers, on the main
/// thread (a service job's thread runs locally); throws as requireWorkers with no worker.
bool distribute(const std::string& what);

struct Item {
  std::int64_t key = 0;
  std::string bytes;
};

struct CoordinatorStats {
  std::int64_t items = 0;         ///< results received
  std::int64_t requests = 0;      ///< batch requests served
  std::int64_t messages_in = 0;   ///< every message from workers
  std::int64_t bytes_in = 0, bytes_out = 0;
  double wall_s = 0;
  double busy_s = 0;  ///< rank 0's time handling messages and ticks (the rest it waited): its capacity
};

struct CoordinateOptions {
  double tick_s = 0.5;                    ///< `tick` is called at least this often
  const std::atomic<bool>* stop = nullptr;  ///< true: hand out nothing more; workers finish their batches
};

/// Rank 0: sends `job` to every worker, hands out `keys` on request and passes results to
/// `on_results` (on this thread, in arrival order); `tick` runs at least every tick_s and once at the
/// end. Returns when every worker has finished. An exception from a callback stops the hand-out and is
/// rethrown once the workers are done; a worker's failure is rethrown as ClusterError.
CoordinatorStats coordinate(const std::string& job, const std::vector<std::int64_t>& keys,
                            const std::function<void(std::vector<Item>&&)>& on_results, const std::function<void()>& tick,
                            const CoordinateOptions& options = {});

/// What a worker runs for a job: work(thread, key) -> result bytes, on `threads` threads (each thread
/// index 0..threads-1 runs on one thread only, so per-thread state such as an mjData can be kept).
struct WorkerJob {
  std::function<std::string(int thread, std::int64_t key)> work;
  int threads = 1;
  int batch = 0;  ///< keys asked for per request; 0: about a quarter of a second of work (benchmarks fix it)
};

/// Ranks > 0: serves jobs until rank 0 ends the session. `start` turns a job text into its work (it
/// may throw: the message goes to rank 0, which fails the job).
void serve(const std::function<WorkerJob(const std::string& job)>& start);

/// Little binary codec for results: values appended in order and read back in the same order.
class ByteWriter {
 public:
  template <class T>
  ByteWriter& put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
    return *this;
  }
  ByteWriter& put(const std::string& s);
  ByteWriter& put(const std::vector<double>& v);
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& in) : in_(in) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    need(sizeof v);
    std::memcpy(&v, in_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  std::string getString();
  std::vector<double> getDoubles();
  bool done() const { return at_ == in_.size(); }

 private:
  void need(std::size_t n) const;
  const std::string& in_;
  std::size_t at_ = 0;
};

}  // namespace travsim::cluster
