// Closed-loop validation: do the paths planned on a robot's maps get driven to the goal?
//
// N seeded start/goal pairs (tile centres on tiles the robot can leave and enter, at least
// min_distance_m apart) are drawn on the terrain; each is planned on the maps and, when a path is
// found, replayed in MuJoCo (plan::replayRoute). The
// answer is the reach rate against the mean predicted path probability, per pair and in bins
// (reliability, Brier score, expected calibration error), and the same for every transition driven.
// Pair k depends only on the seed and k, and every replay starts from a fresh mjData: the same
// numbers with any thread count.
#pragma once

#include "label/calibration.h"
#include "label/maps.h"
#include "plan/route.h"
#include "terrain/heightmap.h"
#include "terrain/raster_io.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace travsim::app {

struct ValidateConfig {
  int pairs = 50;
  double min_distance_m = 8.0;   ///< straight-line distance between start and goal centres
  std::uint64_t seed = 1;
  int threads = 1;
  plan::CostModel cost;
  double min_path_probability = 0;  ///< plan::RouteRequest::min_path_probability
  /// A failed path's failing transition is run as its labelling trial and then this many times more
  /// from starts jittered by +-kRepeatJitterM and +-kRepeatJitterDeg: a one-sample label says little
  /// where 1 mm flips the outcome (2-6 % of a campaign's trials), the repeats' rate says how often
  /// the transition holds. 0: the labelling trial only.
  int trial_repeats = 5;
  /// false: failed paths are not re-run as trials at all (trial_outcome stays "-").
  bool diagnose_failures = true;
};

/// Jitter of the repeated diagnosis trials: far below what the maps resolve (0.05 m cells, 45 deg
/// entries), above the millimetre at which outcomes already flip.
constexpr double kRepeatJitterM = 0.02, kRepeatJitterDeg = 2.0;

/// One start/goal pair, planned and (if a path was found) replayed.
struct PairResult {
  int index = 0;
  plan::Tile start, goal;
  plan::Waypoint start_m, goal_m;
  bool planned = false;
  std::string why_not;  ///< when not planned
  double predicted_p = 0, best_p = 0, length_m = 0;
  std::vector<plan::Tile> tiles;
  std::vector<double> edge_p;
  std::vector<plan::Waypoint> points;  ///< the path driven (terrain local frame)
  bool reached = false;
  std::string outcome = "-", detail;
  int failed_step = -1;  ///< 0-based transition index tiles[k] -> tiles[k + 1] where it failed
  double fail_x_m = 0, fail_y_m = 0, sim_time_s = 0;
  /// A failed path's failing transition run again as a trial entered the way the path entered it
  /// (the turn from the previous leg; the first leg from the centre at rest): "success" says the
  /// path failed in motion where the transition, as trials measure it, holds; a failure says the
  /// map over-rated a transition that trials fail. "-" when the path did not fail.
  std::string trial_outcome = "-";
  double entry_turn_rad = 0;
  int trial_repeats = 0, trial_repeats_succeeded = 0;  ///< the jittered repeats of that trial
};

/// A transition where paths failed, with every pair that failed on it: pairs share corridors, so one
/// over-rated transition fails many of them (traced: 5 of a held-out terrain's 6 failed paths were
/// one tile's NE edge entered 45 deg off, a transition its trial fails 5 times of 5).
struct FailingTransition {
  plan::Tile from;
  std::string dir;             ///< N, NE, ... toward the next tile
  bool first_leg = false;      ///< a path's first transition (from the centre at rest, no entry turn)
  double entry_turn_rad = 0;   ///< the path's turn into it (multiples of 45 deg; 0 on a first leg)
  double edge_p = 0;           ///< the map's p the planner weighed it with (the lowest over its pairs)
  std::vector<int> pairs;      ///< indices of the pairs that failed on it, ascending
  std::string trial_outcome = "-";  ///< its labelling trial's outcome (the same for every pair)
  int trial_repeats = 0, trial_repeats_succeeded = 0;  ///< the jittered repeats, summed over its pairs
};

/// The failed paths' failing transitions, each once: most pairs first, then by tile and direction.
std::vector<FailingTransition> failingTransitions(const std::vector<PairResult>& pairs);

/// How many of the planned paths get reached if each is reached with its predicted P, independently
/// (a Poisson-binomial): element k is the probability of exactly k; size planned + 1.
std::vector<double> reachedCountDistribution(const std::vector<PairResult>& pairs);

/// The share of planned paths issue 19 asks a robot to reach on a terrain.
constexpr double kReachBar = 0.9;
/// Fewer than kReachBar of `planned` paths (none planned: nothing to fall short of).
inline bool belowReachBar(int reached, int planned) { return reached < kReachBar * planned - 1e-9; }
/// A chance as validate writes it: three decimals, or "< 0.001".
std::string chanceText(double chance);

struct ValidateSummary {
  std::string robot;
  int pairs = 0, planned = 0, reached = 0;
  double planned_share = 0;     ///< pairs that got a path at all
  double reach_rate = 0;        ///< reached / planned
  double mean_predicted_p = 0;  ///< over planned pairs
  label::Reliability paths;        ///< predicted path P vs reached, over planned pairs
  label::Reliability transitions;  ///< every transition driven: success up to the failure, the failure
  int failures_trial_failed = 0;     ///< failed paths whose failing transition fails as a trial too
  int failures_trial_succeeded = 0;  ///< ... and those where that trial succeeds (failed in motion)
  /// Over every failure: the jittered repeats of its failing transition, those that succeeded, and
  /// the mean map p of those transitions (what the repeats' success rate is to be read against).
  int repeat_trials = 0, repeat_trials_succeeded = 0;
  double failed_edges_mean_p = 0;
  /// Distinct failing transitions (failingTransitions; pooled: summed over terrains) and the most
  /// failed paths any one of them accounts for.
  int failing_transitions = 0, most_failures_on_one_transition = 0;
  /// Under the maps' own P (reachedCountDistribution): the chance of reaching no more paths than were
  /// reached, and of reaching fewer than kReachBar of them. Small: the terrain did worse than its maps
  /// say beyond chance. Paths sharing a corridor fail together, so outcomes spread wider than this
  /// independent model: read it against 0.01, not 0.05.
  double chance_of_at_most_reached = 1, chance_below_reach_bar = 0;
  double turn_exponent = 1;  ///< what the planner weighed entry turns with (plan::CostModel)
  bool entry_turns = false;  ///< the maps hold a value per entry turn (label::TraversabilityMaps::entry_p)
  double wall_s = 0;
};

struct ValidateResult {
  ValidateSummary summary;
  std::vector<PairResult> pairs;
};

/// Throws plan::PlanInputError when the maps hold no two usable tiles min_distance_m apart, and
/// std::invalid_argument for a bad config.
ValidateResult runValidation(const std::string& robot, const terrain::Heightmap& terrain,
                             const label::TraversabilityMaps& maps, const ValidateConfig& config,
                             const std::function<void(int done, int total)>& progress = {},
                             const std::atomic<bool>* cancel = nullptr);

/// DIR/validate.json, validate.md, pairs.csv, validate.png (paths over the hillshade: reached green,
/// failed red with an X where they failed). Atomic writes.
void writeValidation(const std::string& dir, const terrain::Heightmap& terrain, const ValidateResult& result,
                     const ValidateConfig& config, const std::string& title);

/// What validate.json holds: counts, rates, reliability of paths and transitions, the config.
std::string validationSummaryJson(const ValidateResult& result, const ValidateConfig& config);

/// Validations of one model on several terrains, pooled: a check of a map on ground it never saw
/// wants more pairs than one terrain holds, and its failures cluster where pairs share a corridor.
/// Each terrain's pairs are drawn with the config's seed, so its result is the one a run on that
/// terrain alone gives.
struct ValidationSet {
  std::vector<std::string> names;       ///< one per terrain, unique (validationNames)
  std::vector<ValidateResult> results;  ///< in the order of names
  ValidateSummary pooled;               ///< every terrain's pairs counted together (poolValidations)
};

/// Directory names for terrain files: their stems, made unique with _2, _3, ... in order.
std::vector<std::string> validationNames(const std::vector<std::string>& terrain_paths);

/// One summary over every result's pairs (reliability bins pooled, wall time summed). Throws
/// std::invalid_argument on no results or results of different robots.
ValidateSummary poolValidations(const std::vector<ValidateResult>& results);

/// Validates `model` on each terrain file in turn, its maps computed there (what `validate --model M
/// --terrain A B ...` runs); `robot` empty: the model's. `each` gets every terrain's result with the
/// terrain, to write or print it while the terrain is loaded; `progress` is runValidation's, per terrain.
/// Throws what loadRaster, computeMaps and runValidation throw.
ValidationSet validateOnTerrains(const label::Model& model, const std::string& robot,
                                 const std::vector<std::string>& terrain_paths, const terrain::RasterLoadOptions& load,
                                 double tile_m, const ValidateConfig& config,
                                 const std::function<void(std::size_t index, const terrain::Heightmap&, const ValidateResult&)>& each = {},
                                 const std::function<void(std::size_t index, int done, int total)>& progress = {});

/// DIR/validate.json ("terrains": each name with its summary, and the pooled counts at the top level,
/// as a one-terrain validate.json has them) and DIR/validate.md (a row per terrain and one for all);
/// each terrain's own files are writeValidation's, in DIR/NAME. Atomic writes.
void writeValidationSet(const std::string& dir, const ValidationSet& set, const ValidateConfig& config,
                        const std::string& title);

/// The summary as markdown lines (a table row block used by validate.md and the pipeline's report).
std::string reliabilityTableMarkdown(const label::Reliability& r, const std::string& what);

}  // namespace travsim::app
