// Coordinator capacity under MPI: fake instant trials, so rank 0's work is all that is measured —
// receiving results, decoding them, committing them to a real trials.sqlite, and answering batch
// requests. Run under mpirun (rank 0 coordinates, the others are workers):
//   mpirun --oversubscribe -n 3 build/bench/bench_cluster [results] [batch ...]
// For each batch size (keys a worker asks for per request; 0: the adaptive size campaigns use) it
// prints results/s committed, requests/s served, rows per transaction and message sizes.
#include "common/cluster.h"
#include "label/store.h"
#include "terrain/features.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using namespace travsim;

namespace {

// A record the size of a real one: every feature, a detail text, all the drive statistics.
label::TrialRecord fakeRecord(std::int64_t id) {
  label::TrialRecord r;
  r.id = id, r.row = static_cast<int>(id % 97), r.col = static_cast<int>(id % 89), r.seed = static_cast<std::uint64_t>(id) * 7919;
  r.features.assign(terrain::featureNames().size(), 0.25);
  r.outcome = id % 3 ? sim::Outcome::Success : sim::Outcome::Stuck;
  r.detail = "reached the target tile in 3.42 s";
  r.time_s = 3.42, r.distance_m = 0.65, r.steps = 855;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const cluster::Session mpi(&argc, &argv);
  if (!cluster::launched() || cluster::size() < 2) {
    std::fprintf(stderr, "run under mpirun with two or more ranks: mpirun --oversubscribe -n 3 %s\n", argv[0]);
    return 2;
  }
  const std::int64_t n = argc > 1 ? std::atoll(argv[1]) : 200000;
  std::vector<int> batches;
  for (int i = 2; i < argc; ++i) batches.push_back(std::atoi(argv[i]));
  if (batches.empty()) batches = {5, 64, 0};
  if (cluster::rank() > 0) {
    cluster::serve([](const std::string& job) {
      cluster::WorkerJob w;
      w.batch = std::atoi(job.c_str());
      w.work = [](int, std::int64_t key) { return label::encodeTrialRecord(fakeRecord(key)); };
      return w;
    });
    return 0;
  }
  std::printf("coordinator capacity: %lld fake instant trials per run, %d worker ranks, record %zu bytes encoded\n",
              static_cast<long long>(n), cluster::size() - 1, label::encodeTrialRecord(fakeRecord(1)).size());
  std::printf("| keys per request | results/s (wall) | requests/s (wall) | rank 0 busy | results/s rank 0 can take | requests/s rank 0 can serve | rows per transaction | request bytes | response bytes |\n|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::int64_t> keys(static_cast<size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) keys[static_cast<size_t>(i)] = i;
  for (int batch : batches) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("travsim_bench_cluster_" + std::to_string(batch));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    label::TrialStore store = label::TrialStore::open((dir / "trials.sqlite").string());
    std::vector<label::TrialRecord> pending;
    std::int64_t commits = 0, committed = 0;
    cluster::CoordinateOptions options;
    options.tick_s = 0.1;
    const cluster::CoordinatorStats s = cluster::coordinate(
        std::to_string(batch), keys,
        [&](std::vector<cluster::Item>&& items) {
          for (const cluster::Item& it : items) pending.push_back(label::decodeTrialRecord(it.bytes));
        },
        [&] {
          if (pending.empty()) return;
          // Campaigns commit every 0.5 s; here every 0.1 s, so a run has several transactions.
          store.insert(pending);
          committed += static_cast<std::int64_t>(pending.size()), ++commits;
          pending.clear();
        },
        options);
    if (committed != n || store.count() != n) {
      std::fprintf(stderr, "committed %lld of %lld\n", static_cast<long long>(committed), static_cast<long long>(n));
      return 1;
    }
    std::printf("| %s | %.0f | %.0f | %.0f %% | %.0f | %.0f | %.0f | %.0f | %.0f |\n",
                batch > 0 ? std::to_string(batch).c_str() : "adaptive (~0.25 s of work)", s.items / s.wall_s, s.requests / s.wall_s,
                100 * s.busy_s / s.wall_s, s.items / s.busy_s, s.requests / s.busy_s,
                static_cast<double>(committed) / std::max<std::int64_t>(commits, 1),
                static_cast<double>(s.bytes_in) / std::max<std::int64_t>(s.messages_in, 1),
                static_cast<double>(s.bytes_out) / std::max<std::int64_t>(s.requests, 1));
    std::fflush(stdout);
    std::filesystem::remove_all(dir);
  }
  return 0;
}
