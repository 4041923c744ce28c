// The travsim executable end to end: real files, real exit codes.
#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace travsim {
namespace {

using testing::runTravsim;
using testing::scratchDir;

using testing::slurp;

void expectBadInput(const std::string& args, const std::string& fragment) {
  const auto r = runTravsim(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
  EXPECT_NE(r.output.find(fragment), std::string::npos) << args << "\n" << r.output;
  EXPECT_EQ(r.output.find("terminate"), std::string::npos) << r.output;
}

TEST(Cli, HelpOnEveryLevelAndVersion) {
  for (const char* args : {"--help", "terrain --help", "terrain generate --help", "terrain info --help",
                           "terrain features --help", "terrain labels --help", "terrain convert --help",
                           "robots --help", "envelope --help", "trial --help", "campaign --help", "export --help",
                           "merge --help", "world --help"}) {
    const auto r = runTravsim(args);
    EXPECT_EQ(r.exit_code, 0) << args;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << args;
  }
  EXPECT_NE(runTravsim("terrain generate --help").output.find("course"), std::string::npos);
  const auto v = runTravsim("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.output.rfind("travsim ", 0), 0u);
}

TEST(Cli, GenerateInfoFeaturesLabelsConvert) {
  const auto dir = scratchDir("cli_pipeline");
  const std::string tif = (dir / "ramp.tif").string();
  auto r = runTravsim("terrain generate --kind ramp --slope-deg 20 --size-m 4,3 --resolution-m 0.05 "
                      "--seed 3 --preview " + (dir / "ramp.png").string() + " -o " + tif);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GT(std::filesystem::file_size(dir / "ramp.png"), 1000u);

  r = runTravsim("terrain info --json " + tif);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto info = nlohmann::json::parse(r.output);
  EXPECT_EQ(info["rows"], 60);
  EXPECT_EQ(info["cols"], 80);
  EXPECT_DOUBLE_EQ(info["resolution_m"].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ(info["width_m"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(info["nan_fraction"].get<double>(), 0.0);
  EXPECT_NEAR(info["max_m"].get<double>(), 3.975 * std::tan(20 * M_PI / 180), 1e-4);
  EXPECT_EQ(info["crs"], "local");
  EXPECT_NE(info["metadata"]["TRAVSIM_GENERATOR"].get<std::string>().find("slope_deg=20"),
            std::string::npos);

  const auto csv = dir / "features.csv";
  r = runTravsim("terrain features " + tif + " --tile-m 0.65 -o " + csv.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string text = slurp(csv);
  EXPECT_EQ(text.rfind("row,col,dir,height_diff_m,slope_rad,roughness_m,max_height_m", 0), 0u);
  std::istringstream lines(text);
  std::string line;
  int rows = -1;
  while (std::getline(lines, line)) ++rows;
  // 4 x 6 tiles; interior transitions: E/W 4*5*2, N/S 3*6*2, diagonals 3*5*4
  EXPECT_EQ(rows, 40 + 36 + 60);
  EXPECT_NE(r.output.find("one tile 0.65 x 0.65 m footprint"), std::string::npos) << r.output;
  r = runTravsim("terrain features " + tif + " --robot asguard -o " + csv.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("asguard's 0.9 x 0.43 m footprint"), std::string::npos) << r.output;
  EXPECT_NE(slurp(csv).find(",footprint_start_pitch_rad,"), std::string::npos);

  r = runTravsim("terrain labels " + tif + " -o " + (dir / "labels.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("traversable 100 %"), std::string::npos) << r.output;

  r = runTravsim("terrain convert " + tif + " " + (dir / "coarse.tif").string() + " --resolution-m 0.1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto coarse = nlohmann::json::parse(runTravsim("terrain info --json " + (dir / "coarse.tif").string()).output);
  EXPECT_EQ(coarse["rows"], 30);
  EXPECT_EQ(coarse["cols"], 40);
}

TEST(Cli, SameCommandSameBytes) {
  const auto dir = scratchDir("cli_determinism");
  for (const char* name : {"a.tif", "b.tif"}) {
    ASSERT_EQ(runTravsim("terrain generate --kind rocks --seed 11 --size-m 3,3 -o " + (dir / name).string())
                  .exit_code,
              0);
  }
  EXPECT_EQ(slurp(dir / "a.tif"), slurp(dir / "b.tif"));
}

TEST(Cli, BadUsageIsExitTwoWithOneMessage) {
  const auto dir = scratchDir("cli_bad");
  const std::string out = (dir / "x.tif").string();
  expectBadInput("fly", "fly");
  expectBadInput("terrain generate --kind ramp --bogus 1 -o " + out, "--bogus");
  expectBadInput("terrain generate --kind ramp", "--output");
  expectBadInput("terrain generate --kind ramp --slope-deg abc -o " + out, "abc");
  expectBadInput("terrain generate --kind mountain -o " + out, "unknown terrain kind 'mountain'");
  expectBadInput("terrain generate --kind step --slope-deg 10 -o " + out, "--slope-deg does not apply");
  expectBadInput("terrain generate --kind flat --size-m 100000,100000 --resolution-m 1 -o " + out,
                 "over the limit");
  expectBadInput("terrain generate --kind flat --size-m 10 -o " + out, "--size-m expects");
  expectBadInput("terrain generate --kind flat --resolution-m 0 -o " + out, "resolution");
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Cli, BadTerrainFilesAreExitTwo) {
  const auto dir = scratchDir("cli_badfiles");
  expectBadInput("terrain info " + (dir / "missing.tif").string(), "no such file");
  expectBadInput("terrain info " + dir.string(), "is a directory");
  std::ofstream(dir / "note.txt") << "hello\n";
  expectBadInput("terrain info " + (dir / "note.txt").string(), "not a raster");
  const std::string tif = (dir / "flat.tif").string();
  ASSERT_EQ(runTravsim("terrain generate --kind flat --size-m 2,2 -o " + tif).exit_code, 0);
  expectBadInput("terrain features " + tif + " --tile-m 0 -o " + (dir / "f.csv").string(), "tile size");
  expectBadInput("terrain features " + tif + " --tile-m 5 -o " + (dir / "f.csv").string(), "larger than");
  expectBadInput("terrain features " + tif + " --footprint-m 0,0.4 -o " + (dir / "f.csv").string(),
                 "--footprint-m: each side must be in (0, 20] m");
  expectBadInput("terrain features " + tif + " --footprint-m 0.9 -o " + (dir / "f.csv").string(), "two numbers");
  expectBadInput("terrain features " + tif + " --robot nosuchbot -o " + (dir / "f.csv").string(), "nosuchbot");
  expectBadInput("terrain labels " + tif + " --traversable-rad 1 --untraversable-rad 0.5 -o " +
                     (dir / "l.tif").string(),
                 "thresholds");
  EXPECT_FALSE(std::filesystem::exists(dir / "f.csv"));
}

}  // namespace
}  // namespace travsim

namespace travsim {
namespace {

TEST(CliSim, RobotsListsTheBuiltIns) {
  const auto r = testing::runTravsim("robots --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto robots = nlohmann::json::parse(r.output);
  std::set<std::string> names;
  for (const auto& robot : robots) {
    names.insert(robot["name"].get<std::string>());
    EXPECT_GT(robot["nominal_speed_mps"].get<double>(), 0.0);
  }
  EXPECT_TRUE(names.count("summit_xl") && names.count("asguard") && names.count("asguard_coop"));
  EXPECT_EQ(testing::runTravsim("robots").exit_code, 0);
}

TEST(CliSim, SingleEnvelopeProbeAsJson) {
  const auto r = testing::runTravsim("envelope --robot summit_xl --family step --value 0.1 --json 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto probe = nlohmann::json::parse(r.output);
  EXPECT_EQ(probe["outcome"], "success");
  EXPECT_EQ(probe["family"], "step");
}

TEST(CliSim, TradrFlippersHeldFlatFailTheStepTheyClimbInAuto) {
  auto r = testing::runTravsim("envelope --robot tradr --flippers flat --family step --value 0.2 --json 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(r.output)["outcome"], "stuck");
  r = testing::runTravsim("envelope --robot tradr --family step --value 0.2 --json 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(r.output)["outcome"], "success");
  r = testing::runTravsim("envelope --robot tradr --flippers fly --family step --value 0.2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("auto, approach, climb, descend, flat"), std::string::npos) << r.output;
  r = testing::runTravsim("envelope --robot summit_xl --flippers flat");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("has no flippers"), std::string::npos) << r.output;
}

// bspl5 at a 1.5 rad/s yaw limit rolls over turning on the spot: the envelope says so in
// words and JSON null, not "nan".
TEST(CliSim, AnEnvelopeWhoseTurnTipsTheRobotSaysSo) {
  const auto dir = testing::scratchDir("cli_tipping_turn");
  const auto robots = testing::runTravsim("robots --json");
  ASSERT_EQ(robots.exit_code, 0) << robots.output;
  std::string bspl5;
  for (const auto& robot : nlohmann::json::parse(robots.output))
    if (robot["name"] == "bspl5") bspl5 = robot["model_dir"].get<std::string>();
  ASSERT_FALSE(bspl5.empty());
  std::filesystem::copy(bspl5, dir / "bspl5", std::filesystem::copy_options::recursive |
                                                                        std::filesystem::copy_options::overwrite_existing);
  std::string sidecar = testing::slurp(dir / "bspl5" / "robot.json");
  const std::string limit = "\"max_yaw_rate_radps\": 0.8";
  ASSERT_NE(sidecar.find(limit), std::string::npos);
  sidecar.replace(sidecar.find(limit), limit.size(), "\"max_yaw_rate_radps\": 1.5");
  std::ofstream(dir / "bspl5" / "robot.json") << sidecar;
  const auto r = testing::runTravsim("envelope --robot " + (dir / "bspl5").string() + " -o " + (dir / "env.json").string() +
                                     " 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("turn none (it tipped or the simulation failed turning on the spot)"), std::string::npos) << r.output;
  EXPECT_TRUE(nlohmann::json::parse(testing::slurp(dir / "env.json"))["turn_rate_radps"].is_null());
}

TEST(CliSim, BadRobotInputIsExitTwo) {
  auto r = testing::runTravsim("envelope --robot hovercraft");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown robot 'hovercraft'"), std::string::npos) << r.output;
  r = testing::runTravsim("envelope --robot summit_xl --family swim --value 1");
  EXPECT_EQ(r.exit_code, 2);
  r = testing::runTravsim("envelope --robot summit_xl --value 1");
  EXPECT_EQ(r.exit_code, 2);
  const auto dir = testing::scratchDir("cli_bad_robot");
  std::ofstream(dir / "robot.json") << "{\"name\": 3}";
  r = testing::runTravsim("envelope --robot " + dir.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("'name' must be a string"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace travsim

namespace travsim {
namespace {

TEST(CliRender, SceneMapsPathsAndTrialAndReplayFrames) {
  const auto dir = testing::scratchDir("cli_render");
  const std::string tif = (dir / "bumps.tif").string();
  ASSERT_EQ(testing::runTravsim("terrain generate --kind bumps --size-m 5,5 --seed 2 -o " + tif).exit_code, 0);
  for (const char* camera : {"chase", "top", "side"}) {
    const auto r = testing::runTravsim("render scene --robot asguard --terrain " + tif + " --tile 3,3 --dir E --camera " +
                                       camera + " --width 160 --height 120 --quality fast -o " +
                                       (dir / (std::string(camera) + ".png")).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_GT(std::filesystem::file_size(dir / (std::string(camera) + ".png")), 500u);
  }
  auto r = testing::runTravsim("render scene --robot asguard --terrain " + tif + " --camera fisheye -o " + (dir / "x.png").string());
  EXPECT_EQ(r.exit_code, 2);
  std::ofstream(dir / "p.geojson") << R"({"type":"LineString","coordinates":[[1,1],[4,4]]})";
  r = testing::runTravsim("render paths --terrain " + tif + " " + (dir / "p.geojson").string() + " --labels a,b -o " +
                          (dir / "paths.png").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;  // two labels for one path
  r = testing::runTravsim("render paths --terrain " + tif + " " + (dir / "p.geojson").string() + " -o " +
                          (dir / "paths.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = testing::runTravsim("trial --robot asguard --terrain " + tif + " --tile 3,3 --dir E --frames " +
                          (dir / "frames").string() + " --fps 5 --width 96 --height 72 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "frame_00000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "frame_00003.png"));
  // A replay records its settle and drive as well, and recording changes none of its numbers.
  auto timeLine = [](const std::string& out) {
    const size_t at = out.find("\"time_s\"");
    return at == std::string::npos ? std::string() : out.substr(at, out.find('\n', at) - at);
  };
  const std::string replay = "replay --robot asguard --terrain " + tif + " --path " + (dir / "p.geojson").string() + " --json";
  const auto plain = testing::runTravsim(replay);
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  r = testing::runTravsim(replay + " --frames " + (dir / "replay_frames").string() + " --fps 2 --width 96 --height 72");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(timeLine(plain.output).empty()) << plain.output;
  EXPECT_EQ(timeLine(r.output), timeLine(plain.output));
  EXPECT_NE(r.output.find("replay: "), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "replay_frames" / "frame_00000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "replay_frames" / "frame_00004.png"));
}

}  // namespace
}  // namespace travsim
