// Failure-driven retraining: plan paths on the training terrain with the current model, drive them,
// run the transitions along them as new trials (failures first), retrain on everything, repeat.
//
// Why: a campaign samples transitions uniformly, but the planner only ever uses the few it rates
// safest, and that is where the models are over-confident (validate: transitions rated 0.9-1.0 and
// driven succeed 97 % of the time). Trials along planned paths put the labels where the paths go.
// New trials run on the training terrain only, so a check terrain stays unseen by every round.
//
// DIR/round_K/campaign (a campaign of exactly the transitions chosen, resumable), DIR/round_K/model.json,
// DIR/round_K/validation (the training-terrain replays that chose them), DIR/round_K/check (the check
// terrain's validation), DIR/refine.json and DIR/refine.md (one row per round, round 0 = the start).
#pragma once

#include "app/validate.h"
#include "label/learn.h"
#include "terrain/raster_io.h"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace travsim::app {

struct RefineConfig {
  std::string robot;
  std::string terrain_path;            ///< training terrain: new trials run here
  terrain::RasterLoadOptions load;
  std::vector<std::string> campaigns;  ///< the campaign(s) the first model trains on
  double tile_m = 0.65;
  int rounds = 2;
  std::int64_t trials_per_round = 300;  ///< at most this many new trials a round
  ValidateConfig paths;                ///< pairs planned and driven on the training terrain (seed + round)
  label::TrainParams train;
  std::string check_terrain;           ///< optional: validated after every round (never trained on)
  int check_pairs = 30;
};

struct RefineRound {
  int round = 0;
  std::int64_t trials_added = 0, failures_added = 0;  ///< new trials and how many of them failed
  std::int64_t training_rows = 0;
  ValidateSummary training;              ///< the replays that chose this round's trials (round >= 1)
  std::optional<ValidateSummary> check;  ///< the model after this round, on the check terrain
  std::string model_path;
};

/// Runs (or, with its outputs present, continues) the rounds into `dir`. Throws CampaignError,
/// TerrainError, PlanInputError for bad inputs.
std::vector<RefineRound> runRefine(const RefineConfig& config, const std::string& dir,
                                   const std::function<void(const std::string&)>& log = {});

}  // namespace travsim::app
