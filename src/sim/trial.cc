#include "sim/trial.h"

#include "sim/controller.h"

#include "common/hash.h"
#include "common/units.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace travsim::sim {
namespace {

double unitFromSeed(std::uint64_t seed, int k) {  // in [-1, 1)
  return static_cast<double>(mix64(seed + 0x51ed2701ULL * (k + 1)) >> 11) * 0x1.0p-52 - 1.0;
}

bool footprintOk(const World& w, double x, double y, double yaw) {
  return terrain::footprintOverKnownGround(w.terrain, x, y, yaw, placementFootprintOf(w.robot));
}

}  // namespace

std::uint64_t trialSeed(std::uint64_t campaign_seed, std::uint64_t trial_id) {
  return mix64(mix64(campaign_seed) ^ (trial_id * 0xd1b54a32d192ed03ULL));
}

bool transitionPlaceable(const World& w, const terrain::TileGrid& grid, int row, int col,
                         terrain::Direction dir, std::string* why) {
  const auto off = terrain::directionOffset(dir);
  std::ostringstream msg;
  if (!grid.contains(row, col)) {
    msg << "tile (" << row << ", " << col << ") is outside the " << grid.rows << " x " << grid.cols << " tile grid";
  } else if (!grid.contains(row + off[0], col + off[1])) {
    msg << "the " << terrain::directionName(dir) << " neighbour of tile (" << row << ", " << col
        << ") is outside the " << grid.rows << " x " << grid.cols << " tile grid";
  } else {
    const double yaw = terrain::directionYawRad(dir);
    if (!footprintOk(w, grid.centerX(col), grid.centerY(row), yaw)) {
      msg << "the robot's footprint at tile (" << row << ", " << col
          << ") leaves the terrain or covers unknown (NaN) cells";
    } else if (!footprintOk(w, grid.centerX(col + off[1]), grid.centerY(row + off[0]), yaw)) {
      msg << "the robot's footprint at the target tile (" << row + off[0] << ", " << col + off[1]
          << ") leaves the terrain or covers unknown (NaN) cells";
    } else {
      return true;
    }
  }
  if (why) *why = msg.str();
  return false;
}

double legGoalToleranceM(double tile_m) { return std::max(0.3, 0.25 * tile_m); }

double approachTurnFromSeed(std::uint64_t seed) {
  const double u = 0.5 * (unitFromSeed(seed, 3) + 1.0);  // [0, 1)
  return (u < 1.0 / 3 ? -0.25 : u < 2.0 / 3 ? 0.0 : 0.25) * kPi;
}

TrialResult runTrial(const World& w, mjData* d, const terrain::TileGrid& grid, const TrialSpec& spec) {
  std::string why;
  if (!transitionPlaceable(w, grid, spec.row, spec.col, spec.dir, &why)) throw SimError(why);
  const auto off = terrain::directionOffset(spec.dir);
  TrialResult r;
  r.start_x_m = grid.centerX(spec.col) + spec.jitter_m * unitFromSeed(spec.seed, 0);
  r.start_y_m = grid.centerY(spec.row) + spec.jitter_m * unitFromSeed(spec.seed, 1);
  r.start_yaw_rad = terrain::directionYawRad(spec.dir) + spec.jitter_rad * unitFromSeed(spec.seed, 2);
  if (spec.approach_m > 0) {
    // Where the path follower hands over to this leg; where that footprint is not over known
    // ground (at the map's edge), the trial starts at the centre.
    const double yaw = r.start_yaw_rad + spec.approach_turn_rad;
    const double x = r.start_x_m - spec.approach_m * std::cos(yaw), y = r.start_y_m - spec.approach_m * std::sin(yaw);
    if (footprintOk(w, x, y, yaw)) r.start_x_m = x, r.start_y_m = y, r.start_yaw_rad = yaw;
  }
  r.goal_x_m = grid.centerX(spec.col + off[1]);
  r.goal_y_m = grid.centerY(spec.row + off[0]);

  auto controller = makeController(w);
  placeRobotOnGround(w, d, r.start_x_m, r.start_y_m, r.start_yaw_rad, spec.clearance_m);
  // A path reaches a tile with its wheels at any phase: the trial draws one from the seed.
  if (w.robot.locomotion == Locomotion::StarWheels) {
    r.start_wheel_phase_rad = 0.5 * (unitFromSeed(spec.seed, 4) + 1.0) * 2 * kPi / 5;
    turnStarWheels(w, d, r.start_wheel_phase_rad, spec.clearance_m);
  }
  if (!settle(w, d, *controller, spec.settle_max_s, &r.settle_s, spec.observer)) {
    r.outcome = Outcome::SimError;
    r.detail = "MuJoCo instability while settling";
    r.drive.outcome = Outcome::SimError;
    return r;
  }
  DriveSpec drive;
  drive.goal_x_m = r.goal_x_m;
  drive.goal_y_m = r.goal_y_m;
  const double distance = std::hypot(r.goal_x_m - r.start_x_m, r.goal_y_m - r.start_y_m);
  drive.time_limit_s = spec.time_limit_s.value_or(3.0 * distance / w.robot.nominal_speed_mps);
  drive.goal_tolerance_m =
      spec.goal_tolerance_m.value_or(spec.approach_m > 0 ? legGoalToleranceM(grid.tile_m) : 0.25 * grid.tile_m);
  drive.observer = spec.observer;
  // A robot that has not come 5 cm closer in 2 s (1 m of driving at nominal speed), or that crawls
  // too slowly to arrive even at thrice its recent rate, has failed: running on to the limit only
  // costs time (asguard_coop's crawls were 48 % of its campaign).
  drive.progress_window_s = kTrialProgressWindowS;
  drive.too_slow_factor = kTrialTooSlowFactor;
  if (spec.approach_m > 0) {
    // As a replay leg drives it: along the line between the two tile centres.
    drive.follow_line = true;
    drive.line_from_x_m = grid.centerX(spec.col);
    drive.line_from_y_m = grid.centerY(spec.row);
  }
  r.drive = driveToGoal(w, d, *controller, drive);
  r.outcome = r.drive.outcome;
  r.detail = r.drive.detail;
  return r;
}

}  // namespace travsim::sim
