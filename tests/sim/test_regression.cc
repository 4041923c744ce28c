// Fixed-terrain regression tests: what each robot model can and cannot do. Tolerances are stated
// per test; the envelope figures they protect are in models/README.md.
#include "sim/sim.h"
#include "terrain/generators.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace travsim::sim {
namespace {

struct Expectation {
  const char* robot;
  // `travsim envelope` as models/README.md's table gives it (2026-12-17 physics; asguard_coop and
  // bspl5 2026-12-18 (twentieth session) with its roll feedforward and 65 % careful duty, turns the
  // mean of four spins since then).
  double envelope_ramp_deg, envelope_step_m, envelope_ditch_m;
  double envelope_turn_radps;  ///< pinned to at least 0.8 x this (a spin's rate scatters)
  /// An issue's goals, held exactly (the largest pass of each sweep); 0: none. bspl5: issue 21's
  /// ramp >= 20 deg, step >= 0.10 m, ditch >= 0.10 m for a Minitaur-class robot.
  double goal_ramp_deg = 0, goal_step_m = 0, goal_ditch_m = 0;
};

const Expectation kRobots[] = {
    {"summit_xl", 45, 0.22, 0.25, 2.73},
    {"asguard", 35, 0.22, 0.25, 1.28},
    {"asguard_coop", 35, 0.38, 0.60, 0.39},
    {"tradr", 40, 0.32, 0.30, 1.27},
    {"bspl5", 20, 0.12, 0.15, 0.80, 20, 0.10, 0.10},
    {"trx4", 45, 0.08, 0.10, 0.14},
};

// The probe sweeps' spacing (sim/envelope.h): a pin is one probe step either way.
constexpr double kRampProbeStepDeg = 5, kStepProbeStepM = 0.02, kDitchProbeStepM = 0.05;

class RobotRegression : public ::testing::TestWithParam<Expectation> {};

bool passes(const Expectation& e, ProbeFamily family, double value, std::string* why) {
  const ProbeResult r = runProbe(loadRobot(e.robot), family, value);
  *why = std::string(outcomeName(r.drive.outcome)) + " " + r.drive.detail;
  return r.drive.outcome == Outcome::Success;
}

TEST_P(RobotRegression, ReachesAGoalThreeMetresAheadAndHoldsStill) {
  const RobotSpec robot = loadRobot(GetParam().robot);
  const ProbeCourse course = makeProbeCourse(robot, ProbeFamily::Flat, 3.0);
  const World w = buildWorld(course.terrain, robot);
  DataPtr d = makeData(w);
  auto controller = makeController(w);
  placeRobot(w, d.get(), course.start_x_m, course.start_y_m, 0.0);
  ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
  DriveSpec spec;
  spec.goal_x_m = course.goal_x_m;
  spec.goal_y_m = course.goal_y_m;
  spec.time_limit_s = 1.5 * 3.0 / robot.nominal_speed_mps;  // 1.5x the nominal time
  const DriveResult r = driveToGoal(w, d.get(), *controller, spec);
  EXPECT_EQ(r.outcome, Outcome::Success) << r.detail;

  // Stop: the base stays within 2 cm over 2 s once it has braked (0.5 s).
  controller->stop();
  for (int i = 0; i < static_cast<int>(0.5 / w.model()->opt.timestep); ++i) {
    controller->update(w.model(), d.get());
    ASSERT_TRUE(stepChecked(w, d.get()));
  }
  const BaseState a = baseState(w, d.get());
  for (int i = 0; i < static_cast<int>(2.0 / w.model()->opt.timestep); ++i) {
    controller->update(w.model(), d.get());
    ASSERT_TRUE(stepChecked(w, d.get()));
  }
  const BaseState b = baseState(w, d.get());
  EXPECT_LT(std::hypot(b.x - a.x, b.y - a.y), 0.02);
}

TEST_P(RobotRegression, AWallOfSixtyCentimetresStopsIt) {
  std::string why;
  EXPECT_FALSE(passes(GetParam(), ProbeFamily::Step, 0.60, &why)) << why;
}

// The whole sweep, pinned to the documented envelope within one probe step (issue 21): a model change
// that moves a robot's ramp, step or ditch further than that must update models/README.md too. The
// on-the-spot turn must keep at least 0.8 of its documented rate, upright, and the sweep must meet
// the robot's goals.
TEST_P(RobotRegression, ItsEnvelopeIsTheDocumentedOneWithinOneProbeStep) {
  const Envelope e = runEnvelope(loadRobot(GetParam().robot));
  constexpr double kSlack = 1e-9;
  EXPECT_NEAR(e.ramp_up_deg, GetParam().envelope_ramp_deg, kRampProbeStepDeg + kSlack);
  EXPECT_NEAR(e.step_m, GetParam().envelope_step_m, kStepProbeStepM + kSlack);
  EXPECT_NEAR(e.ditch_m, GetParam().envelope_ditch_m, kDitchProbeStepM + kSlack);
  EXPECT_GE(e.turn_rate_radps, 0.8 * GetParam().envelope_turn_radps) << "NaN: it tipped turning on the spot";
  EXPECT_GE(e.ramp_up_deg, GetParam().goal_ramp_deg);
  EXPECT_GE(e.step_m, GetParam().goal_step_m - kSlack);
  EXPECT_GE(e.ditch_m, GetParam().goal_ditch_m - kSlack);
}

TEST_P(RobotRegression, SameProbeSameNumbers) {
  const RobotSpec robot = loadRobot(GetParam().robot);
  const ProbeResult a = runProbe(robot, ProbeFamily::Step, 0.1);
  const ProbeResult b = runProbe(robot, ProbeFamily::Step, 0.1);
  EXPECT_EQ(a.drive.steps, b.drive.steps);
  EXPECT_EQ(a.drive.end.x, b.drive.end.x);
  EXPECT_EQ(a.drive.end.z, b.drive.end.z);
}

INSTANTIATE_TEST_SUITE_P(Robots, RobotRegression, ::testing::ValuesIn(kRobots),
                         [](const auto& info) { return std::string(info.param.robot); });

TEST(SummitXl, ReachesItsTopSpeedAndTurnsOnTheSpot) {
  double speed = 0, turn = 0;
  measureFlat(loadRobot("summit_xl"), &speed, &turn);
  EXPECT_NEAR(speed, 1.5, 0.05);
  EXPECT_GE(turn, 2.5);
}

TEST(AsguardCoop, ClimbsAStepASingleAsguardCannot) {
  std::string why;
  const Expectation single = kRobots[1], coop = kRobots[2];
  EXPECT_FALSE(passes(single, ProbeFamily::Step, 0.30, &why)) << why;
  EXPECT_TRUE(passes(coop, ProbeFamily::Step, 0.30, &why)) << why;
}

TEST(Tradr, DrivesAtTrackSpeedAndTurnsOnTheSpotLikeTheRealRobot) {
  double speed = 0, turn = 0;
  measureFlat(loadRobot("tradr"), &speed, &turn);
  EXPECT_NEAR(speed, 0.60, 0.03);
  // Real robot: steering efficiency about 0.41 of the ideal 3.0 rad/s.
  EXPECT_GE(turn, 1.0);
  EXPECT_LE(turn, 1.4);
}

TEST(Tradr, ClimbsATwentyCentimetreStepWithItsFlippersAndNotWithThemHeldFlat) {
  RobotSpec robot = loadRobot("tradr");
  ASSERT_EQ(robot.flipper_mode, "auto");
  const ProbeResult with_flippers = runProbe(robot, ProbeFamily::Step, 0.20);
  EXPECT_EQ(with_flippers.drive.outcome, Outcome::Success) << with_flippers.drive.detail;
  robot.flipper_mode = "flat";
  const ProbeResult flat = runProbe(robot, ProbeFamily::Step, 0.20);
  EXPECT_EQ(flat.drive.outcome, Outcome::Stuck) << outcomeName(flat.drive.outcome) << " " << flat.drive.detail;
}

TEST(Tradr, ClimbsAFlightOfStairs) {
  // Five risers of 0.17 m on 0.29 m treads (a 30 deg flight), landing 0.85 m up.
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Stairs;
  p.size_x_m = 6, p.size_y_m = 3, p.at_m = 2.0, p.rise_m = 0.17, p.run_m = 0.29, p.stair_count = 5;
  const RobotSpec robot = loadRobot("tradr");
  const World w = buildWorld(terrain::generateTerrain(p), robot);
  DataPtr d = makeData(w);
  auto controller = makeController(w);
  placeRobot(w, d.get(), 1.0, 1.5, 0.0);
  ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
  DriveSpec spec;
  spec.goal_x_m = 2.0 + 5 * 0.29 + 0.8, spec.goal_y_m = 1.5, spec.time_limit_s = 20;
  const DriveResult r = driveToGoal(w, d.get(), *controller, spec);
  EXPECT_EQ(r.outcome, Outcome::Success) << r.detail;
  EXPECT_GT(r.end.z, 0.85);
}

// Issue 21's goals for the closed-loop trot (a Minitaur runs 2 m/s and turns 1 rad/s): 1.14 m/s and
// 0.80 rad/s measured (0.8 commanded, four 12 s spins); the turn needs the feet gathered under the
// body (turn_gather_m).
TEST(Bspl5, RunsAMetrePerSecondAndTurnsOnTheSpotAtEightTenthsOfARadianPerSecond) {
  double speed = 0, turn = 0;
  measureFlat(loadRobot("bspl5"), &speed, &turn);
  EXPECT_GE(speed, 1.0);
  EXPECT_LE(speed, 1.3);
  EXPECT_GE(turn, 0.75);
  RobotSpec spread = loadRobot("bspl5");
  spread.turn_gather_m = 0;
  measureFlat(spread, &speed, &turn);
  EXPECT_LT(turn, 0.7) << "feet left at the hips turn as well: the gathered stance is not what turns it";
}

// Commanded 1.5 rad/s on the spot, the gathered trot rolls bspl5 over (5 of 8 spins; 1 rad/s: 2 of
// 8, why its max_yaw_rate_radps is 0.8): the envelope gives no turn rate for a robot on its back.
TEST(Bspl5, TheEnvelopeGivesNoTurnRateWhereTheTurnRollsItOver) {
  RobotSpec robot = loadRobot("bspl5");
  robot.max_yaw_rate_radps = 1.5;
  double speed = 0, turn = 0;
  measureFlat(robot, &speed, &turn);
  EXPECT_TRUE(std::isnan(turn)) << turn;
  EXPECT_GE(speed, 1.0);
}

// The open-loop pattern generator is still a mode a sidecar can choose (gait.mode open_loop): with
// bspl5's links it walks forward on flat ground, much slower than the closed-loop trot.
TEST(Bspl5, TheOpenLoopModeStillWalks) {
  RobotSpec robot = loadRobot("bspl5");
  ASSERT_EQ(robot.gait_mode, "raibert");
  robot.gait_mode = "open_loop";
  robot.gait_frequency_hz = 2.0, robot.skid_factor = 2.0, robot.heading_kp = 2.0;  // the former sidecar's
  double speed = 0, turn = 0;
  measureFlat(robot, &speed, &turn);
  EXPECT_GT(speed, 0.3);
  EXPECT_LT(speed, 0.8);
}

// Trot with heading feedback on flat ground: 5 m at the nominal command.
TEST(Bspl5, TrotsAtLeastThirtyCentimetresPerSecondAndHoldsItsHeadingOverFiveMetres) {
  const RobotSpec robot = loadRobot("bspl5");
  const ProbeCourse course = makeProbeCourse(robot, ProbeFamily::Flat, 8.0);
  const World w = buildWorld(course.terrain, robot);
  DataPtr d = makeData(w);
  auto controller = makeController(w);
  placeRobot(w, d.get(), 1.5, course.start_y_m, 0.0);
  ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
  const BaseState start = baseState(w, d.get());
  controller->setTwist(robot.nominal_speed_mps, 0.0);
  double worst_heading = 0;
  BaseState s = start;
  const double t0 = d->time;
  while (std::hypot(s.x - start.x, s.y - start.y) < 5.0 && d->time - t0 < 30.0) {
    controller->update(w.model(), d.get());
    ASSERT_TRUE(stepChecked(w, d.get()));
    s = baseState(w, d.get());
    worst_heading = std::max(worst_heading, std::abs(std::remainder(s.yaw - start.yaw, 2 * M_PI)));
  }
  const double speed = std::hypot(s.x - start.x, s.y - start.y) / (d->time - t0);
  EXPECT_GE(speed, 0.30);
  EXPECT_LT(worst_heading, 10.0 * M_PI / 180.0);
  EXPECT_GT(s.x - start.x, 4.8);  // it went forward, not round
}

// Walking along a 15 deg side slope (a ramp rising east, the robot heading north), the legs' roll
// feedforward keeps the body level: the posture feedback alone (posture_kp 2) leaves it rolled toward
// the low side by half the slope (0.14 rad, 0.03 with it). Mean |roll| over 3 s of walking, after
// 1 s to start; the walk must cover a metre.
double meanRollWalkingAcrossASlope(const RobotSpec& robot) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Ramp;
  p.size_x_m = 6, p.size_y_m = 6, p.slope_deg = 15, p.at_m = 0.5;
  const World w = buildWorld(terrain::generateTerrain(p), robot);
  DataPtr d = makeData(w);
  auto controller = makeController(w);
  placeRobotOnGround(w, d.get(), 3.0, 1.0, M_PI / 2);
  EXPECT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
  controller->setTwist(robot.nominal_speed_mps, 0.0);
  double roll_sum = 0;
  int n = 0;
  const double t0 = d->time;
  while (d->time - t0 < 4.0) {
    controller->update(w.model(), d.get());
    if (!stepChecked(w, d.get())) return std::nan("");
    if (d->time - t0 > 1.0) roll_sum += std::abs(baseState(w, d.get()).roll), ++n;
  }
  EXPECT_GT(baseState(w, d.get()).y, 2.0) << "it did not walk along the slope";
  return roll_sum / n;
}

TEST(Bspl5, ItsLegsHoldTheBodyLevelAcrossASideSlope) {
  RobotSpec robot = loadRobot("bspl5");
  ASSERT_EQ(robot.roll_feedforward, 1.0);
  const double with_feedforward = meanRollWalkingAcrossASlope(robot);
  robot.roll_feedforward = 0;
  const double feedback_only = meanRollWalkingAcrossASlope(robot);
  EXPECT_LT(with_feedforward, 0.05) << "feedback alone: " << feedback_only;
  EXPECT_GT(feedback_only, 0.06);
}

// The toe constraint closes every five-bar leg: while trotting the two distal links' toe points stay
// within a few millimetres of each other (a loose chain would let the leg fold).
TEST(Bspl5, ItsFiveBarLegsStayClosedWhileTrotting) {
  const RobotSpec robot = loadRobot("bspl5");
  const ProbeCourse course = makeProbeCourse(robot, ProbeFamily::Flat, 4.0);
  const World w = buildWorld(course.terrain, robot);
  const mjModel* m = w.model();
  ASSERT_EQ(m->neq, 4);
  DataPtr d = makeData(w);
  auto controller = makeController(w);
  placeRobot(w, d.get(), 1.5, course.start_y_m, 0.0);
  ASSERT_TRUE(settle(w, d.get(), *controller, 2.0, nullptr));
  controller->setTwist(robot.nominal_speed_mps, 0.0);
  double worst_gap = 0;
  for (int i = 0; i < 3000; ++i) {
    controller->update(m, d.get());
    ASSERT_TRUE(stepChecked(w, d.get()));
    for (int e = 0; e < m->neq; ++e) {
      const int b1 = m->eq_obj1id[e], b2 = m->eq_obj2id[e];
      mjtNum p1[3], p2[3];
      mju_rotVecMat(p1, m->eq_data + mjNEQDATA * e, d->xmat + 9 * b1);
      mju_rotVecMat(p2, m->eq_data + mjNEQDATA * e + 3, d->xmat + 9 * b2);
      worst_gap = std::max(worst_gap, std::hypot(d->xpos[3 * b1] + p1[0] - d->xpos[3 * b2] - p2[0],
                                                 d->xpos[3 * b1 + 1] + p1[1] - d->xpos[3 * b2 + 1] - p2[1],
                                                 d->xpos[3 * b1 + 2] + p1[2] - d->xpos[3 * b2 + 2] - p2[2]));
    }
  }
  EXPECT_LT(worst_gap, 0.005);
  EXPECT_GT(baseState(w, d.get()).x, 2.3);  // and it walked
}

}  // namespace
}  // namespace travsim::sim
