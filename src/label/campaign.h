// Campaigns: many trials of one robot on one terrain, in parallel, into a crash-safe store.
//
// Plan: every transition (tile x 8 directions) whose two tiles are placeable for the robot (footprint
// inside the terrain, no unknown cell under it) is a candidate; the candidates are shuffled with the
// campaign seed and the first N (or a fraction, or all) become trials 0..N-1. Trial k's seed is
// sim::trialSeed(seed, k). Shard K/N owns the trials with id % N == K - 1. Results depend only on
// the plan and the trial seeds, never on thread count or order: every trial starts from a reset mjData.
//
// Under MPI (mpirun -n N, N >= 2; common/cluster.h) rank 0 plans, hands the trials to ranks 1..N-1
// in batches on demand and is the only writer of the store; each worker runs --threads threads. The
// trials and their results are the same as in one process.
//
// Directory: trials.sqlite (source of truth), trials.csv (exported at the end), manifest.json
// (command, config, seed, version, robot and terrain hashes, summary).
#pragma once

#include "common/cluster.h"
#include "label/store.h"
#include "terrain/raster_io.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace travsim::label {

struct PlannedTrial {
  std::int64_t id = 0;
  int row = 0, col = 0;
  terrain::Direction dir = terrain::Direction::N;
};

struct CampaignConfig {
  std::string robot;         ///< built-in name or model directory
  std::string terrain_path;  ///< raster file
  terrain::RasterLoadOptions load;
  double tile_m = 0.65;
  std::uint64_t seed = 0;
  /// List: exactly the transitions in `transitions`, in that order (ids 0..n-1), e.g. the ones a
  /// refinement round picked along replayed paths.
  enum class Selection { Count, Fraction, All, List } selection = Selection::Count;
  std::int64_t trials = 0;   ///< Selection::Count
  double fraction = 0;       ///< Selection::Fraction, in (0, 1]
  std::vector<PlannedTrial> transitions;  ///< Selection::List (ids are ignored)
  int threads = 1;
  int shard_index = 0, shard_count = 1;  ///< 0-based K-1 of N
  std::optional<double> timestep_s;      ///< overrides the robot's time step
  double jitter_m = 0, jitter_deg = 0;   ///< seeded spawn jitter (see sim/trial.h)
  /// > 0: approach trials (sim/trial.h), starting this far behind A's centre with a seeded turn of
  /// -45, 0 or +45 deg; 0: trials start at A's centre facing B.
  double approach_m = 0;
  std::string command;                   ///< the command line, for the manifest
};


struct CampaignProgress {
  std::int64_t done = 0;     ///< finished in this shard, including resumed ones
  std::int64_t total = 0;    ///< planned in this shard
  std::int64_t resumed = 0;  ///< already in the store when this run started
  std::map<sim::Outcome, std::int64_t> outcomes;
  double elapsed_s = 0, trials_per_s = 0, eta_s = 0;
  int workers = 0;  ///< MPI worker ranks running the trials (0: this process's threads)
};

struct CampaignSummary {
  CampaignProgress progress;
  std::int64_t candidates = 0, planned = 0;  ///< whole plan (all shards)
  std::int64_t sim_steps = 0;                ///< MuJoCo steps run by this invocation
  double sim_s = 0;                          ///< simulated seconds run by this invocation
  double wall_s = 0;
  std::string dir;
};

/// The approach_m a campaign directory ran with (its manifest's config; 0 for centre trials or when
/// the directory has no manifest).
double campaignApproachM(const std::string& dir);

/// Validates the config (throws CampaignError naming the flag: trials <= 0, fraction outside (0, 1],
/// threads < 1, bad shard, tile size) — before any file is touched.
void validateConfig(const CampaignConfig& config);

/// Runs (or with `resume`, continues) a campaign into `dir`. Throws CampaignError when the directory
/// is unusable, already holds a campaign and resume is off, or holds one with another robot, terrain
/// or config, or another run holds the directory (DIR/campaign.lock); terrain::TerrainError /
/// sim::RobotError for bad inputs. `cancel` (may be null) stops
/// the workers after their current trial; everything finished is kept.
CampaignSummary runCampaign(const CampaignConfig& config, const std::string& dir, bool resume,
                            const std::function<void(const CampaignProgress&)>& progress = {},
                            const std::atomic<bool>* cancel = nullptr);

/// The number of trials the config plans (whole plan, all shards): loads the terrain and the robot and
/// runs the planning stage only. Throws as runCampaign does, e.g. when --trials exceeds the transitions
/// the terrain offers. For checking a request before queueing it.
std::int64_t plannedTrialCount(const CampaignConfig& config);

/// Rewrites DIR/trials.csv from DIR/trials.sqlite; returns the number of trials.
std::int64_t exportCampaign(const std::string& dir);

/// Joins shard directories of one campaign into `out_dir`. Refuses shards of different campaigns,
/// the same shard twice, or overlapping trials. Returns the number of trials merged.
std::int64_t mergeCampaigns(const std::vector<std::string>& dirs, const std::string& out_dir);

/// Raster load options as JSON text and back (what rank 0 sends workers under MPI).
std::string loadOptionsJson(const terrain::RasterLoadOptions& options);
terrain::RasterLoadOptions loadOptionsFromJson(const std::string& json_text);

/// A worker rank's side of a campaign under MPI (common/cluster.h): loads the terrain and robot of
/// the config rank 0 sent, plans the same trials and runs those it is given by id.
cluster::WorkerJob campaignWorkerJob(const std::string& config_json);
/// Ranks > 0 under MPI: runs the campaign and settle jobs rank 0 sends until it ends the session.
void serveClusterJobs();

/// FNV-1a hash of a heightmap's geometry and heights (hex), as recorded in manifests.
std::string terrainHash(const terrain::Heightmap& map);

}  // namespace travsim::label
