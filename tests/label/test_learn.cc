// Learned models and maps on a real campaign: accuracy, the wall map, round trips, bad inputs.
#include "label/label.h"
#include "sim/trial.h"
#include "terrain/terrain.h"
#include "campaign_cache.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <fstream>


namespace travsim::label {
namespace {

using testing::runTravsim;
using testing::scratchDir;

// One 800-trial summit_xl campaign on a 14 x 14 m mixed terrain, shared with the planning tests.
const std::string& trainingCampaign() {
  static const std::string dir = testing::sharedCampaign("summit_xl", 800);
  return dir;
}

Model quickModel(ModelKind kind) {
  const Dataset data = loadDataset(trainingCampaign());
  TrainParams p;
  p.kind = kind;
  p.max_depth = 5;
  p.seed = 9;
  return trainModel(data, p, evaluateBySplits(data, p, 3, 0.2));
}

TEST(Learn, ModelsPredictHeldOutTrialsWellAboveChance) {
  const Dataset data = loadDataset(trainingCampaign());
  EXPECT_EQ(data.x.size() + data.excluded_sim_error + data.excluded_invalid, 800u);
  const double base_rate = static_cast<double>(data.positives()) / data.x.size();
  for (ModelKind kind : {ModelKind::Mlp, ModelKind::Tree, ModelKind::Forest}) {
    TrainParams p;
    p.kind = kind;
    p.max_depth = 5;
    const Evaluation e = evaluateBySplits(data, p, 5, 0.2);
    EXPECT_GT(e.accuracy.mean, std::max(0.8, base_rate + 0.05)) << modelKindName(kind);
    EXPECT_GT(e.auc.mean, 0.85) << modelKindName(kind);
    EXPECT_GE(e.accuracy.std, 0.0);
  }
}

TEST(Learn, FlatGroundIsPassableAndAWallIsNot) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Step;
  p.size_x_m = p.size_y_m = 10.0;
  p.step_height_m = 0.6;
  p.at_m = 4.55;  // the boundary between tile columns 6 and 7
  const terrain::Heightmap wall = terrain::generateTerrain(p);
  // The MLP is the map model. Tree-like models give a leaf's success fraction, and a leaf that holds
  // the wall also holds smaller steps (p ~ 0.11 for a depth-5 tree, ~0.33 for a depth-5 forest here).
  for (ModelKind kind : {ModelKind::Mlp}) {
    const TraversabilityMaps maps = computeMaps(quickModel(kind), wall, 0.65);
    ASSERT_EQ(maps.geometry.rows, 15);
    for (terrain::Direction d : terrain::kDirections) {
      const auto& band = maps.p[static_cast<int>(d)];
      const auto off = terrain::directionOffset(d);
      for (int r = 0; r < 15; ++r)
        for (int c = 0; c < 15; ++c) {
          const float v = band(r, c);
          if (r + off[0] < 0 || r + off[0] >= 15 || c + off[1] < 0 || c + off[1] >= 15) {
            EXPECT_TRUE(std::isnan(v));  // the neighbour is off the grid
            continue;
          }
          const int to = c + off[1];
          const bool edge_ring = r == 0 || c == 0 || r == 14 || c == 14 || r + off[0] == 0 || to == 0 ||
                                 r + off[0] == 14 || to == 14;
          if (std::isnan(v)) {  // only where the footprint would hang over the terrain's edge
            EXPECT_TRUE(edge_ring) << terrain::directionName(d) << " " << r << "," << c;
            continue;
          }
          if (c == 6 && to == 7) {
            EXPECT_LT(v, 0.1) << modelKindName(kind) << " into the wall " << r << "," << c;
          } else if (c != 6 && c != 7 && to != 6 && to != 7) {
            EXPECT_GT(v, 0.9) << modelKindName(kind) << " flat " << terrain::directionName(d) << " " << r << "," << c;
          }
        }
    }
  }
}

// A campaign of approach trials gives models the entry turn as an input (drawn from each trial's
// seed), and their maps a value per entry. Here only straight-on entries succeed: the maps say so per
// entry, their first eight bands hold the mean, and the GeoTIFF keeps all 32 bands.
TEST(EntryTurns, AnApproachCampaignsModelAndMapsKnowEachEntry) {
  const auto dir = scratchDir("entry_turns");
  terrain::GeneratorParams g;
  g.kind = terrain::TerrainKind::Rough;
  g.size_x_m = g.size_y_m = 6.5;
  g.seed = 5;
  const terrain::Heightmap ground = terrain::generateTerrain(g);
  const terrain::Footprint fp{0.7, 0.6};
  const auto features = terrain::computeAllTransitionFeatures(ground, 0.65, fp);
  std::vector<TrialRecord> trials;
  int turned = 0;
  for (std::uint64_t seed = 1; trials.size() < 1200; ++seed) {
    const auto& f = features[(seed * 7919) % features.size()];
    if (!f.valid) continue;
    TrialRecord t;
    t.id = static_cast<std::int64_t>(trials.size()) + 1;
    t.row = f.row, t.col = f.col, t.dir = f.dir, t.seed = seed, t.features = f.values();
    const bool straight = std::abs(sim::approachTurnFromSeed(seed)) < 0.1;
    turned += !straight;
    t.outcome = straight ? sim::Outcome::Success : sim::Outcome::Stuck;
    trials.push_back(t);
  }
  EXPECT_GT(turned, 700);  // a third of the seeds come in straight on
  const auto approach = dir / "approach", centre = dir / "centre";
  std::filesystem::create_directories(approach);
  std::filesystem::create_directories(centre);
  writeTrialsCsv((approach / "trials.csv").string(), "summit_xl", fp, trials);
  writeTrialsCsv((centre / "trials.csv").string(), "summit_xl", fp, trials);
  std::ofstream((approach / "manifest.json").string()) << R"({"config": {"approach_m": 0.3}})";

  const Dataset with = loadDataset(approach.string()), without = loadDataset(centre.string());
  EXPECT_EQ(with.feature_names, modelFeatureNames(true));
  EXPECT_EQ(without.feature_names, modelFeatureNames(false));
  ASSERT_EQ(with.x.size(), trials.size());
  for (size_t i = 0; i < trials.size(); ++i) {
    ASSERT_EQ(with.x[i].back() == 0, trials[i].outcome == sim::Outcome::Success) << "row " << i;
    // Before the turn: the ground of that entry (terrain's entry_* features of the trial's turn).
    const int steps = static_cast<int>(with.x[i].back());
    const size_t n = with.x[i].size();
    for (int k = 0; k < 3; ++k)
      ASSERT_NEAR(with.x[i][n - 4 + k], trials[i].features[21 + 3 * (steps + 1) + k], 1e-6) << "row " << i;  // CSV digits
  }
  EXPECT_EQ(terrain::featureNames()[21 + 3 * 2 + 2], "entry_p45_rise_m");
  EXPECT_THROW(modelInputs(trials[0].features, trials[0].dir, 2), ModelError);  // no trial turns 90 deg in
  EXPECT_THROW(modelInputs(std::vector<double>(21, 0.0), trials[0].dir, 0), ModelError);  // features of an older version
  TrainParams p;
  p.kind = ModelKind::Tree;  // a forest's random feature subsets would blur the one rule
  p.max_depth = 3;
  p.seed = 3;
  const Model model = trainModel(with, p, evaluateBySplits(with, p, 2, 0.2));
  EXPECT_TRUE(model.knowsEntryTurns());
  EXPECT_FALSE(trainModel(without, p, {}).knowsEntryTurns());

  const TraversabilityMaps maps = computeMaps(model, ground, 0.65);
  ASSERT_TRUE(maps.hasEntries());
  int known = 0;
  for (int d = 0; d < terrain::kDirectionCount; ++d)
    for (int r = 0; r < maps.geometry.rows; ++r)
      for (int c = 0; c < maps.geometry.cols; ++c) {
        const float mean = maps.p[d](r, c);
        if (std::isnan(mean)) continue;
        ++known;
        const float left = maps.entry_p[0][d](r, c), on = maps.entry_p[1][d](r, c), right = maps.entry_p[2][d](r, c);
        EXPECT_GT(on, 0.9f);
        EXPECT_LT(left, 0.1f);
        EXPECT_LT(right, 0.1f);
        EXPECT_NEAR(mean, (left + on + right) / 3, 1e-5);
      }
  EXPECT_GT(known, 300);
  const std::string tif = (dir / "maps.tif").string();
  writeMapsGeoTiff(tif, maps);
  const TraversabilityMaps back = loadMapsGeoTiff(tif);
  ASSERT_TRUE(back.hasEntries());
  for (int e = 0; e < kEntryTurns; ++e)
    for (int d = 0; d < terrain::kDirectionCount; ++d)
      for (int r = 0; r < maps.geometry.rows; ++r)
        for (int c = 0; c < maps.geometry.cols; ++c) {
          const float a = maps.entry_p[e][d](r, c), b = back.entry_p[e][d](r, c);
          ASSERT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << "entry " << e << " dir " << d;
        }
  // A map of a centre-start model stays the 8 bands it was.
  writeMapsGeoTiff(tif, computeMaps(trainModel(without, p, {}), ground, 0.65));
  EXPECT_FALSE(loadMapsGeoTiff(tif).hasEntries());
}

TEST(Learn, ModelFileRoundTripsAndTrainingIsDeterministic) {
  const auto dir = scratchDir("learn_roundtrip");
  const Model a = quickModel(ModelKind::Mlp), b = quickModel(ModelKind::Mlp);
  saveModel(a, (dir / "a.json").string());
  saveModel(b, (dir / "b.json").string());
  std::ifstream fa(dir / "a.json"), fb(dir / "b.json");
  const std::string ta((std::istreambuf_iterator<char>(fa)), {}), tb((std::istreambuf_iterator<char>(fb)), {});
  EXPECT_EQ(ta, tb);
  const Model back = loadModel((dir / "a.json").string());
  const Dataset data = loadDataset(trainingCampaign());
  const std::vector<std::vector<double>> some(data.x.begin(), data.x.begin() + 50);
  EXPECT_EQ(a.predict(some), back.predict(some));
  EXPECT_EQ(back.robot, "summit_xl");
  EXPECT_EQ(back.feature_names, modelFeatureNames());
  EXPECT_DOUBLE_EQ(back.footprint.length_m, 0.73);  // summit_xl's, from the campaign: maps need it
  EXPECT_DOUBLE_EQ(back.footprint.width_m, 0.61);
}

// A bent power calibration survives the model file, and a file whose k is not a positive number is
// refused naming the field (maps from it would be silently wrong).
TEST(Learn, ThePowerCalibrationsExponentRoundTripsAndABadOneIsRefused) {
  const auto dir = scratchDir("learn_calibration_k");
  Model m = quickModel(ModelKind::Mlp);
  m.calibration.fitted = true;
  m.calibration.method = Calibration::Method::Power;
  m.calibration.a = 1.3, m.calibration.b = 0.001, m.calibration.k = 1.9;
  m.calibration_source = "closed_loop";
  const std::string file = (dir / "bent.json").string();
  saveModel(m, file);
  const Model back = loadModel(file);
  EXPECT_DOUBLE_EQ(back.calibration.k, 1.9);
  EXPECT_DOUBLE_EQ(back.calibration.apply(0.95), m.calibration.apply(0.95));
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const std::string key = "\"k\": 1.9";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, key.size(), "\"k\": -2");
  const std::string bad = (dir / "bad_k.json").string();
  std::ofstream(bad) << text;
  try {
    loadModel(bad);
    FAIL() << "a negative k was accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("calibration k"), std::string::npos) << e.what();
  }
}

// Random splits train in parallel threads; each split seeds its own shuffle and OpenCV's RNG, so the
// metrics are the same numbers with one thread or four (and nothing crashes while they run at once).
TEST(Learn, SplitsTrainedInParallelGiveTheSameMetrics) {
  const Dataset data = loadDataset(trainingCampaign());
  for (ModelKind kind : {ModelKind::Mlp, ModelKind::Tree, ModelKind::Forest}) {
    TrainParams p;
    p.kind = kind;
    p.seed = 5;
    p.forest_trees = 10;
    p.threads = 1;
    const Evaluation one = evaluateBySplits(data, p, 8, 0.2);
    p.threads = 4;
    const Evaluation four = evaluateBySplits(data, p, 8, 0.2);
    EXPECT_EQ(one.accuracy.mean, four.accuracy.mean) << modelKindName(kind);
    EXPECT_EQ(one.accuracy.std, four.accuracy.std) << modelKindName(kind);
    EXPECT_EQ(one.auc.mean, four.auc.mean) << modelKindName(kind);
  }
}

TEST(Learn, MapsGeoTiffAndPngThroughTheCli) {
  const auto dir = scratchDir("learn_cli_maps");
  const std::string model = (dir / "m.json").string();
  auto r = runTravsim("train --data " + trainingCampaign() + " --model tree --max-depth 5 --repeats 3 -o " + model);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("accuracy"), std::string::npos);
  const std::string terrain_tif = (dir / "t.tif").string();
  ASSERT_EQ(runTravsim("terrain generate --kind rough --size-m 6.5,3.25 -o " + terrain_tif).exit_code, 0);
  r = runTravsim("map --model " + model + " --terrain " + terrain_tif + " -o " + (dir / "maps.tif").string() +
                 " --png " + (dir / "maps.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TraversabilityMaps maps = loadMapsGeoTiff((dir / "maps.tif").string());
  EXPECT_EQ(maps.geometry.rows, 5);
  EXPECT_EQ(maps.geometry.cols, 10);
  EXPECT_DOUBLE_EQ(maps.geometry.resolution_m, 0.65);
  EXPECT_EQ(maps.robot, "summit_xl");
  EXPECT_TRUE(std::isnan(maps.p[0](0, 3)));   // N of the north row: off the grid
  EXPECT_TRUE(std::isnan(maps.p[0](1, 3)));   // into the north row: summit_xl would hang over the edge
  EXPECT_FALSE(std::isnan(maps.p[0](2, 3)));
  EXPECT_FALSE(std::isnan(maps.p[2](0, 3)));  // along the north row, heading east: it fits
  EXPECT_GT(std::filesystem::file_size(dir / "maps.png"), 1000u);
  r = runTravsim("evaluate --model " + model + " --data " + trainingCampaign() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

TEST(LearnBadInputs, DatasetsAndModelFiles) {
  const auto dir = scratchDir("learn_bad");
  auto expect2 = [](const std::string& args, const std::string& fragment) {
    const auto r = runTravsim(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(fragment), std::string::npos) << args << "\n" << r.output;
  };
  std::string header = "id,robot,footprint_length_m,footprint_width_m,row,col,dir,seed";
  for (const std::string& f : terrain::featureNames()) header += "," + f;
  header += ",outcome\n";
  // A trial row: every feature 0 but the first (height_diff_m), given as text.
  auto row = [](int id, const std::string& dir, const std::string& height_diff, const std::string& outcome) {
    std::string r = std::to_string(id) + ",summit_xl,0.72,0.61,1,1," + dir + ",0," + height_diff;
    for (size_t i = 1; i < terrain::featureNames().size(); ++i) r += ",0";
    return r + "," + outcome + "\n";
  };
  std::ofstream(dir / "empty.csv") << header;
  expect2("train --data " + (dir / "empty.csv").string() + " -o " + (dir / "m.json").string(), "no usable trials");
  std::ofstream(dir / "one_class.csv") << header << row(0, "N", "0", "success") << row(1, "E", "0.1", "success");
  expect2("train --data " + (dir / "one_class.csv").string() + " -o " + (dir / "m.json").string(), "both classes");
  std::ofstream(dir / "columns.csv") << "id,robot,dir,outcome\n0,summit_xl,N,success\n";
  expect2("train --data " + (dir / "columns.csv").string() + " -o " + (dir / "m.json").string(),
          "missing columns: footprint_length_m, footprint_width_m, height_diff_m");
  std::ofstream(dir / "text.csv") << header << row(0, "N", "abc", "success");
  expect2("train --data " + (dir / "text.csv").string() + " -o " + (dir / "m.json").string(),
          "text.csv:2: column 'height_diff_m' is not a number: 'abc'");
  std::ofstream(dir / "footprints.csv") << header << row(0, "N", "0", "success")
                                        << [&] {
                                             std::string r = row(1, "E", "0.1", "stuck");
                                             return r.replace(r.find("0.72"), 4, "0.90");
                                           }();
  expect2("train --data " + (dir / "footprints.csv").string() + " -o " + (dir / "m.json").string(),
          "footprints.csv:3: footprint differs from the first row's");
  expect2("train --data " + (dir / "nothing").string() + " -o " + (dir / "m.json").string(), "no such file");
  expect2("train --data " + trainingCampaign() + " --model svm -o " + (dir / "m.json").string(), "unknown model kind");
  EXPECT_FALSE(std::filesystem::exists(dir / "m.json"));

  std::ofstream(dir / "corrupt.json") << "{ \"format\": \"travsim-model-1\", ";
  expect2("evaluate --model " + (dir / "corrupt.json").string() + " --data " + trainingCampaign(), "corrupted model file");
  std::ofstream(dir / "incomplete.json") << "{ \"format\": \"travsim-model-1\", \"robot\": \"summit_xl\" }";
  expect2("evaluate --model " + (dir / "incomplete.json").string() + " --data " + trainingCampaign(), "incomplete model file");

  Model other = quickModel(ModelKind::Tree);
  other.robot = "asguard";
  saveModel(other, (dir / "asguard.json").string());
  expect2("evaluate --model " + (dir / "asguard.json").string() + " --data " + trainingCampaign(),
          "trained for robot 'asguard'");
  Model resized = quickModel(ModelKind::Tree);
  resized.footprint.length_m += 0.1;  // the robot's model changed since
  saveModel(resized, (dir / "resized.json").string());
  expect2("evaluate --model " + (dir / "resized.json").string() + " --data " + trainingCampaign(), "footprint");
  Model features = quickModel(ModelKind::Tree);
  features.feature_names[0] = "colour";
  saveModel(features, (dir / "features.json").string());
  expect2("evaluate --model " + (dir / "features.json").string() + " --data " + trainingCampaign(), "features differ");
  expect2("map --model " + (dir / "features.json").string() + " --terrain " + trainingCampaign() + "/../mixed.tif -o " +
              (dir / "x.tif").string(),
          "features");
}

}  // namespace
}  // namespace travsim::label

namespace travsim::label {
namespace {

// An over-confident model: outcomes drawn with probability q, predictions pushed toward 0 and 1.
TEST(Calibration, PlattScalingMakesAnOverConfidentModelsEceSmallerOnHeldOutRows) {
  std::mt19937 rng(11);  // test data only
  std::uniform_real_distribution<double> u(0.02, 0.98);
  auto draw = [&](int n, std::vector<double>* p, std::vector<int>* y) {
    for (int i = 0; i < n; ++i) {
      const double q = u(rng);
      y->push_back(std::uniform_real_distribution<double>(0, 1)(rng) < q);
      const double z = 3.0 * std::log(q / (1 - q));
      p->push_back(1 / (1 + std::exp(-z)));
    }
  };
  std::vector<double> fit_p, test_p;
  std::vector<int> fit_y, test_y;
  draw(3000, &fit_p, &fit_y);
  draw(3000, &test_p, &test_y);
  const Calibration c = fitPlatt(fit_p, fit_y);
  ASSERT_FALSE(c.empty());
  EXPECT_NEAR(c.a, 1.0 / 3.0, 0.06);  // undoes the factor 3
  std::vector<double> calibrated;
  for (double p : test_p) calibrated.push_back(c.apply(p));
  const Reliability before = reliability(test_p, test_y), after = reliability(calibrated, test_y);
  EXPECT_GT(before.ece, 0.08);
  EXPECT_LT(after.ece, 0.5 * before.ece);
  EXPECT_LT(after.brier, before.brier);
  // Monotone: the ranking of transitions survives.
  EXPECT_LT(c.apply(0.9), c.apply(0.99));
  EXPECT_LT(c.apply(0.99), c.apply(0.999));
  EXPECT_THROW(fitPlatt({0.5}, {1}), std::invalid_argument);
  EXPECT_THROW(fitPlatt({0.5, 0.6}, {1, 1}), std::invalid_argument);
}

// Closed-loop form: the robot succeeds with q = e^-b p^a (k = 1), the model says p (raw forests: too low).
TEST(Calibration, PowerFitRecoversTheExponentAndKeepsThePlannersRanking) {
  std::mt19937 rng(5);  // test data only
  std::uniform_real_distribution<double> u(0.2, 1.0);
  const double true_a = 0.25, true_b = 0.005;
  auto draw = [&](int n, std::vector<double>* p, std::vector<int>* y) {
    for (int i = 0; i < n; ++i) {
      const double raw = u(rng);
      const double q = std::exp(-(true_a * -std::log(raw) + true_b));
      p->push_back(raw);
      y->push_back(std::uniform_real_distribution<double>(0, 1)(rng) < q);
    }
  };
  std::vector<double> fit_p, test_p;
  std::vector<int> fit_y, test_y;
  draw(6000, &fit_p, &fit_y);
  draw(6000, &test_p, &test_y);
  const Calibration c = fitPower(fit_p, fit_y);
  ASSERT_FALSE(c.empty());
  EXPECT_EQ(c.method, Calibration::Method::Power);
  EXPECT_NEAR(c.a, true_a, 0.05);
  EXPECT_GE(c.b, 0.0);
  EXPECT_LT(c.b, 0.02);
  std::vector<double> calibrated;
  for (double p : test_p) calibrated.push_back(c.apply(p));
  const Reliability before = reliability(test_p, test_y), after = reliability(calibrated, test_y);
  EXPECT_GT(before.ece, 0.1);  // under-confident raw outputs
  EXPECT_LT(after.ece, 0.25 * before.ece);
  // Data linear in -ln p give a hazard exponent of 1: the form only bends where the data do.
  EXPECT_NEAR(c.k, 1.0, 0.15);
  for (double p : {0.3, 0.8, 0.99})
    EXPECT_NEAR(c.apply(p), std::exp(-(c.a * std::pow(-std::log(p), c.k) + c.b)), 1e-12);
  EXPECT_LT(c.apply(0.9), c.apply(0.99));
  EXPECT_THROW(fitPower({0.5, 0.6}, {0, 0}), std::invalid_argument);
}

// What the closed-loop rows of the demo's robots look like (README: Closed-loop validation): raw
// forests that fail 20-30 % where they say 0.6 and almost never where they say 0.97, a hazard
// -ln q = 1.5 (-ln p)^2. A line through -ln p (k = 1) cannot be right at both ends; the fit finds the
// bend and gets the top of the scale, where planned paths live, right to the third decimal.
TEST(Calibration, PowerFitFindsAConvexHazardAndGetsTheTopOfTheScaleRight) {
  std::mt19937 rng(11);  // test data only
  std::uniform_real_distribution<double> u(0.4, 1.0), coin(0, 1);
  const double true_a = 1.5, true_k = 2.0;
  const auto truth = [&](double raw) { return std::exp(-true_a * std::pow(-std::log(raw), true_k)); };
  std::vector<double> p;
  std::vector<int> y;
  for (int i = 0; i < 20000; ++i) {
    const double raw = u(rng);
    p.push_back(raw);
    y.push_back(coin(rng) < truth(raw));
  }
  const Calibration c = fitPower(p, y);
  ASSERT_FALSE(c.empty());
  EXPECT_NEAR(c.k, true_k, 0.25);
  EXPECT_NEAR(c.a, true_a, 0.4);
  for (double raw : {0.9, 0.97, 0.99}) EXPECT_NEAR(c.apply(raw), truth(raw), 0.003) << raw;
  EXPECT_NEAR(c.apply(0.6), truth(0.6), 0.03);
}

// Transitions entered turning fail more often: -ln p' = (a (-ln p) + b)(1 + c k) with k the 45 deg
// steps of the turn; the fit finds c = turn_exponent - 1 and a, and without turns it is 1.
TEST(Calibration, PowerFitWithTurnsRecoversTheTurnExponent) {
  std::mt19937 rng(7);  // test data only
  std::uniform_real_distribution<double> u(0.5, 1.0), coin(0, 1);
  const double true_a = 0.5, true_e = 3.0;
  std::vector<double> p;
  std::vector<int> k, y;
  for (int i = 0; i < 20000; ++i) {
    const double raw = u(rng);
    const int steps = i % 3;
    p.push_back(raw);
    k.push_back(steps);
    y.push_back(coin(rng) < std::pow(raw, true_a * (1 + (true_e - 1) * steps)));
  }
  const Calibration c = fitPowerWithTurns(p, k, y);
  ASSERT_FALSE(c.empty());
  EXPECT_NEAR(c.a, true_a, 0.05);
  EXPECT_NEAR(c.turn_exponent, true_e, 0.3);
  EXPECT_DOUBLE_EQ(fitPower(p, y).turn_exponent, 1.0);
  EXPECT_THROW(fitPowerWithTurns({0.5, 0.6}, {0}, {0, 1}), std::invalid_argument);
}

TEST(Calibration, ReliabilityBinsCountEveryRow) {
  const Reliability r = reliability({0.05, 0.15, 0.95, 0.95, 1.0}, {0, 0, 1, 0, 1}, 10);
  std::int64_t n = 0;
  for (const auto& b : r.bins) n += b.count;
  EXPECT_EQ(n, 5);
  EXPECT_EQ(r.bins[9].count, 3);  // 1.0 falls in the last bin
  EXPECT_NEAR(r.bins[9].observed, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.brier, (0.05 * 0.05 + 0.15 * 0.15 + 0.05 * 0.05 + 0.95 * 0.95 + 0) / 5, 1e-12);
}

}  // namespace
}  // namespace travsim::label
