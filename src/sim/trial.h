// One traversal trial: tile A -> neighbour tile B in one of the 8 directions.
//
// The robot is placed at A's centre heading toward B (plus an optional seeded jitter), tilted like the
// ground plane under its footprint and `clearance_m` above the ground's highest rise over that plane
// (placeRobotOnGround), allowed to settle with its drives braked (at most settle_max_s; done when a
// RestDetector says it is at rest), then driven toward B's centre. Success when the
// base comes within goal_tolerance_m of B's centre before the time limit (default 3 x start-to-goal
// distance / nominal speed after settling). The tolerance defaults to 0.25 x tile size (0.16 m for
// 0.65 m tiles) for a centre start and to legGoalToleranceM for an approach trial, which is a leg of
// a path as replayRoute drives it. A trial stops as stuck as soon as it is clearly failing (below).
#pragma once

#include "sim/drive.h"
#include "sim/world.h"
#include "terrain/features.h"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace travsim::sim {

/// How a trial stops early on a clear failure (README: Trials). Measured on 300 approach trials per
/// robot of the demo's training terrain against the drive's defaults (4 s, off): 10-22 % less
/// simulated time for asguard, asguard_coop, tradr and bspl5 (2 % for summit_xl), 0-5 of 300 outcomes
/// other (success 204/199/104/201/98 -> 204/194/102/198/96), about what any change of the start
/// state moves by chaos. Recorded in a campaign's identity (stop_rule).
constexpr double kTrialProgressWindowS = 2.0;
constexpr double kTrialTooSlowFactor = 3.0;

struct TrialSpec {
  int row = 0, col = 0;  ///< tile A
  terrain::Direction dir = terrain::Direction::N;
  std::uint64_t seed = 0;      ///< drives the jitter, the approach turn and the star wheels' phase; recorded
  double jitter_m = 0.0;       ///< uniform position jitter (each axis, ±) at spawn
  double jitter_rad = 0.0;     ///< uniform heading jitter (±) at spawn
  /// Start the way a path follower enters A: approach_m behind A's centre along the approach heading
  /// (A->B's heading + approach_turn_rad), facing along it. 0: at A's centre facing B.
  double approach_m = 0.0;
  double approach_turn_rad = 0.0;
  double clearance_m = 0.02;  ///< gap below the base at placement (m)
  double settle_max_s = 2.0;
  std::optional<double> time_limit_s;
  std::optional<double> goal_tolerance_m;
  /// Called after every step of settling and driving (e.g. to record frames). May be empty.
  std::function<void(const mjData*)> observer;
};

struct TrialResult {
  Outcome outcome = Outcome::Stuck;
  std::string detail;
  double settle_s = 0;
  double start_x_m = 0, start_y_m = 0, start_yaw_rad = 0, goal_x_m = 0, goal_y_m = 0;
  double start_wheel_phase_rad = 0;  ///< star wheels: turned this far from the model's pose (turnStarWheels)
  DriveResult drive;  ///< time, distance, max |roll| / |pitch|, mean power, end pose, steps
};

/// Can a trial from tile (row, col) in `dir` be run: both tiles on the grid, the robot's footprint at
/// both centres inside the terrain and over known ground. `why` (optional) says what is wrong.
bool transitionPlaceable(const World& world, const terrain::TileGrid& grid, int row, int col,
                         terrain::Direction dir, std::string* why = nullptr);

/// Runs one trial on `d` (reset inside). Throws SimError when the transition is not placeable.
TrialResult runTrial(const World& world, mjData* d, const terrain::TileGrid& grid, const TrialSpec& spec);

/// Where a path's leg counts as reached, in a replay and in an approach trial alike: within
/// max(0.3 m, 0.25 x tile) of the next tile's centre. A follower passing B 0.2 m off its centre has
/// reached B (0.3 m is inside a 0.65 m tile); 0.16 m failed such passes as "stuck" (17 % of the
/// +-45 deg entries over level ground).
double legGoalToleranceM(double tile_m);

/// The approach turn of an approach trial: -45, 0 or +45 deg, uniform over the seed (a path on the
/// 8-connected grid goes straight or turns by 45 deg at most tiles).
double approachTurnFromSeed(std::uint64_t seed);

/// Seed of trial `trial_id` in a campaign seeded `campaign_seed` (independent of order and threads).
std::uint64_t trialSeed(std::uint64_t campaign_seed, std::uint64_t trial_id);

}  // namespace travsim::sim
