#include "app/refine.h"
#include "common/files.h"

#include "label/campaign.h"
#include "label/maps.h"
#include "plan/graph.h"
#include "sim/sim.h"
#include "terrain/features.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <tuple>

namespace fs = std::filesystem;
using nlohmann::json;

namespace travsim::app {
namespace {

std::string fixed(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// The transitions along the replayed paths, most telling first: each failure, then what failed paths
// drove before failing, then the transitions of reached paths. Each once; only placeable ones.
std::vector<label::PlannedTrial> transitionsAlong(const ValidateResult& replays, const sim::World& world,
                                                  const terrain::TileGrid& grid, std::size_t limit) {
  std::vector<label::PlannedTrial> out;
  std::set<std::tuple<int, int, int>> seen;
  auto add = [&](const PairResult& p, std::size_t step) {
    const auto dir = plan::stepDirection(p.tiles[step], p.tiles[step + 1]);
    if (!dir || out.size() >= limit) return;
    const plan::Tile a = p.tiles[step];
    if (!seen.insert({a.row, a.col, static_cast<int>(*dir)}).second) return;
    if (sim::transitionPlaceable(world, grid, a.row, a.col, *dir)) out.push_back({0, a.row, a.col, *dir});
  };
  for (const PairResult& p : replays.pairs)
    if (p.planned && !p.reached && p.failed_step >= 0) add(p, static_cast<std::size_t>(p.failed_step));
  for (const PairResult& p : replays.pairs)
    if (p.planned && !p.reached)
      for (int k = 0; k < p.failed_step; ++k) add(p, static_cast<std::size_t>(k));
  for (const PairResult& p : replays.pairs)
    if (p.planned && p.reached)
      for (std::size_t k = 0; k + 1 < p.tiles.size(); ++k) add(p, k);
  return out;
}

json summaryJson(const ValidateSummary& s) {
  return {{"pairs", s.pairs},         {"planned", s.planned},
          {"reached", s.reached},     {"reach_rate", s.reach_rate},
          {"mean_predicted_p", s.mean_predicted_p}, {"path_ece", s.paths.ece},
          {"transition_ece", s.transitions.ece}};
}

void writeReport(const std::string& dir, const RefineConfig& cfg, const std::vector<RefineRound>& rounds) {
  json rows = json::array();
  std::ostringstream md;
  md << "# Failure-driven retraining: " << cfg.robot << "\n\n"
     << "Each round plans " << cfg.paths.pairs << " seeded pairs on the training terrain (" << cfg.terrain_path
     << ") with the current model, drives them, runs up to " << cfg.trials_per_round
     << " of the transitions along them as new trials (failures first) and retrains on everything."
     << (cfg.check_terrain.empty() ? "" : " The check terrain (" + cfg.check_terrain + ") is never trained on.") << "\n\n"
     << "| round | trials added | of them failed | training rows | training terrain: reached / planned | check terrain: "
        "reached / planned | check: reach rate | check: mean predicted P | check: transition ECE |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const RefineRound& r : rounds) {
    json row{{"round", r.round}, {"trials_added", r.trials_added}, {"failures_added", r.failures_added},
             {"training_rows", r.training_rows}, {"model", r.model_path}};
    if (r.round > 0) row["training_terrain"] = summaryJson(r.training);
    if (r.check) row["check_terrain"] = summaryJson(*r.check);
    rows.push_back(row);
    md << "| " << r.round << " | " << r.trials_added << " | " << r.failures_added << " | " << r.training_rows << " | "
       << (r.round > 0 ? std::to_string(r.training.reached) + " / " + std::to_string(r.training.planned) : "-") << " | ";
    if (r.check)
      md << r.check->reached << " / " << r.check->planned << " | " << fixed(r.check->reach_rate) << " | "
         << fixed(r.check->mean_predicted_p) << " | " << fixed(r.check->transitions.ece) << " |\n";
    else
      md << "- | - | - | - |\n";
  }
  writeFileAtomically((fs::path(dir) / "refine.json").string(),
                               json{{"robot", cfg.robot}, {"seed", cfg.paths.seed}, {"rounds", rows}}.dump(2) + "\n");
  writeFileAtomically((fs::path(dir) / "refine.md").string(), md.str());
}

}  // namespace

std::vector<RefineRound> runRefine(const RefineConfig& cfg, const std::string& dir,
                                   const std::function<void(const std::string&)>& log) {
  auto say = [&](const std::string& line) {
    if (log) log(line);
  };
  if (cfg.rounds < 0 || cfg.rounds > 100) throw label::CampaignError("--rounds must be in [0, 100]");
  if (cfg.trials_per_round < 1) throw label::CampaignError("--trials must be at least 1");
  if (cfg.campaigns.empty()) throw label::CampaignError("refine needs the campaign the first model trains on");
  const terrain::Heightmap training = terrain::loadRaster(cfg.terrain_path, cfg.load);
  std::optional<terrain::Heightmap> check;
  if (!cfg.check_terrain.empty()) check = terrain::loadRaster(cfg.check_terrain, cfg.load);
  const sim::World world = sim::buildWorld(training, sim::loadRobot(cfg.robot));
  const terrain::TileGrid grid = terrain::makeTileGrid(training.geometry, cfg.tile_m);
  fs::create_directories(dir);

  std::vector<label::Dataset> data;
  for (const std::string& c : cfg.campaigns) data.push_back(label::loadDataset(c));
  std::vector<RefineRound> rounds;
  auto trainRound = [&](RefineRound& r, const fs::path& rdir) {
    const label::Dataset all = label::mergeDatasets(data);
    const label::Model model = label::trainModel(all, cfg.train, label::Evaluation{});
    fs::create_directories(rdir);
    r.model_path = (rdir / "model.json").string();
    label::saveModel(model, r.model_path);
    r.training_rows = static_cast<std::int64_t>(all.x.size());
    if (check) {
      ValidateConfig vc = cfg.paths;
      vc.pairs = cfg.check_pairs;
      const ValidateResult v = runValidation(cfg.robot, *check, label::computeMaps(model, *check, cfg.tile_m), vc);
      writeValidation((rdir / "check").string(), *check, v, vc, cfg.robot + " on the check terrain, round " + std::to_string(r.round));
      r.check = v.summary;
      say("round " + std::to_string(r.round) + ": check terrain reached " + std::to_string(v.summary.reached) + " of " +
          std::to_string(v.summary.planned) + " planned paths, mean predicted P " + fixed(v.summary.mean_predicted_p) +
          ", transition ECE " + fixed(v.summary.transitions.ece));
    }
    return model;
  };

  RefineRound start;
  label::Model model = trainRound(start, fs::path(dir) / "round_0");
  rounds.push_back(start);
  for (int k = 1; k <= cfg.rounds; ++k) {
    const fs::path rdir = fs::path(dir) / ("round_" + std::to_string(k));
    RefineRound r;
    r.round = k;
    ValidateConfig vc = cfg.paths;
    vc.seed = cfg.paths.seed + static_cast<std::uint64_t>(k);
    const ValidateResult replays = runValidation(cfg.robot, training, label::computeMaps(model, training, cfg.tile_m), vc);
    writeValidation((rdir / "validation").string(), training, replays, vc, cfg.robot + " on the training terrain, round " + std::to_string(k));
    r.training = replays.summary;
    const std::vector<label::PlannedTrial> chosen =
        transitionsAlong(replays, world, grid, static_cast<std::size_t>(cfg.trials_per_round));
    if (chosen.empty()) {
      say("round " + std::to_string(k) + ": no path to learn from; stopping");
      break;
    }
    label::CampaignConfig cc;
    cc.robot = cfg.robot;
    cc.terrain_path = cfg.terrain_path;
    cc.load = cfg.load;
    cc.tile_m = cfg.tile_m;
    cc.seed = vc.seed;
    // The new trials measure what the base campaign's did: approach trials stay approach trials.
    cc.approach_m = cfg.campaigns.empty() ? 0.0 : label::campaignApproachM(cfg.campaigns.front());
    cc.selection = label::CampaignConfig::Selection::List;
    cc.transitions = chosen;
    cc.threads = cfg.paths.threads;
    cc.command = "travsim refine";
    const label::CampaignSummary cs = label::runCampaign(cc, (rdir / "campaign").string(), true);
    r.trials_added = cs.progress.done;
    for (const auto& [outcome, n] : cs.progress.outcomes)
      if (outcome != sim::Outcome::Success) r.failures_added += n;
    data.push_back(label::loadDatasetPart((rdir / "campaign").string()));  // may be all successes
    say("round " + std::to_string(k) + ": training terrain reached " + std::to_string(r.training.reached) + " of " +
        std::to_string(r.training.planned) + "; " + std::to_string(r.trials_added) + " new trials (" +
        std::to_string(r.failures_added) + " failed)");
    model = trainRound(r, rdir);
    rounds.push_back(r);
    writeReport(dir, cfg, rounds);
  }
  writeReport(dir, cfg, rounds);
  return rounds;
}

}  // namespace travsim::app
