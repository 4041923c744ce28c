// Planning on 8-direction maps: optimality of Dijkstra/A*, the sampling planners, files, bad inputs,
// and the robot comparison on a wall with a step and a ramp.
#include "app/compare.h"
#include "label/label.h"
#include "plan/plan.h"
#include "terrain/terrain.h"
#include "campaign_cache.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>

#include <iostream>

#include <cmath>
#include <fcntl.h>
#include <fstream>
#include <random>
#include <sys/file.h>
#include <unistd.h>

namespace travsim::plan {
namespace {

using testing::runTravsim;
using testing::scratchDir;

label::TraversabilityMaps randomMaps(int rows, int cols, std::uint32_t seed, double unknown_fraction = 0.05) {
  std::mt19937 rng(seed);  // test data only; the planners themselves are deterministic
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  label::TraversabilityMaps m;
  m.robot = "test";
  m.tile_m = 0.65;
  m.terrain_height_m = rows * 0.65;
  m.geometry = terrain::localGeometry(rows, cols, 0.65);
  for (auto& band : m.p) {
    band.resize(rows, cols);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) band(r, c) = u(rng) < unknown_fraction ? std::nanf("") : 0.3f + 0.7f * u(rng);
  }
  return m;
}

TEST(GraphPlanners, DijkstraAndAStarAgreeOnCostAndAStarExpandsFewer) {
  CostModel model;
  model.min_probability = 0.45;
  std::int64_t dijkstra_expanded = 0, astar_expanded = 0;
  int found = 0;
  for (std::uint32_t seed = 1; seed <= 25; ++seed) {
    const CostGrid g = makeCostGrid(randomMaps(40, 60, seed), model);
    const Tile s{static_cast<int>(seed % 40), 0}, t{static_cast<int>((seed * 7) % 40), 59};
    const GridPath d = dijkstra(g, s, t), a = astar(g, s, t);
    ASSERT_EQ(d.found, a.found) << seed;
    if (!d.found) continue;
    ++found;
    EXPECT_NEAR(d.cost, a.cost, 1e-6 * d.cost) << seed;
    EXPECT_GE(d.cost, d.length_m - 1e-9);  // risk only adds
    EXPECT_EQ(d.tiles.front(), s);
    EXPECT_EQ(d.tiles.back(), t);
    dijkstra_expanded += d.expanded, astar_expanded += a.expanded;
  }
  EXPECT_GE(found, 15);
  EXPECT_LT(astar_expanded, dijkstra_expanded);
  std::cout << "expanded over " << found << " random maps: dijkstra " << dijkstra_expanded << ", A* " << astar_expanded << "\n";
}

TEST(GraphPlanners, ImpassableEdgesAreNeverUsed) {
  label::TraversabilityMaps m = randomMaps(10, 10, 3, 0.0);
  for (auto& band : m.p) band.col(5).setConstant(0.1f);  // nothing leaves column 5
  for (int d : {0, 4}) m.p[d].col(5).setConstant(0.99f);  // ... except north and south
  const GridPath p = dijkstra(makeCostGrid(m, {}), {5, 0}, {5, 9});
  EXPECT_FALSE(p.found);  // column 5 is a trap: you can enter it but never leave east or west
}

TEST(SamplingPlanners, FindPathsNoCheaperThanTheDijkstraOptimum) {
  label::TraversabilityMaps m = randomMaps(20, 30, 5, 0.0);
  CostModel model;
  model.min_probability = 0.25;  // every edge passable: the samplers must find a path
  const CostGrid g = makeCostGrid(m, model);
  const MapFrame f = mapFrame(m);
  const Tile st = f.tileAt(1.0, 1.0), gt = f.tileAt(18.0, 11.0);
  const Waypoint s{f.centerX(st.col), f.centerY(st.row)}, t{f.centerX(gt.col), f.centerY(gt.row)};
  const GridPath optimum = dijkstra(g, st, gt);
  ASSERT_TRUE(optimum.found);
  for (Sampler sampler : {Sampler::RrtStar, Sampler::PrmStar}) {
    const ContinuousPath p = planSampling(g, f, model, sampler, s, t, 0.5, 7);
    ASSERT_TRUE(p.found) << samplerName(sampler);
    EXPECT_GE(p.cost, optimum.cost - 1e-6) << samplerName(sampler);
    EXPECT_LT(p.cost, 3.0 * optimum.cost) << samplerName(sampler);
    EXPECT_NEAR(p.points.front().x, s.x, 1e-9);
  }
  // A path through tile centres costs exactly what Dijkstra charged for it.
  std::vector<Waypoint> centres;
  for (const Tile& tile : optimum.tiles) centres.push_back({f.centerX(tile.col), f.centerY(tile.row)});
  EXPECT_NEAR(scorePolyline(g, f, model, centres).cost, optimum.cost, 1e-4 * optimum.cost);
}

// Rough ground (the mixed terrain's 0.03 m base, so the models see ground like the ground they learned
// on: on perfectly flat ground with zero roughness, far from any trial, the 800-trial summit model
// guessed anything between 0.3 and 1 for a 0.30 m step) split by a 1 m wall along x = 9.75 m, with
// two openings: a 0.30 m step straight ahead (short way) and, near the south edge, a 6 deg ramp up to
// the same 0.30 m plateau (long way). summit_xl's envelope stops at 0.22 m steps, asguard_coop's at
// 0.38 m. A cautious planner (--min-p 0.6) is used.
constexpr double kStepX = 10.075;  // mid-tile
std::string wallTerrain(const std::filesystem::path& dir) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Rough;
  p.amplitude_m = 0.03;
  p.seed = 5;
  p.size_x_m = 19.5, p.size_y_m = 13.0;
  terrain::Heightmap m = terrain::generateTerrain(p);
  const auto& g = m.geometry;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const double x = g.cellCenterX(c), y = g.cellCenterY(r);
      float z = x >= kStepX ? 0.30f : 0.0f;
      const bool step_gap = y >= 5.2 && y <= 7.8;
      const bool ramp_lane = y <= 2.6;
      if (ramp_lane) z = static_cast<float>(std::clamp((x - 7.0) * std::tan(6 * M_PI / 180), 0.0, 0.30));
      if (!step_gap && !ramp_lane && std::abs(x - kStepX) < 0.65) z = 1.0f;  // the wall
      m.elevation_m(r, c) += z;
    }
  const std::string path = (dir / "wall.tif").string();
  terrain::writeHeightmap(path, m);
  return path;
}

// Models of the five robots (step envelopes: summit_xl and asguard ~0.22 m, tradr 0.32 m, asguard_coop
// ~0.38 m, bspl5 0.12 m), forests trained on 800 trials each of the shared test campaigns (mixed
// terrain); built once for all test processes (lock file).
// asguard_coop needs 800 trials: from 500 (and its MLP) the 0.30 m step came out at p 0.25-0.6, below
// the comparison's 0.6, once its trials ran under Euler integration (outcomes within chaos of before).
std::string models() {
  const std::filesystem::path base = std::filesystem::path(TEST_TMP_DIR) / "plan_models";
  std::filesystem::create_directories(base);
  const int lock = ::open((base / "lock").c_str(), O_CREAT | O_RDWR, 0644);
  flock(lock, LOCK_EX);
  for (const std::string robot : {"summit_xl", "asguard_coop", "asguard", "tradr", "bspl5"}) {
    constexpr int trials = 800;
    const std::string campaign = testing::sharedCampaign(robot, trials);
    const std::string model = (base / (robot + ".json")).string();
    // A model left by an older build, or trained before its campaign was run again (a robot model
    // changed), is trained again.
    if (std::filesystem::exists(model) &&
        std::filesystem::last_write_time(model) > std::filesystem::last_write_time(campaign + "/trials.sqlite")) {
      try {
        if (label::loadModel(model).feature_names == label::modelFeatureNames()) continue;
      } catch (const label::LabelError&) {
      }
    }
    const label::Dataset data = label::loadDataset(campaign);
    label::TrainParams tp;
    tp.kind = label::ModelKind::Forest;  // the pipeline's map model
    tp.seed = 3;
    label::saveModel(label::trainModel(data, tp, label::evaluateBySplits(data, tp, 3, 0.2)), model);
  }
  flock(lock, LOCK_UN);
  ::close(lock);
  return base.string();
}

// The comparison as a library call (app::runCompare, what the CLI and the service run).
TEST(Compare, RobotsThatClimbTheStepTakeTheShortWay) {
  // A length-first planner (lambda 2 m per nat): the comparison is about what each robot's map allows,
  // not about how much risk is worth a detour. The coop's forest rates the two edges up the 0.30 m step
  // about 0.78 and 0.73 (trained on 800 trials; 0.79 / 0.71 from 1,500: it is what the mixed terrain's
  // few clean steps say, not noise), so at the default lambda 10 their 5.6 m of risk outweigh the 3.2 m
  // detour and it goes round like summit_xl, whose map forbids the step (< 0.6). At lambda 2 the step
  // costs 1.3 m: the robot whose map allows it takes it.
  const auto dir = scratchDir("compare_wall");
  app::CompareConfig c;
  c.robots = {"summit_xl", "asguard_coop"};
  c.terrain_path = wallTerrain(dir);
  c.models_dir = models();
  c.from = {2, 6.5}, c.to = {17, 6.5};
  c.cost.min_probability = 0.6;
  c.cost.lambda = 2.0;
  c.replay = true;
  const std::string out = (dir / "out").string();
  const std::vector<app::CompareRow> rows = app::runCompare(c, out);
  ASSERT_EQ(rows.size(), 2u);
  const Route& summit = rows[0].route;
  const Route& coop = rows[1].route;
  ASSERT_TRUE(coop.found);
  ASSERT_TRUE(summit.found);
  EXPECT_LT(coop.length_m, 17.0);                        // through the step
  EXPECT_GT(summit.length_m, coop.length_m + 1.5);       // round by the ramp
  double summit_min_y = 1e9;
  for (const Waypoint& w : summit.points) summit_min_y = std::min(summit_min_y, w.y);
  EXPECT_LT(summit_min_y, 2.6);  // through the ramp lane
  // The coop crosses the step's line inside the gap in the wall.
  std::optional<double> coop_cross_y;
  for (size_t i = 1; i < coop.points.size() && !coop_cross_y; ++i) {
    const Waypoint &a = coop.points[i - 1], &b = coop.points[i];
    if ((a.x < kStepX) != (b.x < kStepX)) coop_cross_y = a.y + (b.y - a.y) * (kStepX - a.x) / (b.x - a.x);
  }
  ASSERT_TRUE(coop_cross_y.has_value());
  EXPECT_GT(*coop_cross_y, 5.2);
  EXPECT_LT(*coop_cross_y, 7.8);
  // The files say what the rows say.
  std::ifstream in(out + "/compare.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(j["robots"][1]["length_m"].get<double>(), coop.length_m);
  // Each path was driven: the files carry the replay as the row does.
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_TRUE(rows[i].replay.has_value()) << rows[i].robot;
    EXPECT_EQ(j["robots"][i]["replay"]["reached"].get<bool>(), rows[i].replay->reached);
    EXPECT_GT(rows[i].replay->time_s, 0.0);
    EXPECT_TRUE(rows[i].replay->reached) << rows[i].robot << ": " << rows[i].replay->detail;
  }
  EXPECT_NE(app::compareTableMarkdown(rows).find("| replay |"), std::string::npos);
  EXPECT_EQ(readLineString(rows[0].path_file).size(), summit.points.size());
  for (const char* f : {"/compare.md", "/compare.csv", "/path_summit_xl.csv", "/maps_asguard_coop.tif"})
    EXPECT_TRUE(std::filesystem::exists(out + f)) << f;
}

// Issue 21's comparison on the arena: from the ground west of the terraces (y 6.5) onto the top one
// (0.90 m up, x 28..32). asguard_coop climbs the 0.25, 0.30 and 0.35 m steps straight ahead; the
// robots whose steps stop below 0.35 m go round by the top terrace's ramp from the north (x 28..32,
// y 11..15.2), about twice as far.
TEST(Compare, OnTheArenaTheCoopClimbsTheTerracesWhereTheOthersGoRound) {
  const auto dir = scratchDir("compare_arena");
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Arena;
  app::CompareConfig c;
  c.terrain_path = (dir / "arena.tif").string();
  terrain::writeHeightmap(c.terrain_path, terrain::generateTerrain(p));
  c.robots = {"summit_xl", "asguard", "asguard_coop", "tradr", "bspl5"};
  c.models_dir = models();
  c.from = {18.0, 6.5}, c.to = {30.0, 6.5};
  const std::vector<app::CompareRow> rows = app::runCompare(c, (dir / "out").string());
  ASSERT_EQ(rows.size(), 5u);
  std::map<std::string, Route> by_robot;
  for (const app::CompareRow& row : rows) {
    EXPECT_TRUE(row.route.found) << row.robot << " has no path";
    by_robot[row.robot] = row.route;
  }
  const Route& coop = by_robot["asguard_coop"];
  const Route& asguard = by_robot["asguard"];
  ASSERT_TRUE(coop.found && asguard.found);
  EXPECT_LT(coop.tiles.size(), asguard.tiles.size());
  EXPECT_LT(coop.length_m, 16.0);  // up the steps
  double asguard_max_y = 0;
  for (const Waypoint& w : asguard.points) asguard_max_y = std::max(asguard_max_y, w.y);
  EXPECT_GT(asguard_max_y, 11.0);  // round by the ramp
}

// The CLI around it: exit codes and messages.
TEST(CompareCli, AMissingModelIsExitTwoNamingTheRobot) {
  const auto dir = scratchDir("compare_cli");
  const std::string terrain_tif = wallTerrain(dir);
  const auto r = runTravsim("compare --robots summit_xl,trx4 --terrain " + terrain_tif + " --from 2,6.5 --to 17,6.5 --models " +
                            models() + " -o " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("compare: no model for 'trx4'"), std::string::npos) << r.output;
}

TEST(PlanCli, ExitCodesAndFiles) {
  const auto dir = scratchDir("plan_cli");
  label::TraversabilityMaps m = randomMaps(10, 20, 9, 0.0);
  m.robot = "summit_xl";
  for (auto& band : m.p) band.col(10).setConstant(0.05f);  // a barrier nobody crosses
  const std::string maps = (dir / "maps.tif").string();
  label::writeMapsGeoTiff(maps, m);
  auto r = runTravsim("plan --maps " + maps + " --from 1,1 --to 5,5 -o " + (dir / "p.geojson").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto pts = readLineString((dir / "p.geojson").string());
  EXPECT_GE(pts.size(), 2u);
  EXPECT_TRUE(std::filesystem::exists(dir / "p.csv"));
  r = runTravsim("plan --maps " + maps + " --from 1,1 --to 12,5 -o " + (dir / "q.geojson").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("no path"), std::string::npos);
  r = runTravsim("plan --maps " + maps + " --from -3,1 --to 5,5 -o " + (dir / "q.geojson").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("outside the map"), std::string::npos);
  r = runTravsim("plan --maps " + maps + " --from 1,1 --to 500,5 -o " + (dir / "q.geojson").string());
  EXPECT_EQ(r.exit_code, 2);
  r = runTravsim("plan --maps " + maps + " --from 6.9,1 --to 1,5 -o " + (dir / "q.geojson").string());  // start in the barrier
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("cannot leave"), std::string::npos) << r.output;
  r = runTravsim("plan --maps " + maps + " --from 1,1 --to 5,5 --planner teleport -o " + (dir / "q.geojson").string());
  EXPECT_EQ(r.exit_code, 2);
  const std::string terrain_tif = (dir / "flat.tif").string();
  ASSERT_EQ(runTravsim("terrain generate --kind flat --size-m 4,4 -o " + terrain_tif).exit_code, 0);
  r = runTravsim("plan --maps " + terrain_tif + " --from 1,1 --to 2,2 -o " + (dir / "q.geojson").string());
  EXPECT_EQ(r.exit_code, 2);  // a terrain is not a maps file
  EXPECT_NE(r.output.find("not a travsim maps file"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "q.geojson"));

  // Georeferenced maps: --crs takes and the GeoJSON gives coordinates in the raster's CRS.
  label::TraversabilityMaps geo = randomMaps(10, 20, 9, 0.0);
  geo.robot = "summit_xl";
  geo.geometry.geotransform = {500000.0, 0.65, 0.0, 4000000.0 + 6.5, 0.0, -0.65};
  const std::string geo_maps = (dir / "geo.tif").string();
  label::writeMapsGeoTiff(geo_maps, geo);
  r = runTravsim("plan --maps " + geo_maps + " --crs --from 500001,4000001 --to 500005,4000005 -o " +
                 (dir / "geo.geojson").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto geo_pts = readLineString((dir / "geo.geojson").string());
  EXPECT_NEAR(geo_pts.front().x, 500001.0, 1e-6);
  EXPECT_NEAR(geo_pts.front().y, 4000001.0, 1e-6);
  EXPECT_NEAR(geo_pts.back().x, 500005.0, 1e-6);
  r = runTravsim("plan --maps " + geo_maps + " --from 500001,4000001 --to 500005,4000005 -o " +
                 (dir / "q.geojson").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;  // without --crs these are metres far outside the map
}

TEST(Replay, DrivesAPlannedPathOnFlatGround) {
  const auto dir = scratchDir("replay_flat");
  const std::string terrain_tif = (dir / "flat.tif").string();
  ASSERT_EQ(runTravsim("terrain generate --kind flat --size-m 8,6 -o " + terrain_tif).exit_code, 0);
  std::ofstream(dir / "path.geojson") << R"({"type":"Feature","geometry":{"type":"LineString",
      "coordinates":[[1.5,1.5],[3.5,1.5],[5.5,3.5],[6.5,4.5]]},"properties":{}})";
  auto r = runTravsim("replay --robot summit_xl --terrain " + terrain_tif + " --path " + (dir / "path.geojson").string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_TRUE(j["reached"].get<bool>()) << r.output;
  // Into a wall: the replay says where and how it ended.
  const std::string wall = (dir / "wall.tif").string();
  ASSERT_EQ(runTravsim("terrain generate --kind step --step-height-m 0.6 --at-m 4 --size-m 8,6 -o " + wall).exit_code, 0);
  r = runTravsim("replay --robot summit_xl --terrain " + wall + " --path " + (dir / "path.geojson").string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto k = nlohmann::json::parse(r.output);
  EXPECT_FALSE(k["reached"].get<bool>());
  EXPECT_EQ(k["failed_leg"], 2);
  EXPECT_LT(k["fail_at_m"][0].get<double>(), 4.2);
  std::ofstream(dir / "outside.geojson") << R"({"type":"LineString","coordinates":[[1.5,1.5],[30,1.5]]})";
  r = runTravsim("replay --robot summit_xl --terrain " + terrain_tif + " --path " + (dir / "outside.geojson").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("outside the terrain"), std::string::npos) << r.output;
  std::ofstream(dir / "broken.geojson") << "{ not json";
  r = runTravsim("replay --robot summit_xl --terrain " + terrain_tif + " --path " + (dir / "broken.geojson").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST(Replay, RepeatsTheSamePathMovedByMicrometresAndCountsTheReached) {
  const auto dir = scratchDir("replay_repeats");
  const std::string flat = (dir / "flat.tif").string(), wall = (dir / "wall.tif").string();
  ASSERT_EQ(runTravsim("terrain generate --kind flat --size-m 8,6 -o " + flat).exit_code, 0);
  ASSERT_EQ(runTravsim("terrain generate --kind step --step-height-m 0.6 --at-m 4 --size-m 8,6 -o " + wall).exit_code, 0);
  const std::string path = (dir / "path.geojson").string();
  std::ofstream(path) << R"({"type":"LineString","coordinates":[[1.5,1.5],[3.5,1.5],[5.5,3.5]]})";
  const std::string replay = "replay --robot summit_xl --path " + path + " --json --terrain ";
  const auto plain = nlohmann::json::parse(runTravsim(replay + flat).output);
  auto r = runTravsim(replay + flat + " --repeats 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j["repeats"].size(), 3u);
  EXPECT_EQ(j["repeats_reached"], 3);
  // Repeat 0 is the plain replay; the others are moved, so chaos gives them their own times.
  EXPECT_EQ(j["repeats"][0]["time_s"], plain["time_s"]);
  EXPECT_EQ(j["time_s"], plain["time_s"]);
  EXPECT_DOUBLE_EQ(j["shift_m"].get<double>(), 1e-6);
  r = runTravsim(replay + wall + " --repeats 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto k = nlohmann::json::parse(r.output);
  EXPECT_EQ(k["repeats_reached"], 0);
  for (const auto& x : k["repeats"]) EXPECT_EQ(x["failed_leg"], 2) << r.output;
  // Moving the last repeat more than a centimetre would replay another path.
  r = runTravsim(replay + flat + " --repeats 3 --shift-m 0.01");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("at most 0.01 m"), std::string::npos) << r.output;
  r = runTravsim("replay --robot summit_xl --path " + path + " --terrain " + flat + " --repeats 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("in 2 of 2 repeats"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace travsim::plan

namespace travsim::plan {
namespace {

// A corridor of p = 0.9 straight ahead, a detour of p = 0.999 around it.
label::TraversabilityMaps corridorMaps() {
  const int rows = 5, cols = 12;
  label::TraversabilityMaps m;
  m.robot = "test";
  m.tile_m = 1.0;
  m.terrain_height_m = rows;
  m.geometry = terrain::localGeometry(rows, cols, 1.0);
  for (auto& band : m.p) {
    band.resize(rows, cols);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) band(r, c) = r == 2 ? 0.9f : 0.999f;
  }
  return m;
}

// With a turn exponent the planner's nodes carry the incoming direction: an edge entered turning by
// k x 45 deg weighs p^(1 + (E - 1) k) in the cost and in P(path); unset, the maps' own exponent.
TEST(TurnExponent, TurnsCostMoreAndTheirEdgesCountWithTheExponent) {
  label::TraversabilityMaps maps = corridorMaps();
  for (auto& band : maps.p) band.setConstant(0.99f);
  RouteRequest req;
  req.from = {0.5, 0.5};  // row 4, col 0
  req.to = {11.5, 3.5};   // row 1, col 11: three diagonal steps somewhere along the way
  req.cost.lambda = 10;
  req.cost.turn_exponent = 1.0;
  const Route plain = planRoute(maps, req);
  ASSERT_TRUE(plain.found);
  auto turns = [](const Route& r) {
    int steps = 0;
    for (size_t i = 2; i < r.tiles.size(); ++i) {
      const int a = static_cast<int>(*stepDirection(r.tiles[i - 2], r.tiles[i - 1]));
      const int b = static_cast<int>(*stepDirection(r.tiles[i - 1], r.tiles[i]));
      steps += std::min((a - b + 8) % 8, (b - a + 8) % 8);
    }
    return steps;
  };
  req.cost.turn_exponent = 20.0;
  const Route straight = planRoute(maps, req);
  ASSERT_TRUE(straight.found);
  EXPECT_LE(turns(straight), 2);  // one turn onto the diagonal and one off it: the fewest possible
  EXPECT_LE(turns(straight), turns(plain));
  double product = 1;
  for (size_t i = 0; i < straight.edge_p.size(); ++i) {
    int steps = 0;
    if (i > 0) {
      const int a = static_cast<int>(*stepDirection(straight.tiles[i - 1], straight.tiles[i]));
      const int b = static_cast<int>(*stepDirection(straight.tiles[i], straight.tiles[i + 1]));
      steps = std::min((a - b + 8) % 8, (b - a + 8) % 8);
    }
    EXPECT_NEAR(straight.edge_p[i], std::pow(0.99, 1 + 19.0 * steps), 1e-5) << "edge " << i;
    product *= straight.edge_p[i];
  }
  EXPECT_NEAR(straight.success_probability, product, 1e-9);
  EXPECT_NEAR(straight.cost, straight.length_m - req.cost.lambda * std::log(straight.success_probability), 1e-3);
  // Unset: the maps' own exponent, which their GeoTIFF keeps.
  maps.turn_exponent = 20.0;
  req.cost.turn_exponent.reset();
  EXPECT_NEAR(planRoute(maps, req).success_probability, straight.success_probability, 1e-12);
  const auto dir = scratchDir("turn_exponent");
  const std::string tif = (dir / "maps.tif").string();
  label::writeMapsGeoTiff(tif, maps);
  EXPECT_DOUBLE_EQ(label::loadMapsGeoTiff(tif).turn_exponent, 20.0);
}

// Maps that hold a value per entry turn: each edge of a path weighs the entry the path drives it with
// (the first straight on), and a turn sharper than 45 deg, which no trial measures, is not taken.
TEST(EntryTurns, EachEdgeWeighsItsEntryAndSharperTurnsAreNotTaken) {
  label::TraversabilityMaps maps = corridorMaps();
  maps.entry_p.resize(label::kEntryTurns);
  for (int e = 0; e < label::kEntryTurns; ++e)
    for (int d = 0; d < terrain::kDirectionCount; ++d) maps.entry_p[e][d] = maps.p[d];
  for (int d = 0; d < terrain::kDirectionCount; ++d) {
    maps.entry_p[0][d].setConstant(0.97f);  // turning -45 deg
    maps.entry_p[1][d].setConstant(0.999f);
    maps.entry_p[2][d].setConstant(0.95f);  // turning +45 deg
    maps.p[d].setConstant((0.97f + 0.999f + 0.95f) / 3);
  }
  RouteRequest req;
  req.from = {0.5, 0.5};  // row 4, col 0
  req.to = {11.5, 3.5};   // row 1, col 11
  const Route r = planRoute(maps, req);
  ASSERT_TRUE(r.found);
  ASSERT_EQ(r.edge_p.size() + 1, r.tiles.size());
  double product = 1;
  int turns = 0;
  for (size_t i = 0; i < r.edge_p.size(); ++i) {
    int steps = 0;
    if (i > 0)
      steps = terrain::entryTurnSteps(*stepDirection(r.tiles[i - 1], r.tiles[i]), *stepDirection(r.tiles[i], r.tiles[i + 1]));
    ASSERT_LE(std::abs(steps), 1) << "edge " << i;
    turns += steps != 0;
    EXPECT_FLOAT_EQ(static_cast<float>(r.edge_p[i]), maps.entry_p[static_cast<size_t>(steps + 1)][0](0, 0)) << "edge " << i;
    product *= r.edge_p[i];
  }
  EXPECT_EQ(turns, 1);  // it sets off on the diagonal (a first edge is straight on) and turns off it once
  EXPECT_NEAR(r.success_probability, product, 1e-9);
  // Only an L with a right-angle corner joins the two ends: the averaged maps drive round it, the
  // maps with entries refuse it.
  for (auto* set : {&maps.p, &maps.entry_p[0], &maps.entry_p[1], &maps.entry_p[2]})
    for (int d = 0; d < terrain::kDirectionCount; ++d) {
      const auto o = terrain::directionOffset(terrain::kDirections[d]);
      for (int row = 0; row < 5; ++row)
        for (int c = 0; c < 12; ++c) {
          auto on_l = [](int rr, int cc) { return (rr == 4 && cc <= 5) || (cc == 5 && rr <= 4); };
          const bool corner_cut = (row == 4 && c == 4 && d == 1) || (row == 3 && c == 5 && d == 5);  // NE, SW
          if (!on_l(row, c) || !on_l(row + o[0], c + o[1]) || corner_cut) (*set)[d](row, c) = std::nanf("");
        }
    }
  req.to = {5.5, 4.5};  // row 0, col 5
  EXPECT_FALSE(planRoute(maps, req).found);
  label::TraversabilityMaps averaged = maps;
  averaged.entry_p.clear();
  const Route around = planRoute(averaged, req);
  ASSERT_TRUE(around.found);
  EXPECT_EQ(around.tiles.size(), 10u);
}

TEST(MinPathProbability, TradesLengthForSafetyOrRefusesNamingTheBestP) {
  const label::TraversabilityMaps maps = corridorMaps();
  RouteRequest req;
  req.from = {0.5, 2.5};  // row 2
  req.to = {11.5, 2.5};
  req.cost.lambda = 0.01;  // nearly shortest: straight down the risky row
  const Route straight = planRoute(maps, req);
  ASSERT_TRUE(straight.found);
  EXPECT_LT(straight.success_probability, 0.5);
  // The cost is exactly length + lambda x -ln P(path).
  EXPECT_NEAR(straight.cost, straight.length_m - req.cost.lambda * std::log(straight.success_probability), 1e-3);
  req.min_path_probability = 0.8;
  const Route safe = planRoute(maps, req);
  ASSERT_TRUE(safe.found) << safe.why_not;
  EXPECT_GE(safe.success_probability, 0.8);
  EXPECT_GT(safe.length_m, straight.length_m);
  EXPECT_GT(safe.lambda_used, req.cost.lambda);
  ASSERT_EQ(safe.edge_p.size(), safe.tiles.size() - 1);
  req.min_path_probability = 0.9999;
  const Route none = planRoute(maps, req);
  EXPECT_FALSE(none.found);
  EXPECT_GT(none.best_success_probability, 0.8);
  EXPECT_LT(none.best_success_probability, 0.9999);
  EXPECT_NE(none.why_not.find("safest path has P(success)"), std::string::npos) << none.why_not;
  // A refusal keeps the safest path's transitions: their product is its P, and the riskiest is the
  // one leaving the start on the 0.9 row (every other edge is 0.999), named in why_not.
  ASSERT_FALSE(none.transitions.empty());
  double product = 1;
  for (const PathTransition& t : none.transitions) product *= t.p;
  EXPECT_NEAR(product, none.best_success_probability, 1e-9);
  const auto worst = riskiestTransitions(none.transitions, 2);
  ASSERT_EQ(worst.size(), 2u);
  EXPECT_EQ(worst[0].step, 0);
  EXPECT_EQ(worst[0].from.row, 2);
  EXPECT_NEAR(worst[0].p, 0.9, 1e-6);
  EXPECT_NEAR(worst[1].p, 0.999, 1e-6);
  EXPECT_NE(none.why_not.find("its riskiest transitions: p 0.900 leaving (0.50, 2.50) m toward "), std::string::npos)
      << none.why_not;
  ASSERT_EQ(safe.transitions.size(), safe.edge_p.size());
  for (size_t i = 0; i < safe.transitions.size(); ++i) {
    EXPECT_EQ(safe.transitions[i].p, safe.edge_p[i]);
    EXPECT_EQ(stepDirection(safe.tiles[i], safe.tiles[i + 1]), safe.transitions[i].dir);
  }
  // No chain at all says so, with the bar as given (the pipeline's report quotes it): nothing leaves
  // column 6.
  label::TraversabilityMaps walled = maps;
  for (auto& band : walled.p) band.col(6).setConstant(0.1f);
  req.min_path_probability = 0;
  req.cost.min_probability = 0.55;
  const Route blocked = planRoute(walled, req);
  EXPECT_FALSE(blocked.found);
  EXPECT_EQ(blocked.why_not, "no chain of passable transitions (p >= 0.55) joins start and goal");
}

TEST(MinPathProbability, TheCliExitsThreeAndNamesTheBestP) {
  const auto dir = scratchDir("min_path_p");
  const std::string maps_tif = (dir / "maps.tif").string();
  label::writeMapsGeoTiff(maps_tif, corridorMaps());
  auto r = runTravsim("plan --maps " + maps_tif + " --from 0.5,2.5 --to 11.5,2.5 --min-path-p 0.9999 -o " +
                      (dir / "p.geojson").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("safest path has P(success) 0.89"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("its riskiest transitions: p 0.900 leaving (0.50, 2.50) m"), std::string::npos) << r.output;
  r = runTravsim("plan --maps " + maps_tif + " --from 0.5,2.5 --to 11.5,2.5 --min-path-p 0.8 -o " + (dir / "p.geojson").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // The tile CSV says how the path leaves each tile and P so far; its last row leaves nothing.
  std::ifstream csv(dir / "p.csv");
  std::string line, last, before_last;
  std::getline(csv, line);
  EXPECT_EQ(line, "step,row,col,x_m,y_m,dir,entry_turn_deg,p,path_p");
  int rows = 0;
  while (std::getline(csv, line)) before_last = last, last = line, ++rows;
  EXPECT_GE(rows, 12);
  EXPECT_EQ(last.substr(last.size() - 4), ",,,,") << last;
  const double path_p = std::stod(before_last.substr(before_last.rfind(',') + 1));
  const size_t at = r.output.find("P(success) ");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_NEAR(path_p, std::stod(r.output.substr(at + 11)), 1e-3) << before_last;
  EXPECT_NE(before_last.find(",0.999000,"), std::string::npos) << before_last;  // it enters the goal from row 1 or 3
  r = runTravsim("plan --maps " + maps_tif + " --from 0.5,2.5 --to 11.5,2.5 --min-path-p 1.5 -o " + (dir / "p.geojson").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

}  // namespace
}  // namespace travsim::plan
