// Campaigns end to end: determinism across threads, crash safety under kill -9, shards, bad inputs.
#include "label/label.h"
#include "terrain/terrain.h"
#include "test_util.h"

#include "common/units.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include <iostream>

#include <chrono>
#include <csignal>
#include <fstream>
#include <sstream>
#include <thread>

#include <sys/mount.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

namespace travsim::label {
namespace {

using testing::runTravsim;
using testing::scratchDir;

using testing::slurp;

// A small mixed terrain where successes and failures are both common.
const std::string& mixedTerrain() {
  static const std::string path = [] {
    // One per test process: ctest runs tests of this file in parallel processes, and a shared folder
    // was wiped by one while another read it.
    const auto dir = scratchDir("campaign_terrain_" + std::to_string(::getpid()));
    terrain::GeneratorParams p;
    p.kind = terrain::TerrainKind::Mixed;
    p.size_x_m = p.size_y_m = 7.0;
    p.seed = 3;
    const std::string out = (dir / "mixed.tif").string();
    terrain::writeHeightmap(out, terrain::generateTerrain(p));
    return out;
  }();
  return path;
}

CampaignConfig smallConfig(int threads, std::int64_t trials = 24) {
  CampaignConfig c;
  c.robot = "summit_xl";
  c.terrain_path = mixedTerrain();
  c.trials = trials;
  c.seed = 11;
  c.threads = threads;
  return c;
}

std::string csvOf(const std::string& dir) { return slurp(std::filesystem::path(dir) / "trials.csv"); }

TEST(Campaign, SameResultsOnOneAndTwoThreads) {
  const auto dir = scratchDir("campaign_threads");
  const auto one = runCampaign(smallConfig(1), (dir / "t1").string(), false);
  const auto two = runCampaign(smallConfig(2), (dir / "t2").string(), false);
  EXPECT_EQ(one.progress.done, 24);
  EXPECT_EQ(two.progress.done, 24);
  const std::string a = csvOf((dir / "t1").string()), b = csvOf((dir / "t2").string());
  EXPECT_EQ(a, b);  // every outcome and metric, to 9 significant digits
  const auto ra = TrialStore::open((dir / "t1" / "trials.sqlite").string()).all();
  const auto rb = TrialStore::open((dir / "t2" / "trials.sqlite").string()).all();
  ASSERT_EQ(ra.size(), rb.size());
  for (size_t i = 0; i < ra.size(); ++i) {  // and bit for bit in the store
    EXPECT_EQ(ra[i].end_x_m, rb[i].end_x_m);
    EXPECT_EQ(ra[i].mean_power_w, rb[i].mean_power_w);
    EXPECT_EQ(ra[i].steps, rb[i].steps);
  }
  // Both classes appear on this terrain, and the features travel with the outcomes.
  EXPECT_NE(a.find(",success,"), std::string::npos);
  EXPECT_TRUE(a.find(",tipped,") != std::string::npos || a.find(",stuck,") != std::string::npos);
  EXPECT_EQ(ra[0].features.size(), terrain::featureNames().size());
  // The footprint features are summit_xl's: the footprint is recorded with them.
  EXPECT_EQ(TrialStore::open((dir / "t1" / "trials.sqlite").string()).footprint().length_m, 0.73);
  EXPECT_NE(a.find("\n0,summit_xl,0.73,0.61,"), std::string::npos) << a.substr(0, 400);
  const std::string manifest = slurp(dir / "t1" / "manifest.json");
  EXPECT_NE(manifest.find("\"seed\": 11"), std::string::npos);
  EXPECT_NE(manifest.find("robot_hash"), std::string::npos);
  EXPECT_NE(manifest.find("terrain_hash"), std::string::npos);
}

pid_t spawnTravsim(const std::vector<std::string>& args, const std::string& log = "/dev/null") {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(TRAVSIM_EXE));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int null_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    dup2(null_fd, 1), dup2(null_fd, 2);
    execv(TRAVSIM_EXE, argv.data());
    _exit(127);
  }
  return pid;
}

TEST(Campaign, SurvivesKillNineAtFiveMomentsAndResumesToTheSameResult) {
  const auto dir = scratchDir("campaign_kill");
  const std::string ref = (dir / "reference").string(), crashed = (dir / "crashed").string();
  const std::vector<std::string> common{"campaign", "--robot", "summit_xl", "--terrain", mixedTerrain(),
                                        "--trials", "150", "--seed", "5", "--threads", "2"};
  auto args = [&](const std::string& out, bool resume) {
    std::vector<std::string> a = common;
    a.insert(a.end(), {"-o", out});
    if (resume) a.push_back("--resume");
    return a;
  };
  int status = 0;
  waitpid(spawnTravsim(args(ref, false)), &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);

  // Kill moments chosen by progress, not by clock (machines and parallel ctest differ in speed): each
  // run is killed once the store holds at least the next threshold, mid-batch, wherever it is. The
  // last threshold leaves more than one commit batch (32 trials) to go, so the run cannot finish first.
  const std::int64_t kill_at[] = {15, 40, 60, 80, 100};
  std::int64_t last_count = 0;
  for (int k = 0; k < 5; ++k) {
    const std::string log = (dir / ("run" + std::to_string(k + 1) + ".log")).string();
    const pid_t pid = spawnTravsim(args(crashed, k > 0), log);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(15));
      if (!std::filesystem::exists(crashed + "/trials.sqlite")) continue;
      if (TrialStore::open(crashed + "/trials.sqlite").count() >= kill_at[k]) break;
    }
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "run " << k + 1 << " ended before it was killed (exit "
                                     << (WIFEXITED(status) ? WEXITSTATUS(status) : -1) << "): " << slurp(log);
    const auto n = TrialStore::open(crashed + "/trials.sqlite").count();
    EXPECT_GE(n, last_count) << "a kill lost committed trials";
    std::cout << "killed run " << k + 1 << " with " << n << " trials committed\n";
    last_count = n;
  }
  EXPECT_LT(last_count, 150) << "the campaign finished before the last kill; kills came too late";
  waitpid(spawnTravsim(args(crashed, true)), &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);

  const auto store = TrialStore::open(crashed + "/trials.sqlite");
  const auto ids = store.finishedIds();
  EXPECT_EQ(store.count(), 150);
  EXPECT_EQ(ids.size(), 150u);
  EXPECT_EQ(*ids.begin(), 0);
  EXPECT_EQ(*ids.rbegin(), 149);
  EXPECT_EQ(csvOf(crashed), csvOf(ref));
}

TEST(Campaign, ShardsMergeIntoTheWholeCampaign) {
  const auto dir = scratchDir("campaign_shards");
  runCampaign(smallConfig(2, 20), (dir / "whole").string(), false);
  CampaignConfig s1 = smallConfig(1, 20), s2 = smallConfig(1, 20);
  s1.shard_index = 0, s1.shard_count = 2;
  s2.shard_index = 1, s2.shard_count = 2;
  EXPECT_EQ(runCampaign(s1, (dir / "s1").string(), false).progress.total, 10);
  EXPECT_EQ(runCampaign(s2, (dir / "s2").string(), false).progress.total, 10);
  EXPECT_EQ(mergeCampaigns({(dir / "s1").string(), (dir / "s2").string()}, (dir / "merged").string()), 20);
  EXPECT_EQ(csvOf((dir / "merged").string()), csvOf((dir / "whole").string()));

  EXPECT_THROW(mergeCampaigns({(dir / "s1").string(), (dir / "s1").string()}, (dir / "twice").string()),
               CampaignError);
  CampaignConfig other = smallConfig(1, 20);
  other.seed = 12, other.shard_index = 1, other.shard_count = 2;
  runCampaign(other, (dir / "other").string(), false);
  try {
    mergeCampaigns({(dir / "s1").string(), (dir / "other").string()}, (dir / "mixed").string());
    FAIL() << "merged shards of different campaigns";
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos) << e.what();
  }
  // The merged store resumes as the whole plan: nothing left to do.
  EXPECT_EQ(runCampaign(smallConfig(2, 20), (dir / "merged").string(), true).progress.resumed, 20);
}

TEST(Campaign, ResumeRefusesAnotherCampaignAndReRunRefusesWithoutResume) {
  const auto dir = scratchDir("campaign_resume_mismatch");
  const std::string out = (dir / "c").string();
  runCampaign(smallConfig(2, 6), out, false);
  EXPECT_THROW(runCampaign(smallConfig(2, 6), out, false), CampaignError);  // no --resume
  CampaignConfig other_robot = smallConfig(2, 6);
  other_robot.robot = "asguard";
  try {
    runCampaign(other_robot, out, true);
    FAIL();
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("robot was \"summit_xl\""), std::string::npos) << e.what();
  }
  CampaignConfig other_count = smallConfig(2, 8);
  EXPECT_THROW(runCampaign(other_count, out, true), CampaignError);
  CampaignConfig other_start = smallConfig(2, 6);
  other_start.approach_m = 0.3;  // approach trials measure something else: not the same campaign
  EXPECT_THROW(runCampaign(other_start, out, true), CampaignError);
  EXPECT_EQ(runCampaign(smallConfig(1, 6), out, true).progress.resumed, 6);  // threads may change
}

TEST(Campaign, InstabilityIsRecordedAndTheCampaignGoesOn) {
  const auto dir = scratchDir("campaign_unstable");
  // TRADR at 20 ms (5x its step): some settles blow up (2 of these 6; at 30-50 ms, every one).
  CampaignConfig c = smallConfig(2, 6);
  c.robot = "tradr";
  c.timestep_s = 0.02;
  const auto s = runCampaign(c, (dir / "c").string(), false);
  EXPECT_EQ(s.progress.done, 6);
  ASSERT_TRUE(s.progress.outcomes.count(sim::Outcome::SimError));
  EXPECT_GE(s.progress.outcomes.at(sim::Outcome::SimError), 1);
  EXPECT_LT(s.progress.outcomes.at(sim::Outcome::SimError), 6);
}

TEST(CampaignBadInputs, ClearErrorsAndExitTwo) {
  const auto dir = scratchDir("campaign_bad");
  const std::string base = "campaign --robot summit_xl --terrain " + mixedTerrain() + " --seed 1 ";
  auto expect2 = [](const std::string& args, const std::string& fragment) {
    const auto r = runTravsim(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(fragment), std::string::npos) << args << "\n" << r.output;
  };
  expect2(base + "--trials 0 -o " + (dir / "a").string(), "--trials must be a positive");
  expect2(base + "--trials -5 -o " + (dir / "a").string(), "--trials must be a positive");
  expect2(base + "--trials 5 --threads 0 -o " + (dir / "a").string(), "--threads must be at least 1");
  expect2(base + "--fraction 1.5 -o " + (dir / "a").string(), "--fraction must be in (0, 1]");
  expect2(base + "--trials 5 --all -o " + (dir / "a").string(), "exactly one of");
  expect2(base + "--trials 99999999 -o " + (dir / "a").string(), "exceeds the");
  expect2(base + "--trials 5 --shard 3/2 -o " + (dir / "a").string(), "--shard");
  expect2(base + "--trials 5 --approach-m 2 -o " + (dir / "a").string(), "--approach-m must be in [0, 0.65]");
  std::ofstream(dir / "file") << "x";
  expect2(base + "--trials 5 -o " + (dir / "file" / "sub").string(), "cannot create the output directory");
  expect2("campaign --robot submarine --terrain " + mixedTerrain() + " --trials 5 -o " + (dir / "b").string(),
          "unknown robot");
  expect2("campaign --robot summit_xl --terrain " + (dir / "none.tif").string() + " --trials 5 -o " +
              (dir / "b").string(),
          "no such file");
  EXPECT_FALSE(std::filesystem::exists(dir / "a" / "trials.sqlite"));
}

TEST(TrialBadInputs, TileOutsideTheMapOrOnUnknownGround) {
  const auto dir = scratchDir("trial_bad");
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 6.5;
  terrain::Heightmap m = terrain::generateTerrain(p);
  m.elevation_m.block(0, 0, 40, 40).setConstant(std::numeric_limits<float>::quiet_NaN());  // NW corner unknown
  const std::string tif = (dir / "holes.tif").string();
  terrain::writeHeightmap(tif, m);
  const std::string base = "trial --robot summit_xl --terrain " + tif + " ";
  auto r = runTravsim(base + "--tile 50,3 --dir E");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("outside the 10 x 10 tile grid"), std::string::npos) << r.output;
  r = runTravsim(base + "--tile 1,1 --dir E");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown (NaN) cells"), std::string::npos) << r.output;
  r = runTravsim(base + "--tile 5,5 --dir up");
  EXPECT_EQ(r.exit_code, 2);
  r = runTravsim(base + "--tile 5,5 --dir E --json");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"outcome\": \"success\""), std::string::npos) << r.output;
}

// An approach trial starts where a replay hands over to the leg: approach_m behind A's centre on the
// approach heading (the direction's heading plus the seeded turn), facing along it.
TEST(Trial, ApproachTrialsStartBehindTheCentreOnTheirHeadingAndReachTheTileOnFlatGround) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 6.5;
  const terrain::Heightmap m = terrain::generateTerrain(p);
  const sim::World world = sim::buildWorld(m, sim::loadRobot("summit_xl"));
  const terrain::TileGrid grid = terrain::makeTileGrid(m.geometry, 0.65);
  sim::DataPtr d = sim::makeData(world);
  std::set<long> turns_seen;
  for (std::uint64_t seed = 0; seed < 12; ++seed) turns_seen.insert(std::lround(sim::approachTurnFromSeed(seed) * 4 / kPi));
  EXPECT_EQ(turns_seen, (std::set<long>{-1, 0, 1}));  // -45, 0 and +45 deg all occur
  for (double turn_deg : {-45.0, 0.0, 45.0}) {
    sim::TrialSpec spec;
    spec.row = 5, spec.col = 5, spec.dir = terrain::Direction::NE;
    spec.approach_m = 0.3;
    spec.approach_turn_rad = degToRad(turn_deg);
    const sim::TrialResult r = sim::runTrial(world, d.get(), grid, spec);
    const double yaw = terrain::directionYawRad(terrain::Direction::NE) + degToRad(turn_deg);
    EXPECT_NEAR(r.start_x_m, grid.centerX(5) - 0.3 * std::cos(yaw), 1e-9);
    EXPECT_NEAR(r.start_y_m, grid.centerY(5) - 0.3 * std::sin(yaw), 1e-9);
    EXPECT_NEAR(r.start_yaw_rad, yaw, 1e-12);
    EXPECT_EQ(r.outcome, sim::Outcome::Success) << turn_deg << " deg: " << r.detail;
  }
  // Near the map's edge the approach footprint leaves the terrain: the trial starts at the centre.
  sim::TrialSpec edge;
  edge.row = 0, edge.col = 1, edge.dir = terrain::Direction::S;
  edge.approach_m = 0.3;
  if (sim::transitionPlaceable(world, grid, 0, 1, terrain::Direction::S)) {
    const sim::TrialResult r = sim::runTrial(world, d.get(), grid, edge);
    EXPECT_NEAR(r.start_y_m, grid.centerY(0), 1e-9);
  }
}

// The pipeline's default training terrain (mixed, seed 1, 20 x 20 m at 0.05 m), where the traced trials ran.
terrain::Heightmap pipelineTrainingTerrain() {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Mixed;
  p.size_x_m = p.size_y_m = 20.0;
  p.seed = 1;
  return terrain::generateTerrain(p);
}

// A leg is reached within legGoalToleranceM of the next tile's centre, in a replay and in an approach
// trial alike. This trial of the pipeline's training terrain (summit_xl, tile 16,11 W, +45 deg entry
// down a cross slope) passes B 0.2 m off its centre: reached; with the centre trial's 0.16 m it turned
// back and ran out of time ("stuck"), a failure no replay would have had.
TEST(Trial, AnApproachTrialPassingItsTileOffCentreHasReachedIt) {
  EXPECT_DOUBLE_EQ(sim::legGoalToleranceM(0.65), 0.3);
  EXPECT_DOUBLE_EQ(sim::legGoalToleranceM(2.0), 0.5);
  const terrain::Heightmap m = pipelineTrainingTerrain();
  const sim::World world = sim::buildWorld(m, sim::loadRobot("summit_xl"));
  const terrain::TileGrid grid = terrain::makeTileGrid(m.geometry, 0.65);
  sim::DataPtr d = sim::makeData(world);
  sim::TrialSpec spec;
  spec.row = 16, spec.col = 11, spec.dir = terrain::Direction::W;
  spec.seed = 12338523443094961893ULL;
  spec.approach_m = 0.3;
  spec.approach_turn_rad = sim::approachTurnFromSeed(spec.seed);
  ASSERT_NEAR(spec.approach_turn_rad, degToRad(45.0), 1e-12);
  const sim::TrialResult reached = sim::runTrial(world, d.get(), grid, spec);
  EXPECT_EQ(reached.outcome, sim::Outcome::Success) << reached.detail;
  spec.goal_tolerance_m = 0.25 * grid.tile_m;
  const sim::TrialResult strict = sim::runTrial(world, d.get(), grid, spec);
  EXPECT_EQ(strict.outcome, sim::Outcome::Stuck) << "with 0.16 m: " << strict.detail;
}

// tradr entering tile 22,11 of the training terrain at +45 deg beside a rock: with its flippers in
// "approach" (front up, rear down) the long contact patch stalled both belts for 4 s ("stuck"); a
// level robot that mostly turns lifts all four flippers (posture "turn") and makes the tile.
TEST(Trial, TradrLiftsItsFlippersToTurnOnTheSpotAndNoLongerStallsBesideARock) {
  const terrain::Heightmap m = pipelineTrainingTerrain();
  const sim::World world = sim::buildWorld(m, sim::loadRobot("tradr"));
  const terrain::TileGrid grid = terrain::makeTileGrid(m.geometry, 0.65);
  sim::DataPtr d = sim::makeData(world);
  sim::TrialSpec spec;
  spec.row = 22, spec.col = 11, spec.dir = terrain::Direction::SE;
  spec.seed = 12998890766801830217ULL;
  spec.approach_m = 0.3;
  spec.approach_turn_rad = sim::approachTurnFromSeed(spec.seed);
  const sim::TrialResult r = sim::runTrial(world, d.get(), grid, spec);
  EXPECT_EQ(r.outcome, sim::Outcome::Success) << r.detail;

  // On the spot, on level ground: every flipper set point goes to the "turn" posture (-30 deg);
  // driving straight on, they come back to "flat" (+5 deg).
  terrain::GeneratorParams f;
  f.kind = terrain::TerrainKind::Flat;
  const sim::World flat = sim::buildWorld(terrain::generateTerrain(f), sim::loadRobot("tradr"));
  sim::DataPtr fd = sim::makeData(flat);
  sim::placeRobot(flat, fd.get(), 5.0, 5.0, 0.0);
  auto controller = sim::makeController(flat);
  ASSERT_TRUE(sim::settle(flat, fd.get(), *controller, 2.0, nullptr));
  const mjModel* model = flat.model();
  const std::vector<int> flippers{mj_name2id(model, mjOBJ_ACTUATOR, "flipper_fl"), mj_name2id(model, mjOBJ_ACTUATOR, "flipper_fr"),
                                  mj_name2id(model, mjOBJ_ACTUATOR, "flipper_rl"), mj_name2id(model, mjOBJ_ACTUATOR, "flipper_rr")};
  sim::runTwist(flat, fd.get(), *controller, 0.0, 1.2, 1.5);
  for (int a : flippers) EXPECT_NEAR(fd->ctrl[a], degToRad(-30.0), 1e-6) << "turning, actuator " << a;
  sim::runTwist(flat, fd.get(), *controller, 0.6, 0.0, 1.5);
  for (int a : flippers) EXPECT_NEAR(fd->ctrl[a], degToRad(5.0), 1e-6) << "driving on, actuator " << a;
}

// A trial stops as stuck once it is clearly failing, not at its time limit: bspl5 against a 1.5 m
// wall after 2 s without 5 cm of progress (the wheeled robots climb a vertical face and tip back); in a crawl that cannot arrive in time even at thrice its recent
// rate (tradr, tile 23,20 SE of the training terrain; tile 20,19 W, which ran to its 4.44 s limit
// 0.735 m short, ends by the first rule since tradr backs off a wedged pivot).
TEST(Trial, AClearlyFailingTrialStopsEarly) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 6.5;
  terrain::Heightmap walled = terrain::generateTerrain(p);
  const terrain::TileGrid flat_grid = terrain::makeTileGrid(walled.geometry, 0.65);
  const int wall_col = static_cast<int>((flat_grid.centerX(5) + 0.5) / walled.geometry.resolution_m);
  walled.elevation_m.rightCols(walled.geometry.cols - wall_col).setConstant(1.5f);
  const sim::World world = sim::buildWorld(walled, sim::loadRobot("bspl5"));
  sim::DataPtr d = sim::makeData(world);
  sim::TrialSpec into_wall;
  into_wall.row = 5, into_wall.col = 5, into_wall.dir = terrain::Direction::E;
  into_wall.approach_m = 0.3;
  const double limit_s = 3.0 * (0.3 + 0.65) / world.robot.nominal_speed_mps;
  const sim::TrialResult blocked = sim::runTrial(world, d.get(), flat_grid, into_wall);
  EXPECT_EQ(blocked.outcome, sim::Outcome::Stuck) << blocked.detail;
  EXPECT_NE(blocked.detail.find("of progress in 2 s"), std::string::npos) << blocked.detail;
  EXPECT_LT(blocked.drive.time_s, limit_s - 1.0);

  const terrain::Heightmap m = pipelineTrainingTerrain();
  const sim::World tradr = sim::buildWorld(m, sim::loadRobot("tradr"));
  const terrain::TileGrid grid = terrain::makeTileGrid(m.geometry, 0.65);
  sim::DataPtr td = sim::makeData(tradr);
  sim::TrialSpec crawl;
  crawl.row = 23, crawl.col = 20, crawl.dir = terrain::Direction::SE;
  crawl.seed = 13192468378517527909ULL;
  crawl.approach_m = 0.3;
  crawl.approach_turn_rad = sim::approachTurnFromSeed(crawl.seed);
  const sim::TrialResult slow = sim::runTrial(tradr, td.get(), grid, crawl);
  EXPECT_EQ(slow.outcome, sim::Outcome::Stuck) << slow.detail;
  EXPECT_EQ(slow.detail.rfind("too slow to arrive in time", 0), 0u) << slow.detail;
  const double crawl_limit_s = 3.0 * std::hypot(slow.goal_x_m - slow.start_x_m, slow.goal_y_m - slow.start_y_m) /
                               tradr.robot.nominal_speed_mps;
  EXPECT_GE(slow.drive.time_s, 0.5 * crawl_limit_s);  // the rule waits for the budget's second half
  EXPECT_LT(slow.drive.time_s, crawl_limit_s - 1.0) << slow.detail;
}

TEST(CampaignBadInputs, DiskFullKeepsWhatWasCommitted) {
  const auto dir = scratchDir("campaign_diskfull");
  const std::string mnt = (dir / "tiny").string();
  std::filesystem::create_directories(mnt);
  if (mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=96k") != 0) GTEST_SKIP() << "cannot mount a small tmpfs here";
  const auto r = runTravsim("campaign --robot summit_xl --terrain " + mixedTerrain() +
                            " --trials 400 --seed 2 --threads 2 -o " + mnt + "/c");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("full"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("terminate"), std::string::npos) << r.output;
  umount(mnt.c_str());
}

}  // namespace
}  // namespace travsim::label

namespace travsim::label {
namespace {

// What an MPI worker sends rank 0 for a trial: every field comes back, and a message cut short or
// with bytes to spare is refused rather than read as another trial.
TEST(ClusterCodec, ATrialRecordRoundTripsAndABrokenMessageIsRefused) {
  TrialRecord r;
  r.id = 12345, r.row = 7, r.col = 9, r.dir = terrain::Direction::SW, r.seed = 0x9e3779b97f4a7c15ULL;
  r.features = {0.1, -2.5, std::nan(""), 1e300};
  r.outcome = sim::Outcome::Tipped, r.detail = "roll 1.2 rad, pitch 0.1 rad beyond the limits";
  r.settle_s = 0.4, r.time_s = 2.5, r.distance_m = 0.61, r.max_abs_roll_rad = 1.2, r.max_abs_pitch_rad = 0.1;
  r.mean_power_w = 33.0, r.end_x_m = 4.1, r.end_y_m = 5.2, r.end_z_m = 0.3, r.end_yaw_rad = -1.0, r.steps = 1250;
  const std::string bytes = encodeTrialRecord(r);
  const TrialRecord back = decodeTrialRecord(bytes);
  EXPECT_EQ(back.id, r.id);
  EXPECT_EQ(back.row, r.row);
  EXPECT_EQ(back.col, r.col);
  EXPECT_EQ(back.dir, r.dir);
  EXPECT_EQ(back.seed, r.seed);
  ASSERT_EQ(back.features.size(), r.features.size());
  EXPECT_EQ(back.features[1], r.features[1]);
  EXPECT_TRUE(std::isnan(back.features[2]));
  EXPECT_EQ(back.features[3], r.features[3]);
  EXPECT_EQ(back.outcome, r.outcome);
  EXPECT_EQ(back.detail, r.detail);
  for (auto [a, b] : {std::pair{back.settle_s, r.settle_s}, {back.time_s, r.time_s}, {back.distance_m, r.distance_m},
                      {back.max_abs_roll_rad, r.max_abs_roll_rad}, {back.mean_power_w, r.mean_power_w},
                      {back.end_x_m, r.end_x_m}, {back.end_yaw_rad, r.end_yaw_rad}})
    EXPECT_EQ(a, b);
  EXPECT_EQ(back.steps, r.steps);
  EXPECT_THROW(decodeTrialRecord(bytes.substr(0, bytes.size() - 1)), std::exception);
  EXPECT_THROW(decodeTrialRecord(bytes + "x"), CampaignError);
  EXPECT_THROW(decodeTrialRecord(std::string()), std::exception);
}

}  // namespace
}  // namespace travsim::label
