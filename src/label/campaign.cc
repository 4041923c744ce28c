#include "label/campaign.h"

#include "common/units.h"
#include "common/files.h"

#include "common/cluster.h"
#include "common/hash.h"
#include "common/parallel.h"
#include "sim/sim.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <condition_variable>
#include <cmath>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;
using nlohmann::json;

namespace travsim::label {
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kStoreName = "trials.sqlite";
constexpr size_t kBatch = 32;        // rows per transaction
constexpr double kCommitEveryS = 0.5;

std::string hex(std::uint64_t v) {
  std::ostringstream s;
  s << std::hex << v;
  return s.str();
}

// Fisher-Yates with splitmix64: the same order on every platform and standard library.
void seededShuffle(std::vector<PlannedTrial>& v, std::uint64_t seed) {
  std::uint64_t state = seed ^ 0x63616d706169676eULL;
  auto next = [&] {
    const std::uint64_t z = mix64(state);
    state += 0x9e3779b97f4a7c15ULL;
    return z;
  };
  for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[next() % i]);
}

// What makes two runs the same campaign (threads and the command line do not).
json identity(const CampaignConfig& c, const sim::RobotSpec& robot, const std::string& terrain_hash) {
  json j{{"robot", robot.name},
         {"robot_hash", robot.sidecar_hash},
         {"terrain_hash", terrain_hash},
         {"footprint_m", robot.feature_footprint_m},  // the features' (TrialStore::footprint)
         {"tile_m", c.tile_m},
         {"seed", c.seed},
         {"jitter_m", c.jitter_m},
         {"jitter_deg", c.jitter_deg},
         {"timestep_s", c.timestep_s ? json(*c.timestep_s) : json(nullptr)},
         {"features", terrain::featureNames()},
         // absent: trials that ran to the 4 s watchdog or the time limit (before 2026-12-17)
         {"stop_rule", {{"progress_window_s", sim::kTrialProgressWindowS}, {"too_slow_factor", sim::kTrialTooSlowFactor}}},
         {"shard", std::to_string(c.shard_index + 1) + "/" + std::to_string(c.shard_count)}};
  if (c.approach_m > 0) {  // absent: the centre start of older campaigns
    j["approach_m"] = c.approach_m;
    j["goal_tolerance_m"] = sim::legGoalToleranceM(c.tile_m);  // absent: approach trials before 2026-12-16's 0.3 m
  }
  switch (c.selection) {
    case CampaignConfig::Selection::Count: j["trials"] = c.trials; break;
    case CampaignConfig::Selection::Fraction: j["fraction"] = c.fraction; break;
    case CampaignConfig::Selection::All: j["all"] = true; break;
    case CampaignConfig::Selection::List: {
      json list = json::array();
      for (const PlannedTrial& t : c.transitions) list.push_back({t.row, t.col, terrain::directionName(t.dir)});
      j["transitions"] = list;
      break;
    }
  }
  return j;
}

std::string describeMismatch(const json& stored, const json& now) {
  std::string out;
  for (const auto& [key, value] : now.items()) {
    const json old = stored.contains(key) ? stored[key] : json(nullptr);
    if (old != value) out += (out.empty() ? "" : "; ") + key + " was " + old.dump() + ", now " + value.dump();
  }
  for (const auto& [key, value] : stored.items())
    if (!now.contains(key)) out += (out.empty() ? "" : "; ") + key + " was " + value.dump() + ", now unset";
  return out;
}

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

void ensureWritableDir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw CampaignError(dir + ": cannot create the output directory" + (ec ? ": " + ec.message() : ""));
  const fs::path probe = fs::path(dir) / ".travsim_write_test";
  {
    std::ofstream out(probe);
    if (!out) throw CampaignError(dir + ": output directory is not writable");
  }
  fs::remove(probe, ec);
}

}  // namespace

std::string terrainHash(const terrain::Heightmap& map) {
  const auto& g = map.geometry;
  std::uint64_t h = fnv1a(&g.rows, sizeof g.rows);
  h = fnv1a(&g.cols, sizeof g.cols, h);
  h = fnv1a(&g.resolution_m, sizeof g.resolution_m, h);
  h = fnv1a(map.elevation_m.data(), sizeof(float) * map.elevation_m.size(), h);
  return hex(h);
}

double campaignApproachM(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "manifest.json");
  if (!in) return 0;
  const json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("config") || !j["config"].is_object()) return 0;
  const json& a = j["config"].value("approach_m", json(0.0));
  return a.is_number() ? a.get<double>() : 0;
}

void validateConfig(const CampaignConfig& c) {
  using S = CampaignConfig::Selection;
  if (c.selection == S::Count && c.trials <= 0)
    throw CampaignError("--trials must be a positive number of trials, got " + std::to_string(c.trials));
  if (c.selection == S::List && c.transitions.empty()) throw CampaignError("a transition list must not be empty");
  if (c.selection == S::Fraction && !(c.fraction > 0 && c.fraction <= 1))
    throw CampaignError("--fraction must be in (0, 1], got " + std::to_string(c.fraction));
  if (c.threads < 1) throw CampaignError("--threads must be at least 1, got " + std::to_string(c.threads));
  if (c.threads > 256) throw CampaignError("--threads " + std::to_string(c.threads) + " is absurd (max 256)");
  if (c.shard_count < 1 || c.shard_index < 0 || c.shard_index >= c.shard_count)
    throw CampaignError("--shard must be K/N with 1 <= K <= N");
  auto number = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  if (!(c.tile_m > 0 && c.tile_m <= 100)) throw CampaignError("--tile-m must be in (0, 100] m, got " + number(c.tile_m));
  // Jitter moves the spawn inside its tile: beyond half a tile the trial starts on another tile.
  if (!(c.jitter_m >= 0 && c.jitter_m <= 0.5 * c.tile_m))
    throw CampaignError("--jitter-m must be in [0, " + number(0.5 * c.tile_m) + "] m (half a tile), got " + number(c.jitter_m));
  if (!(c.jitter_deg >= 0 && c.jitter_deg <= 180))
    throw CampaignError("--jitter-deg must be in [0, 180], got " + number(c.jitter_deg));
  if (!(c.approach_m >= 0 && c.approach_m <= c.tile_m))
    throw CampaignError("--approach-m must be in [0, " + number(c.tile_m) + "] m (one tile), got " + number(c.approach_m));
  // Contact-rich robots go unstable well above 10 ms; below 10 us a trial takes hours.
  if (c.timestep_s && !(*c.timestep_s >= 1e-5 && *c.timestep_s <= 0.05))
    throw CampaignError("--timestep-s must be in [1e-05, 0.05] s, got " + number(*c.timestep_s));
}

namespace {

// What a campaign runs on, loaded and compiled once.
struct CampaignInputs {
  terrain::Heightmap map;
  sim::RobotSpec robot;
  terrain::TileGrid grid;
  std::vector<terrain::TileStats> stats;
  sim::World world;
  std::string terrain_hash;
};

CampaignInputs loadInputs(const CampaignConfig& config) {
  terrain::Heightmap map = terrain::loadRaster(config.terrain_path, config.load);
  sim::RobotSpec robot = sim::loadRobot(config.robot);
  terrain::TileGrid grid = terrain::makeTileGrid(map.geometry, config.tile_m);
  std::vector<terrain::TileStats> stats = terrain::computeTileStats(map, grid);
  sim::WorldOptions wopts;
  wopts.timestep_s = config.timestep_s;
  sim::World world = sim::buildWorld(map, robot, wopts);
  std::string hash = terrainHash(map);
  return {std::move(map), std::move(robot), grid, std::move(stats), std::move(world), std::move(hash)};
}

// The whole plan (ids 0..planned-1, the same for every shard) and this shard's part of it.
struct TrialPlan {
  std::int64_t candidates = 0, planned = 0;
  std::vector<PlannedTrial> shard;
};

TrialPlan planTrials(const CampaignConfig& config, const sim::World& world, const terrain::TileGrid& grid) {
  std::vector<PlannedTrial> candidates;
  for (int r = 0; r < grid.rows; ++r)
    for (int c = 0; c < grid.cols; ++c)
      for (terrain::Direction d : terrain::kDirections)
        if (sim::transitionPlaceable(world, grid, r, c, d)) candidates.push_back({0, r, c, d});
  if (candidates.empty())
    throw CampaignError(config.terrain_path + ": no tile transition can hold the robot (terrain too small for its "
                        "footprint, or unknown cells everywhere)");
  TrialPlan plan;
  plan.candidates = static_cast<std::int64_t>(candidates.size());
  using S = CampaignConfig::Selection;
  if (config.selection == S::List) {
    for (const PlannedTrial& t : config.transitions) {
      std::string why;
      if (!sim::transitionPlaceable(world, grid, t.row, t.col, t.dir, &why)) throw CampaignError("transition list: " + why);
    }
    candidates = config.transitions;
  } else {
    seededShuffle(candidates, config.seed);
  }
  plan.planned = static_cast<std::int64_t>(candidates.size());
  if (config.selection == S::Count) {
    if (config.trials > plan.planned)
      throw CampaignError("--trials " + std::to_string(config.trials) + " exceeds the " + std::to_string(plan.planned) +
                          " distinct transitions this terrain offers the robot (use --all)");
    plan.planned = config.trials;
  } else if (config.selection == S::Fraction) {
    plan.planned = std::max<std::int64_t>(1, std::llround(config.fraction * plan.planned));
  }
  for (std::int64_t id = 0; id < plan.planned; ++id) {
    candidates[id].id = id;
    if (id % config.shard_count == config.shard_index) plan.shard.push_back(candidates[id]);
  }
  return plan;
}

// An exclusive lock on the campaign directory for this run: a second run on it (two --resume at once)
// would insert the same trial ids. flock, so a killed run's lock goes with its process.
class DirLock {
 public:
  explicit DirLock(const std::string& dir) {
    std::string holder;
    fd_ = lockFileExclusive((fs::path(dir) / "campaign.lock").string(), &holder);
    if (fd_ < 0) throw CampaignError(dir + " is in use by another travsim run (pid " + holder + "); wait for it or stop it");
  }
  ~DirLock() { ::close(fd_); }
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

 private:
  int fd_ = -1;
};

// The store: new, or the same campaign resumed (identity checked).
TrialStore openOrResumeStore(const std::string& dir, bool resume, const json& ident, const std::string& robot,
                             std::int64_t planned) {
  const std::string store_path = (fs::path(dir) / kStoreName).string();
  if (fs::exists(store_path) && !resume)
    throw CampaignError(dir + " already holds a campaign; pass --resume to continue it, or choose another directory");
  TrialStore store = TrialStore::open(store_path);
  if (auto stored = store.meta("identity")) {
    json old;
    try {
      old = json::parse(*stored);
    } catch (const json::exception&) {
      throw CampaignError(store_path + ": corrupt campaign identity");
    }
    if (old != ident) {
      const bool other_version = old.value("features", json()) != ident["features"];
      throw CampaignError(dir + " holds a different campaign; refusing to resume (" + describeMismatch(old, ident) + ")" +
                          (other_version ? ". It was made by another travsim version: remove " + dir +
                                               " to run it again, or choose another directory"
                                         : ""));
    }
  } else {
    store.setMeta("identity", ident.dump());
    store.setMeta("robot", robot);
    store.setMeta("planned", std::to_string(planned));
  }
  return store;
}

json startManifest(const CampaignConfig& config, const CampaignInputs& in, const json& ident, const TrialPlan& plan) {
  const terrain::Heightmap& map = in.map;
  return {{"travsim_version", TRAVSIM_VERSION},
          {"command", config.command},
          {"config", ident},
          {"seed", config.seed},
          {"threads", config.threads},
          {"robot", {{"name", in.robot.name}, {"hash", in.robot.sidecar_hash}, {"model_dir", in.robot.model_dir}}},
          {"terrain",
           {{"path", fs::absolute(config.terrain_path).string()},
            {"hash", in.terrain_hash},
            {"rows", map.rows()},
            {"cols", map.cols()},
            {"resolution_m", map.resolution()},
            {"metadata", map.metadata}}},
          {"plan",
           {{"candidates", plan.candidates},
            {"planned", plan.planned},
            {"in_shard", plan.shard.size()},
            {"trial_seed", "sim::trialSeed(seed, id)"}}},
          {"started_utc", utcNow()},
          {"feature_names", terrain::featureNames()}};
}

// One trial, recorded: features, outcome and drive statistics. A SimError (MuJoCo refused mid-trial)
// is an outcome, not a failure of the campaign.
TrialRecord runPlannedTrial(const CampaignConfig& config, const CampaignInputs& in, const terrain::Footprint& footprint,
                            mjData* data, const PlannedTrial& t) {
  sim::TrialSpec spec;
  spec.row = t.row, spec.col = t.col, spec.dir = t.dir;
  spec.seed = sim::trialSeed(config.seed, static_cast<std::uint64_t>(t.id));
  spec.jitter_m = config.jitter_m, spec.jitter_rad = degToRad(config.jitter_deg);
  if (config.approach_m > 0) spec.approach_m = config.approach_m, spec.approach_turn_rad = sim::approachTurnFromSeed(spec.seed);
  TrialRecord rec;
  rec.id = t.id, rec.row = t.row, rec.col = t.col, rec.dir = t.dir, rec.seed = spec.seed;
  rec.features = terrain::transitionFeatures(in.map, in.grid, in.stats, t.row, t.col, t.dir, footprint).values();
  try {
    const sim::TrialResult r = sim::runTrial(in.world, data, in.grid, spec);
    rec.outcome = r.outcome, rec.detail = r.detail, rec.settle_s = r.settle_s;
    rec.time_s = r.drive.time_s, rec.distance_m = r.drive.distance_m;
    rec.max_abs_roll_rad = r.drive.max_abs_roll_rad, rec.max_abs_pitch_rad = r.drive.max_abs_pitch_rad;
    rec.mean_power_w = r.drive.mean_power_w;
    rec.end_x_m = r.drive.end.x, rec.end_y_m = r.drive.end.y, rec.end_z_m = r.drive.end.z;
    rec.end_yaw_rad = r.drive.end.yaw, rec.steps = r.drive.steps;
  } catch (const sim::SimError& e) {
    rec.outcome = sim::Outcome::SimError;
    rec.detail = e.what();
  }
  return rec;
}

// What a worker rank needs to run a campaign's trials itself (the config; never the directory).
json configJson(const CampaignConfig& c) {
  json list = json::array();
  for (const PlannedTrial& t : c.transitions) list.push_back({t.row, t.col, static_cast<int>(t.dir)});
  return {{"robot", c.robot}, {"terrain_path", c.terrain_path}, {"load", json::parse(loadOptionsJson(c.load))}, {"tile_m", c.tile_m}, {"seed", c.seed},
          {"selection", static_cast<int>(c.selection)}, {"trials", c.trials}, {"fraction", c.fraction},
          {"transitions", list}, {"threads", c.threads},
          {"timestep_s", c.timestep_s ? json(*c.timestep_s) : json(nullptr)}, {"jitter_m", c.jitter_m},
          {"jitter_deg", c.jitter_deg}, {"approach_m", c.approach_m}};
}

CampaignConfig configFromJson(const json& j) {
  CampaignConfig c;
  c.robot = j.at("robot"), c.terrain_path = j.at("terrain_path");
  c.load = loadOptionsFromJson(j.at("load").dump());
  c.tile_m = j.at("tile_m"), c.seed = j.at("seed");
  c.selection = static_cast<CampaignConfig::Selection>(j.at("selection").get<int>());
  c.trials = j.at("trials"), c.fraction = j.at("fraction");
  for (const json& t : j.at("transitions")) c.transitions.push_back({0, t[0], t[1], static_cast<terrain::Direction>(t[2].get<int>())});
  c.threads = j.at("threads");
  if (!j.at("timestep_s").is_null()) c.timestep_s = j["timestep_s"].get<double>();
  c.jitter_m = j.at("jitter_m"), c.jitter_deg = j.at("jitter_deg"), c.approach_m = j.at("approach_m");
  return c;
}

// Elapsed time, rate over this run's trials and ETA, from the counts in `prog`.
void updateRate(CampaignProgress& prog, Clock::time_point t_run) {
  prog.elapsed_s = std::chrono::duration<double>(Clock::now() - t_run).count();
  const double fresh = static_cast<double>(prog.done - prog.resumed);
  prog.trials_per_s = prog.elapsed_s > 0 ? fresh / prog.elapsed_s : 0;
  prog.eta_s = prog.trials_per_s > 0 ? (prog.total - prog.done) / prog.trials_per_s : 0;
}

struct RunTotals {
  std::int64_t steps = 0;
  double sim_s = 0;
};

// Workers (one mjData each, one shared World) run `todo` through parallelFor on a thread of their own;
// results flow to this thread, the only writer of the store, which commits them in batches and reports
// progress.
RunTotals runTrialsParallel(const CampaignConfig& config, const CampaignInputs& in, const std::vector<PlannedTrial>& todo,
                            TrialStore& store, CampaignProgress& prog,
                            const std::function<void(const CampaignProgress&)>& progress,
                            const std::atomic<bool>* cancel) {
  std::mutex mutex;
  std::condition_variable wake;
  std::vector<TrialRecord> pending;
  std::exception_ptr failure;
  bool running = true;
  std::atomic<bool> stop{false};  // cancel, or the store failed
  RunTotals totals;
  const terrain::Footprint footprint = sim::footprintOf(in.robot);
  std::vector<sim::DataPtr> data(static_cast<size_t>(config.threads));
  auto trialOne = [&](int worker, std::int64_t i) {
    if (cancel && cancel->load()) stop = true;
    if (stop) return;
    if (!data[worker]) data[worker] = sim::makeData(in.world);
    TrialRecord rec = runPlannedTrial(config, in, footprint, data[worker].get(), todo[static_cast<size_t>(i)]);
    std::lock_guard<std::mutex> lock(mutex);
    totals.sim_s += rec.settle_s + rec.time_s;
    totals.steps += rec.steps + static_cast<std::int64_t>(rec.settle_s / in.world.model()->opt.timestep);
    pending.push_back(std::move(rec));
    if (pending.size() >= kBatch) wake.notify_one();
  };
  const auto t_run = Clock::now();
  std::thread runner([&] {
    try {
      parallelFor(static_cast<std::int64_t>(todo.size()), config.threads, trialOne, &stop);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      failure = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mutex);
    running = false;
    wake.notify_one();
  });

  auto report = [&] {
    updateRate(prog, t_run);
    if (progress) progress(prog);
  };
  std::exception_ptr store_failure;
  for (bool finished_all = false; !finished_all;) {
    std::vector<TrialRecord> batch;
    {
      std::unique_lock<std::mutex> lock(mutex);
      wake.wait_for(lock, std::chrono::duration<double>(kCommitEveryS), [&] { return pending.size() >= kBatch || !running; });
      batch.swap(pending);
      finished_all = !running;
    }
    if (!batch.empty() && !store_failure) {
      try {
        store.insert(batch);
        for (const TrialRecord& r : batch) ++prog.outcomes[r.outcome];
        prog.done += static_cast<std::int64_t>(batch.size());
      } catch (...) {  // disk full or similar: stop the workers, keep what is committed
        store_failure = std::current_exception();
        stop = true;
      }
    }
    report();
  }
  runner.join();
  if (store_failure) std::rethrow_exception(store_failure);
  if (failure) std::rethrow_exception(failure);
  return totals;
}


// Under MPI: rank 0 hands the trials to the worker ranks (cluster::coordinate) and is the only writer
// of the store; results are committed in batches at least every kCommitEveryS.
RunTotals runTrialsCluster(const CampaignConfig& config, const CampaignInputs& in, const std::vector<PlannedTrial>& todo,
                           TrialStore& store, CampaignProgress& prog,
                           const std::function<void(const CampaignProgress&)>& progress, const std::atomic<bool>* cancel) {
  RunTotals totals;
  std::vector<std::int64_t> keys;
  for (const PlannedTrial& t : todo) keys.push_back(t.id);
  std::vector<TrialRecord> pending;
  const double timestep = in.world.model()->opt.timestep;
  const auto t_run = Clock::now();
  prog.workers = cluster::size() - 1;
  auto commit = [&] {
    if (!pending.empty()) {
      store.insert(pending);
      for (const TrialRecord& r : pending) ++prog.outcomes[r.outcome];
      prog.done += static_cast<std::int64_t>(pending.size());
      pending.clear();
    }
    updateRate(prog, t_run);
    if (progress) progress(prog);
  };
  const json job{{"kind", "campaign"}, {"config", configJson(config)}};
  cluster::CoordinateOptions options;
  options.tick_s = kCommitEveryS, options.stop = cancel;
  cluster::coordinate(
      job.dump(), keys,
      [&](std::vector<cluster::Item>&& items) {
        for (const cluster::Item& it : items) {
          TrialRecord r = decodeTrialRecord(it.bytes);
          totals.sim_s += r.settle_s + r.time_s;
          totals.steps += r.steps + static_cast<std::int64_t>(r.settle_s / timestep);
          pending.push_back(std::move(r));
        }
      },
      commit, options);
  return totals;
}
}  // namespace

std::int64_t plannedTrialCount(const CampaignConfig& config) {
  validateConfig(config);
  const CampaignInputs in = loadInputs(config);
  return planTrials(config, in.world, in.grid).planned;
}

CampaignSummary runCampaign(const CampaignConfig& config, const std::string& dir, bool resume,
                            const std::function<void(const CampaignProgress&)>& progress,
                            const std::atomic<bool>* cancel) {
  validateConfig(config);
  const bool distributed = cluster::distribute("campaign");
  if (distributed && config.shard_count > 1)
    throw CampaignError("--shard " + std::to_string(config.shard_index + 1) + "/" + std::to_string(config.shard_count) +
                        " under MPI: rank 0 hands out every trial of the plan itself; drop --shard (shards are for "
                        "separate runs, e.g. a Slurm job array)");
  const auto t_start = Clock::now();
  const CampaignInputs in = loadInputs(config);
  const TrialPlan plan = planTrials(config, in.world, in.grid);

  ensureWritableDir(dir);
  const DirLock lock(dir);
  const json ident = identity(config, in.robot, in.terrain_hash);
  TrialStore store = openOrResumeStore(dir, resume, ident, in.robot.name, plan.planned);
  const std::set<std::int64_t> finished = store.finishedIds();
  std::vector<PlannedTrial> todo;
  for (const PlannedTrial& t : plan.shard)
    if (!finished.count(t.id)) todo.push_back(t);
  json manifest = startManifest(config, in, ident, plan);
  writeFileAtomically((fs::path(dir) / "manifest.json").string(), manifest.dump(2) + "\n");

  CampaignSummary summary;
  summary.dir = dir;
  summary.candidates = plan.candidates;
  summary.planned = plan.planned;
  CampaignProgress& prog = summary.progress;
  prog.total = static_cast<std::int64_t>(plan.shard.size());
  prog.resumed = static_cast<std::int64_t>(plan.shard.size() - todo.size());
  prog.done = prog.resumed;
  for (const TrialRecord& r : store.all()) ++prog.outcomes[r.outcome];

  const RunTotals totals = distributed ? runTrialsCluster(config, in, todo, store, prog, progress, cancel)
                                      : runTrialsParallel(config, in, todo, store, prog, progress, cancel);

  summary.sim_steps = totals.steps;
  summary.sim_s = totals.sim_s;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  const auto records = store.all();
  writeTrialsCsv((fs::path(dir) / "trials.csv").string(), in.robot.name, sim::footprintOf(in.robot), records);
  json counts;
  for (const auto& [o, n] : prog.outcomes) counts[sim::outcomeName(o)] = n;
  manifest["summary"] = {{"trials_in_store", records.size()},
                         {"complete", prog.done == prog.total},
                         {"outcomes", counts},
                         {"wall_s_last_run", summary.wall_s},
                         {"trials_per_s_last_run", prog.trials_per_s},
                         {"finished_utc", utcNow()}};
  writeFileAtomically((fs::path(dir) / "manifest.json").string(), manifest.dump(2) + "\n");
  return summary;
}

std::int64_t exportCampaign(const std::string& dir) {
  const std::string store_path = (fs::path(dir) / kStoreName).string();
  if (!fs::exists(store_path)) throw CampaignError(dir + ": no campaign here (no " + std::string(kStoreName) + ")");
  const TrialStore store = TrialStore::open(store_path);
  const auto records = store.all();
  writeTrialsCsv((fs::path(dir) / "trials.csv").string(), store.meta("robot").value_or("unknown"), store.footprint(),
                 records);
  return static_cast<std::int64_t>(records.size());
}

std::int64_t mergeCampaigns(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty()) throw CampaignError("merge: no shard directories given");
  json common;
  std::string robot;
  terrain::Footprint footprint;
  std::set<std::string> shards;
  std::map<std::int64_t, std::string> owner;
  std::vector<TrialRecord> all;
  for (const std::string& d : dirs) {
    const std::string path = (fs::path(d) / kStoreName).string();
    if (!fs::exists(path)) throw CampaignError(d + ": no campaign here (no " + std::string(kStoreName) + ")");
    const TrialStore store = TrialStore::open(path);
    const auto ident_text = store.meta("identity");
    if (!ident_text) throw CampaignError(d + ": the store has no campaign identity");
    json ident = json::parse(*ident_text);
    const std::string shard = ident.value("shard", "1/1");
    ident.erase("shard");
    if (common.is_null()) {
      common = ident;
      robot = store.meta("robot").value_or("unknown");
      footprint = store.footprint();
    } else if (ident != common) {
      throw CampaignError(d + " is a shard of a different campaign (" + describeMismatch(common, ident) + ")");
    }
    if (!shards.insert(shard).second)
      throw CampaignError(shard == "1/1" ? d + " and another directory both hold the whole campaign (shard 1/1): merge joins "
                                           "the shards of one campaign run with --shard K/N, not two campaigns"
                                         : d + ": shard " + shard + " is given twice");
    for (TrialRecord& r : store.all()) {
      if (auto it = owner.find(r.id); it != owner.end())
        throw CampaignError("trial " + std::to_string(r.id) + " is in both " + it->second + " and " + d);
      owner[r.id] = d;
      all.push_back(std::move(r));
    }
  }
  ensureWritableDir(out_dir);
  const std::string out_path = (fs::path(out_dir) / kStoreName).string();
  if (fs::exists(out_path)) throw CampaignError(out_dir + " already holds a campaign; merge into a new directory");
  TrialStore out = TrialStore::open(out_path);
  common["shard"] = "1/1";  // the merged store resumes as the whole plan
  out.setMeta("identity", common.dump());
  out.setMeta("robot", robot);
  std::sort(all.begin(), all.end(), [](const TrialRecord& a, const TrialRecord& b) { return a.id < b.id; });
  for (size_t i = 0; i < all.size(); i += 1000)
    out.insert(std::vector<TrialRecord>(all.begin() + i, all.begin() + std::min(all.size(), i + 1000)));
  writeTrialsCsv((fs::path(out_dir) / "trials.csv").string(), robot, footprint, all);
  json manifest{{"travsim_version", TRAVSIM_VERSION}, {"merged_from", dirs}, {"config", common},
                {"trials", all.size()}, {"merged_utc", utcNow()}};
  writeFileAtomically((fs::path(out_dir) / "manifest.json").string(), manifest.dump(2) + "\n");
  return static_cast<std::int64_t>(all.size());
}

std::string loadOptionsJson(const terrain::RasterLoadOptions& o) {
  json load{{"band", o.band}, {"height_offset_m", o.height_offset_m}, {"max_cells", o.max_cells}};
  if (o.nodata) load["nodata"] = *o.nodata;
  if (o.height_scale_m) load["height_scale_m"] = *o.height_scale_m;
  if (o.resolution_m) load["resolution_m"] = *o.resolution_m;
  return load.dump();
}

terrain::RasterLoadOptions loadOptionsFromJson(const std::string& text) {
  const json load = json::parse(text);
  terrain::RasterLoadOptions o;
  o.band = load.at("band"), o.height_offset_m = load.at("height_offset_m"), o.max_cells = load.at("max_cells");
  if (load.contains("nodata")) o.nodata = load["nodata"].get<double>();
  if (load.contains("height_scale_m")) o.height_scale_m = load["height_scale_m"].get<double>();
  if (load.contains("resolution_m")) o.resolution_m = load["resolution_m"].get<double>();
  return o;
}

cluster::WorkerJob campaignWorkerJob(const std::string& config_json) {
  struct State {
    CampaignConfig config;
    CampaignInputs in;
    std::vector<PlannedTrial> plan;
    terrain::Footprint footprint;
    std::vector<sim::DataPtr> data;
  };
  CampaignConfig config = configFromJson(json::parse(config_json));
  CampaignInputs in = loadInputs(config);
  std::vector<PlannedTrial> plan = planTrials(config, in.world, in.grid).shard;
  auto state = std::make_shared<State>(State{config, std::move(in), std::move(plan), {}, {}});
  state->footprint = sim::footprintOf(state->in.robot);
  state->data.resize(static_cast<size_t>(std::max(1, config.threads)));
  cluster::WorkerJob job;
  job.threads = std::max(1, config.threads);
  job.work = [state](int thread, std::int64_t id) {
    if (id < 0 || id >= static_cast<std::int64_t>(state->plan.size()))
      throw CampaignError("trial id " + std::to_string(id) + " is not in this worker's plan (a different terrain or robot file?)");
    sim::DataPtr& d = state->data[static_cast<size_t>(thread)];
    if (!d) d = sim::makeData(state->in.world);
    return encodeTrialRecord(runPlannedTrial(state->config, state->in, state->footprint, d.get(), state->plan[static_cast<size_t>(id)]));
  };
  return job;
}

}  // namespace travsim::label
