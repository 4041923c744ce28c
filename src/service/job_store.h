// Jobs and terrains of the service, persisted in SQLite (DIR/service.sqlite) and mirrored in memory
// so status requests never touch the disk.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace travsim::service {

enum class JobState { Queued, Running, Done, Failed, Cancelled };
const char* jobStateName(JobState s);
bool isFinal(JobState s);

struct Job {
  std::int64_t seq = 0;  ///< submission order
  std::string id, kind, robot, terrain;
  nlohmann::json parameters;
  JobState state = JobState::Queued;
  double progress = 0;        ///< 0..1
  std::int64_t done = 0, total = 0;  ///< work units (trials for campaigns)
  double eta_s = -1;          ///< < 0: unknown
  std::string error;
  double created = 0, started = 0, finished = 0;  ///< Unix time, s (0: not yet)
  std::string depends_on;     ///< job id this one needs done first, or empty

  nlohmann::json toJson() const;
};

struct TerrainRecord {
  std::string id;
  int rows = 0, cols = 0;
  double resolution_m = 0;
  std::string source;  ///< "upload" or the generator description
  double created = 0;
};

class JobStore {
 public:
  /// Opens (creating) PATH. Throws ServiceError naming the path.
  explicit JobStore(const std::string& path);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  /// Assigns seq and id ("job-000042"), stores and returns the job.
  Job add(Job job);
  std::optional<Job> get(const std::string& id) const;
  std::vector<Job> all() const;
  /// Writes every field of the job (matched by id).
  void update(const Job& job);
  /// Progress only, in memory; persisted by the next update() or flushProgress().
  void setProgress(const std::string& id, std::int64_t done, std::int64_t total, double eta_s);
  std::int64_t countIn(JobState s) const;

  void addTerrain(const TerrainRecord& t);
  std::optional<TerrainRecord> terrain(const std::string& id) const;

 private:
  void exec(const std::string& sql);
  void write(const Job& job);
  sqlite3* db_ = nullptr;
  std::string path_;
  mutable std::mutex mutex_;
  std::map<std::string, Job> jobs_;
  std::map<std::string, TerrainRecord> terrains_;
  std::int64_t next_seq_ = 1;
};

}  // namespace travsim::service
