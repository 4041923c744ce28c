#include "app/pipeline.h"

#include "app/calibrate.h"
#include "app/refine.h"
#include "app/dataset.h"
#include "app/train_map.h"

#include "common/json_number.h"
#include "common/files.h"

#include "app/validate.h"
#include "label/label.h"
#include "plan/route.h"
#include "sim/sim.h"
#include "terrain/terrain.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace travsim::app {
using plan::planRoute;
using plan::PlanInputError;
using plan::replayRoute;
using plan::ReplayResult;
using plan::Route;
using plan::RouteRequest;
using plan::Waypoint;
using plan::writeRoute;
namespace {

using Clock = std::chrono::steady_clock;

json terrainJson(const TerrainSource& t) {
  if (!t.file.empty()) return {{"file", t.file}};
  return {{"generator", {{"kind", t.kind}, {"size_m", t.size_m}, {"resolution_m", t.resolution_m}, {"seed", t.seed}}}};
}

// For a reader: "mixed, seed 1, 20 x 20 m at 0.05 m" or the raster's path.
std::string terrainSummary(const TerrainSource& t) {
  if (!t.file.empty()) return t.file;
  std::ostringstream s;
  s << t.kind << ", seed " << t.seed << ", " << t.size_m[0] << " x " << t.size_m[1] << " m at " << t.resolution_m << " m";
  return s.str();
}

// Typed reads with errors that name the field.
template <typename T>
T get(const json& j, const std::string& key, const std::string& where, T fallback) {
  if (!j.contains(key)) return fallback;
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (const auto v = integerOf<T>(j.at(key))) return *v;
    throw PipelineError(where + ": field '" + key + "' has the wrong type: expected a whole number in range, got " + j.at(key).dump());
  }
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw PipelineError(where + ": field '" + key + "' has the wrong type (" + j.at(key).dump() + ")");
  }
}

void onlyKeys(const json& j, const std::set<std::string>& allowed, const std::string& where) {
  for (const auto& [key, _] : j.items())
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw PipelineError(where + ": unknown field '" + key + "' (known: " + list + ")");
    }
}

TerrainSource terrainFrom(const json& j, const std::string& where, TerrainSource t) {
  if (!j.is_object()) throw PipelineError(where + " must be an object with 'file' or 'generator'");
  onlyKeys(j, {"file", "generator"}, where);
  if (j.contains("file")) {
    t.file = get<std::string>(j, "file", where, "");
    return t;
  }
  if (!j.contains("generator")) throw PipelineError(where + " needs 'file' or 'generator'");
  const json& g = j["generator"];
  onlyKeys(g, {"kind", "size_m", "resolution_m", "seed"}, where + ".generator");
  t.file.clear();
  t.kind = get<std::string>(g, "kind", where + ".generator", t.kind);
  t.size_m = get<std::array<double, 2>>(g, "size_m", where + ".generator", t.size_m);
  t.resolution_m = get<double>(g, "resolution_m", where + ".generator", t.resolution_m);
  t.seed = get<unsigned long long>(g, "seed", where + ".generator", t.seed);
  return t;
}

terrain::Heightmap materialise(const TerrainSource& t, const std::string& path) {
  if (!t.file.empty()) return terrain::loadRaster(t.file);
  if (fs::exists(path)) return terrain::loadRaster(path);
  terrain::GeneratorParams p;
  p.kind = terrain::parseTerrainKind(t.kind);
  p.size_x_m = t.size_m[0], p.size_y_m = t.size_m[1];
  p.resolution_m = t.resolution_m;
  p.seed = t.seed;
  terrain::Heightmap map = terrain::generateTerrain(p);
  terrain::writeHeightmap(path, map);
  return map;
}

std::string fixed(double v, int digits = 3) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

// Seeded pairs planned with the config's cost model, as validation and calibration drive them.
ValidateConfig pairsConfig(const PipelineConfig& c, int pairs, std::uint64_t seed) {
  ValidateConfig vc;
  vc.pairs = pairs;
  vc.min_distance_m = c.validation_min_distance_m;
  vc.seed = seed;
  vc.threads = c.threads;
  vc.cost.lambda = c.lambda;
  vc.cost.min_probability = c.min_probability;
  return vc;
}

// Closed-loop validation of one robot's maps on the target terrain (skipped when its validate.json
// exists). Timings are left out: summary.json must be the same for the same config.
json validateOnTarget(const PipelineConfig& c, const std::string& robot, const terrain::Heightmap& target,
                      const label::TraversabilityMaps& maps, const fs::path& dir) {
  if (c.validation_pairs < 1) return nullptr;
  json v;
  if (fs::exists(dir / "validate.json")) {
    std::ifstream in(dir / "validate.json");
    v = json::parse(in);
  } else {
    ValidateConfig vc = pairsConfig(c, c.validation_pairs, c.seed);
    vc.min_path_probability = c.minPathProbabilityFor(robot);
    try {
      const ValidateResult vr = runValidation(robot, target, maps, vc);
      writeValidation(dir.string(), target, vr, vc, robot + " on the target terrain");
      v = json::parse(validationSummaryJson(vr, vc));
    } catch (const PlanInputError& e) {
      return {{"error", e.what()}};
    }
  }
  v.erase("wall_s");
  v.erase("pairs_per_s");
  return v;
}

// The report's opening: one line per robot (does it reach its goal?) and the validation table.
constexpr int kMinPathsToJudge = 5;

// "the demo path failed (tipped on leg 2 of 25, at (14.6, 13.1) m)": where, so a reader can look.
std::string demoFailure(const json& replay) {
  std::string what = "the demo path failed (" + replay["outcome"].get<std::string>();
  if (replay.value("failed_leg", -1) > 0 && replay.contains("legs"))
    what += " on leg " + std::to_string(replay["failed_leg"].get<int>()) + " of " + std::to_string(replay["legs"].get<int>());
  if (replay.contains("fail_x_m"))
    what += ", at (" + fixed(replay["fail_x_m"].get<double>(), 1) + ", " + fixed(replay["fail_y_m"].get<double>(), 1) + ") m";
  return what + ")";
}

std::pair<std::string, std::string> robotVerdicts(const json& robots, const PipelineConfig& c) {
  std::ostringstream headline, vtable;
  // The failures columns split the failed paths: the failing transition also fails as the trial that
  // labels it (the map over-rated it) / succeeds as that trial (the path failed in motion); then how
  // often those transitions hold over jittered repeats (ValidateConfig::trial_repeats), beside their map p.
  vtable << "| robot | pairs | got a path | reached | reach rate | mean predicted P | path ECE | transition ECE | "
            "failures: trial fails / trial succeeds | failing transitions re-run: succeeded (map p) |\n"
            "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : robots) {
    const std::string name = r["robot"].get<std::string>();
    const double min_path_probability = c.minPathProbabilityFor(name);
    const json& p = r["path"];
    std::string demo = "no path between the demo's start and goal";
    if (p.contains("why_not")) demo += ": " + p["why_not"].get<std::string>();
    // Refused, not absent: say how close the safest path came to the bar.
    const double best = p.value("best_success_probability", 0.0);
    if (!p["found"].get<bool>() && best > 0) {
      demo = "the demo path was refused (its safest P " + fixed(best, 2) + " is below " + fixed(min_path_probability, 2);
      // Where its P went: the reader sees whether one bad spot or the whole way refused it.
      std::string worst;
      for (const json& t : p.value("riskiest_transitions", json::array()))
        worst += std::string(worst.empty() ? "" : ", ") + fixed(t["p"].get<double>(), 3) + " toward " +
                 t["dir"].get<std::string>() + " at (" + fixed(t["x_m"].get<double>(), 1) + ", " +
                 fixed(t["y_m"].get<double>(), 1) + ") m";
      demo += worst.empty() ? ")" : "; its riskiest transitions: " + worst + ")";
    }
    if (p["found"].get<bool>() && r.contains("replay"))
      demo = r["replay"]["reached"].get<bool>() ? "the demo path was driven to the goal" : demoFailure(r["replay"]);
    const json v = r.value("validation", json());
    if (v.is_null() || v.contains("error")) {
      headline << "- **" << name << "**: " << demo << "; no validation"
               << (v.contains("error") ? " (" + v["error"].get<std::string>() + ")" : "") << ".\n";
      continue;
    }
    const int planned = v["planned"].get<int>(), reached = v["reached"].get<int>(), pairs = v["pairs"].get<int>();
    headline << "- **" << name << "**: ";
    if (planned == 0) {
      headline << "no path for any of " << pairs << " random pairs";
    } else {
      // How far the map's own promise is from what happened: the reader's measure of calibration.
      const double predicted = v["mean_predicted_p"].get<double>(), rate = double(reached) / planned;
      const double gap = predicted - rate;
      // A handful of paths cannot tell a 13-point gap from luck: two standard errors of the observed
      // rate, were the prediction right, is the noise.
      const double noise = 2 * std::sqrt(std::max(predicted * (1 - predicted), 1e-4) / planned);
      const std::string calibration =
          planned < kMinPathsToJudge ? "too few paths to judge the map's calibration"
          : std::abs(gap) <= 0.05    ? "the map is well calibrated"
          : std::abs(gap) <= noise   ? "the map agrees with it within the noise of " + std::to_string(planned) + " paths"
                                     : std::string("the map is ") + (gap > 0 ? "over" : "under") + "-confident by " +
                                         fixed(100 * std::abs(gap), 0) + " points";
      headline << (planned == 1 ? std::string(reached ? "reached the goal on its one planned path (" : "failed on its one planned path (")
                   : reached == planned ? "reached the goal on all " + std::to_string(planned) + " planned paths ("
                                        : "reached the goal on " + std::to_string(reached) + " of " + std::to_string(planned) + " planned paths (")
               << fixed(100 * rate, 0) << " %) at a predicted " << fixed(100 * predicted, 0)
               << " %: " << calibration << "; " << planned << " of " << pairs << " random pairs got a path";
    }
    headline << "; " << demo << ".\n";
    vtable << "| " << name << " | " << pairs << " | " << planned << " | " << reached << " | "
           << (planned ? fixed(v["reach_rate"].get<double>()) : "-") << " | "
           << (planned ? fixed(v["mean_predicted_p"].get<double>()) : "-") << " | "
           << (planned ? fixed(v["paths"]["ece"].get<double>()) : "-") << " | "
           << (planned ? fixed(v["transitions"]["ece"].get<double>()) : "-") << " | ";
    if (v.contains("failures_as_trials"))
      vtable << v["failures_as_trials"]["failed"].get<int>() << " / " << v["failures_as_trials"]["succeeded"].get<int>();
    else
      vtable << "-";
    vtable << " | ";
    const json f = v.value("failures_as_trials", json::object());
    const int repeats = f.value("repeats", 0), held = f.value("repeats_succeeded", 0);
    if (repeats > 0)
      vtable << held << " of " << repeats << " (" << fixed(100.0 * held / repeats, 0) << " %; p "
             << fixed(f.value("failed_edges_mean_p", 0.0), 2) << ")";
    else
      vtable << "-";
    vtable << " |\n";
  }
  return {headline.str(), vtable.str()};
}

}  // namespace

PipelineConfig defaultPipelineConfig() { return {}; }

PipelineConfig loadPipelineConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw PipelineError(path + ": cannot be read");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw PipelineError(path + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw PipelineError(path + ": the config must be a JSON object");
  onlyKeys(j, {"robots", "training_terrain", "target_terrain", "trials", "robot_trials", "approach_m", "jitter_m", "jitter_deg", "map_model", "calibration_pairs",
               "robot_calibration_pairs", "calibration_fit_turns",
               "calibration_rounds", "tile_m", "seed", "threads", "start_m", "goal_m",
               "lambda", "min_probability", "min_path_probability", "robot_min_path_probability", "validation_pairs",
               "validation_min_distance_m", "repeats", "hidden", "max_depth", "render_width", "render_height", "dataset_frames",
               "refine_rounds", "refine_trials", "refine_pairs"},
           path);
  PipelineConfig c;
  c.robots = get<std::vector<std::string>>(j, "robots", path, c.robots);
  if (j.contains("training_terrain")) c.training = terrainFrom(j["training_terrain"], path + ": training_terrain", c.training);
  if (j.contains("target_terrain")) c.target = terrainFrom(j["target_terrain"], path + ": target_terrain", c.target);
  c.trials = get<long long>(j, "trials", path, c.trials);
  c.robot_trials = get<std::map<std::string, long long>>(j, "robot_trials", path, c.robot_trials);
  c.tile_m = get<double>(j, "tile_m", path, c.tile_m);
  c.approach_m = get<double>(j, "approach_m", path, c.approach_m);
  c.jitter_m = get<double>(j, "jitter_m", path, c.jitter_m);
  c.jitter_deg = get<double>(j, "jitter_deg", path, c.jitter_deg);
  c.map_model = get<std::string>(j, "map_model", path, c.map_model);
  c.calibration_pairs = get<int>(j, "calibration_pairs", path, c.calibration_pairs);
  c.calibration_rounds = get<int>(j, "calibration_rounds", path, c.calibration_rounds);
  c.robot_calibration_pairs = get<std::map<std::string, int>>(j, "robot_calibration_pairs", path, c.robot_calibration_pairs);
  c.calibration_fit_turns = get<bool>(j, "calibration_fit_turns", path, c.calibration_fit_turns);
  c.seed = get<unsigned long long>(j, "seed", path, c.seed);
  c.threads = get<int>(j, "threads", path, c.threads);
  c.start_m = get<std::array<double, 2>>(j, "start_m", path, c.start_m);
  c.goal_m = get<std::array<double, 2>>(j, "goal_m", path, c.goal_m);
  c.lambda = get<double>(j, "lambda", path, c.lambda);
  c.min_probability = get<double>(j, "min_probability", path, c.min_probability);
  c.min_path_probability = get<double>(j, "min_path_probability", path, c.min_path_probability);
  c.robot_min_path_probability =
      get<std::map<std::string, double>>(j, "robot_min_path_probability", path, c.robot_min_path_probability);
  c.validation_pairs = get<int>(j, "validation_pairs", path, c.validation_pairs);
  c.validation_min_distance_m = get<double>(j, "validation_min_distance_m", path, c.validation_min_distance_m);
  c.repeats = get<int>(j, "repeats", path, c.repeats);
  c.hidden = get<int>(j, "hidden", path, c.hidden);
  c.max_depth = get<int>(j, "max_depth", path, c.max_depth);
  c.render_width = get<int>(j, "render_width", path, c.render_width);
  c.render_height = get<int>(j, "render_height", path, c.render_height);
  c.dataset_frames = get<int>(j, "dataset_frames", path, c.dataset_frames);
  c.refine_rounds = get<int>(j, "refine_rounds", path, c.refine_rounds);
  c.refine_trials = get<int>(j, "refine_trials", path, c.refine_trials);
  c.refine_pairs = get<int>(j, "refine_pairs", path, c.refine_pairs);
  auto range = [&](const char* field, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi))
      throw PipelineError(path + ": field '" + field + "' = " + fixed(v, 6) + " is outside [" + fixed(lo, 3) + ", " + fixed(hi, 3) + "]");
  };
  // A per-robot override list: each value in range, and (when the file gives the list) only the run's robots.
  auto rangePerRobot = [&](const std::string& field, const auto& own, double lo, double hi) {
    for (const auto& [robot, v] : own) {
      range((field + "." + robot).c_str(), static_cast<double>(v), lo, hi);
      if (j.contains(field) && std::find(c.robots.begin(), c.robots.end(), robot) == c.robots.end())
        throw PipelineError(path + ": " + field + ": unknown robot '" + robot + "' (not one of the config's robots)");
    }
  };
  if (c.robots.empty()) throw PipelineError(path + ": field 'robots' is empty");
  range("trials", static_cast<double>(c.trials), 1, 1e7);
  rangePerRobot("robot_trials", c.robot_trials, 1, 1e7);
  range("tile_m", c.tile_m, 0.05, 100);
  range("approach_m", c.approach_m, 0, c.tile_m);
  range("jitter_m", c.jitter_m, 0, 0.5 * c.tile_m);
  range("jitter_deg", c.jitter_deg, 0, 180);
  if (c.map_model != "forest" && c.map_model != "mlp" && c.map_model != "tree")
    throw PipelineError(path + ": field 'map_model' must be \"forest\", \"mlp\" or \"tree\", got \"" + c.map_model + "\"");
  range("calibration_pairs", c.calibration_pairs, 0, 100000);
  range("calibration_rounds", c.calibration_rounds, 1, 20);
  rangePerRobot("robot_calibration_pairs", c.robot_calibration_pairs, 0, 100000);
  range("threads", c.threads, 1, 256);
  range("lambda", c.lambda, 0, 1000);
  range("min_probability", c.min_probability, 0, 0.999);
  range("min_path_probability", c.min_path_probability, 0, 1);
  rangePerRobot("robot_min_path_probability", c.robot_min_path_probability, 0, 1);
  range("validation_pairs", c.validation_pairs, 0, 100000);
  range("validation_min_distance_m", c.validation_min_distance_m, 0, 1e6);
  range("repeats", c.repeats, 1, 100000);
  range("hidden", c.hidden, 1, 10000);
  range("max_depth", c.max_depth, 1, 64);
  range("render_width", c.render_width, 16, 4096);
  range("render_height", c.render_height, 16, 4096);
  range("dataset_frames", c.dataset_frames, 0, 1000000);
  range("refine_rounds", c.refine_rounds, 0, 20);
  range("refine_trials", c.refine_trials, 1, 1000000);
  range("refine_pairs", c.refine_pairs, 1, 100000);
  return c;
}

std::string pipelineConfigJson(const PipelineConfig& c) {
  json j{{"robots", c.robots}, {"training_terrain", terrainJson(c.training)}, {"target_terrain", terrainJson(c.target)},
              {"trials", c.trials}, {"robot_trials", c.robot_trials}, {"approach_m", c.approach_m},
              {"jitter_m", c.jitter_m}, {"jitter_deg", c.jitter_deg}, {"map_model", c.map_model},
              {"calibration_pairs", c.calibration_pairs}, {"robot_calibration_pairs", c.robot_calibration_pairs},
              {"calibration_fit_turns", c.calibration_fit_turns},
              {"calibration_rounds", c.calibration_rounds}, {"tile_m", c.tile_m}, {"seed", c.seed}, {"threads", c.threads},
              {"start_m", c.start_m}, {"goal_m", c.goal_m}, {"lambda", c.lambda},
              {"min_probability", c.min_probability}, {"min_path_probability", c.min_path_probability},
              {"robot_min_path_probability", c.robot_min_path_probability},
              {"validation_pairs", c.validation_pairs}, {"validation_min_distance_m", c.validation_min_distance_m},
              {"repeats", c.repeats}, {"hidden", c.hidden},
              {"max_depth", c.max_depth}, {"render_width", c.render_width}, {"render_height", c.render_height},
              {"dataset_frames", c.dataset_frames}};
  // Only when on: a run from before the stage existed keeps its identity (checkOrRecordConfig).
  if (c.refine_rounds > 0) j["refine_rounds"] = c.refine_rounds, j["refine_trials"] = c.refine_trials, j["refine_pairs"] = c.refine_pairs;
  return j.dump(2);
}

namespace {

// Runs named stages, logs each one's wall time and keeps them for the report.
class StageTimer {
 public:
  explicit StageTimer(std::function<void(const std::string&)> log) : log_(std::move(log)) {}
  void run(const std::string& name, const std::function<void()>& fn) {
    const auto t0 = Clock::now();
    fn();
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    timings_.emplace_back(name, s);
    say(name + ": " + fixed(s, 1) + " s");
  }
  void say(const std::string& line) const {
    if (log_) log_(line);
  }
  const std::vector<std::pair<std::string, double>>& timings() const { return timings_; }

 private:
  std::function<void(const std::string&)> log_;
  std::vector<std::pair<std::string, double>> timings_;
};

// A directory holds one pipeline config: a re-run resumes it, another config is refused.
void checkOrRecordConfig(const PipelineConfig& c, const fs::path& root) {
  // Threads change speed, never results: they are not part of the identity.
  json identity = json::parse(pipelineConfigJson(c));
  identity.erase("threads");
  const fs::path config_file = root / "pipeline_config.json";
  if (fs::exists(config_file)) {
    std::ifstream in(config_file);
    json old;
    try {
      old = json::parse(in);
    } catch (const json::exception&) {
      throw PipelineError(config_file.string() + ": corrupt; remove it or choose another directory");
    }
    old.erase("threads");
    // Keys that only add outputs, from a run before they existed: that run goes on with them.
    for (const char* added : {"dataset_frames"})
      if (!old.contains(added)) old[added] = identity[added];
    if (old != identity)
      throw PipelineError(root.string() + " holds a pipeline run with another config; choose another directory (or delete it)");
  }
  writeFileAtomically(config_file.string(), pipelineConfigJson(c) + "\n");
}

json campaignStage(const PipelineConfig& c, const std::string& robot, const fs::path& root, const fs::path& rdir) {
  label::CampaignConfig cc;
  cc.robot = robot;
  cc.terrain_path = c.training.file.empty() ? (root / "training_terrain.tif").string() : c.training.file;
  cc.trials = c.trialsFor(robot);
  cc.seed = c.seed;
  cc.threads = c.threads;
  cc.tile_m = c.tile_m;
  cc.approach_m = c.approach_m;
  cc.jitter_m = c.jitter_m, cc.jitter_deg = c.jitter_deg;
  cc.command = "travsim pipeline";
  const label::CampaignSummary s = label::runCampaign(cc, (rdir / "campaign").string(), true);  // resumes
  json outcomes;
  for (const auto& [o, n] : s.progress.outcomes) outcomes[sim::outcomeName(o)] = n;
  return {{"trials", s.progress.done}, {"outcomes", outcomes}};
}

label::TrainParams trainParams(const PipelineConfig& c, const std::string& kind) {
  label::TrainParams p;
  p.kind = label::parseModelKind(kind);
  p.hidden = c.hidden;
  if (p.kind != label::ModelKind::Forest) p.max_depth = c.max_depth;  // forests keep their depth 8
  p.seed = c.seed;
  p.threads = c.threads;  // splits in parallel: the same numbers with any thread count
  return p;
}

// Trains (or reloads) the MLP, the tree and the forest; returns config.map_model's, which makes the maps.
label::Model modelsStage(const PipelineConfig& c, const fs::path& rdir, json& r) {
  const label::Dataset data = label::loadDataset((rdir / "campaign").string());
  label::Model chosen;
  for (const char* kind : {"mlp", "tree", "forest"}) {
    const fs::path file = rdir / (std::string("model_") + kind + ".json");
    if (!fs::exists(file)) trainAndSave(data, trainParams(c, kind), c.repeats, 0.2, file.string());
    const label::Model m = label::loadModel(file.string());
    const auto metric = [](const label::Metric& x) { return json{{"mean", x.mean}, {"std", x.std}}; };
    r["models"][kind] = {{"accuracy", metric(m.evaluation.accuracy)}, {"sensitivity", metric(m.evaluation.sensitivity)},
                         {"specificity", metric(m.evaluation.specificity)}, {"roc_auc", metric(m.evaluation.auc)}};
    if (kind == c.map_model) chosen = m;
  }
  return chosen;
}

// Failure-driven retraining of the map model on the training terrain (app/refine.h; resumes from its
// rounds; run only with refine_rounds > 0): the last round's model goes on to calibration. The models
// table keeps the campaign's.
label::Model refineStage(const PipelineConfig& c, const std::string& robot, const fs::path& root, const fs::path& rdir,
                         label::Model model, json& r) {
  RefineConfig rc;
  rc.robot = robot;
  rc.terrain_path = c.training.file.empty() ? (root / "training_terrain.tif").string() : c.training.file;
  rc.campaigns = {(rdir / "campaign").string()};
  rc.tile_m = c.tile_m;
  rc.rounds = c.refine_rounds;
  rc.trials_per_round = c.refine_trials;
  rc.paths = pairsConfig(c, c.refine_pairs, c.seed);
  // The rounds plan on raw model outputs, as calibration's first round does: neither bar means there
  // what it means on calibrated maps.
  rc.paths.cost.min_probability = CalibrateConfig{}.first_round_min_p;
  rc.paths.min_path_probability = 0;
  rc.paths.diagnose_failures = false;
  rc.train = trainParams(c, c.map_model);
  try {
    const std::vector<RefineRound> rounds = runRefine(rc, (rdir / "refine").string());
    json rows = json::array();
    for (const RefineRound& k : rounds) {
      if (k.round == 0) continue;
      rows.push_back({{"round", k.round}, {"trials_added", k.trials_added}, {"failures_added", k.failures_added},
                      {"training_rows", k.training_rows}, {"planned", k.training.planned}, {"reached", k.training.reached},
                      {"mean_predicted_p", k.training.mean_predicted_p}, {"transition_ece", k.training.transitions.ece}});
    }
    r["refine"] = rows;
    return label::loadModel(rounds.back().model_path);
  } catch (const PlanInputError& e) {
    r["refine"] = {{"error", e.what()}};  // no pairs to plan: the campaign's model goes on
    return model;
  }
}

// Closed-loop calibration of the map model on the training terrain (the target stays unseen).
// When the replays drove no failure to fit on, the raw model is kept and the report says so.
label::Model calibrateStage(const PipelineConfig& c, const label::Model& model, const terrain::Heightmap& training,
                            const fs::path& rdir, json& r) {
  const int pairs = c.calibrationPairsFor(model.robot);
  if (pairs < 1) return model;
  const fs::path file = rdir / ("model_" + c.map_model + "_calibrated.json");
  const fs::path info = rdir / "calibration.json";
  if (!fs::exists(file) && !fs::exists(info)) {
    CalibrateConfig cc;
    cc.paths = pairsConfig(c, pairs, c.seed + 1000);  // not the validation's pairs
    cc.rounds = c.calibration_rounds;
    cc.fit_turns = c.calibration_fit_turns;
    cc.tile_m = c.tile_m;
    json j;
    try {
      const CalibrateResult cr = calibrateClosedLoop(model, training, "the training terrain", cc);
      label::saveModel(cr.model, file.string());
      writeDrivenTransitionsCsv((rdir / "calibration_rows.csv").string(), cr.driven);
      json rounds = json::array();
      for (const CalibrateRound& k : cr.rounds)
        rounds.push_back({{"round", k.round}, {"planned", k.summary.planned}, {"reached", k.summary.reached},
                          {"mean_predicted_p", k.summary.mean_predicted_p}, {"transitions", k.rows}, {"failed", k.failures}});
      j = {{"method", "power"}, {"a", cr.model.calibration.a}, {"b", cr.model.calibration.b},
           {"k", cr.model.calibration.k}, {"turn_exponent", cr.model.calibration.turn_exponent}, {"transitions", cr.rows},
           {"failed", cr.failures}, {"ece_raw", cr.ece_raw}, {"ece", cr.ece}, {"rounds", rounds}};
    } catch (const label::ModelError& e) {
      j = {{"error", e.what()}};
    } catch (const PlanInputError& e) {
      j = {{"error", e.what()}};
    }
    writeFileAtomically(info.string(), j.dump(2) + "\n");
  }
  std::ifstream in(info);
  r["calibration"] = json::parse(in);
  return fs::exists(file) ? label::loadModel(file.string()) : model;
}

label::TraversabilityMaps mapsStage(const PipelineConfig& c, const label::Model& model, const terrain::Heightmap& target,
                                    const fs::path& rdir) {
  const fs::path file = rdir / "maps.tif";
  label::TraversabilityMaps maps;
  if (fs::exists(file)) {
    maps = label::loadMapsGeoTiff(file.string());
  } else {
    const bool calibrated = !model.calibration.empty();
    maps = mapAndSave(model, "model_" + c.map_model + (calibrated ? "_calibrated" : "") + ".json", target, c.tile_m, file.string());
  }
  if (!fs::exists(rdir / "maps.png")) label::writeMapsPng((rdir / "maps.png").string(), maps, &target);
  return maps;
}

Route pathStage(const PipelineConfig& c, const label::TraversabilityMaps& maps, const fs::path& rdir, json& r) {
  RouteRequest req;
  req.from = {c.start_m[0], c.start_m[1]};
  req.to = {c.goal_m[0], c.goal_m[1]};
  req.cost.lambda = c.lambda;
  req.cost.min_probability = c.min_probability;
  req.min_path_probability = c.minPathProbabilityFor(maps.robot);
  Route route;
  try {
    route = planRoute(maps, req);
  } catch (const PlanInputError& e) {
    r["path_error"] = e.what();
    route.why_not = e.what();
  }
  r["path"] = {{"found", route.found}, {"tiles_crossed", route.tiles.size()}, {"length_m", route.length_m},
               {"cost", route.cost}, {"success_probability", route.success_probability},
               {"best_success_probability", route.best_success_probability}};
  json riskiest = json::array();
  for (const plan::PathTransition& t : plan::riskiestTransitions(route.transitions, 3))
    riskiest.push_back({{"step", t.step}, {"row", t.from.row}, {"col", t.from.col}, {"x_m", t.x_m}, {"y_m", t.y_m},
                        {"dir", terrain::directionName(t.dir)}, {"entry_turn_deg", t.entry_turn_deg}, {"p", t.p}});
  r["path"]["riskiest_transitions"] = riskiest;
  if (route.found) writeRoute((rdir / "path.geojson").string(), maps, route);
  else r["path"]["why_not"] = route.why_not;
  return route;
}

// The demo path driven in MuJoCo; returns the report's replay cell.
std::string replayStage(const PipelineConfig& c, const std::string& robot, const terrain::Heightmap& target,
                        const Route& route, json& r) {
  if (!route.found) return "-";
  plan::ReplayOptions options;
  options.tile_m = c.tile_m;
  const ReplayResult rr = replayRoute(robot, target, route.points, options);
  r["replay"] = {{"reached", rr.reached}, {"outcome", sim::outcomeName(rr.outcome)}, {"failed_leg", rr.failed_leg},
                 {"legs", route.points.size() - 1}, {"time_s", rr.time_s}};
  if (!rr.reached) r["replay"]["fail_x_m"] = rr.fail_x_m, r["replay"]["fail_y_m"] = rr.fail_y_m;
  return rr.reached ? "reached in " + fixed(rr.time_s, 1) + " s"
                    : std::string(sim::outcomeName(rr.outcome)) + " on leg " + std::to_string(rr.failed_leg);
}

void renderStage(const PipelineConfig& c, const std::string& robot, const terrain::Heightmap& target, const Route& route,
                 const fs::path& rdir) {
  const fs::path png = rdir / "scene.png";
  if (fs::exists(png)) return;
  const sim::World world = sim::buildWorld(target, sim::loadRobot(robot));
  sim::DataPtr d = sim::makeData(world);
  const double x = route.found ? route.points.front().x : c.start_m[0];
  const double y = route.found ? route.points.front().y : c.start_m[1];
  const double yaw = route.found && route.points.size() > 1 ? std::atan2(route.points[1].y - y, route.points[1].x - x) : 0.0;
  sim::placeRobot(world, d.get(), x, y, yaw);
  auto ctl = sim::makeController(world);
  sim::settle(world, d.get(), *ctl, 2.0, nullptr);
  sim::Renderer renderer(world, c.render_width, c.render_height, sim::Quality::Figure, c.tile_m);
  sim::writePng(png.string(), renderer.render(d.get(), {}));
}

// One robot's stages, in order; each resumes from its files. Returns the robot's summary.json entry.
struct RobotRun {
  json summary;
  Route route;
  std::string replay_text;
};

RobotRun runRobot(const PipelineConfig& c, const std::string& robot, const fs::path& root, const terrain::Heightmap& training,
                  const terrain::Heightmap& target, StageTimer& stages) {
  const fs::path rdir = root / robot;
  RobotRun run;
  json& r = run.summary;
  r["robot"] = robot;
  stages.run(robot + " campaign", [&] { r["campaign"] = campaignStage(c, robot, root, rdir); });
  label::Model model;
  stages.run(robot + " models", [&] { model = modelsStage(c, rdir, r); });
  if (c.refine_rounds > 0) stages.run(robot + " refine", [&] { model = refineStage(c, robot, root, rdir, model, r); });
  stages.run(robot + " calibrate", [&] { model = calibrateStage(c, model, training, rdir, r); });
  label::TraversabilityMaps maps;
  stages.run(robot + " maps", [&] { maps = mapsStage(c, model, target, rdir); });
  stages.run(robot + " path", [&] { run.route = pathStage(c, maps, rdir, r); });
  stages.run(robot + " replay", [&] { run.replay_text = replayStage(c, robot, target, run.route, r); });
  stages.run(robot + " validate", [&] {
    if (c.validation_pairs >= 1) r["validation"] = validateOnTarget(c, robot, target, maps, rdir / "validation");
  });
  stages.run(robot + " render", [&] { renderStage(c, robot, target, run.route, rdir); });
  return run;
}

// What each robot's closed-loop calibration found on the training terrain.
std::string calibrationTable(const json& robots) {
  std::ostringstream md, notes;
  md << "\n## Calibration (closed loop, training terrain)\n\nEach map value is p' = exp(-(a (-ln p)^k + b)) of the model's P "
        "p, fitted on the transitions driven along replayed paths on the training terrain (app/calibrate.h); a transition "
        "entered turning by n x 45 deg counts as p'^(1 + (E - 1) n), the turn exponent E fitted with it (1: turns cost nothing "
        "beyond the map's entry bands).\n\n"
        "| robot | a | k | b | turn E | transitions driven | failed | ECE raw | ECE calibrated | last round: reached / planned |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  bool any = false;
  for (const json& r : robots) {
    if (!r.contains("calibration")) continue;
    any = true;
    const json& k = r["calibration"];
    md << "| " << r["robot"].get<std::string>() << " | ";
    if (k.contains("error")) {
      md << "none (below) | | | | | | | | |\n";
      notes << "- " << r["robot"].get<std::string>() << ": " << k["error"].get<std::string>() << "\n";
      continue;
    }
    const json& last = k["rounds"].back();
    md << fixed(k["a"].get<double>()) << " | " << fixed(k.value("k", 1.0), 2) << " | " << fixed(k["b"].get<double>(), 4) << " | "
       << fixed(k.value("turn_exponent", 1.0), 2) << " | " << k["transitions"].get<long long>()
       << " | " << k["failed"].get<long long>() << " | " << fixed(k["ece_raw"].get<double>()) << " | "
       << fixed(k["ece"].get<double>()) << " | " << last["reached"].get<int>() << " / " << last["planned"].get<int>() << " |\n";
  }
  if (!notes.str().empty()) md << "\nNot calibrated:\n\n" << notes.str();
  return any ? md.str() : std::string();
}

// Each refine round per robot (refine_rounds > 0): what it added and how the paths that chose the
// trials fared; empty when no robot refined.
std::string refineTable(const json& robots) {
  std::ostringstream md;
  bool any = false;
  md << "\n## Failure-driven retraining (training terrain)\n\nEach round plans seeded pairs on the training terrain "
        "with the current model, drives them, runs the transitions along them as new trials (failures first) and "
        "retrains on everything (app/refine.h); the last round's model is calibrated and makes the maps.\n\n"
        "| robot | round | trials added | of them failed | training rows | paths reached / planned | mean predicted P | "
        "transition ECE |\n|---|---|---|---|---|---|---|---|\n";
  for (const json& r : robots) {
    if (!r.contains("refine")) continue;
    any = true;
    const std::string name = r["robot"].get<std::string>();
    if (r["refine"].is_object()) {
      md << "| " << name << " | - | " << r["refine"].value("error", std::string("not refined")) << " | | | | | |\n";
      continue;
    }
    for (const json& k : r["refine"])
      md << "| " << name << " | " << k["round"].get<int>() << " | " << k["trials_added"].get<long long>() << " | "
         << k["failures_added"].get<long long>() << " | " << k["training_rows"].get<long long>() << " | "
         << k["reached"].get<int>() << " / " << k["planned"].get<int>() << " | " << fixed(k["mean_predicted_p"].get<double>())
         << " | " << fixed(k["transition_ece"].get<double>()) << " |\n";
  }
  return any ? md.str() : std::string();
}

// The first robot's labelled camera frames of the target terrain, from its maps (app/dataset.h), and
// their mosaic; skipped when dataset/dataset.json exists (it is written last).
json datasetStage(const PipelineConfig& c, const terrain::Heightmap& target, const fs::path& root) {
  const std::string robot = c.robots.front();
  const fs::path dir = root / "dataset", meta = dir / "dataset.json";
  json out{{"robot", robot}, {"dir", "dataset"}, {"mosaic", "dataset_mosaic.png"}};
  if (!fs::exists(meta)) {
    DatasetConfig d;
    d.robot = robot, d.frames = c.dataset_frames, d.seed = c.seed, d.threads = c.threads;
    d.width = c.render_width, d.height = c.render_height;
    writeDataset(target, label::loadMapsGeoTiff((root / robot / "maps.tif").string()), d, dir.string());
  }
  if (!fs::exists(root / "dataset_mosaic.png")) writeDatasetMosaic(dir.string(), (root / "dataset_mosaic.png").string());
  std::ifstream in(meta);
  const json m = json::parse(in);
  out["frames"] = m.at("frames");
  out["pixels"] = m.at("pixels");
  return out;
}

std::string datasetSection(const json& d) {
  if (d.is_null()) return {};
  const json& p = d["pixels"];
  const double all = std::max<double>(1, p["traversable"].get<double>() + p["not_traversable"].get<double>() + p["unknown"].get<double>() +
                                             p["sky"].get<double>() + p["robot"].get<double>());
  auto share = [&](const char* k) { return fixed(100 * p[k].get<double>() / all, 1) + " %"; };
  std::ostringstream md;
  md << "\n## Camera dataset\n\n" << d["frames"].get<int>() << " labelled frames of the target terrain from "
     << d["robot"].get<std::string>() << "'s front camera in `dataset/` (`travsim render dataset`: rgb/, depth/ in mm, trav/ classes, "
        "trav_prob/, segment/, frames.jsonl with each camera's intrinsics and pose, dataset.json with the class table): "
        "a pixel is traversable where the robot's map gives P >= 0.5 for leaving its tile away from the camera. Pixels: "
     << "traversable " << share("traversable") << ", not traversable " << share("not_traversable") << ", unknown " << share("unknown")
     << ", sky " << share("sky") << ", robot " << share("robot") << ". Three frames (RGB | classes | depth):\n\n"
     << "![camera dataset](dataset_mosaic.png)\n";
  return md.str();
}

// "bspl5 750, tradr 900" for the robots of the run with their own value in `own`; empty if none.
template <class V, class Show>
std::string robotOverrides(const PipelineConfig& c, const std::map<std::string, V>& own, Show show) {
  std::string out;
  for (const std::string& robot : c.robots)
    if (const auto it = own.find(robot); it != own.end()) out += (out.empty() ? "" : ", ") + robot + " " + show(it->second);
  return out;
}

std::string trialOverrides(const PipelineConfig& c) {  // " (bspl5 750, ...)"
  const std::string o = robotOverrides(c, c.robot_trials, [](long long n) { return std::to_string(n); });
  return o.empty() ? o : " (" + o + ")";
}

// ", paths with P < 0.80 (tradr 0.90) refused"; a per-robot bar shows even where the global one is 0.
std::string pathBarSummary(const PipelineConfig& c) {
  const std::string o = robotOverrides(c, c.robot_min_path_probability, [](double p) { return fixed(p, 2); });
  if (c.min_path_probability > 0)
    return ", paths with P < " + fixed(c.min_path_probability, 2) + (o.empty() ? o : " (" + o + ")") + " refused";
  return o.empty() ? o : ", paths refused below their robot's bar (" + o + "; the others: none)";
}

std::string calibrationOverrides(const PipelineConfig& c) {  // "; bspl5 20, ..."
  const std::string o = robotOverrides(c, c.robot_calibration_pairs, [](int n) { return std::to_string(n); });
  return o.empty() ? o : "; " + o;
}

std::string reportMarkdown(const PipelineConfig& c, const json& robots, const std::string& comparison, const json& dataset,
                           const std::vector<std::pair<std::string, double>>& timings) {
  const auto [headline, vtable] = robotVerdicts(robots, c);
  std::ostringstream md;
  md << "# travsim pipeline report\n\n" << headline << "\n" << c.robots.size() << " robots; training terrain "
     << terrainSummary(c.training) << "; target terrain (held out) " << terrainSummary(c.target) << "; " << c.trials
     << " trials per robot" << trialOverrides(c) << ", seed " << c.seed << ", tiles " << c.tile_m << " m. Path from (" << c.start_m[0] << ", "
     << c.start_m[1] << ") to (" << c.goal_m[0] << ", " << c.goal_m[1] << ") m, cost = distance + " << c.lambda
     << " m x -ln p, edges with p < " << c.min_probability << " impassable"
     << pathBarSummary(c)
     << ". Trials "
     << (c.approach_m > 0 ? "start " + fixed(c.approach_m, 2) + " m behind the tile's centre, heading in at -45, 0 or +45 deg "
                            "(where a replay hands over to the leg) and follow the line between the centres"
                          : std::string("start at rest at the tile's centre facing the neighbour"))
     << "; maps from the " << c.map_model << " model"
     << (c.approach_m > 0 ? ", one value per direction and entry turn (a path weighs each edge with the turn it enters "
                            "it with, and turns at most 45 deg at a tile)"
                          : std::string())
     << (c.calibration_pairs > 0 ? ", calibrated closed-loop on the training terrain (" + std::to_string(c.calibration_rounds) +
                                       " rounds of " + std::to_string(c.calibration_pairs) + " replayed paths" +
                                       calibrationOverrides(c) + (c.calibration_fit_turns ? ", with a turn exponent" : "") + ")"
                                 : std::string())
     << (c.refine_rounds > 0 ? ", retrained first on " + std::to_string(c.refine_rounds) +
                                   (c.refine_rounds == 1 ? " round" : " rounds") + " of up to " +
                                   std::to_string(c.refine_trials) + " trials along " + std::to_string(c.refine_pairs) +
                                   " replayed paths (failure-driven retraining, below)"
                             : std::string())
     << ".\n\n## Models (mean ± std over " << c.repeats
     << " random splits)\n\n| robot | model | accuracy | sensitivity | specificity | ROC AUC | trials (success / all) |\n"
        "|---|---|---|---|---|---|---|\n";
  for (const json& r : robots)
    for (const char* kind : {"mlp", "tree", "forest"}) {
      if (!r["models"].contains(kind)) continue;
      const json& m = r["models"][kind];
      auto pm = [&](const char* k) { return fixed(m[k]["mean"].get<double>()) + " ± " + fixed(m[k]["std"].get<double>()); };
      const json& o = r["campaign"]["outcomes"];
      md << "| " << r["robot"].get<std::string>() << " | " << kind << " | " << pm("accuracy") << " | " << pm("sensitivity")
         << " | " << pm("specificity") << " | " << pm("roc_auc") << " | " << o.value("success", 0) << " / "
         << r["campaign"]["trials"].get<long long>() << " |\n";
    }
  md << "\n## Does each robot reach its goal?\n\nClosed-loop validation on the target terrain: " << c.validation_pairs
     << " seeded start/goal pairs at least " << c.validation_min_distance_m
     << " m apart per robot, planned on the robot's maps and driven in MuJoCo (each robot's `validation/validate.md` lists "
        "every failure).\n\n"
     << vtable << refineTable(robots) << calibrationTable(robots) << "\n## Comparison on the target terrain\n\n" << comparison << "\n![all paths](paths.png)\n\n## Robots\n\n";
  for (const json& r : robots) {
    const std::string robot = r["robot"].get<std::string>();
    md << "### " << robot << "\n\n![" << robot << " scene](" << robot << "/scene.png)\n\n![" << robot << " maps](" << robot
       << "/maps.png)\n\n";
    if (r.contains("validation") && !r["validation"].contains("error"))
      md << "![" << robot << " validation paths](" << robot << "/validation/validate.png)\n\n";
  }
  md << datasetSection(dataset) << "\n";
  md << "## Stage timings (this run)\n\n| stage | wall s |\n|---|---|\n";
  double total = 0;
  for (const auto& [name, s] : timings) md << "| " << name << " | " << fixed(s, 1) << " |\n", total += s;
  md << "| total | " << fixed(total, 1) << " |\n";
  return md.str();
}

// Inline markdown of the report (**bold**, `code`) as HTML, text escaped.
std::string inlineHtml(const std::string& text) {
  std::string out;
  bool bold = false, code = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (!code && ch == '*' && i + 1 < text.size() && text[i + 1] == '*') {
      out += bold ? "</strong>" : "<strong>", bold = !bold, ++i;
    } else if (ch == '`') {
      out += code ? "</code>" : "<code>", code = !code;
    } else if (ch == '<') out += "&lt;";
    else if (ch == '>') out += "&gt;";
    else if (ch == '&') out += "&amp;";
    else out += ch;
  }
  if (code) out += "</code>";
  if (bold) out += "</strong>";
  return out;
}

// The report's markdown as one HTML page, its images beside it (relative paths): headings, lists,
// tables (the first row a header) and images. Sized for a laptop screen; long cells wrap.
std::string markdownToHtml(const std::string& markdown) {
  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset=\"utf-8\">"
          "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>travsim pipeline report</title><style>"
          "body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;line-height:1.4}"
          "table{border-collapse:collapse;font-size:0.9em;margin:0.5em 0}"
          "td,th{border:1px solid #bbb;padding:3px 6px;overflow-wrap:break-word}th{background:#eee}"
          "img{max-width:100%}ul.verdicts li{margin:0.3em 0}</style></head><body>\n";
  std::istringstream lines(markdown);
  enum class Block { None, Table, List } block = Block::None;
  bool header_row = false, first_list = true;
  auto close = [&] {
    if (block == Block::Table) html << "</table>\n";
    if (block == Block::List) html << "</ul>\n";
    block = Block::None;
  };
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("|", 0) == 0) {
      if (line.find("|---") == 0) continue;
      if (block != Block::Table) close(), html << "<table>\n", block = Block::Table, header_row = true;
      const char* cell_tag = header_row ? "th" : "td";
      header_row = false;
      html << "<tr>";
      std::stringstream cells(line.substr(1));
      for (std::string cell; std::getline(cells, cell, '|');)
        html << "<" << cell_tag << ">" << inlineHtml(cell) << "</" << cell_tag << ">";
      html << "</tr>\n";
      continue;
    }
    if (line.rfind("- ", 0) == 0) {
      if (block != Block::List) {
        close();
        html << (first_list ? "<ul class=\"verdicts\">\n" : "<ul>\n");
        block = Block::List, first_list = false;
      }
      html << "<li>" << inlineHtml(line.substr(2)) << "</li>\n";
      continue;
    }
    close();
    if (line.rfind("### ", 0) == 0) html << "<h3>" << inlineHtml(line.substr(4)) << "</h3>\n";
    else if (line.rfind("## ", 0) == 0) html << "<h2>" << inlineHtml(line.substr(3)) << "</h2>\n";
    else if (line.rfind("# ", 0) == 0) html << "<h1>" << inlineHtml(line.substr(2)) << "</h1>\n";
    else if (line.rfind("![", 0) == 0) {
      const auto alt_end = line.find("]("), end = line.rfind(')');
      html << "<p><img src=\"" << line.substr(alt_end + 2, end - alt_end - 2) << "\" alt=\""
           << inlineHtml(line.substr(2, alt_end - 2)) << "\"></p>\n";
    } else if (!line.empty()) html << "<p>" << inlineHtml(line) << "</p>\n";
  }
  close();
  html << "</body></html>\n";
  return html.str();
}

}  // namespace

std::string runPipeline(const PipelineConfig& c, const std::string& dir, const std::function<void(const std::string&)>& log) {
  for (const std::string& r : c.robots) sim::loadRobot(r);  // unknown robots fail before any work
  fs::create_directories(dir);
  const fs::path root(dir);
  checkOrRecordConfig(c, root);
  StageTimer stages(log);

  terrain::Heightmap training, target;
  stages.run("terrains", [&] {
    training = materialise(c.training, (root / "training_terrain.tif").string());
    target = materialise(c.target, (root / "target_terrain.tif").string());
  });

  json robots = json::array();
  std::vector<label::FigurePath> figure_paths;
  std::ostringstream comparison;
  comparison << "| robot | tiles crossed | length (m) | cost | P(success) | planner time (ms) | replay |\n"
                "|---|---|---|---|---|---|---|\n";
  for (const std::string& robot : c.robots) {
    const RobotRun run = runRobot(c, robot, root, training, target, stages);
    const Route& route = run.route;
    if (route.found) {
      label::FigurePath fp;
      fp.label = robot;
      for (const Waypoint& w : route.points) fp.points.push_back({w.x, w.y});
      figure_paths.push_back(std::move(fp));
    }
    const std::string tiles = route.found                           ? std::to_string(route.tiles.size())
                              : route.best_success_probability > 0 ? "refused (safest P " + fixed(route.best_success_probability, 2) + ")"
                                                                   : "no path";
    comparison << "| " << robot << " | " << tiles << " | "
               << fixed(route.length_m, 2) << " | " << fixed(route.cost, 2) << " | " << fixed(route.success_probability)
               << " | " << fixed(route.time_s * 1000, 2) << " | " << run.replay_text << " |\n";
    robots.push_back(run.summary);
  }
  stages.run("figures", [&] { label::writePathsPng((root / "paths.png").string(), target, figure_paths); });
  json dataset;
  if (c.dataset_frames > 0) stages.run("camera dataset", [&] { dataset = datasetStage(c, target, root); });

  // Report: the numbers in summary.json (same seed, same numbers), the story in report.md/html.
  writeFileAtomically((root / "summary.json").string(),
                      json{{"config", json::parse(pipelineConfigJson(c))}, {"robots", robots}, {"dataset", dataset}}.dump(2) + "\n");
  const std::string md = reportMarkdown(c, robots, comparison.str(), dataset, stages.timings());
  writeFileAtomically((root / "report.md").string(), md);
  writeFileAtomically((root / "report.html").string(), markdownToHtml(md));
  stages.say("report: " + (root / "report.md").string() + ", " + (root / "report.html").string());
  return (root / "report.md").string();
}

}  // namespace travsim::app
