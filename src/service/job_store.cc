#include "service/job_store.h"

#include "service/service.h"

#include <sqlite3.h>

#include <cstdio>

namespace travsim::service {
namespace {

struct Statement {
  Statement(sqlite3* db, const char* sql, const std::string& path) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr) != SQLITE_OK)
      throw ServiceError(path + ": " + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(stmt); }
  void text(int i, const std::string& v) { sqlite3_bind_text(stmt, i, v.c_str(), -1, SQLITE_TRANSIENT); }
  void real(int i, double v) { sqlite3_bind_double(stmt, i, v); }
  void integer(int i, std::int64_t v) { sqlite3_bind_int64(stmt, i, v); }
  sqlite3_stmt* stmt = nullptr;
};

std::string column(sqlite3_stmt* st, int i) {
  const unsigned char* t = sqlite3_column_text(st, i);
  return t ? reinterpret_cast<const char*>(t) : "";
}

JobState parseState(const std::string& s) {
  if (s == "running") return JobState::Running;
  if (s == "done") return JobState::Done;
  if (s == "failed") return JobState::Failed;
  if (s == "cancelled") return JobState::Cancelled;
  return JobState::Queued;
}

}  // namespace

const char* jobStateName(JobState s) {
  switch (s) {
    case JobState::Queued: return "queued";
    case JobState::Running: return "running";
    case JobState::Done: return "done";
    case JobState::Failed: return "failed";
    case JobState::Cancelled: return "cancelled";
  }
  return "?";
}

bool isFinal(JobState s) { return s == JobState::Done || s == JobState::Failed || s == JobState::Cancelled; }

nlohmann::json Job::toJson() const {
  nlohmann::json j{{"id", id},           {"kind", kind},         {"robot", robot},       {"terrain", terrain},
                   {"parameters", parameters}, {"state", jobStateName(state)}, {"progress", progress},
                   {"done", done},       {"total", total},       {"created", created}};
  j["eta_s"] = eta_s >= 0 ? nlohmann::json(eta_s) : nlohmann::json();
  j["started"] = started > 0 ? nlohmann::json(started) : nlohmann::json();
  j["finished"] = finished > 0 ? nlohmann::json(finished) : nlohmann::json();
  j["error"] = error.empty() ? nlohmann::json() : nlohmann::json(error);
  if (!depends_on.empty()) j["depends_on"] = depends_on;
  return j;
}

JobStore::JobStore(const std::string& path) : path_(path) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr) !=
      SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw ServiceError(path + ": cannot open the job store: " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  // WAL + NORMAL survives a killed process (the case the service must handle); FULL would also
  // survive power loss at a cost on every progress update.
  exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;");
  exec("CREATE TABLE IF NOT EXISTS jobs (seq INTEGER PRIMARY KEY, id TEXT UNIQUE NOT NULL, kind TEXT, robot TEXT, "
       "terrain TEXT, parameters TEXT, state TEXT, progress REAL, done INTEGER, total INTEGER, eta_s REAL, error TEXT, "
       "created REAL, started REAL, finished REAL, depends_on TEXT);"
       "CREATE TABLE IF NOT EXISTS terrains (id TEXT PRIMARY KEY, rows INTEGER, cols INTEGER, resolution_m REAL, "
       "source TEXT, created REAL);");
  {
    Statement st(db_, "SELECT seq, id, kind, robot, terrain, parameters, state, progress, done, total, eta_s, error, "
                      "created, started, finished, depends_on FROM jobs ORDER BY seq", path_);
    while (sqlite3_step(st.stmt) == SQLITE_ROW) {
      Job j;
      j.seq = sqlite3_column_int64(st.stmt, 0);
      j.id = column(st.stmt, 1), j.kind = column(st.stmt, 2), j.robot = column(st.stmt, 3);
      j.terrain = column(st.stmt, 4);
      j.parameters = nlohmann::json::parse(column(st.stmt, 5), nullptr, false);
      if (j.parameters.is_discarded()) j.parameters = nlohmann::json::object();
      j.state = parseState(column(st.stmt, 6));
      j.progress = sqlite3_column_double(st.stmt, 7);
      j.done = sqlite3_column_int64(st.stmt, 8), j.total = sqlite3_column_int64(st.stmt, 9);
      j.eta_s = sqlite3_column_double(st.stmt, 10);
      j.error = column(st.stmt, 11);
      j.created = sqlite3_column_double(st.stmt, 12), j.started = sqlite3_column_double(st.stmt, 13);
      j.finished = sqlite3_column_double(st.stmt, 14);
      j.depends_on = column(st.stmt, 15);
      next_seq_ = std::max(next_seq_, j.seq + 1);
      jobs_[j.id] = j;
    }
  }
  Statement st(db_, "SELECT id, rows, cols, resolution_m, source, created FROM terrains", path_);
  while (sqlite3_step(st.stmt) == SQLITE_ROW) {
    TerrainRecord t;
    t.id = column(st.stmt, 0);
    t.rows = sqlite3_column_int(st.stmt, 1), t.cols = sqlite3_column_int(st.stmt, 2);
    t.resolution_m = sqlite3_column_double(st.stmt, 3);
    t.source = column(st.stmt, 4);
    t.created = sqlite3_column_double(st.stmt, 5);
    terrains_[t.id] = t;
  }
}

JobStore::~JobStore() { sqlite3_close(db_); }

void JobStore::exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    throw ServiceError(path_ + ": " + msg);
  }
}

void JobStore::write(const Job& j) {
  Statement st(db_, "INSERT OR REPLACE INTO jobs (seq, id, kind, robot, terrain, parameters, state, progress, done, "
                    "total, eta_s, error, created, started, finished, depends_on) "
                    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16)", path_);
  st.integer(1, j.seq);
  st.text(2, j.id), st.text(3, j.kind), st.text(4, j.robot), st.text(5, j.terrain);
  st.text(6, j.parameters.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  st.text(7, jobStateName(j.state));
  st.real(8, j.progress);
  st.integer(9, j.done), st.integer(10, j.total);
  st.real(11, j.eta_s);
  st.text(12, j.error);
  st.real(13, j.created), st.real(14, j.started), st.real(15, j.finished);
  st.text(16, j.depends_on);
  if (sqlite3_step(st.stmt) != SQLITE_DONE) throw ServiceError(path_ + ": " + sqlite3_errmsg(db_));
}

Job JobStore::add(Job job) {
  std::lock_guard lock(mutex_);
  job.seq = next_seq_++;
  char id[32];
  std::snprintf(id, sizeof id, "job-%06lld", static_cast<long long>(job.seq));
  job.id = id;
  write(job);
  jobs_[job.id] = job;
  return job;
}

std::optional<Job> JobStore::get(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second;
}

std::vector<Job> JobStore::all() const {
  std::lock_guard lock(mutex_);
  std::vector<Job> out;
  for (const auto& [_, j] : jobs_) out.push_back(j);
  std::sort(out.begin(), out.end(), [](const Job& a, const Job& b) { return a.seq < b.seq; });
  return out;
}

void JobStore::update(const Job& job) {
  std::lock_guard lock(mutex_);
  write(job);
  jobs_[job.id] = job;
}

void JobStore::setProgress(const std::string& id, std::int64_t done, std::int64_t total, double eta_s) {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return;
  it->second.done = done, it->second.total = total, it->second.eta_s = eta_s;
  it->second.progress = total > 0 ? static_cast<double>(done) / total : 0.0;
}

std::int64_t JobStore::countIn(JobState s) const {
  std::lock_guard lock(mutex_);
  std::int64_t n = 0;
  for (const auto& [_, j] : jobs_) n += j.state == s;
  return n;
}

void JobStore::addTerrain(const TerrainRecord& t) {
  std::lock_guard lock(mutex_);
  Statement st(db_, "INSERT OR REPLACE INTO terrains (id, rows, cols, resolution_m, source, created) "
                    "VALUES (?1, ?2, ?3, ?4, ?5, ?6)", path_);
  st.text(1, t.id);
  st.integer(2, t.rows), st.integer(3, t.cols);
  st.real(4, t.resolution_m);
  st.text(5, t.source);
  st.real(6, t.created);
  if (sqlite3_step(st.stmt) != SQLITE_DONE) throw ServiceError(path_ + ": " + sqlite3_errmsg(db_));
  terrains_[t.id] = t;
}

std::optional<TerrainRecord> JobStore::terrain(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = terrains_.find(id);
  if (it == terrains_.end()) return std::nullopt;
  return it->second;
}

}  // namespace travsim::service
