// Resting poses: where a robot comes to rest when placed on the terrain, and at what roll and pitch.
//
// Two methods for one placement (x, y, heading):
//  - physics: the robot is dropped level from just above the highest ground under its footprint and
//    simulated with its drives braked until it is still (RestDetector in drive.cc: over the last
//    0.15 s, sampled every 0.025 s, the base moved less than 2 mm and turned less than 0.3 deg) or
//    `max_time_s` passes;
//  - quasi-static: no dynamics. The robot's support geometry (surface points of its collision geoms,
//    in the joint configuration it stands in on flat ground) is a rigid body; with x, y and heading
//    fixed, its resting pose is the roll and pitch that minimise the height of its centre of mass when
//    it is lowered onto the ground until the first point touches (potential energy subject to
//    non-penetration). A pattern search from the ground plane's tilt finds the local minimum, as a
//    robot set down gently would.
// Angles follow BaseState: ZYX Euler, roll > 0 lifts the left side, pitch > 0 lowers the nose.
#pragma once

#include "sim/world.h"

#include <vector>

namespace travsim::sim {

struct PoseResult {
  double roll_rad = 0, pitch_rad = 0;
  double height_m = 0;       ///< base origin above the ground at (x, y)
  int contacts = 0;          ///< robot-terrain contacts (physics) or support points within 5 mm (quasi-static)
  double spread_m = 0;       ///< largest distance between two contact points, in the ground plane
  bool stable = false;       ///< at rest, not tipped, slid less than 5 cm (physics); a minimum found (quasi-static)
  double settle_s = 0;       ///< simulated time to rest (physics)
  double slide_m = 0;        ///< horizontal drift of the base while settling (physics)
};

/// Physics settle on d (reset inside). The controller must belong to the world.
PoseResult settlePhysics(const World& world, mjData* d, class Controller& controller, double x_m, double y_m,
                         double yaw_rad, double max_time_s = 2.0);

/// The rigid support geometry of a robot for the quasi-static method.
struct SupportGeometry {
  std::vector<Eigen::Vector3d> points;  ///< base frame, m: the lowest point of each spacing x spacing column
  std::vector<Eigen::Vector3d> coarse;  ///< the same at 3 x spacing, for the search's first steps
  Eigen::Vector3d com{0, 0, 0};         ///< base frame, m
};
/// Settles the robot on flat ground once (physics) to take its standing joint configuration, then
/// samples its collision geoms every `spacing_m` (points below the centre of mass only).
SupportGeometry supportGeometry(const World& world, double spacing_m = 0.03);

PoseResult settleQuasiStatic(const World& world, const SupportGeometry& support, double x_m, double y_m, double yaw_rad);

}  // namespace travsim::sim
