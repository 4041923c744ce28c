// The main job: for each robot, a campaign on a training terrain, MLP and tree models, maps of a
// target terrain, a planned path replayed in simulation, renders; then the comparison table and a
// report (report.md, report.html, summary.json) that a person reads instead of the logs.
//
// Stages write their outputs atomically and are skipped when their output exists, so an interrupted
// run continues where it stopped (campaigns resume trial by trial). DIR/pipeline_config.json records
// the config; a DIR made with another config is refused.
#pragma once

#include "common/errors.h"

#include <array>
#include <functional>
#include <optional>
#include <stdexcept>
#include <map>
#include <string>
#include <vector>

namespace travsim::app {

/// Bad pipeline config (unknown key, wrong type, value out of range), naming the field: exit code 2.
class PipelineError : public InputError {
 public:
  using InputError::InputError;
};

struct TerrainSource {
  std::string file;  ///< a raster, or empty for the generator below
  std::string kind = "mixed";
  std::array<double, 2> size_m{20, 20};
  double resolution_m = 0.05;
  unsigned long long seed = 1;
};

struct PipelineConfig {
  std::vector<std::string> robots{"summit_xl", "asguard", "asguard_coop", "tradr", "bspl5"};
  TerrainSource training{{}, "mixed", {20, 20}, 0.05, 1};
  TerrainSource target{{}, "mixed", {20, 20}, 0.05, 2};
  /// 1,500, not 2,000: approach trials take 1.5-2.5 x a centre trial's simulated time (they start
  /// 0.3 m further back and many turn), and the demo must stay within 15 min on 2 cores (1,500:
  /// 14 m 02 s from a fresh clone; 1,000: 9 m 23 s, but maps that refused 95 of 100 pairs).
  long long trials = 1500;
  /// Per-robot trial counts that replace `trials`. asguard_coop: 500; its trials cost 2-3 x a
  /// summit_xl's (750 were 76 s of a 16 m 46 s demo) and it got no held-out path at edges >= 0.9 with
  /// 750 either. bspl5 has the default since its gait runs 35 x real time: with 1,500 (68 s of
  /// campaign, 750: 34 s) sixteen held-out terrains got 219 paths, 208 reached (0.950, predicted
  /// 0.934), against 168 and 163 (0.970, 0.928) with 750 (README, Closed-loop validation).
  std::map<std::string, long long> robot_trials{{"asguard_coop", 500}};
  long long trialsFor(const std::string& robot) const {
    const auto it = robot_trials.find(robot);
    return it == robot_trials.end() ? trials : it->second;
  }
  /// Approach trials (sim/trial.h): start this far behind the tile's centre, as a replay hands over
  /// to the leg (its 0.3 m waypoint radius). 0: trials from the tile's centre.
  double approach_m = 0.3;
  /// Seeded start jitter of every campaign trial (sim/trial.h: x and y each within +-jitter_m, heading
  /// within +-jitter_deg), so trials see the offsets a path follower drives with. 0: none.
  double jitter_m = 0, jitter_deg = 0;
  double tile_m = 0.65;
  unsigned long long seed = 1;
  int threads = 2;
  std::array<double, 2> start_m{2, 2}, goal_m{10, 18};
  /// lambda in m per nat (plan/graph.h); 0.9 on calibrated maps: an edge the robot fails one time in ten
  /// in motion is not worth a path through it (measured: README, Closed-loop validation).
  double lambda = 10.0, min_probability = 0.9;
  /// Paths below this P are refused. 0.8: on maps with entry turns, 2 x 100 held-out pairs were reached
  /// 75 of 75 (summit_xl), 78 of 82 (asguard) and 38 of 47 (tradr) times, against 80 of 85, 90 of 110 and
  /// 59 of 77 at 0.7 (README, Closed-loop validation); most pairs are refused, and the report says so.
  double min_path_probability = 0.8;
  /// Per-robot bars that replace it: tradr, bspl5 and asguard_coop 0.9. At 0.8 their calibrated maps
  /// promised what they reached, 87-88 % on four held-out terrains (the coop 87 % on six), below the
  /// 90 % a path should be driven; at 0.9 they reached 96 %, 90 % and 90 %, serving a third to a half as
  /// many pairs. asguard 0.95: on twelve held-out terrains it reached 90.5 % at 0.8 (four terrains
  /// below 90 %), 93 % at 0.9 and 97 % at 0.95 (every terrain >= 90.9 %, 42 % of pairs served
  /// against 53 %); four more terrains confirmed it (README, Closed-loop validation).
  std::map<std::string, double> robot_min_path_probability{
      {"tradr", 0.9}, {"bspl5", 0.9}, {"asguard_coop", 0.9}, {"asguard", 0.95}};
  double minPathProbabilityFor(const std::string& robot) const {
    const auto it = robot_min_path_probability.find(robot);
    return it == robot_min_path_probability.end() ? min_path_probability : it->second;
  }
  /// The model the maps come from: "forest" (vote shares: no 1.0 from extrapolation), "mlp" or "tree".
  std::string map_model = "forest";
  /// Closed-loop calibration on the training terrain (app/calibrate.h): pairs a round, rounds; 0 pairs: none.
  int calibration_pairs = 40, calibration_rounds = 3;
  /// Per-robot pairs a round that replace `calibration_pairs`: asguard_coop 20 (its paths take long to
  /// drive). With 10 (13-19 replayed paths) its fit swung with any change of the forest: the turn
  /// exponent fell 4.9 -> 1 and 2 x 100 held-out pairs got 40 paths, 22 reached; with 20: 0 / 1; with 40
  /// (2026-12-18) sixteen held-out terrains got 60 paths, 58 reached, against 72 / 67 with 20. Not
  /// tradr with fewer: with 30 its turn exponent came out 1 and 2 x 100 held-out pairs were reached
  /// 47 / 63 at a predicted 0.86, against 54 / 66 with 40. bspl5 has the default since its faster gait
  /// (30 until then): with 30 its fit (8 failures in 889 transitions) came out a 0.43, with 40 a 0.17
  /// (7 in 1,184; 60: 0.17 again), and sixteen held-out terrains got 352 paths, 333 reached (0.946,
  /// predicted 0.938), against 219 / 208 (0.950, 0.934), for 8 s more of the demo.
  std::map<std::string, int> robot_calibration_pairs{{"asguard_coop", 20}};
  /// Fit how much harder a transition entered turning is (CalibrateConfig::fit_turns). On: with maps
  /// per entry turn, the bend k and slowing into corners, 2 x 100 held-out pairs were reached 75 / 78,
  /// 111 / 118, 54 / 66 (summit_xl, asguard, tradr; gaps -0.03, -0.01, +0.04) against 78 / 80, 87 / 91,
  /// 40 / 54 (-0.04, -0.04, +0.12) without (README, Closed-loop validation).
  bool calibration_fit_turns = true;
  int calibrationPairsFor(const std::string& robot) const {  // calibration_pairs 0: no robot is calibrated
    if (calibration_pairs < 1) return 0;
    const auto it = robot_calibration_pairs.find(robot);
    return it == robot_calibration_pairs.end() ? calibration_pairs : it->second;
  }
  /// Failure-driven retraining (app/refine.h) of the map model on the training terrain before its
  /// calibration: rounds (0: none, the default), new trials a round at most, pairs planned a round.
  /// Off by default: on tradr, 2 x 300 trials gave sixteen held-out terrains 440 / 491 (0.896,
  /// predicted 0.949) against 379 / 413 (0.918, 0.952) without, for about 80 s of the demo (README).
  int refine_rounds = 0, refine_trials = 300, refine_pairs = 40;
  int validation_pairs = 20;                    ///< closed-loop validation on the target terrain
  double validation_min_distance_m = 8.0;
  /// Random splits behind the models' metrics (the saved model trains on every row either way): 30,
  /// not 100, saved 30 s of the demo and moves no map.
  int repeats = 30, hidden = 10, max_depth = 5;
  int render_width = 640, render_height = 480;
  /// Labelled camera frames (app/dataset.h) of the target terrain from the first robot's maps, at the
  /// render size; 0: none. 100 take about 7 s on 2 cores.
  int dataset_frames = 100;
};

/// The built-in default (above), as documented in the README.
PipelineConfig defaultPipelineConfig();
/// Reads and validates a JSON config; missing keys keep their defaults. Throws PipelineError.
PipelineConfig loadPipelineConfig(const std::string& path);
/// The config as JSON text (what pipeline_config.json holds).
std::string pipelineConfigJson(const PipelineConfig& c);

/// Runs (or continues) the pipeline into `dir`; `log` receives one line per stage. Returns the
/// path of report.md.
std::string runPipeline(const PipelineConfig& config, const std::string& dir,
                        const std::function<void(const std::string&)>& log = {});

}  // namespace travsim::app
