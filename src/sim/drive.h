// Driving a placed robot to a goal, with the outcomes of a traversal trial.
#pragma once

#include "sim/controller.h"
#include "sim/world.h"

#include <array>
#include <deque>
#include <functional>
#include <string>

namespace travsim::sim {

/// How a drive ended: reached the goal, no progress or out of time, roll/pitch past the robot's limits,
/// left the terrain, or a simulation failure (README: Simulation).
enum class Outcome { Success, Stuck, Tipped, OffMap, SimError };
const char* outcomeName(Outcome o);

struct DriveSpec {
  double goal_x_m = 0, goal_y_m = 0;
  double time_limit_s = 10;
  /// Follow the straight line from (line_from_x_m, line_from_y_m) to the goal: the controller steers
  /// for a point lookahead ahead of the base's projection on it (pure pursuit), so the robot crosses
  /// the ground a transition's features describe instead of cutting across a neighbour tile.
  bool follow_line = false;
  double line_from_x_m = 0, line_from_y_m = 0;
  /// Carrot distance along the line; below the robot's slowdown radius the robot would crawl.
  double lookahead_m = 0.3;
  /// Success when the base's planar distance to the goal falls below this.
  double goal_tolerance_m = 0.15;
  /// Arrive no faster than this (m/s; 0: at the nominal speed): over the last arrive_zone_m before
  /// the tolerance circle the speed limit falls linearly from the nominal speed to it. A path slows
  /// into a corner so that the next leg starts as its trial does, not carried on by momentum.
  double arrive_speed_mps = 0;
  double arrive_zone_m = 0.5;
  /// Stuck when the distance to the goal shrank by less than min_progress_m over progress_window_s.
  double progress_window_s = 4.0;
  double min_progress_m = 0.05;
  /// Also stuck, in the second half of the time limit, when the distance left (beyond the tolerance)
  /// exceeds too_slow_factor x the progress rate over the last window x the time left: a crawl that
  /// cannot arrive in time. 0: off.
  double too_slow_factor = 0;
  /// Called after every step with the current state (read only: render from a copy). May be empty.
  std::function<void(const mjData*)> observer;
};

struct DriveResult {
  Outcome outcome = Outcome::Stuck;
  std::string detail;            ///< why (e.g. "pitch 1.02 rad > 0.90")
  double time_s = 0;             ///< simulated time of the drive
  double distance_m = 0;         ///< planar path length of the base
  double max_abs_roll_rad = 0, max_abs_pitch_rad = 0;
  double mean_power_w = 0;       ///< mean of sum |actuator force x velocity|
  BaseState end;
  int steps = 0;
};

/// At rest = the base moved less than 2 mm and turned less than 0.3 deg over the last 0.15 s (sampled
/// every 25 ms). Displacement, not velocity: braked track servos and stiff legs hum at a few cm/s
/// without going anywhere, and a velocity test never fires on them.
class RestDetector {
 public:
  /// Call after every step; true once the base has been at rest over the whole window.
  bool atRest(const World& world, const mjData* d);

 private:
  std::deque<std::array<double, 6>> window_;  // x, y, z, roll, pitch, yaw of the last samples
  double next_sample_s_ = -1;
};

/// Lets a freshly placed robot come to rest with its drives braked: at most max_time_s, done when a
/// RestDetector says so. Returns false on a simulation error.
bool settle(const World& world, mjData* d, Controller& controller, double max_time_s, double* settle_time_s,
            const std::function<void(const mjData*)>& observer = {});

/// Drives toward the goal until success, tipping, leaving the terrain, no progress, the time limit or
/// a simulation error.
DriveResult driveToGoal(const World& world, mjData* d, Controller& controller, const DriveSpec& spec);

/// Runs a twist (open loop) for duration_s; returns the mean yaw rate and planar speed over its last
/// half; `ok` false where the simulation failed or the robot tipped (it stops there).
struct TwistResult {
  bool ok = true;  ///< false: a simulation error or the robot tipped (roll/pitch past its limits)
  double yaw_rate_radps = 0, speed_mps = 0;
};
TwistResult runTwist(const World& world, mjData* d, Controller& controller, double speed_mps,
                     double yaw_rate_radps, double duration_s);

}  // namespace travsim::sim
