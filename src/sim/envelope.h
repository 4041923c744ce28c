// Capability envelope: fixed terrains that measure what a robot model can do.
//
// Every probe is a straight drive along +x on a 4 m wide terrain at 0.05 m: the robot is placed at
// x = 1.5 m, the feature starts 0.5 m ahead of its front, the goal is 0.3 m plus half a robot length
// beyond the feature; success within settle time + 3 x distance / nominal speed counts as passed.
//   ramp   : incline of the given slope, 2.0 m horizontal run, then a plateau
//   step   : a step up of the given height
//   ditch  : a trench of the given width, 0.5 m deep
// Families are swept upward (ramps 5-45 deg by 5, steps 0.02-0.40 m by 0.02, ditches 0.05-0.60 m by
// 0.05) and a family stops after two consecutive failures; the envelope value is the largest pass.
// Flat speed: mean planar speed over the second half of 4 s at the nominal command. Turn rate: mean
// yaw rate over the second half of 12 s of an on-the-spot turn at the maximum yaw-rate command, the
// mean of four such spins (left and right, from headings 0 and 90 deg; star wheels turn in irregular
// hops: 2 s windows of asguard_coop's spin read 0 to 0.47 rad/s, whole spins 0.27 to 0.53). NaN where
// the robot tipped or the simulation failed in any of them (bspl5 at a 1 rad/s command rolled over
// after 4.5 s).
#pragma once

#include "sim/drive.h"
#include "sim/robot.h"
#include "terrain/heightmap.h"

#include <functional>
#include <string>
#include <vector>

namespace travsim::sim {

enum class ProbeFamily { Flat, Ramp, Step, Ditch };
const char* probeFamilyName(ProbeFamily f);

/// The fixed terrain of one probe, and where the robot starts and must go.
struct ProbeCourse {
  terrain::Heightmap terrain;
  double start_x_m = 0, start_y_m = 0, goal_x_m = 0, goal_y_m = 0;
  double time_limit_s = 0;  ///< for the drive, after settling
};
/// Flat: value = goal distance (m). Ramp: slope in degrees. Step: height in m. Ditch: width in m.
ProbeCourse makeProbeCourse(const RobotSpec& robot, ProbeFamily family, double value);

struct ProbeResult {
  ProbeFamily family = ProbeFamily::Flat;
  double value = 0;
  DriveResult drive;
  double settle_s = 0;
  double wall_s = 0;
};
/// Builds the world, settles the robot and drives it across the probe's feature.
ProbeResult runProbe(const RobotSpec& robot, ProbeFamily family, double value);

struct Envelope {
  std::string robot;
  double ramp_up_deg = 0, step_m = 0, ditch_m = 0;
  double flat_speed_mps = 0, turn_rate_radps = 0;
  std::vector<ProbeResult> probes;
  double sim_s = 0, wall_s = 0;
};

/// Runs every family; `progress` (may be empty) receives one line per probe.
Envelope runEnvelope(const RobotSpec& robot, const std::function<void(const ProbeResult&)>& progress = {});

/// Flat-ground speed and on-the-spot turn rate (see the file comment).
void measureFlat(const RobotSpec& robot, double* speed_mps, double* turn_rate_radps);

}  // namespace travsim::sim
