// Closed-loop validation as a library call: real MuJoCo replays on real generated terrains.
#include "app/calibrate.h"
#include "app/validate.h"
#include "terrain/terrain.h"
#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace travsim::app {
namespace {

using testing::scratchDir;

// Maps that rate every transition of the terrain's tile grid at p.
label::TraversabilityMaps uniformMaps(const terrain::Heightmap& t, const std::string& robot, float p) {
  label::TraversabilityMaps m;
  m.robot = robot;
  m.tile_m = 0.65;
  const int rows = static_cast<int>(t.geometry.heightM() / m.tile_m), cols = static_cast<int>(t.geometry.widthM() / m.tile_m);
  m.terrain_height_m = t.geometry.heightM();
  m.geometry = terrain::localGeometry(rows, cols, m.tile_m);
  for (int d = 0; d < 8; ++d) {
    m.p[d].resize(rows, cols);
    const auto o = terrain::directionOffset(terrain::kDirections[d]);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        const bool inside = r + o[0] >= 0 && c + o[1] >= 0 && r + o[0] < rows && c + o[1] < cols;
        // Keep the robot off the border tiles: its footprint must stay on the terrain.
        const bool border = r < 1 || c < 1 || r >= rows - 1 || c >= cols - 1 || r + o[0] < 1 || c + o[1] < 1 ||
                            r + o[0] >= rows - 1 || c + o[1] >= cols - 1;
        m.p[d](r, c) = inside && !border ? p : (inside ? 0.0f : std::nanf(""));
      }
  }
  return m;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

terrain::Heightmap flatTerrain(double size_m) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = size_m;
  p.resolution_m = 0.05;
  return terrain::generateTerrain(p);
}

// A wall of height_m across the terrain at x = at_m.
terrain::Heightmap wallTerrain(double size_m, double height_m, double at_m) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Step;
  p.size_x_m = p.size_y_m = size_m;
  p.resolution_m = 0.05;
  p.step_height_m = height_m;
  p.at_m = at_m;
  return terrain::generateTerrain(p);
}

TEST(Validate, PathsPlannedOnFlatGroundAreReachedAndThreadsDoNotChangeTheResult) {
  const terrain::Heightmap flat = flatTerrain(7.8);
  const label::TraversabilityMaps maps = uniformMaps(flat, "summit_xl", 0.99f);
  ValidateConfig cfg;
  cfg.pairs = 4;
  cfg.min_distance_m = 3.0;
  cfg.seed = 7;
  cfg.threads = 1;
  const ValidateResult one = runValidation("summit_xl", flat, maps, cfg);
  cfg.threads = 2;
  const ValidateResult two = runValidation("summit_xl", flat, maps, cfg);
  EXPECT_EQ(one.summary.planned, 4);
  EXPECT_EQ(one.summary.reached, 4) << "a path on flat ground must be driven to the goal";
  for (const PairResult& p : one.pairs) {
    EXPECT_GE(std::hypot(p.goal_m.x - p.start_m.x, p.goal_m.y - p.start_m.y), 3.0);
    EXPECT_NEAR(p.predicted_p, std::pow(0.99, static_cast<double>(p.edge_p.size())), 1e-4);
  }
  const auto d1 = scratchDir("validate_t1"), d2 = scratchDir("validate_t2");
  writeValidation(d1.string(), flat, one, cfg, "flat");
  writeValidation(d2.string(), flat, two, cfg, "flat");
  EXPECT_EQ(slurp((d1 / "pairs.csv").string()), slurp((d2 / "pairs.csv").string()));
  const auto j = nlohmann::json::parse(slurp((d1 / "validate.json").string()));
  EXPECT_EQ(j["reached"], 4);
  EXPECT_NEAR(j["reach_rate"].get<double>(), 1.0, 1e-12);
  EXPECT_TRUE(std::ifstream(d1 / "validate.png").good());
  // Another seed draws other pairs.
  cfg.seed = 8;
  const ValidateResult other = runValidation("summit_xl", flat, maps, cfg);
  bool differs = false;
  for (int k = 0; k < cfg.pairs; ++k)
    differs |= !(other.pairs[k].start == one.pairs[k].start) || !(other.pairs[k].goal == one.pairs[k].goal);
  EXPECT_TRUE(differs);
}

// The closed-loop fit itself runs in the pipeline test (real campaign, real replays).
TEST(Calibrate, RoundsOutsideTheRangeAreAClearError) {
  const terrain::Heightmap t = flatTerrain(6.0);
  CalibrateConfig c;
  c.rounds = 0;
  try {
    calibrateClosedLoop(label::Model{}, t, "flat", c);
    ADD_FAILURE() << "no error";
  } catch (const label::ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("--rounds"), std::string::npos) << e.what();
  }
}

TEST(Validate, AWallTheMapsIgnoreFailsThePathAndSaysWhere) {
  // A 0.6 m wall across the middle, maps that call everything safe: every path must fail at the wall.
  const terrain::Heightmap wall = wallTerrain(7.8, 0.6, 3.9);
  const label::TraversabilityMaps maps = uniformMaps(wall, "summit_xl", 0.99f);
  ValidateConfig cfg;
  cfg.pairs = 6;
  cfg.min_distance_m = 4.5;
  cfg.seed = 3;
  cfg.threads = 2;
  const ValidateResult r = runValidation("summit_xl", wall, maps, cfg);
  int crossing = 0;
  for (const PairResult& q : r.pairs) {
    if (!q.planned) continue;
    const bool crosses = (q.start_m.x < 3.9) != (q.goal_m.x < 3.9);
    crossing += crosses;
    if (crosses && q.start_m.x < 3.9) {  // uphill: the 0.6 m wall stops a summit_xl
      EXPECT_FALSE(q.reached) << "pair " << q.index;
      EXPECT_GE(q.failed_step, 0);
      // The wall fails the transition as a trial too: the maps, not the driving, are wrong here.
      EXPECT_NE(q.trial_outcome, "-") << "pair " << q.index;
      EXPECT_NE(q.trial_outcome, "success") << "pair " << q.index;
      // ... and from every jittered start: no lucky label could have made the wall passable.
      EXPECT_EQ(q.trial_repeats, cfg.trial_repeats) << "pair " << q.index;
      EXPECT_EQ(q.trial_repeats_succeeded, 0) << "pair " << q.index;
    }
    if (q.reached) {
      EXPECT_EQ(q.trial_outcome, "-");
      EXPECT_EQ(q.trial_repeats, 0);
    }
  }
  EXPECT_GT(crossing, 0);
  EXPECT_LT(r.summary.reach_rate, r.summary.mean_predicted_p);
  EXPECT_EQ(r.summary.failures_trial_failed + r.summary.failures_trial_succeeded, r.summary.planned - r.summary.reached);
  EXPECT_GT(r.summary.failures_trial_failed, 0);
  EXPECT_EQ(r.summary.repeat_trials, cfg.trial_repeats * (r.summary.planned - r.summary.reached));
  EXPECT_NEAR(r.summary.failed_edges_mean_p, 0.99, 1e-6);
  const auto dir = scratchDir("validate_wall");
  writeValidation(dir.string(), wall, r, cfg, "wall");
  const std::string md = slurp((dir / "validate.md").string());
  EXPECT_NE(md.find("also fail as the trial that labels the transition"), std::string::npos) << md;
  EXPECT_NE(md.find("jittered repeats succeeded"), std::string::npos) << md;
  EXPECT_NE(slurp((dir / "pairs.csv").string()).find(",entry_turn_deg,trial_outcome,trial_repeats,trial_repeats_succeeded,detail"),
            std::string::npos);
  // Each failed path is counted once under its failing transition; the list says how many it failed.
  const std::vector<FailingTransition> failing = failingTransitions(r.pairs);
  size_t failed_paths = 0;
  for (size_t k = 0; k < failing.size(); ++k) {
    failed_paths += failing[k].pairs.size();
    if (k > 0) {
      EXPECT_GE(failing[k - 1].pairs.size(), failing[k].pairs.size());
    }
    EXPECT_EQ(failing[k].trial_repeats_succeeded, 0);
  }
  EXPECT_EQ(static_cast<int>(failed_paths), r.summary.planned - r.summary.reached);
  EXPECT_EQ(r.summary.failing_transitions, static_cast<int>(failing.size()));
  EXPECT_EQ(r.summary.most_failures_on_one_transition, static_cast<int>(failing.front().pairs.size()));
  EXPECT_NE(md.find("## Failing transitions"), std::string::npos) << md;
  const auto j = nlohmann::json::parse(slurp((dir / "validate.json").string()));
  EXPECT_EQ(j["failing_transitions"].size(), failing.size());
  EXPECT_EQ(j["failures_as_trials"]["distinct_transitions"], r.summary.failing_transitions);
  EXPECT_EQ(j["failures_as_trials"]["repeats"], r.summary.repeat_trials);
  EXPECT_EQ(j["failures_as_trials"]["repeats_succeeded"], 0);
  // The CLI's summary line counts them too: where to look first when a terrain's rate is low.
  terrain::writeHeightmap((dir / "wall.tif").string(), wall);
  label::writeMapsGeoTiff((dir / "maps.tif").string(), maps);
  const auto cli = testing::runTravsim("validate --maps " + (dir / "maps.tif").string() + " --terrain " +
                                       (dir / "wall.tif").string() + " --pairs 6 --min-distance-m 4.5 --seed 3 --threads 2 -o " +
                                       (dir / "cli").string());
  EXPECT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_NE(cli.output.find("; " + std::to_string(r.summary.planned - r.summary.reached) + " failures on " +
                            std::to_string(r.summary.failing_transitions) + " transitions (" +
                            std::to_string(r.summary.most_failures_on_one_transition) + " on one), chance of so few "),
            std::string::npos)
      << cli.output;
  // The repeats are seeded by the pair: one thread writes the same pairs.csv.
  cfg.threads = 1;
  const auto one = scratchDir("validate_wall_1");
  writeValidation(one.string(), wall, runValidation("summit_xl", wall, maps, cfg), cfg, "wall");
  EXPECT_EQ(slurp((one / "pairs.csv").string()), slurp((dir / "pairs.csv").string()));
}

// Failed paths are grouped by the transition they failed on, entered the same way: two paths that
// failed on tile 2,3's N edge entered at +45 deg are one transition, a third entered straight is another.
TEST(Validate, FailedPathsAreGroupedByTheTransitionTheyFailedOn) {
  auto failed = [](int index, double entry_turn_deg, int step) {
    PairResult p;
    p.index = index, p.planned = true, p.reached = false;
    p.tiles = {{3, 2}, {2, 3}, {1, 3}, {0, 3}};
    p.edge_p = {0.99, 0.97 - 0.01 * index, 0.99};
    p.failed_step = step;
    p.entry_turn_rad = entry_turn_deg * M_PI / 180;
    p.trial_outcome = "stuck", p.trial_repeats = 5, p.trial_repeats_succeeded = index;
    return p;
  };
  PairResult reached = failed(1, 0, -1);
  reached.reached = true;
  const std::vector<PairResult> pairs = {failed(4, 45, 1), reached, failed(2, 0, 1), failed(0, 45, 1), failed(3, 0, 0)};
  const std::vector<FailingTransition> t = failingTransitions(pairs);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[0].pairs, (std::vector<int>{0, 4}));  // most failures first, pairs ascending
  EXPECT_EQ(t[0].from.row, 2);
  EXPECT_EQ(t[0].from.col, 3);
  EXPECT_EQ(t[0].dir, "N");
  EXPECT_NEAR(t[0].entry_turn_rad * 180 / M_PI, 45, 1e-9);
  EXPECT_NEAR(t[0].edge_p, 0.93, 1e-12);  // the lowest p any of its pairs was planned with
  EXPECT_EQ(t[0].trial_repeats, 10);
  EXPECT_EQ(t[0].trial_repeats_succeeded, 4);
  EXPECT_EQ(t[1].pairs, (std::vector<int>{2}));  // one failure each: by tile, row 2 before row 3
  EXPECT_FALSE(t[1].first_leg);
  EXPECT_EQ(t[2].pairs, (std::vector<int>{3}));  // tile 3,2 NE, the path's first leg
  EXPECT_TRUE(t[2].first_leg);
  EXPECT_EQ(t[2].dir, "NE");
}

// Several terrains: each one's result is its own run, the pool counts every pair once.
TEST(Validate, SeveralTerrainsArePooledPairByPair) {
  const terrain::Heightmap wall = wallTerrain(5.2, 0.6, 2.6), flat = flatTerrain(5.2);
  ValidateConfig cfg;
  cfg.pairs = 3;
  cfg.min_distance_m = 2.0;
  cfg.seed = 5;
  cfg.threads = 2;
  ValidationSet set;
  set.names = validationNames({"a/held.tif", "b/held.tif", "flat"});
  EXPECT_EQ(set.names, (std::vector<std::string>{"held", "held_2", "flat"}));
  set.names.pop_back();
  set.results.push_back(runValidation("summit_xl", flat, uniformMaps(flat, "summit_xl", 0.99f), cfg));
  set.results.push_back(runValidation("summit_xl", wall, uniformMaps(wall, "summit_xl", 0.99f), cfg));
  set.pooled = poolValidations(set.results);
  const ValidateSummary &a = set.results[0].summary, &b = set.results[1].summary, &all = set.pooled;
  EXPECT_EQ(all.pairs, 6);
  EXPECT_EQ(all.planned, a.planned + b.planned);
  EXPECT_EQ(all.reached, a.reached + b.reached);
  EXPECT_EQ(all.transitions.count, a.transitions.count + b.transitions.count);
  EXPECT_NEAR(all.mean_predicted_p * all.planned, a.mean_predicted_p * a.planned + b.mean_predicted_p * b.planned, 1e-9);
  EXPECT_EQ(all.failures_trial_failed, a.failures_trial_failed + b.failures_trial_failed);
  EXPECT_EQ(all.repeat_trials, a.repeat_trials + b.repeat_trials);
  EXPECT_EQ(all.repeat_trials_succeeded, a.repeat_trials_succeeded + b.repeat_trials_succeeded);

  const auto dir = scratchDir("validate_set");
  writeValidationSet(dir.string(), set, cfg, "two terrains");
  const auto j = nlohmann::json::parse(slurp((dir / "validate.json").string()));
  EXPECT_EQ(j["reached"], all.reached);
  EXPECT_EQ(j["pairs"], 6);
  ASSERT_EQ(j["terrains"].size(), 2u);
  EXPECT_EQ(j["terrains"][1]["name"], "held_2");
  EXPECT_EQ(j["terrains"][1]["planned"], b.planned);
  const std::string md = slurp((dir / "validate.md").string());
  EXPECT_NE(md.find("| [held_2](held_2/validate.md) | 3 | " + std::to_string(b.planned) + " | "), std::string::npos) << md;
  EXPECT_NE(md.find("| **all** | 6 | " + std::to_string(all.planned) + " | " + std::to_string(all.reached) + " | "),
            std::string::npos) << md;

  set.results[1].summary.robot = "asguard";
  EXPECT_THROW(poolValidations(set.results), std::invalid_argument);
  EXPECT_THROW(poolValidations({}), std::invalid_argument);
}

// A terrain's shortfall is read against what its maps predict: the chance of reaching so few if
// every path were reached with its own predicted P.
TEST(Validate, ChanceOfSoFewIsThePoissonBinomialOfThePredictedPathP) {
  auto path = [](int index, double p, bool reached) {
    PairResult r;
    r.index = index, r.planned = true, r.reached = reached, r.predicted_p = p;
    r.tiles = {{2, 2}, {2, 3}};
    r.edge_p = {p};
    r.failed_step = reached ? -1 : 0;
    return r;
  };
  PairResult refused;
  refused.index = 3;  // not planned: no part of the count
  const std::vector<PairResult> pairs = {path(0, 0.5, true), path(1, 0.8, false), path(2, 0.9, false), refused};
  const std::vector<double> pmf = reachedCountDistribution(pairs);
  ASSERT_EQ(pmf.size(), 4u);
  EXPECT_NEAR(pmf[0], 0.5 * 0.2 * 0.1, 1e-12);
  EXPECT_NEAR(pmf[1], 0.5 * 0.2 * 0.1 + 0.5 * 0.8 * 0.1 + 0.5 * 0.2 * 0.9, 1e-12);
  EXPECT_NEAR(pmf[3], 0.5 * 0.8 * 0.9, 1e-12);
  EXPECT_NEAR(pmf[0] + pmf[1] + pmf[2] + pmf[3], 1.0, 1e-12);

  ValidateResult one;
  one.summary.robot = "summit_xl";
  one.pairs = pairs;
  const ValidateSummary s = poolValidations({one});
  EXPECT_EQ(s.reached, 1);
  EXPECT_NEAR(s.chance_of_at_most_reached, pmf[0] + pmf[1], 1e-12);
  EXPECT_NEAR(s.chance_below_reach_bar, pmf[0] + pmf[1] + pmf[2], 1e-12);  // below 90 % of 3: 2 or fewer

  // Ten paths at 0.99 with three failures: far short of the maps; all reached: no shortfall at all.
  std::vector<PairResult> short_pairs, fine_pairs;
  for (int k = 0; k < 10; ++k) short_pairs.push_back(path(k, 0.99, k >= 3)), fine_pairs.push_back(path(k, 0.99, true));
  ValidateResult bad, good;
  bad.summary.robot = good.summary.robot = "summit_xl";
  bad.pairs = short_pairs, good.pairs = fine_pairs;
  bad.summary = poolValidations({bad}), good.summary = poolValidations({good});
  EXPECT_LT(bad.summary.chance_of_at_most_reached, 0.001);
  EXPECT_NEAR(good.summary.chance_of_at_most_reached, 1.0, 1e-12);
  EXPECT_NEAR(good.summary.chance_below_reach_bar, 1 - std::pow(0.99, 10) - 10 * 0.01 * std::pow(0.99, 9), 1e-12);

  ValidationSet set;
  set.names = {"short", "fine"};
  set.results = {bad, good};
  set.pooled = poolValidations(set.results);
  const auto dir = scratchDir("validate_chance");
  ValidateConfig cfg;
  writeValidationSet(dir.string(), set, cfg, "chance");
  const std::string md = slurp((dir / "validate.md").string());
  EXPECT_NE(md.find("1 of 2 terrains with paths are below 90 %"), std::string::npos) << md;
  EXPECT_NE(md.find("Short beyond chance (< 0.01): short (7 of 10, chance < 0.001)."), std::string::npos) << md;
  const auto j = nlohmann::json::parse(slurp((dir / "validate.json").string()));
  EXPECT_NEAR(j["terrains"][1]["chance_of_at_most_reached"].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(j["reach_bar"], kReachBar);
}

TEST(Validate, BadConfigsAndHopelessMapsAreClearErrors) {
  const terrain::Heightmap flat = flatTerrain(5.2);
  const label::TraversabilityMaps maps = uniformMaps(flat, "summit_xl", 0.99f);
  ValidateConfig cfg;
  cfg.pairs = 0;
  EXPECT_THROW(runValidation("summit_xl", flat, maps, cfg), std::invalid_argument);
  cfg.pairs = 2;
  cfg.min_distance_m = 50;  // farther than the terrain is wide
  try {
    runValidation("summit_xl", flat, maps, cfg);
    FAIL() << "expected a PlanInputError";
  } catch (const plan::PlanInputError& e) {
    EXPECT_NE(std::string(e.what()).find("lower --min-distance-m"), std::string::npos) << e.what();
  }
  cfg.min_distance_m = 1;
  EXPECT_THROW(runValidation("asguard", flat, maps, cfg), std::invalid_argument);  // maps of another robot
}

}  // namespace
}  // namespace travsim::app

#include "app/refine.h"
#include "campaign_cache.h"
#include "label/label.h"

namespace travsim::app {
namespace {

TEST(Refine, ARoundAddsExactlyTheTrialsItSaysAndRetrainsOnThem) {
  const std::string base = testing::sharedCampaign("summit_xl", 800);
  const std::string terrain_tif = (std::filesystem::path(base).parent_path() / "mixed.tif").string();
  RefineConfig cfg;
  cfg.robot = "summit_xl";
  cfg.terrain_path = terrain_tif;
  cfg.campaigns = {base};
  cfg.rounds = 1;
  cfg.trials_per_round = 25;
  cfg.paths.pairs = 4;
  cfg.paths.min_distance_m = 4;
  cfg.paths.threads = 2;
  cfg.train.seed = 1;
  const auto dir = scratchDir("refine_round");
  const std::vector<RefineRound> rounds = runRefine(cfg, dir.string());
  ASSERT_EQ(rounds.size(), 2u);
  const RefineRound& r = rounds[1];
  EXPECT_GT(r.trials_added, 0);
  EXPECT_LE(r.trials_added, 25);
  // The round's campaign holds exactly the trials it reports, and the model trained on base + them.
  // (Read from the store: the round's trials alone may be all successes, which no dataset accepts.)
  const auto added = label::TrialStore::open((dir / "round_1" / "campaign" / "trials.sqlite").string()).all();
  std::int64_t added_usable = 0;
  for (const auto& t : added) added_usable += t.outcome != sim::Outcome::SimError;
  const label::Dataset start = label::loadDataset(base);
  EXPECT_EQ(static_cast<std::int64_t>(added.size()), r.trials_added);
  EXPECT_EQ(r.training_rows, static_cast<std::int64_t>(start.x.size()) + added_usable);
  EXPECT_EQ(rounds[0].training_rows, static_cast<std::int64_t>(start.x.size()));
  EXPECT_EQ(label::loadModel(r.model_path).data_rows, r.training_rows);
  const auto j = nlohmann::json::parse(slurp((dir / "refine.json").string()));
  EXPECT_EQ(j["rounds"].size(), 2u);
  EXPECT_EQ(j["rounds"][1]["trials_added"], r.trials_added);
  // Run again: the same round, resumed, adds nothing new and reports the same.
  const std::vector<RefineRound> again = runRefine(cfg, dir.string());
  EXPECT_EQ(again[1].trials_added, r.trials_added);
  EXPECT_EQ(again[1].training_rows, r.training_rows);
}

}  // namespace
}  // namespace travsim::app
