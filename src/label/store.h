// The crash-safe trial store: one SQLite database (WAL journal) per campaign directory.
//
// Tables: meta(key, value) holds the campaign's identity (config JSON, robot and terrain hashes);
// trials(id PRIMARY KEY, ...) holds one row per finished trial, so a trial can never be stored twice.
// Rows are committed in small transactions: a crash loses at most the uncommitted batch, never a
// committed row, and never leaves a half-written one.
#pragma once

#include "common/errors.h"

#include "sim/trial.h"
#include "terrain/features.h"

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

struct sqlite3;

namespace travsim::label {

/// Bad input to the labelling layer; the CLI maps it to exit code 2. One type per kind of input:
class LabelError : public InputError {
 public:
  using InputError::InputError;
};
/// Campaign configs and directories, trial stores (unwritable, mismatched resume, corrupt).
class CampaignError : public LabelError {
 public:
  using LabelError::LabelError;
};
/// Datasets, model files and training parameters.
class ModelError : public LabelError {
 public:
  using LabelError::LabelError;
};
/// Maps files and figures.
class MapsError : public LabelError {
 public:
  using LabelError::LabelError;
};
/// Pose maps, patches and their .npy files.
class PoseMapError : public LabelError {
 public:
  using LabelError::LabelError;
};

/// A trial as stored: where, which seed, its features and its result.
struct TrialRecord {
  std::int64_t id = 0;
  int row = 0, col = 0;
  terrain::Direction dir = terrain::Direction::N;
  std::uint64_t seed = 0;
  std::vector<double> features;  ///< terrain::featureNames() order
  sim::Outcome outcome = sim::Outcome::Stuck;
  std::string detail;
  double settle_s = 0, time_s = 0, distance_m = 0, max_abs_roll_rad = 0, max_abs_pitch_rad = 0;
  double mean_power_w = 0;
  double end_x_m = 0, end_y_m = 0, end_z_m = 0, end_yaw_rad = 0;
  std::int64_t steps = 0;
};

class TrialStore {
 public:
  /// Opens (creating if needed) DIR/trials.sqlite. Throws CampaignError naming the path.
  static TrialStore open(const std::string& path);
  TrialStore(TrialStore&&) noexcept;
  TrialStore& operator=(TrialStore&&) noexcept;
  ~TrialStore();

  std::optional<std::string> meta(const std::string& key) const;
  void setMeta(const std::string& key, const std::string& value);
  /// The footprint of the campaign's robot (the identity's "footprint_m", m): the footprint features
  /// were computed with it. Throws CampaignError when absent (an older store).
  terrain::Footprint footprint() const;
  std::set<std::int64_t> finishedIds() const;
  std::int64_t count() const;
  /// Inserts all records in one transaction; throws CampaignError (disk full, duplicate id).
  void insert(const std::vector<TrialRecord>& records);
  /// Every stored trial, by id.
  std::vector<TrialRecord> all() const;
  const std::string& path() const { return path_; }

 private:
  TrialStore(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  void exec(const std::string& sql) const;
  sqlite3* db_ = nullptr;
  std::string path_;
};

/// A record as bytes (what an MPI worker sends rank 0) and back; decode throws on a short or long message.
std::string encodeTrialRecord(const TrialRecord& record);
TrialRecord decodeTrialRecord(const std::string& bytes);

/// Writes trials.csv (one row per trial, by id) atomically. Columns: id,robot,footprint_length_m,
/// footprint_width_m,row,col,dir,seed, the feature columns, outcome,settle_s,time_s,distance_m,
/// max_abs_roll_rad,max_abs_pitch_rad,mean_power_w,end_x_m,end_y_m,end_z_m,end_yaw_rad,steps,detail.
void writeTrialsCsv(const std::string& path, const std::string& robot, const terrain::Footprint& footprint,
                    const std::vector<TrialRecord>& trials);

}  // namespace travsim::label
