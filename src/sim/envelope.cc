#include "sim/envelope.h"

#include "common/units.h"

#include "terrain/generators.h"

#include <chrono>
#include <cmath>

namespace travsim::sim {
namespace {

constexpr double kResolutionM = 0.05;
constexpr double kWidthM = 4.0;
constexpr double kStartXM = 1.5;
constexpr double kSettleMaxS = 2.0;
constexpr double kTurnSquareM = 12.0;

double wallSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

const char* probeFamilyName(ProbeFamily f) {
  switch (f) {
    case ProbeFamily::Flat: return "flat";
    case ProbeFamily::Ramp: return "ramp";
    case ProbeFamily::Step: return "step";
    case ProbeFamily::Ditch: return "ditch";
  }
  return "?";
}

ProbeCourse makeProbeCourse(const RobotSpec& robot, ProbeFamily family, double value) {
  const double half_len = 0.5 * robot.footprint_m[0];
  const double feature_x = kStartXM + half_len + 0.5;
  double feature_len = 0;
  terrain::GeneratorParams p;
  p.resolution_m = kResolutionM;
  p.size_y_m = kWidthM;
  p.at_m = feature_x;
  switch (family) {
    case ProbeFamily::Flat: p.kind = terrain::TerrainKind::Flat; break;
    case ProbeFamily::Ramp:
      p.kind = terrain::TerrainKind::Ramp;
      p.slope_deg = value;
      p.ramp_length_m = feature_len = 2.0;
      break;
    case ProbeFamily::Step:
      p.kind = terrain::TerrainKind::Step;
      p.step_height_m = value;
      break;
    case ProbeFamily::Ditch:
      p.kind = terrain::TerrainKind::Ditch;
      p.ditch_width_m = feature_len = value;
      p.ditch_depth_m = 0.5;
      break;
  }
  ProbeCourse c;
  c.start_x_m = kStartXM;
  c.start_y_m = c.goal_y_m = 0.5 * kWidthM;
  c.goal_x_m = family == ProbeFamily::Flat ? kStartXM + value : feature_x + feature_len + half_len + 0.3;
  p.size_x_m = std::ceil((c.goal_x_m + half_len + 1.5) / kResolutionM) * kResolutionM;
  c.terrain = terrain::generateTerrain(p);
  // Path length along the surface, so steep ramps get the time they need.
  double path = c.goal_x_m - c.start_x_m;
  if (family == ProbeFamily::Ramp) path += feature_len * (1.0 / std::cos(value * kPi / 180) - 1.0);
  c.time_limit_s = 3.0 * path / robot.nominal_speed_mps + 2.0;
  return c;
}

ProbeResult runProbe(const RobotSpec& robot, ProbeFamily family, double value) {
  const auto t0 = std::chrono::steady_clock::now();
  const ProbeCourse course = makeProbeCourse(robot, family, value);
  const World world = buildWorld(course.terrain, robot);
  DataPtr data = makeData(world);
  auto controller = makeController(world);
  ProbeResult r;
  r.family = family;
  r.value = value;
  placeRobot(world, data.get(), course.start_x_m, course.start_y_m, 0.0);
  if (!settle(world, data.get(), *controller, kSettleMaxS, &r.settle_s)) {
    r.drive.outcome = Outcome::SimError;
    r.drive.detail = "MuJoCo instability while settling";
  } else {
    DriveSpec spec;
    spec.goal_x_m = course.goal_x_m;
    spec.goal_y_m = course.goal_y_m;
    spec.time_limit_s = course.time_limit_s;
    r.drive = driveToGoal(world, data.get(), *controller, spec);
  }
  r.wall_s = wallSince(t0);
  return r;
}

void measureFlat(const RobotSpec& robot, double* speed_mps, double* turn_rate_radps) {
  const ProbeCourse course = makeProbeCourse(robot, ProbeFamily::Flat, 8.0);
  const World world = buildWorld(course.terrain, robot);
  DataPtr data = makeData(world);
  auto controller = makeController(world);
  placeRobot(world, data.get(), 4.0, course.start_y_m, 0.0);
  settle(world, data.get(), *controller, kSettleMaxS, nullptr);
  const TwistResult fwd = runTwist(world, data.get(), *controller, robot.max_speed_mps, 0.0, 4.0);
  *speed_mps = fwd.ok ? fwd.speed_mps : std::nan("");
  // A square of its own: a spin "on the spot" wanders (asguard_coop drifted 2 m in 12 s and left the
  // 4 m wide probe course).
  terrain::GeneratorParams square;
  square.kind = terrain::TerrainKind::Flat;
  square.size_x_m = square.size_y_m = kTurnSquareM;
  square.resolution_m = kResolutionM;
  const World turn_world = buildWorld(terrain::generateTerrain(square), robot);
  DataPtr turn_data = makeData(turn_world);
  auto turn_controller = makeController(turn_world);
  // Both ways from two headings a quarter turn apart: one spin of a star-wheeled or legged robot
  // depends on where its spokes or feet happen to meet the ground (asguard_coop: 0.27 to 0.53 rad/s).
  double sum = 0;
  for (double heading_rad : {0.0, 0.5 * kPi})
    for (double sign : {1.0, -1.0}) {
      placeRobot(turn_world, turn_data.get(), 0.5 * kTurnSquareM, 0.5 * kTurnSquareM, heading_rad);
      settle(turn_world, turn_data.get(), *turn_controller, kSettleMaxS, nullptr);
      const TwistResult turn = runTwist(turn_world, turn_data.get(), *turn_controller, 0.0, sign * robot.max_yaw_rate_radps, 12.0);
      if (!turn.ok) {
        *turn_rate_radps = std::nan("");
        return;
      }
      sum += sign * turn.yaw_rate_radps;
    }
  *turn_rate_radps = sum / 4;
}

Envelope runEnvelope(const RobotSpec& robot, const std::function<void(const ProbeResult&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  Envelope env;
  env.robot = robot.name;
  measureFlat(robot, &env.flat_speed_mps, &env.turn_rate_radps);
  struct Sweep {
    ProbeFamily family;
    double from, to, step;
    double* best;
  };
  const Sweep sweeps[] = {{ProbeFamily::Ramp, 5, 45, 5, &env.ramp_up_deg},
                          {ProbeFamily::Step, 0.02, 0.40, 0.02, &env.step_m},
                          {ProbeFamily::Ditch, 0.05, 0.60, 0.05, &env.ditch_m}};
  for (const Sweep& sw : sweeps) {
    int failures_in_a_row = 0;
    const int n = static_cast<int>(std::lround((sw.to - sw.from) / sw.step)) + 1;
    for (int i = 0; i < n && failures_in_a_row < 2; ++i) {
      const double value = std::round((sw.from + i * sw.step) * 1e6) / 1e6;  // 0.35, not 0.35000000000000003
      ProbeResult r = runProbe(robot, sw.family, value);
      env.sim_s += r.settle_s + r.drive.time_s;
      if (r.drive.outcome == Outcome::Success) {
        *sw.best = value;
        failures_in_a_row = 0;
      } else {
        ++failures_in_a_row;
      }
      if (progress) progress(r);
      env.probes.push_back(std::move(r));
    }
  }
  env.wall_s = wallSince(t0);
  return env;
}

}  // namespace travsim::sim
