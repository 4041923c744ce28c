// Pose labels (travsim settle): both methods on ramps of known slope, the two methods against each
// other on rough ground, determinism and resume, and the patch export read back.
#include "label/label.h"
#include "label/pose_map.h"
#include "sim/sim.h"
#include "terrain/terrain.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>

namespace travsim::label {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180;

terrain::Heightmap ramp(double slope_deg) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Ramp;
  p.slope_deg = slope_deg;
  p.size_x_m = 6, p.size_y_m = 4, p.at_m = 0;
  return terrain::generateTerrain(p);
}

// Facing uphill (east, the ramp rises along +x) the robot pitches nose-up by the slope; facing across
// (north) it rolls by it. Both methods, within 0.5 deg.
TEST(Poses, OnARampPitchAndRollEqualTheSlope) {
  for (const char* robot : {"summit_xl", "tradr"}) {
    const sim::RobotSpec spec = sim::loadRobot(robot);
    for (double slope : {5.0, 15.0, 30.0}) {
      const sim::World w = sim::buildWorld(ramp(slope), spec);
      sim::DataPtr d = sim::makeData(w);
      const sim::SupportGeometry support = sim::supportGeometry(w);
      for (const bool physics : {true, false}) {
        auto pose = [&](double yaw) {
          auto controller = sim::makeController(w);
          return physics ? sim::settlePhysics(w, d.get(), *controller, 3.0, 2.0, yaw)
                         : sim::settleQuasiStatic(w, support, 3.0, 2.0, yaw);
        };
        const std::string what = std::string(robot) + (physics ? " physics " : " quasi-static ") + std::to_string(slope) + " deg";
        const sim::PoseResult up = pose(0.0), across = pose(M_PI / 2);
        EXPECT_NEAR(-up.pitch_rad / kDeg, slope, 0.5) << what;
        EXPECT_NEAR(up.roll_rad / kDeg, 0.0, 0.5) << what;
        EXPECT_NEAR(-across.roll_rad / kDeg, slope, 0.5) << what;  // the left (north) side is lower
        EXPECT_NEAR(across.pitch_rad / kDeg, 0.0, 0.5) << what;
        EXPECT_TRUE(up.stable && across.stable) << what;
        EXPECT_GE(up.contacts, 3) << what;
      }
    }
  }
}

std::string roughTerrain(const fs::path& dir) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Rough;
  p.size_x_m = p.size_y_m = 4.0;
  p.seed = 8;
  const std::string path = (dir / "rough.tif").string();
  terrain::writeHeightmap(path, terrain::generateTerrain(p));
  return path;
}

TEST(Poses, QuasiStaticAgreesWithPhysicsOnRoughGroundWithinTwoDegrees) {
  const fs::path dir = testing::scratchDir("poses_rough");
  PoseMapConfig c;
  c.robot = "tradr";
  c.terrain_path = roughTerrain(dir);
  c.stride_m = 0.4;
  c.headings = 4;
  c.threads = 2;
  runPoseMap(c, (dir / "physics.tif").string(), "");
  c.method = PoseMethod::QuasiStatic;
  runPoseMap(c, (dir / "qs.tif").string(), "");
  const auto a = loadPoseCsv((dir / "physics.csv").string()), b = loadPoseCsv((dir / "qs.csv").string());
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 40u);
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].row, b[i].row);
    ASSERT_EQ(a[i].heading_deg, b[i].heading_deg);
    sum += std::pow(a[i].pose.roll_rad - b[i].pose.roll_rad, 2) + std::pow(a[i].pose.pitch_rad - b[i].pose.pitch_rad, 2);
  }
  const double rms_deg = std::sqrt(sum / (2 * a.size())) / kDeg;
  std::cout << "quasi-static vs physics, tradr, " << a.size() << " placements: roll/pitch RMS " << rms_deg << " deg\n";
  EXPECT_LE(rms_deg, 2.0);
}

TEST(Poses, SameMapWithOneOrTwoThreadsAndAResumeAddsNothing) {
  const fs::path dir = testing::scratchDir("poses_threads");
  PoseMapConfig c;
  c.robot = "summit_xl";
  c.terrain_path = roughTerrain(dir);
  c.stride_m = 0.5;
  c.threads = 1;
  runPoseMap(c, (dir / "one.tif").string(), "");
  c.threads = 2;
  const PoseMapSummary two = runPoseMap(c, (dir / "two.tif").string(), "");
  EXPECT_EQ(testing::slurp(dir / "one.csv"), testing::slurp(dir / "two.csv"));
  const PoseMapSummary again = runPoseMap(c, (dir / "two.tif").string(), "");
  EXPECT_EQ(again.resumed, two.samples);
  EXPECT_EQ(testing::slurp(dir / "one.csv"), testing::slurp(dir / "two.csv"));
  c.robot = "tradr";
  EXPECT_THROW(runPoseMap(c, (dir / "two.tif").string(), ""), PoseMapError);  // another robot: refused
  // One heading: 7 bands, one pixel per 0.5 m sample; band 6 is `stable`.
  terrain::RasterLoadOptions band;
  band.band = 6;
  const terrain::Heightmap stable = terrain::loadRaster((dir / "one.tif").string(), band);
  EXPECT_EQ(stable.geometry.rows, 8);
  EXPECT_NEAR(stable.geometry.resolution_m, 0.5, 1e-9);
  band.band = 8;
  EXPECT_THROW(terrain::loadRaster((dir / "one.tif").string(), band), terrain::TerrainError);
}

TEST(Poses, PatchesRoundTripThroughNpy) {
  const fs::path dir = testing::scratchDir("poses_patches");
  const terrain::Heightmap map = ramp(20);
  std::vector<PoseSample> samples(1);
  samples[0].row = 10, samples[0].col = 40, samples[0].x_m = 3.0, samples[0].y_m = 2.0, samples[0].heading_deg = 0;
  samples[0].pose.pitch_rad = -20 * kDeg;
  PatchConfig c;
  c.size_x_m = 2, c.size_y_m = 1, c.resolution_m = 0.1;
  ASSERT_EQ(writePosePatches(map, samples, c, (dir / "out").string()), 1);
  int rows = 0, cols = 0;
  const std::vector<float> patch = readNpy((dir / "out" / "patches" / "r00010_c00040_h000.npy").string(), &rows, &cols);
  EXPECT_EQ(rows, 20);
  EXPECT_EQ(cols, 10);
  // Row 0 is 0.95 m ahead, uphill: 0.95 tan 20 deg above the centre; the last row as far below.
  EXPECT_NEAR(patch[0], 0.95 * std::tan(20 * kDeg), 2e-3);
  EXPECT_NEAR(patch[static_cast<size_t>(rows - 1) * cols], -0.95 * std::tan(20 * kDeg), 2e-3);
  EXPECT_NEAR(patch[0], patch[cols - 1], 1e-4);  // level across the slope
  const std::string header = testing::slurp(dir / "out" / "patches" / "r00010_c00040_h000.npy").substr(0, 80);
  EXPECT_NE(header.find("'descr': '<f4'"), std::string::npos);
  const std::string labels = testing::slurp(dir / "out" / "labels.csv");
  EXPECT_NE(labels.find("patches/r00010_c00040_h000.npy,10,40,3,2,0,0,-20,5,1,"), std::string::npos) << labels;
  EXPECT_EQ(poseClass(-25.1 * kDeg), 0);
  EXPECT_EQ(poseClass(24.9 * kDeg), 9);
  EXPECT_EQ(poseClass(0.1 * kDeg), 5);
}

TEST(Trx4, RunsACampaign) {
  const fs::path dir = testing::scratchDir("trx4_campaign");
  CampaignConfig c;
  c.robot = "trx4";
  c.terrain_path = roughTerrain(dir);
  c.trials = 12;
  c.threads = 2;
  const CampaignSummary s = runCampaign(c, (dir / "c").string(), false);
  EXPECT_EQ(s.progress.done, 12);
  EXPECT_GT(s.progress.outcomes.count(sim::Outcome::Success) ? s.progress.outcomes.at(sim::Outcome::Success) : 0, 6);
}

}  // namespace
}  // namespace travsim::label

namespace travsim::label {
namespace {

TEST(PoseCli, SettleAndPatchesFromTheCommandLineWithClearErrors) {
  const std::filesystem::path dir = testing::scratchDir("poses_cli");
  const std::string t = roughTerrain(dir);
  auto r = testing::runTravsim("settle --robot summit_xl --terrain '" + t + "' --stride-m 1 --method quasi-static -o '" +
                               (dir / "p.tif").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("stable"), std::string::npos);
  r = testing::runTravsim("patches --terrain '" + t + "' --poses '" + (dir / "p.tif").string() + "' --size-m 1,1 -o '" +
                          (dir / "patches").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(testing::slurp(dir / "patches" / "labels.csv").find("file,row,col"), 0u);
  for (const auto& [args, text] : std::vector<std::pair<std::string, std::string>>{
           {"settle --robot summit_xl --terrain '" + t + "' --headings 3 -o '" + (dir / "x.tif").string() + "'", "--headings must be 1, 4 or 8"},
           {"settle --robot summit_xl --terrain '" + t + "' --method guess -o '" + (dir / "x.tif").string() + "'", "--method must be"},
           {"settle --robot summit_xl --terrain '" + t + "' --stride-m 0.001 -o '" + (dir / "x.tif").string() + "'", "--stride-m"},
           {"settle --robot summit_xl --terrain '" + (dir / "none.tif").string() + "' -o '" + (dir / "x.tif").string() + "'", "none.tif"},
           {"patches --terrain '" + t + "' -o '" + (dir / "y").string() + "'", "exactly one of --poses and --campaign"},
           {"patches --terrain '" + t + "' --poses '" + (dir / "none.csv").string() + "' -o '" + (dir / "y").string() + "'", "none.csv"}}) {
    r = testing::runTravsim(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(text), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace travsim::label
