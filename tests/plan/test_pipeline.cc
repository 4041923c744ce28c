// The pipeline end to end on a small config: same seed, same numbers; re-runs skip; bad configs.
#include "app/pipeline.h"
#include "label/label.h"
#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>

namespace travsim {
namespace {

using testing::runTravsim;
using testing::scratchDir;

const char* kSmall = R"({ "robots": ["summit_xl"], "trials": 40, "repeats": 2,
  "training_terrain": {"generator": {"kind": "mixed", "size_m": [7, 7], "seed": 3}},
  "target_terrain": {"generator": {"kind": "mixed", "size_m": [7, 7], "seed": 4}},
  "start_m": [2.3, 2.3], "goal_m": [5.0, 5.0], "min_probability": 0.3, "threads": 2,
  "calibration_pairs": 6, "calibration_rounds": 2, "validation_pairs": 4, "validation_min_distance_m": 3,
  "robot_min_path_probability": {"summit_xl": 0.5},
  "render_width": 96, "render_height": 72 })";

nlohmann::json robotsOf(const std::filesystem::path& dir) {
  std::ifstream in(dir / "summary.json");
  return nlohmann::json::parse(in)["robots"];
}

TEST(Pipeline, SameSeedSameNumbersAndReRunsSkipFinishedStages) {
  const auto dir = scratchDir("pipeline_small");
  std::ofstream(dir / "config.json") << kSmall;
  const std::string config = (dir / "config.json").string();
  // Run A as a library call (what the CLI and the service do), run B through the executable.
  std::vector<std::string> log;
  const std::string report_md = app::runPipeline(app::loadPipelineConfig(config), (dir / "a").string(),
                                                 [&](const std::string& line) { log.push_back(line); });
  EXPECT_EQ(report_md, (dir / "a" / "report.md").string());
  ASSERT_FALSE(log.empty());
  EXPECT_NE(log.front().find("terrains: "), std::string::npos) << log.front();
  auto r = runTravsim("pipeline --config " + config + " --threads 1 -o " + (dir / "b").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto a = robotsOf(dir / "a"), b = robotsOf(dir / "b");
  EXPECT_EQ(a, b);  // campaign outcomes, model metrics, path and replay: identical
  EXPECT_EQ(a[0]["campaign"]["trials"], 40);
  for (const char* f : {"report.md", "report.html", "paths.png", "summit_xl/scene.png", "summit_xl/maps.png",
                        "summit_xl/maps.tif", "summit_xl/model_mlp.json", "summit_xl/model_forest.json",
                        "summit_xl/calibration.json", "summit_xl/campaign/trials.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir / "a" / f)) << f;
  std::ifstream md(dir / "a" / "report.md");
  const std::string report((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(report.find("| summit_xl | mlp |"), std::string::npos);
  EXPECT_NE(report.find("| summit_xl | forest |"), std::string::npos);
  EXPECT_NE(report.find("## Calibration (closed loop, training terrain)"), std::string::npos);
  // The robot's own path bar, not the global one, is what its validation planned with and the report says.
  EXPECT_NE(report.find("paths with P < 0.80 (summit_xl 0.50) refused"), std::string::npos) << report;
  std::ifstream vj(dir / "a" / "summit_xl" / "validation" / "validate.json");
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(vj)["config"]["min_path_probability"].get<double>(), 0.5);
  // The calibration either fitted (and the maps come from the calibrated forest) or says why not.
  ASSERT_TRUE(a[0].contains("calibration"));
  if (!a[0]["calibration"].contains("error")) {
    EXPECT_TRUE(std::filesystem::exists(dir / "a" / "summit_xl" / "model_forest_calibrated.json"));
    EXPECT_GT(a[0]["calibration"]["transitions"].get<int>(), 0);
  }
  EXPECT_NE(report.find("Stage timings"), std::string::npos);
  // The front page's verdict is the validation's count, in words that fit it (one path is not "all 1").
  const int planned = a[0]["validation"]["planned"], reached = a[0]["validation"]["reached"];
  const std::string verdict = planned == 0 ? "no path for any of"
                              : planned == 1 ? (reached ? "reached the goal on its one planned path" : "failed on its one planned path")
                              : reached == planned ? "reached the goal on all " + std::to_string(planned) + " planned paths"
                                                   : "reached the goal on " + std::to_string(reached) + " of " + std::to_string(planned) + " planned paths";
  EXPECT_NE(report.find("**summit_xl**: " + verdict), std::string::npos) << report;
  // A demo path that fails says how, on which leg and where.
  if (a[0].contains("replay") && !a[0]["replay"]["reached"].get<bool>()) {
    const auto& rp = a[0]["replay"];
    char where[160];
    std::snprintf(where, sizeof where, "the demo path failed (%s on leg %d of %d, at (%.1f, %.1f) m)",
                  rp["outcome"].get<std::string>().c_str(), rp["failed_leg"].get<int>(), rp["legs"].get<int>(),
                  rp["fail_x_m"].get<double>(), rp["fail_y_m"].get<double>());
    EXPECT_NE(report.find(where), std::string::npos) << where << "\n" << report;
    EXPECT_EQ(rp["legs"].get<int>() + 1, a[0]["path"]["tiles_crossed"].get<int>());
  }
  r = runTravsim("pipeline --config " + config + " -o " + (dir / "a").string());  // every stage is done
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(robotsOf(dir / "a"), a);
}

// A demo path below the robot's bar is refused, and the front page says where its P went: the safest
// path's three riskiest transitions, lowest first, as summary.json lists them.
TEST(Pipeline, ARefusedDemoPathNamesItsRiskiestTransitions) {
  const auto dir = scratchDir("pipeline_refused");
  std::string config = kSmall;
  const std::string bar = R"("summit_xl": 0.5})";
  config.replace(config.find(bar), bar.size(), R"("summit_xl": 0.995})");
  std::ofstream(dir / "config.json") << config;
  const auto r = runTravsim("pipeline --config " + (dir / "config.json").string() + " -o " + (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto path = robotsOf(dir / "run")[0]["path"];
  ASSERT_FALSE(path["found"].get<bool>()) << path;
  const double best = path["best_success_probability"].get<double>();
  ASSERT_GT(best, 0) << path;
  const auto& worst = path["riskiest_transitions"];
  ASSERT_EQ(worst.size(), 3u) << path;
  for (size_t i = 1; i < worst.size(); ++i) EXPECT_LE(worst[i - 1]["p"].get<double>(), worst[i]["p"].get<double>());
  // No edge is less likely than the whole path.
  EXPECT_GE(worst[0]["p"].get<double>(), best - 1e-12);
  EXPECT_LT(worst[0]["p"].get<double>(), 1.0);
  std::ifstream md(dir / "run" / "report.md");
  const std::string report((std::istreambuf_iterator<char>(md)), {});
  char first[96];
  std::snprintf(first, sizeof first, "its riskiest transitions: %.3f toward %s at (%.1f, %.1f) m, ", worst[0]["p"].get<double>(),
                worst[0]["dir"].get<std::string>().c_str(), worst[0]["x_m"].get<double>(), worst[0]["y_m"].get<double>());
  EXPECT_NE(report.find("the demo path was refused (its safest P "), std::string::npos) << report;
  EXPECT_NE(report.find(first), std::string::npos) << first << "\n" << report;
}

// Failure-driven retraining as a stage: the rounds' trials land in the robot's refine/ folder, the
// last round's model is what gets calibrated, and the report has a row per round.
TEST(Pipeline, RefineRoundsRetrainTheMapModelBeforeItsCalibration) {
  const auto dir = scratchDir("pipeline_refine");
  nlohmann::json config = nlohmann::json::parse(kSmall);
  config["refine_rounds"] = 1, config["refine_trials"] = 12, config["refine_pairs"] = 4;
  std::ofstream(dir / "config.json") << config.dump();
  const app::PipelineConfig c = app::loadPipelineConfig((dir / "config.json").string());
  EXPECT_EQ(c.refine_rounds, 1);
  app::runPipeline(c, (dir / "run").string());
  const auto robots = robotsOf(dir / "run");
  ASSERT_TRUE(robots[0].contains("refine"));
  ASSERT_TRUE(robots[0]["refine"].is_array()) << robots[0]["refine"];
  ASSERT_EQ(robots[0]["refine"].size(), 1u);
  const auto& round = robots[0]["refine"][0];
  EXPECT_EQ(round["round"], 1);
  const auto added = round["trials_added"].get<long long>();
  EXPECT_GE(added, 1);
  EXPECT_LE(added, 12);
  const auto rounds_dir = dir / "run" / "summit_xl" / "refine";
  EXPECT_EQ(label::loadDatasetPart((rounds_dir / "round_1" / "campaign").string()).x.size(), static_cast<size_t>(added));
  EXPECT_EQ(round["training_rows"].get<long long>(), 40 + added);
  std::ifstream md(dir / "run" / "report.md");
  const std::string report((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(report.find("## Failure-driven retraining (training terrain)"), std::string::npos) << report;
  EXPECT_NE(report.find("| summit_xl | 1 | " + std::to_string(added) + " | "), std::string::npos) << report;
  EXPECT_NE(report.find("retrained first on 1 round of up to 12 trials along 4 replayed paths"), std::string::npos);
  std::ifstream pc(dir / "run" / "pipeline_config.json");
  EXPECT_EQ(nlohmann::json::parse(pc)["refine_rounds"], 1);
  // Off (the default), the config file does not name the stage: runs from before it resume unchanged.
  EXPECT_FALSE(nlohmann::json::parse(app::pipelineConfigJson(app::defaultPipelineConfig())).contains("refine_rounds"));
}

TEST(Pipeline, BadConfigsAreExitTwoNamingTheField) {
  const auto dir = scratchDir("pipeline_bad");
  auto expect2 = [&](const std::string& text, const std::string& fragment) {
    std::ofstream(dir / "c.json") << text;
    const auto r = runTravsim("pipeline --config " + (dir / "c.json").string() + " -o " + (dir / "out").string());
    EXPECT_EQ(r.exit_code, 2) << text << "\n" << r.output;
    EXPECT_NE(r.output.find(fragment), std::string::npos) << text << "\n" << r.output;
  };
  expect2("{ \"robots\": [\"summit_xl\"], \"trails\": 5 }", "unknown field 'trails'");
  expect2("{ \"trials\": \"many\" }", "field 'trials' has the wrong type");
  expect2("{ \"trials\": 0 }", "field 'trials'");
  expect2("{ \"refine_rounds\": 21 }", "field 'refine_rounds'");
  expect2("{ \"robots\": [\"hovercraft\"] }", "unknown robot 'hovercraft'");
  expect2("{ \"robot_trials\": {\"bspl5\": 0} }", "field 'robot_trials.bspl5'");
  expect2("{ \"robot_trials\": {\"bspl5\": \"few\"} }", "field 'robot_trials' has the wrong type");
  expect2("{ \"robot_trials\": {\"hovercraft\": 10} }", "robot_trials: unknown robot 'hovercraft'");
  expect2("{ \"robot_calibration_pairs\": {\"bspl5\": -1} }", "field 'robot_calibration_pairs.bspl5'");
  expect2("{ \"robot_calibration_pairs\": {\"hovercraft\": 10} }", "robot_calibration_pairs: unknown robot 'hovercraft'");
  expect2("{ \"robot_min_path_probability\": {\"tradr\": 1.5} }", "field 'robot_min_path_probability.tradr'");
  expect2("{ \"robot_min_path_probability\": {\"hovercraft\": 0.9} }", "robot_min_path_probability: unknown robot 'hovercraft'");
  expect2("{ \"calibration_fit_turns\": \"yes\" }", "field 'calibration_fit_turns' has the wrong type");
  expect2("{ \"training_terrain\": {\"generator\": {\"kind\": \"mixed\", \"size\": 3}} }", "unknown field 'size'");
  expect2("{ not json", "not valid JSON");
  std::ofstream(dir / "ok.json") << kSmall;
  std::filesystem::create_directories(dir / "used");
  std::ofstream(dir / "used" / "pipeline_config.json") << "{\"robots\": [\"asguard\"]}";
  const auto r = runTravsim("pipeline --config " + (dir / "ok.json").string() + " -o " + (dir / "used").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("another config"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace travsim
