#include "sim/sim.h"
#include "terrain/generators.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>

namespace travsim::sim {
namespace {

terrain::Heightmap ramp(double slope_deg, double sx = 6, double sy = 3) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Ramp;
  p.slope_deg = slope_deg;
  p.size_x_m = sx;
  p.size_y_m = sy;
  p.resolution_m = 0.05;
  p.base_m = 12.5;  // heights far from zero: the hfield offset must be right too
  return terrain::generateTerrain(p);
}

// Height of MuJoCo's collision surface at (x, y), by casting a ray down at the terrain geom.
double mujocoHeight(const World& w, mjData* d, double x, double y) {
  const mjtNum start[3] = {x, y, 100.0}, dir[3] = {0, 0, -1};
  mjtByte groups[mjNGROUP] = {1, 1, 1, 1, 1, 1};
  int geom = -1;
  const mjtNum dist = mj_ray(w.model(), d, start, dir, groups, 1, w.base_body, &geom);
  EXPECT_EQ(geom, w.terrain_geom);
  return 100.0 - dist;
}

TEST(World, HfieldMatchesTheHeightmapToTheMillimetre) {
  terrain::Heightmap t = ramp(20);
  t.elevation_m(10, 30) += 0.3f;  // a bump, to check row order and position
  const World w = buildWorld(t, loadRobot("summit_xl"));
  DataPtr d = makeData(w);
  mj_forward(w.model(), d.get());
  const auto& g = t.geometry;
  // Rays exactly on the hfield's outer edge (border cell centres) may miss; stay one cell inside.
  for (int r : {1, 10, 31, 58})
    for (int c : {1, 30, 77, 118}) {
      const double x = g.cellCenterX(c), y = g.cellCenterY(r);
      EXPECT_NEAR(mujocoHeight(w, d.get(), x, y), t.at(r, c), 1e-3) << r << "," << c;
      EXPECT_NEAR(w.terrainHeight(x, y), t.at(r, c), 1e-5);
    }
}

TEST(World, UploadedTerrainTakesEffectOnTheNextStep) {
  World w = buildWorld(ramp(10), loadRobot("summit_xl"));
  DataPtr d = makeData(w);
  terrain::Heightmap higher = ramp(10);
  higher.elevation_m.array() += 0.5f;
  uploadTerrain(w, higher);
  mj_forward(w.model(), d.get());
  const double x = higher.geometry.cellCenterX(40), y = higher.geometry.cellCenterY(20);
  EXPECT_NEAR(mujocoHeight(w, d.get(), x, y), higher.at(20, 40), 1e-3);
}

TEST(World, PlacingOffTheTerrainIsAnError) {
  const World w = buildWorld(ramp(0), loadRobot("summit_xl"));
  DataPtr d = makeData(w);
  EXPECT_THROW(placeRobot(w, d.get(), -1.0, 1.0, 0.0), SimError);
  EXPECT_NO_THROW(placeRobot(w, d.get(), 3.0, 1.5, 0.5));
  const BaseState s = baseState(w, d.get());
  EXPECT_NEAR(s.yaw, 0.5, 1e-9);
  EXPECT_NEAR(s.z, 12.5 + w.robot.spawn_height_m + 0.02, 1e-6);
}

// Trials start on slopes: the robot is placed lying on the ground plane, so settling moves it by
// millimetres instead of dropping its downhill end (level, TRADR's fell 0.4 m on 30 deg and tumbled).
TEST(World, PlacedOnASlopeTheRobotLiesOnItAndStaysPut) {
  for (const std::string robot : {"summit_xl", "tradr"}) {
    const World w = buildWorld(ramp(25, 8, 4), loadRobot(robot));
    DataPtr d = makeData(w);
    for (const double yaw : {0.0, M_PI / 2}) {
      placeRobotOnGround(w, d.get(), 4.0, 2.0, yaw);
      const BaseState start = baseState(w, d.get());
      const double along = yaw == 0.0 ? std::abs(start.pitch) : std::abs(start.roll);
      EXPECT_NEAR(along * 180 / M_PI, 25.0, 0.5) << robot << " yaw " << yaw;
      auto controller = makeController(w);
      double settle_s = 0;
      ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, &settle_s));
      const BaseState end = baseState(w, d.get());
      EXPECT_LT(std::hypot(end.x - start.x, end.y - start.y), 0.05) << robot << " yaw " << yaw;
      EXPECT_LT(std::abs(end.roll - start.roll), 3 * M_PI / 180) << robot << " yaw " << yaw;
      EXPECT_LT(std::abs(end.pitch - start.pitch), 3 * M_PI / 180) << robot << " yaw " << yaw;
      EXPECT_LT(settle_s, 1.9) << robot << " yaw " << yaw << ": never came to rest";
    }
  }
}

// Deepest penetration of any robot geom into the terrain (m, >= 0).
double deepestPenetrationM(const World& w, const mjData* d) {
  double deepest = 0;
  for (int i = 0; i < d->ncon; ++i)
    if (d->contact[i].geom1 == w.terrain_geom || d->contact[i].geom2 == w.terrain_geom)
      deepest = std::max(deepest, -d->contact[i].dist);
  return deepest;
}

// The plane fit sees the ground under the footprint only: a robot backed up to a 0.2 m riser has its
// rear (TRADR's flippers, a wheel, a foot) over the step. Placed there, nothing may start inside the
// ground: a flipper started 0.19 m deep was thrown out by MuJoCo in one step, and the trial ended as
// a sim error or a robot flung metres away (3 % of a TRADR campaign before the fix).
TEST(World, PlacedWithItsRearOverARiserNothingStartsInsideTheGround) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Step;
  p.size_x_m = 6, p.size_y_m = 3, p.resolution_m = 0.05, p.at_m = 3.0, p.step_height_m = 0.2;
  const terrain::Heightmap step = terrain::generateTerrain(p);
  for (const std::string robot : {"summit_xl", "asguard", "tradr", "bspl5"}) {
    const World w = buildWorld(step, loadRobot(robot));
    DataPtr d = makeData(w);
    auto controller = makeController(w);
    for (double back = -0.1; back <= 0.5 + 1e-9; back += 0.1) {
      // Facing away from the riser (-x), the footprint's rear edge `back` m short of it.
      const double x = 3.0 - 0.5 * w.robot.footprint_m[0] - back;
      placeRobotOnGround(w, d.get(), x, 1.5, M_PI);
      EXPECT_LT(deepestPenetrationM(w, d.get()), 0.002) << robot << " at x " << x;
      const BaseState start = baseState(w, d.get());
      ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr)) << robot << " at x " << x;
      const BaseState end = baseState(w, d.get());
      // Propped on the step, TRADR slides up to 0.55 m while settling; before the fix it was flung 12 m.
      EXPECT_LT(std::hypot(end.x - start.x, end.y - start.y), 1.0) << robot << " at x " << x;
      EXPECT_LT(std::abs(end.roll), 0.5) << robot << " at x " << x;
    }
  }
}

// Star wheels start a trial at a seeded spoke phase: every wheel turned by the same angle, nothing in
// the ground; other robots are left as placed.
TEST(World, StarWheelsTurnedToAPhaseKeepTheirPatternAndStayOutOfTheGround) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 6, p.resolution_m = 0.05;
  const terrain::Heightmap flat = terrain::generateTerrain(p);
  for (const std::string robot : {"asguard", "asguard_coop", "summit_xl"}) {
    const World w = buildWorld(flat, loadRobot(robot));
    DataPtr d = makeData(w);
    placeRobotOnGround(w, d.get(), 3.0, 3.0, 0.3);
    const std::vector<mjtNum> before(d->qpos, d->qpos + w.model()->nq);
    turnStarWheels(w, d.get(), 0.5);
    const bool star = w.robot.locomotion == Locomotion::StarWheels;
    for (const auto* side : {&w.left_actuators, &w.right_actuators})
      for (int act : *side) {
        const int q = w.model()->jnt_qposadr[w.model()->actuator_trnid[2 * act]];
        EXPECT_NEAR(d->qpos[q] - before[static_cast<size_t>(q)], star ? 0.5 : 0.0, 1e-12) << robot;
      }
    EXPECT_LT(deepestPenetrationM(w, d.get()), 0.002) << robot;
  }
}

// With the phase drawn per trial, a coupled pair turns onto a leg either way about as often; placed
// on the same spokes every time it was stuck on every +45 deg entry and through every -45 deg one.
TEST(Trial, AStarWheeledRobotTurnsOntoALegEitherWayAboutAsOften) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 8, p.resolution_m = 0.05;
  const terrain::Heightmap flat = terrain::generateTerrain(p);
  const World w = buildWorld(flat, loadRobot("asguard_coop"));
  const terrain::TileGrid grid = terrain::makeTileGrid(flat.geometry, 0.65);
  int through[2] = {0, 0};
  std::set<double> phases;
  for (int side = 0; side < 2; ++side)
    for (std::uint64_t seed = 1; seed <= 8; ++seed) {
      TrialSpec spec;
      spec.row = 6, spec.col = 6, spec.dir = terrain::Direction::N, spec.seed = seed;
      spec.approach_m = 0.3;
      spec.approach_turn_rad = (side == 0 ? 1 : -1) * M_PI / 4;
      DataPtr d = makeData(w);
      const TrialResult r = runTrial(w, d.get(), grid, spec);
      through[side] += r.outcome == Outcome::Success;
      EXPECT_GE(r.start_wheel_phase_rad, 0.0);
      EXPECT_LT(r.start_wheel_phase_rad, 2 * M_PI / 5);
      phases.insert(r.start_wheel_phase_rad);
    }
  EXPECT_EQ(phases.size(), 8u) << "the phase comes from the seed";
  EXPECT_LE(std::abs(through[0] - through[1]), 3) << "+45: " << through[0] << " of 8, -45: " << through[1] << " of 8";
  EXPECT_GT(through[0] + through[1], 0);
}

// asguard_coop's rear half steers itself toward the front one through the latch's yaw: a 90 deg corner
// on flat ground is driven as an articulated turn (the latch bends, then straightens on the next
// leg), and an on-the-spot turn keeps the latch near straight instead of folding it to its stop.
TEST(Drive, TheCoupledPairArticulatesThroughACornerAndTurnsOnTheSpotUnfolded) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 10, p.resolution_m = 0.05;
  const World w = buildWorld(terrain::generateTerrain(p), loadRobot("asguard_coop"));
  ASSERT_EQ(w.rear_actuators.size(), 4u);
  ASSERT_GE(w.articulation_qpos, 0);
  DataPtr d = makeData(w);
  auto controller = makeController(w);
  placeRobotOnGround(w, d.get(), 3.0, 3.0, 0.0);
  ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
  double max_bend = 0, last_bend = 0;
  DriveSpec leg;
  leg.follow_line = true;
  leg.goal_tolerance_m = 0.3;
  leg.observer = [&](const mjData* data) {
    last_bend = data->qpos[w.articulation_qpos];
    max_bend = std::max(max_bend, std::abs(last_bend));
  };
  leg.line_from_x_m = 3.0, leg.line_from_y_m = 3.0, leg.goal_x_m = 5.0, leg.goal_y_m = 3.0, leg.time_limit_s = 15;
  ASSERT_EQ(driveToGoal(w, d.get(), *controller, leg).outcome, Outcome::Success);
  EXPECT_LT(max_bend, 0.1) << "straight on, the halves stay in line";
  leg.line_from_x_m = 5.0, leg.line_from_y_m = 3.0, leg.goal_x_m = 5.0, leg.goal_y_m = 6.0;
  const DriveResult corner = driveToGoal(w, d.get(), *controller, leg);
  ASSERT_EQ(corner.outcome, Outcome::Success) << corner.detail;
  EXPECT_GT(max_bend, 0.25) << "the corner bends the latch";
  EXPECT_LT(std::abs(last_bend), 0.15) << "and the next leg straightens it";

  placeRobotOnGround(w, d.get(), 5.0, 5.0, 0.0);
  ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
  const TwistResult spin = runTwist(w, d.get(), *controller, 0.0, w.robot.max_yaw_rate_radps, 4.0);
  ASSERT_TRUE(spin.ok);
  EXPECT_GT(spin.yaw_rate_radps, 0.08);
  EXPECT_LT(std::abs(d->qpos[w.articulation_qpos]), 0.3) << "folded at the latch";
}

// A path slows into its corners (DriveSpec::arrive_speed_mps): on flat ground the summit_xl crosses
// into the goal's tolerance circle at 1.17 m/s (1.5 nominal), and at no more than the asked 0.6 m/s
// when asked; both arrive.
TEST(Drive, ArrivesNoFasterThanAsked) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = 8, p.size_y_m = 3, p.resolution_m = 0.05;
  const World w = buildWorld(terrain::generateTerrain(p), loadRobot("summit_xl"));
  auto speedOnArrival = [&](double arrive_speed_mps) {
    DataPtr d = makeData(w);
    auto controller = makeController(w);
    placeRobotOnGround(w, d.get(), 1.5, 1.5, 0.0);
    EXPECT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
    DriveSpec spec;
    spec.goal_x_m = 6.0, spec.goal_y_m = 1.5, spec.goal_tolerance_m = 0.3, spec.time_limit_s = 10;
    spec.arrive_speed_mps = arrive_speed_mps;
    const DriveResult r = driveToGoal(w, d.get(), *controller, spec);
    EXPECT_EQ(r.outcome, Outcome::Success) << r.detail;
    return std::hypot(d->qvel[w.root_dof], d->qvel[w.root_dof + 1]);
  };
  EXPECT_GT(speedOnArrival(0.0), 1.0);  // slowing inside its 0.4 m slowdown radius only
  EXPECT_LT(speedOnArrival(0.6), 0.7);
}

// A replay leg that enters tile 14,13 of mixed terrain seed 4 heading north and turns 45 deg toward its
// NE neighbour: TRADR pivots with its flippers raised, the front left one lands on a 0.27 m rock beside
// the tile and both belts stall. Without backing off it sat there for 30 s ("stuck" in 4 of the
// held-out validation's paths); with it the leg ends at the goal.
TEST(Drive, ATrackedRobotWhosePivotWedgesOnARockBacksOffAndGetsThere) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Mixed;
  p.size_x_m = p.size_y_m = 20.0;
  p.seed = 4;
  const terrain::Heightmap map = terrain::generateTerrain(p);
  const World w = buildWorld(map, loadRobot("tradr"));
  const terrain::TileGrid grid = terrain::makeTileGrid(map.geometry, 0.65);
  const double cx = grid.centerX(13), cy = grid.centerY(14);
  DataPtr d = makeData(w);
  auto controller = makeController(w);
  placeRobotOnGround(w, d.get(), cx, cy - 0.3, 0.5 * M_PI);
  ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
  DriveSpec spec;  // as plan::replayRoute drives a leg
  spec.goal_x_m = grid.centerX(14), spec.goal_y_m = grid.centerY(13);
  spec.follow_line = true, spec.line_from_x_m = cx, spec.line_from_y_m = cy;
  spec.goal_tolerance_m = legGoalToleranceM(grid.tile_m);
  spec.time_limit_s = 3.0 * std::hypot(spec.goal_x_m - cx, spec.goal_y_m - cy) / w.robot.nominal_speed_mps + 3.0;
  const DriveResult r = driveToGoal(w, d.get(), *controller, spec);
  EXPECT_EQ(r.outcome, Outcome::Success) << r.detail;
}

// tradr turns on the spot beyond its turn_in_place_deg of heading error, flippers raised as for any
// pivot, instead of sweeping its 1.2 m of flippers sideways through a corner on the ground.
TEST(Drive, ATrackedRobotTurnsOnTheSpotBeyondItsTurnInPlaceAngle) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 6, p.resolution_m = 0.05;
  const terrain::Heightmap flat = terrain::generateTerrain(p);
  // The base's largest distance from the straight line to a goal 46 deg to its left.
  auto widestSwing = [&](const RobotSpec& robot) {
    const World w = buildWorld(flat, robot);
    DataPtr d = makeData(w);
    auto controller = makeController(w);
    placeRobotOnGround(w, d.get(), 2.0, 2.0, 0.0);
    EXPECT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
    DriveSpec spec;
    const double bearing = 0.8;
    spec.goal_x_m = 2.0 + 2.5 * std::cos(bearing), spec.goal_y_m = 2.0 + 2.5 * std::sin(bearing);
    spec.goal_tolerance_m = 0.16, spec.time_limit_s = 15;
    double widest = 0;
    spec.observer = [&](const mjData* dd) {
      const BaseState s = baseState(w, dd);
      widest = std::max(widest, std::abs(-(s.x - 2.0) * std::sin(bearing) + (s.y - 2.0) * std::cos(bearing)));
    };
    const DriveResult r = driveToGoal(w, d.get(), *controller, spec);
    EXPECT_EQ(r.outcome, Outcome::Success) << r.detail;
    return widest;
  };
  RobotSpec tradr = loadRobot("tradr");
  ASSERT_LT(tradr.turn_in_place_rad, 0.6);
  const double pivoting = widestSwing(tradr);
  tradr.turn_in_place_rad = 60 * M_PI / 180;  // every other robot's: it drives on while it turns
  const double driving = widestSwing(tradr);
  EXPECT_LT(pivoting, 0.10);  // measured 0.080 m (25 deg), against 0.136 m (60 deg)
  EXPECT_GT(driving, pivoting + 0.03) << pivoting;
}

// Braked belts and stiff legs hum at a few cm/s without going anywhere; settling must still end.
TEST(Settle, TrackedAndLeggedRobotsComeToRestBeforeTheLimit) {
  for (const std::string robot : {"tradr", "bspl5"}) {
    const World w = buildWorld(ramp(0), loadRobot(robot));
    DataPtr d = makeData(w);
    placeRobotOnGround(w, d.get(), 3.0, 1.5, 0.0);
    auto controller = makeController(w);
    double settle_s = 0;
    ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, &settle_s));
    EXPECT_LT(settle_s, 1.0) << robot;
    EXPECT_GT(settle_s, 0.15) << robot;  // the rest window is 0.15 s
  }
}

TEST(MujocoHandlers, ErrorsThrowInsteadOfExiting) {
  installMujocoHandlers();
  EXPECT_THROW(mju_error("provoked"), SimError);
  mju_warning("a recorded warning");
  const auto warnings = takeMujocoWarnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("recorded"), std::string::npos);
}

TEST(Instability, AnAbsurdTimeStepEndsAsSimErrorNotACrash) {
  WorldOptions opts;
  opts.timestep_s = 0.5;
  const World w = buildWorld(ramp(0), loadRobot("summit_xl"), opts);
  DataPtr d = makeData(w);
  auto controller = makeController(w);
  placeRobot(w, d.get(), 3.0, 1.5, 0.0, 0.5);
  DriveSpec spec;
  spec.goal_x_m = 5.0;
  spec.goal_y_m = 1.5;
  spec.time_limit_s = 60;
  const DriveResult r = driveToGoal(w, d.get(), *controller, spec);
  EXPECT_EQ(r.outcome, Outcome::SimError) << outcomeName(r.outcome) << " " << r.detail;
}

TEST(Robots, BuiltInsLoadWithTheirSidecars) {
  const auto names = listRobots();
  for (const char* n : {"summit_xl", "asguard", "asguard_coop", "tradr", "bspl5", "trx4"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  const RobotSpec s = loadRobot("summit_xl");
  EXPECT_DOUBLE_EQ(s.mass_kg, 51.0);
  EXPECT_EQ(s.left_actuators.size(), 2u);
  const World w = buildWorld(ramp(0), s);
  EXPECT_NEAR(mj_getTotalmass(w.model()), 51.0, 0.5);  // the MJCF agrees with ROBOTS.md
  EXPECT_NEAR(mj_getTotalmass(buildWorld(ramp(0), loadRobot("asguard")).model()), 10.0, 0.5);
  EXPECT_NEAR(mj_getTotalmass(buildWorld(ramp(0), loadRobot("tradr")).model()), 29.0, 0.5);
  EXPECT_NEAR(mj_getTotalmass(buildWorld(ramp(0), loadRobot("bspl5")).model()), 6.0, 0.1);
  EXPECT_EQ(loadRobot("bspl5").legs.size(), 4u);
  EXPECT_NEAR(mj_getTotalmass(buildWorld(ramp(0), loadRobot("trx4")).model()), 2.8, 0.05);
}

// tradr's flippers reach 0.26 m beyond its folded 0.68 m in the flat posture: its features look under
// 1.2 m (feature_footprint_m) while placement keeps 0.68 m; the others use footprint_m for both.
TEST(Robots, TradrsFeaturesSeeWhatItsFlippersReach) {
  const RobotSpec tradr = loadRobot("tradr"), summit = loadRobot("summit_xl");
  EXPECT_EQ(summit.feature_footprint_m, summit.footprint_m);
  EXPECT_DOUBLE_EQ(tradr.footprint_m[0], 0.68);
  EXPECT_DOUBLE_EQ(footprintOf(tradr).length_m, 1.20);
  terrain::Heightmap t = ramp(0, 6, 6);
  const terrain::TileGrid grid = terrain::makeTileGrid(t.geometry, 0.65);
  // A 0.15 m ridge 0.45-0.55 m east of tile (4, 4)'s centre: beyond the folded tracks, under the flippers.
  for (int r = 0; r < t.rows(); ++r)
    for (int c = 0; c < t.cols(); ++c) {
      const double dx = t.geometry.cellCenterX(c) - grid.centerX(4);
      if (dx > 0.45 && dx < 0.55) t.elevation_m(r, c) += 0.15f;
    }
  const auto stats = terrain::computeTileStats(t, grid);
  const auto seen = terrain::transitionFeatures(t, grid, stats, 4, 4, terrain::Direction::E, footprintOf(tradr));
  const auto folded = terrain::transitionFeatures(t, grid, stats, 4, 4, terrain::Direction::E, {0.68, 0.59});
  EXPECT_GT(seen.footprint_start_rise_m, 0.1);
  EXPECT_LT(folded.footprint_start_rise_m, 0.02);
  // Placement still rests on the folded footprint: the ground plane under it ignores the box.
  const World w = buildWorld(t, tradr);
  const auto plane = groundPlaneUnder(w, grid.centerX(4), grid.centerY(4), 0.0);
  ASSERT_TRUE(plane);
  EXPECT_LT(plane->max_rise_m, 0.02);
}

void writeRobot(const std::filesystem::path& dir, const std::string& sidecar, const std::string& mjcf) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "robot.json") << sidecar;
  std::ofstream(dir / "r.xml") << mjcf;
}

std::string errorOf(const std::string& dir) {
  try {
    const RobotSpec r = loadRobot(dir);
    buildWorld(ramp(0), r);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Robots, BadRobotsGetClearErrors) {
  EXPECT_NE(errorOf("hovercraft").find("unknown robot 'hovercraft'"), std::string::npos);
  const auto dir = testing::scratchDir("bad_robots");
  const std::string good = std::string(std::istreambuf_iterator<char>(
      *std::make_unique<std::ifstream>(modelsDir() + "/summit_xl/robot.json")), {});
  const std::string mjcf = std::string(std::istreambuf_iterator<char>(
      *std::make_unique<std::ifstream>(modelsDir() + "/summit_xl/summit_xl.xml")), {});
  std::string sidecar = good;
  sidecar.replace(sidecar.find("summit_xl.xml"), 13, "r.xml");

  writeRobot(dir / "ok", sidecar, mjcf);
  EXPECT_EQ(errorOf((dir / "ok").string()), "");

  // Writes the robot, loads it once and expects `needle` in the error it gets.
  auto expectError = [&](const std::string& name, const std::string& text, const std::string& needle,
                         const std::string& model = "") {
    writeRobot(dir / name, text, model.empty() ? mjcf : model);
    const std::string error = errorOf((dir / name).string());
    EXPECT_NE(error.find(needle), std::string::npos) << name << ": " << error;
  };
  expectError("broken_json", "{ \"name\": ", "malformed JSON");

  std::string no_speed = sidecar;
  no_speed.replace(no_speed.find("\"nominal_speed_mps\""), 19, "\"speed\"");
  expectError("missing", no_speed, "missing field 'nominal_speed_mps'");

  std::string typed = sidecar;
  typed.replace(typed.find("\"mass_kg\": 51.0"), 15, "\"mass_kg\": \"heavy\"");
  expectError("typed", typed, "'mass_kg' must be a number");

  std::string flat = sidecar;
  flat.replace(flat.find("\"footprint_m\": [0.73, 0.61]"), 27, "\"footprint_m\": [0.73, 0]");
  expectError("flat", flat, "'footprint_m' = [0.73, 0]");

  std::string feature = sidecar;
  feature.replace(feature.find("\"footprint_m\": [0.73, 0.61]"), 27, "\"footprint_m\": [0.73, 0.61], \"feature_footprint_m\": [-1, 0.6]");
  expectError("feature", feature, "'feature_footprint_m' = [-1, 0.6]");
  feature.replace(feature.find("[-1, 0.6]"), 9, "\"wide\"");
  expectError("feature", feature, "'feature_footprint_m' must be an array of two numbers");

  std::string pivot = sidecar;
  pivot.replace(pivot.find("\"heading_kp\""), 12, "\"turn_in_place_deg\": 2, \"heading_kp\"");
  expectError("pivot", pivot, "'controller.turn_in_place_deg'");

  expectError("bad_mjcf", sidecar, "r.xml", "<mujoco><worldbody><body><geom type=\"sphere\"/></body></worldbody>");

  std::string bad_act = sidecar;
  bad_act.replace(bad_act.find("\"wheel_fl\""), 10, "\"wheel_xx\"");
  expectError("bad_act", bad_act, "'wheel_xx'");
}

TEST(Robots, BadArticulationsGetClearErrors) {
  const auto dir = testing::scratchDir("bad_articulation");
  std::string good = testing::slurp(modelsDir() + "/asguard_coop/robot.json");
  const std::string mjcf = testing::slurp(modelsDir() + "/asguard_coop/asguard_coop.xml");
  good.replace(good.find("asguard_coop.xml"), 16, "r.xml");
  writeRobot(dir / "ok", good, mjcf);
  EXPECT_EQ(errorOf((dir / "ok").string()), "");
  // The sidecar with `from` replaced by `to` must fail naming `needle`.
  auto expectError = [&](const std::string& name, const std::string& from, const std::string& to, const std::string& needle) {
    std::string bad = good;
    bad.replace(bad.find(from), from.size(), to);
    writeRobot(dir / name, bad, mjcf);
    const std::string error = errorOf((dir / name).string());
    EXPECT_NE(error.find(needle), std::string::npos) << error;
  };
  expectError("not_drive", "[\"rear_wheel_fl\", ", "[\"latch_motor\", ",
              "'articulation.rear_actuators' names 'latch_motor', which is not a drive actuator");
  expectError("no_joint", "\"joint\": \"latch_yaw\"", "\"joint\": \"latch_twist\"", "articulation joint 'latch_twist' is not a hinge");
  expectError("no_list", "\"rear_actuators\"", "\"rear_wheels\"", "articulation.rear_actuators");
}

TEST(Robots, BadTrackedRobotsGetClearErrors) {
  const auto dir = testing::scratchDir("bad_tracked");
  const std::string good = testing::slurp(modelsDir() + "/tradr/robot.json");
  const std::string mjcf = testing::slurp(modelsDir() + "/tradr/tradr.xml");
  std::string sidecar = good;
  sidecar.replace(sidecar.find("tradr.xml"), 9, "r.xml");
  writeRobot(dir / "ok", sidecar, mjcf);
  EXPECT_EQ(errorOf((dir / "ok").string()), "");

  std::string mode = sidecar;
  mode.replace(mode.find("\"mode\": \"auto\""), 14, "\"mode\": \"fly\"");
  writeRobot(dir / "mode", mode, mjcf);
  EXPECT_NE(errorOf((dir / "mode").string()).find("'flippers.mode' = 'fly'"), std::string::npos);

  std::string no_climb = sidecar;
  no_climb.replace(no_climb.find("\"climb\""), 7, "\"clamb\"");
  writeRobot(dir / "no_climb", no_climb, mjcf);
  EXPECT_NE(errorOf((dir / "no_climb").string()).find("lacks the posture 'climb'"), std::string::npos);

  // An MJCF without belt geoms cannot be a tracked robot.
  std::string no_belts = mjcf;
  for (std::size_t at; (at = no_belts.find(" user=\"")) != std::string::npos;)
    no_belts.erase(at, no_belts.find('"', at + 7) - at + 1);
  writeRobot(dir / "no_belts", sidecar, no_belts);
  EXPECT_NE(errorOf((dir / "no_belts").string()).find("needs belt geoms"), std::string::npos);
}

TEST(Robots, BadLeggedRobotsGetClearErrors) {
  const auto dir = testing::scratchDir("bad_legged");
  const std::string good = testing::slurp(modelsDir() + "/bspl5/robot.json");
  const std::string mjcf = testing::slurp(modelsDir() + "/bspl5/bspl5.xml");
  std::string sidecar = good;
  sidecar.replace(sidecar.find("bspl5.xml"), 9, "r.xml");
  writeRobot(dir / "ok", sidecar, mjcf);
  EXPECT_EQ(errorOf((dir / "ok").string()), "");

  std::string side = sidecar;
  side.replace(side.find("\"side\": \"left\""), 14, "\"side\": \"up\"");
  writeRobot(dir / "side", side, mjcf);
  EXPECT_NE(errorOf((dir / "side").string()).find("gait.legs[0].side' = 'up'"), std::string::npos);

  std::string reach = sidecar;
  reach.replace(reach.find("\"stance_extension_m\": 0.20"), 26, "\"stance_extension_m\": 0.35");
  writeRobot(dir / "reach", reach, mjcf);
  EXPECT_NE(errorOf((dir / "reach").string()).find("gait.stance_extension_m"), std::string::npos);

  std::string mode = sidecar;
  mode.replace(mode.find("\"mode\": \"raibert\""), 17, "\"mode\": \"gallop\"");
  writeRobot(dir / "mode", mode, mjcf);
  EXPECT_NE(errorOf((dir / "mode").string()).find("'gait.mode' = 'gallop' is neither open_loop nor raibert"),
            std::string::npos);

  std::string tall = sidecar;
  tall.replace(tall.find("\"stance_height_m\": 0.20"), 23, "\"stance_height_m\": 0.31");
  writeRobot(dir / "tall", tall, mjcf);
  EXPECT_NE(errorOf((dir / "tall").string()).find("gait.stance_height_m"), std::string::npos);

  std::string duty = sidecar;
  duty.replace(duty.find("\"duty_factor\": 0.7"), 18, "\"duty_factor\": 1.5");
  writeRobot(dir / "duty", duty, mjcf);
  EXPECT_NE(errorOf((dir / "duty").string()).find("gait.duty_factor"), std::string::npos);

  std::string slow_top = sidecar;
  slow_top.replace(slow_top.find("\"max_speed_mps\": 1.0"), 20, "\"max_speed_mps\": 0.2");
  writeRobot(dir / "slow_top", slow_top, mjcf);
  EXPECT_NE(errorOf((dir / "slow_top").string()).find("max_speed_mps"), std::string::npos);

  std::string motor = sidecar;
  motor.replace(motor.find("\"rr_b\""), 6, "\"rr_x\"");
  writeRobot(dir / "motor", motor, mjcf);
  EXPECT_NE(errorOf((dir / "motor").string()).find("'rr_x'"), std::string::npos);
}

}  // namespace
}  // namespace travsim::sim
