#include "label/store.h"

#include "common/cluster.h"
#include "common/files.h"

#include <nlohmann/json.hpp>
#include <sqlite3.h>

#include <cmath>
#include <cstdio>

namespace travsim::label {
namespace {

struct Statement {
  sqlite3_stmt* stmt = nullptr;
  Statement(sqlite3* db, const char* sql, const std::string& path) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr) != SQLITE_OK)
      throw CampaignError(path + ": " + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(stmt); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
};

const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS trials (
  id INTEGER PRIMARY KEY, row INTEGER NOT NULL, col INTEGER NOT NULL, dir TEXT NOT NULL,
  seed INTEGER NOT NULL, features TEXT NOT NULL, outcome TEXT NOT NULL, detail TEXT NOT NULL,
  settle_s REAL, time_s REAL, distance_m REAL, max_abs_roll_rad REAL, max_abs_pitch_rad REAL,
  mean_power_w REAL, end_x_m REAL, end_y_m REAL, end_z_m REAL, end_yaw_rad REAL, steps INTEGER);
)sql";

// Features as text: %.17g round-trips doubles exactly (and "nan" for invalid ones).
std::string packFeatures(const std::vector<double>& f) {
  std::string out;
  char buf[40];
  for (size_t i = 0; i < f.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.17g", i ? " " : "", f[i]);
    out += buf;
  }
  return out;
}

std::vector<double> unpackFeatures(const std::string& text) {
  std::vector<double> out;
  const char* p = text.c_str();
  char* end = nullptr;
  while (*p) {
    const double v = std::strtod(p, &end);
    if (end == p) break;
    out.push_back(v);
    p = end;
  }
  return out;
}

sim::Outcome parseOutcome(const std::string& s) {
  for (sim::Outcome o : {sim::Outcome::Success, sim::Outcome::Stuck, sim::Outcome::Tipped, sim::Outcome::OffMap,
                         sim::Outcome::SimError})
    if (s == sim::outcomeName(o)) return o;
  throw CampaignError("unknown outcome '" + s + "' in the store");
}

}  // namespace

TrialStore TrialStore::open(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw CampaignError(path + ": cannot open the trial store: " + msg);
  }
  TrialStore store(db, path);
  sqlite3_busy_timeout(db, 5000);
  store.exec("PRAGMA journal_mode=WAL;");
  store.exec("PRAGMA synchronous=NORMAL;");  // WAL + NORMAL: durable across process crashes
  store.exec(kSchema);
  return store;
}

TrialStore::TrialStore(TrialStore&& o) noexcept : db_(o.db_), path_(std::move(o.path_)) { o.db_ = nullptr; }
TrialStore& TrialStore::operator=(TrialStore&& o) noexcept {
  if (this != &o) {
    sqlite3_close(db_);
    db_ = o.db_;
    path_ = std::move(o.path_);
    o.db_ = nullptr;
  }
  return *this;
}
TrialStore::~TrialStore() { sqlite3_close(db_); }

void TrialStore::exec(const std::string& sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    throw CampaignError(path_ + ": " + msg);
  }
}

std::optional<std::string> TrialStore::meta(const std::string& key) const {
  Statement st(db_, "SELECT value FROM meta WHERE key = ?", path_);
  sqlite3_bind_text(st.stmt, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.stmt) == SQLITE_ROW)
    return std::string(reinterpret_cast<const char*>(sqlite3_column_text(st.stmt, 0)));
  return std::nullopt;
}

void TrialStore::setMeta(const std::string& key, const std::string& value) {
  Statement st(db_, "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", path_);
  sqlite3_bind_text(st.stmt, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.stmt, 2, value.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.stmt) != SQLITE_DONE) throw CampaignError(path_ + ": " + sqlite3_errmsg(db_));
}

std::set<std::int64_t> TrialStore::finishedIds() const {
  std::set<std::int64_t> ids;
  Statement st(db_, "SELECT id FROM trials", path_);
  while (sqlite3_step(st.stmt) == SQLITE_ROW) ids.insert(sqlite3_column_int64(st.stmt, 0));
  return ids;
}

std::int64_t TrialStore::count() const {
  Statement st(db_, "SELECT COUNT(*) FROM trials", path_);
  return sqlite3_step(st.stmt) == SQLITE_ROW ? sqlite3_column_int64(st.stmt, 0) : 0;
}

void TrialStore::insert(const std::vector<TrialRecord>& records) {
  if (records.empty()) return;
  exec("BEGIN IMMEDIATE;");
  try {
    Statement st(db_,
                 "INSERT INTO trials (id,row,col,dir,seed,features,outcome,detail,settle_s,time_s,distance_m,"
                 "max_abs_roll_rad,max_abs_pitch_rad,mean_power_w,end_x_m,end_y_m,end_z_m,end_yaw_rad,steps) "
                 "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                 path_);
    for (const TrialRecord& r : records) {
      sqlite3_reset(st.stmt);
      int k = 1;
      sqlite3_bind_int64(st.stmt, k++, r.id);
      sqlite3_bind_int(st.stmt, k++, r.row);
      sqlite3_bind_int(st.stmt, k++, r.col);
      sqlite3_bind_text(st.stmt, k++, terrain::directionName(r.dir), -1, SQLITE_STATIC);
      sqlite3_bind_int64(st.stmt, k++, static_cast<sqlite3_int64>(r.seed));
      const std::string feats = packFeatures(r.features);
      sqlite3_bind_text(st.stmt, k++, feats.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(st.stmt, k++, sim::outcomeName(r.outcome), -1, SQLITE_STATIC);
      sqlite3_bind_text(st.stmt, k++, r.detail.c_str(), -1, SQLITE_TRANSIENT);
      for (double v : {r.settle_s, r.time_s, r.distance_m, r.max_abs_roll_rad, r.max_abs_pitch_rad, r.mean_power_w,
                       r.end_x_m, r.end_y_m, r.end_z_m, r.end_yaw_rad})
        sqlite3_bind_double(st.stmt, k++, v);
      sqlite3_bind_int64(st.stmt, k++, r.steps);
      if (sqlite3_step(st.stmt) != SQLITE_DONE)
        throw CampaignError(path_ + ": storing trial " + std::to_string(r.id) + " failed: " + sqlite3_errmsg(db_));
    }
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK;", nullptr, nullptr, nullptr);
    throw;
  }
  exec("COMMIT;");
}

std::vector<TrialRecord> TrialStore::all() const {
  std::vector<TrialRecord> out;
  Statement st(db_,
               "SELECT id,row,col,dir,seed,features,outcome,detail,settle_s,time_s,distance_m,max_abs_roll_rad,"
               "max_abs_pitch_rad,mean_power_w,end_x_m,end_y_m,end_z_m,end_yaw_rad,steps FROM trials ORDER BY id",
               path_);
  while (sqlite3_step(st.stmt) == SQLITE_ROW) {
    TrialRecord r;
    int k = 0;
    r.id = sqlite3_column_int64(st.stmt, k++);
    r.row = sqlite3_column_int(st.stmt, k++);
    r.col = sqlite3_column_int(st.stmt, k++);
    r.dir = terrain::parseDirection(reinterpret_cast<const char*>(sqlite3_column_text(st.stmt, k++)));
    r.seed = static_cast<std::uint64_t>(sqlite3_column_int64(st.stmt, k++));
    r.features = unpackFeatures(reinterpret_cast<const char*>(sqlite3_column_text(st.stmt, k++)));
    r.outcome = parseOutcome(reinterpret_cast<const char*>(sqlite3_column_text(st.stmt, k++)));
    r.detail = reinterpret_cast<const char*>(sqlite3_column_text(st.stmt, k++));
    for (double* v : {&r.settle_s, &r.time_s, &r.distance_m, &r.max_abs_roll_rad, &r.max_abs_pitch_rad,
                      &r.mean_power_w, &r.end_x_m, &r.end_y_m, &r.end_z_m, &r.end_yaw_rad})
      *v = sqlite3_column_double(st.stmt, k++);
    r.steps = sqlite3_column_int64(st.stmt, k++);
    out.push_back(std::move(r));
  }
  return out;
}

terrain::Footprint TrialStore::footprint() const {
  try {
    const auto identity = meta("identity");
    const auto fp = nlohmann::json::parse(identity.value_or("{}")).value("footprint_m", std::vector<double>{});
    if (fp.size() == 2 && fp[0] > 0 && fp[1] > 0) return {fp[0], fp[1]};
  } catch (const nlohmann::json::exception&) {
  }
  throw CampaignError(path_ + ": no robot footprint recorded (a campaign from another travsim version: run it again)");
}

void writeTrialsCsv(const std::string& path, const std::string& robot, const terrain::Footprint& footprint,
                    const std::vector<TrialRecord>& trials) {
  std::string out = "id,robot,footprint_length_m,footprint_width_m,row,col,dir,seed";
  for (const std::string& f : terrain::featureNames()) out += "," + f;
  out += ",outcome,settle_s,time_s,distance_m,max_abs_roll_rad,max_abs_pitch_rad,mean_power_w,end_x_m,end_y_m,"
         "end_z_m,end_yaw_rad,steps,detail\n";
  char buf[64];
  auto num = [&](double v) {
    if (std::isnan(v)) out += ",nan";
    else {
      std::snprintf(buf, sizeof buf, ",%.9g", v);
      out += buf;
    }
  };
  std::snprintf(buf, sizeof buf, "%.9g,%.9g", footprint.length_m, footprint.width_m);
  const std::string footprint_cells = buf;
  for (const TrialRecord& r : trials) {
    out += std::to_string(r.id) + "," + robot + "," + footprint_cells + "," + std::to_string(r.row) + "," +
           std::to_string(r.col) + "," + terrain::directionName(r.dir) + "," + std::to_string(r.seed);
    for (double f : r.features) num(f);
    out += std::string(",") + sim::outcomeName(r.outcome);
    for (double v : {r.settle_s, r.time_s, r.distance_m, r.max_abs_roll_rad, r.max_abs_pitch_rad, r.mean_power_w,
                     r.end_x_m, r.end_y_m, r.end_z_m, r.end_yaw_rad})
      num(v);
    out += "," + std::to_string(r.steps) + ",\"";
    for (char c : r.detail) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    out += "\"\n";
  }
  writeFileAtomically(path, out);
}

std::string encodeTrialRecord(const TrialRecord& r) {
  cluster::ByteWriter w;
  w.put(r.id).put(r.row).put(r.col).put(static_cast<std::int32_t>(r.dir)).put(r.seed).put(r.features);
  w.put(static_cast<std::int32_t>(r.outcome)).put(r.detail);
  for (double v : {r.settle_s, r.time_s, r.distance_m, r.max_abs_roll_rad, r.max_abs_pitch_rad, r.mean_power_w, r.end_x_m,
                   r.end_y_m, r.end_z_m, r.end_yaw_rad})
    w.put(v);
  w.put(r.steps);
  return w.take();
}

TrialRecord decodeTrialRecord(const std::string& bytes) {
  cluster::ByteReader in(bytes);
  TrialRecord r;
  r.id = in.get<std::int64_t>(), r.row = in.get<int>(), r.col = in.get<int>();
  r.dir = static_cast<terrain::Direction>(in.get<std::int32_t>());
  r.seed = in.get<std::uint64_t>(), r.features = in.getDoubles();
  r.outcome = static_cast<sim::Outcome>(in.get<std::int32_t>()), r.detail = in.getString();
  for (double* v : {&r.settle_s, &r.time_s, &r.distance_m, &r.max_abs_roll_rad, &r.max_abs_pitch_rad, &r.mean_power_w,
                    &r.end_x_m, &r.end_y_m, &r.end_z_m, &r.end_yaw_rad})
    *v = in.get<double>();
  r.steps = in.get<std::int64_t>();
  if (!in.done()) throw CampaignError("a trial record message has trailing bytes");
  return r;
}

}  // namespace travsim::label
