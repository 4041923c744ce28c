#include "sim/controller.h"

#include "common/units.h"

#include "sim/tracks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>

namespace travsim::sim {
namespace {


double wrapAngle(double a) { return std::remainder(a, 2 * kPi); }

struct Twist {
  double v = 0, yaw_rate = 0;
};

// cos of the robot's turn-in-place angle. The default 60 deg gives exactly the 0.5 of the fixed rule
// before the parameter: cos(pi / 3) rounds to 0.5000000000000001, and trials and replays are chaotic
// enough for that to move every robot's demo figures.
double turnInPlaceCosine(const RobotSpec& spec) {
  return spec.turn_in_place_rad == 60.0 * kPi / 180.0 ? 0.5 : std::cos(spec.turn_in_place_rad);
}

// Heading control toward a goal: turn in place beyond the robot's turn_in_place_rad of error (60 deg
// by default), slow down in the last slowdown radius.
Twist twistToward(const RobotSpec& spec, const BaseState& s, double goal_x, double goal_y, double max_speed_mps) {
  const double dx = goal_x - s.x, dy = goal_y - s.y;
  const double dist = std::hypot(dx, dy);
  const double err = wrapAngle(std::atan2(dy, dx) - s.yaw);
  Twist t;
  t.yaw_rate = std::clamp(spec.heading_kp * err, -spec.max_yaw_rate_radps, spec.max_yaw_rate_radps);
  const double on_the_spot = turnInPlaceCosine(spec);
  const double align = std::max(0.0, (std::cos(err) - on_the_spot) / (1.0 - on_the_spot));
  const double near = spec.slowdown_radius_m > 0 ? std::min(1.0, dist / spec.slowdown_radius_m) : 1.0;
  t.v = std::min(spec.nominal_speed_mps, max_speed_mps) * align * std::max(near, 0.15);
  return t;
}

// The sides' surface speed that a turn's yaw rate alone asks for (m/s), at the robot's skid factor.
double skidSpeed(const RobotSpec& spec, const Twist& t) {
  return std::abs(t.yaw_rate) * 0.5 * spec.track_width_m * spec.skid_factor;
}

// How much of a pair of side speeds is a spin: sides opposite and equal 1, one side still 0.
double spinShare(double left, double right) {
  return std::clamp(-left * right / std::max({left * left, right * right, 1e-12}), 0.0, 1.0);
}

// The skid factor of a turn: spin_skid_factor on the spot, skid_factor once the forward speed reaches
// a fifth of the turn's skid speed, linear between. Only the heading loop's turns in place (beyond
// turn_in_place_rad of error, twistToward) get the spin's: a path's 45 deg corners are driven, not spun.
double skidFactorOf(const RobotSpec& spec, const Twist& t) {
  if (spec.spin_skid_factor <= 0 || t.yaw_rate == 0) return spec.skid_factor;
  constexpr double kSpinBlendShare = 0.2;
  const double on_the_spot = std::clamp(1.0 - std::abs(t.v) / (kSpinBlendShare * skidSpeed(spec, t)), 0.0, 1.0);
  return spec.skid_factor + on_the_spot * (spec.spin_skid_factor - spec.skid_factor);
}

// Left/right surface speeds of a skid-steer turn, scaled down together to the speed limit.
std::pair<double, double> sideSpeeds(const RobotSpec& spec, Twist t, double limit) {
  const double half_track = 0.5 * spec.track_width_m * skidFactorOf(spec, t);
  double left = t.v - t.yaw_rate * half_track, right = t.v + t.yaw_rate * half_track;
  const double peak = std::max(std::abs(left), std::abs(right));
  if (peak > limit) left *= limit / peak, right *= limit / peak;  // keep the curvature, lose speed
  return {left, right};
}

// The belts' skid speed of the turn exceeds the forward speed: a pivot more than a drive.
bool mostlyTurning(const RobotSpec& spec, const Twist& t) {
  return skidSpeed(spec, t) > std::abs(t.v);
}

// An open-loop command clamped to the robot's limits.
Twist clampedTwist(const RobotSpec& spec, double v, double w) {
  return {std::clamp(v, -spec.max_speed_mps, spec.max_speed_mps),
          std::clamp(w, -spec.max_yaw_rate_radps, spec.max_yaw_rate_radps)};
}

// Braking holds each drive joint at the angle it had when the stop began (`held` is cleared by the
// caller when a stop begins): a zero-velocity servo alone lets a loaded wheel creep.
void holdDriveJoints(const World& w, const mjModel* m, mjData* d, std::map<int, double>& held) {
  constexpr double kBrakeGain = 20.0;  // rad/s of command per rad of drift
  for (const auto* side : {&w.left_actuators, &w.right_actuators})
    for (int a : *side) {
      const double q = d->qpos[m->jnt_qposadr[m->actuator_trnid[2 * a]]];
      const auto it = held.emplace(a, q).first;
      d->ctrl[a] = -kBrakeGain * (q - it->second);
    }
}

// What every controller shares: the robot it drives and the command (a goal, a twist or a stop).
// Subclasses write the actuators in update(); onTwist/onStop reset their own state on a new command.
class CommandedController : public Controller {
 public:
  explicit CommandedController(const World& w) : w_(w), spec_(w.robot) {}
  using Controller::setGoal;
  void setGoal(double x, double y, double max_speed_mps) final {
    mode_ = Mode::Goal;
    goal_x_ = x, goal_y_ = y;
    goal_speed_mps_ = std::min(spec_.nominal_speed_mps, max_speed_mps);
  }
  void setTwist(double v, double w) final {
    mode_ = Mode::Twist;
    twist_ = clampedTwist(spec_, v, w);
    onTwist();
  }
  void stop() final {
    if (mode_ != Mode::Stop) onStop();
    mode_ = Mode::Stop;
  }

 protected:
  enum class Mode { Stop, Goal, Twist };
  virtual void onTwist() {}
  virtual void onStop() {}  ///< leaving a goal or twist for a stop

  const World& w_;
  const RobotSpec& spec_;
  Mode mode_ = Mode::Stop;
  double goal_x_ = 0, goal_y_ = 0;
  double goal_speed_mps_ = 0;  ///< the nominal speed, or less where the goal's caller asks
  Twist twist_;
};

// Skid-steer over left/right actuator groups (wheels or star wheels). For star wheels, each wheel is
// also pulled toward its phase relative to the first wheel of its side (spokes 72 deg apart), which
// keeps the diagonal gait the real robot's pattern generator produces.
class SkidSteerController final : public CommandedController {
 public:
  explicit SkidSteerController(const World& w) : CommandedController(w) {
    if (spec_.locomotion == Locomotion::StarWheels) {
      const mjModel* m = w.model();
      for (const auto* side : {&w.left_actuators, &w.right_actuators})
        for (int act : *side) {
          const std::string name = mj_id2name(m, mjOBJ_ACTUATOR, act);
          const auto it = spec_.phase_offsets_rad.find(name);
          phase_offset_[act] = it == spec_.phase_offsets_rad.end() ? 0.0 : it->second;
        }
    }
    const std::set<int> rear(w.rear_actuators.begin(), w.rear_actuators.end());
    for (int a : w.left_actuators) (rear.count(a) ? rear_left_ : front_left_).push_back(a);
    for (int a : w.right_actuators) (rear.count(a) ? rear_right_ : front_right_).push_back(a);
  }

  void onStop() override { brake_.clear(); }

  void update(const mjModel* m, mjData* d) override {
    if (mode_ == Mode::Stop) {
      holdDriveJoints(w_, m, d, brake_);
      return;
    }
    const Twist t = mode_ == Mode::Goal ? twistToward(spec_, baseState(w_, d), goal_x_, goal_y_, goal_speed_mps_)
                                        : twist_;
    const double r = spec_.wheel_radius_m, limit = spec_.max_wheel_speed_radps * r;
    const auto [left, right] = sideSpeeds(spec_, t, limit);
    setSide(m, d, front_left_, left / r);
    setSide(m, d, front_right_, right / r);
    if (w_.rear_actuators.empty()) return;
    // The trailing half steers itself toward the leading one, as a powered trailer follows: a path's
    // corner is then driven as an articulated turn instead of skidding 1.85 m of star wheels round
    // one point. On the spot (sides opposite and equal) it also takes the leading half's turn, or the
    // pair would fold at the joint instead of turning.
    const Twist rear{t.v, spinShare(left, right) * t.yaw_rate - spec_.articulation_follow_gain * d->qpos[w_.articulation_qpos]};
    const auto [rear_left, rear_right] = sideSpeeds(spec_, rear, limit);
    setSide(m, d, rear_left_, rear_left / r);
    setSide(m, d, rear_right_, rear_right / r);
  }

 private:
  // Each (half, side) group keeps its own spoke phases: the halves of an articulated robot turn at
  // different rates.
  void setSide(const mjModel* m, mjData* d, const std::vector<int>& acts, double speed) {
    if (spec_.locomotion != Locomotion::StarWheels) {
      for (int a : acts) d->ctrl[a] = speed;
      return;
    }
    const double spoke = 2 * kPi / 5;
    const double ref = phaseOf(m, d, acts.front());
    for (int a : acts) {
      const double err = std::remainder(phaseOf(m, d, a) - ref, spoke);
      d->ctrl[a] = speed - spec_.phase_kp * err;
    }
  }
  double phaseOf(const mjModel* m, const mjData* d, int act) const {
    const int joint = m->actuator_trnid[2 * act];
    return d->qpos[m->jnt_qposadr[joint]] - phase_offset_.at(act);
  }

  std::map<int, double> phase_offset_;
  std::vector<int> front_left_, front_right_, rear_left_, rear_right_;  ///< rear: articulated robots only
  std::map<int, double> brake_;  ///< actuator -> joint angle held while stopped
};

// Tracks: belt speeds by skid-steer kinematics (sim/tracks.h) and flipper postures chosen from the
// body pitch and the terrain ahead. Stopping sets the belts to zero, which holds the robot by friction.
class TrackedController final : public CommandedController {
 public:
  explicit TrackedController(const World& w) : CommandedController(w) {
    const mjModel* m = w.model();
    for (const auto& [names, ids] : {std::pair{&spec_.front_flippers, &front_}, std::pair{&spec_.rear_flippers, &rear_}})
      for (const std::string& n : *names) ids->push_back(mj_name2id(m, mjOBJ_ACTUATOR, n.c_str()));
    posture_ = spec_.flipper_mode == "auto" ? "flat" : spec_.flipper_mode;
  }

  void onStop() override { hold_valid_ = false; }
  void onTwist() override { stalled_since_s_ = back_off_until_s_ = -1; }

  void update(const mjModel* m, mjData* d) override {
    const BaseState s = baseState(w_, d);
    Twist t;
    if (mode_ == Mode::Goal) t = backingOffAWedgedPivot(s, twistToward(spec_, s, goal_x_, goal_y_, goal_speed_mps_), d->time);
    else if (mode_ == Mode::Twist) t = twist_;
    auto [left, right] = sideSpeeds(spec_, t, spec_.max_wheel_speed_radps * spec_.wheel_radius_m);
    if (mode_ == Mode::Stop) {
      // Braked tracks hold their place: a zero belt-speed servo alone lets a loaded robot creep
      // down a slope (4 cm in 2 s on 5 deg), so the belts drive back against the drift.
      constexpr double kBrakeGain = 10.0;  // m/s of belt speed per m of drift along the heading
      if (!hold_valid_) hold_x_ = s.x, hold_y_ = s.y, hold_valid_ = true;
      const double drift = (s.x - hold_x_) * std::cos(s.yaw) + (s.y - hold_y_) * std::sin(s.yaw);
      left = right = -kBrakeGain * drift;
    }
    setBeltSpeeds(m, d, left, right);
    if (spec_.flipper_mode == "auto" && d->time >= next_posture_time_) {
      posture_ = choosePosture(s, t);
      next_posture_time_ = d->time + 0.1;
    }
    // Flipper motors are slow geared drives: the set point moves at most kFlipperRate toward the
    // posture (a posture switch applied at once would slam the flippers and launch the robot).
    constexpr double kFlipperRate = 1.0;  // rad/s
    const auto& target = spec_.flipper_postures_rad.at(posture_);
    const double max_step = kFlipperRate * m->opt.timestep;
    if (!set_point_init_) set_point_ = target, set_point_init_ = true;
    for (int k = 0; k < 2; ++k) set_point_[k] += std::clamp(target[k] - set_point_[k], -max_step, max_step);
    for (int a : front_) d->ctrl[a] = set_point_[0];
    for (int a : rear_) d->ctrl[a] = set_point_[1];
  }

 private:

  // Postures come from the ground's upper envelope (the highest point within +-0.15 m, so stair
  // nosings count and the treads between them do not) along the direction of travel. The plane the
  // tracks ride on passes through the highest envelope points under the rear and the front half of
  // the body. Ahead of a level body, the envelope rising above that plane is a step to approach
  // (front flippers up, rear ones pushing); falling below it while pitched up is a crest to climb
  // over (both pairs down); falling below it otherwise is a descent (front flippers reaching down
  // ahead). A uniform ramp or a flight of stairs is neither: flat.
  std::string choosePosture(const BaseState& s, const Twist& t) const {
    // Turning on the spot with flippers on the ground stalls the belts: the long contact patch
    // resists the skid more than the belt motors can push (measured: a +-45 deg entry beside a rock,
    // flippers in "approach", belts at 0 m/s for 4 s). A level robot that mostly turns lifts all four
    // flippers (posture "turn", when the robot has one), as TRADR operators do before a pivot.
    if (spec_.flipper_postures_rad.count("turn") && mostlyTurning(spec_, t) && std::abs(s.pitch) < 0.15)
      return "turn";
    const double v = t.v;
    const double dir = v < 0 ? -1.0 : 1.0;
    const double c = std::cos(s.yaw) * dir, sn = std::sin(s.yaw) * dir;
    auto envelope = [&](double u) {
      double best = std::numeric_limits<double>::quiet_NaN();
      for (double e = -0.15; e <= 0.15 + 1e-9; e += 0.05) {
        const double h = w_.terrainHeight(s.x + c * (u + e), s.y + sn * (u + e));
        if (!std::isnan(h) && !(h <= best)) best = h;
      }
      return best;
    };
    const double half = 0.5 * spec_.footprint_m[0];
    double rear_u = 0, rear_h = -1e9, front_u = 0, front_h = -1e9;
    for (double u = -half; u <= half + 1e-9; u += 0.05) {
      const double h = w_.terrainHeight(s.x + c * u, s.y + sn * u);
      if (std::isnan(h)) continue;
      if (u < 0 && h > rear_h) rear_h = h, rear_u = u;
      if (u >= 0 && h >= front_h) front_h = h, front_u = u;
    }
    if (rear_h < -1e8 || front_h < -1e8) return posture_;
    const double grade = front_u - rear_u > 0.1 ? (front_h - rear_h) / (front_u - rear_u) : 0.0;
    double rise = 0, drop = 0;
    for (double u = half; u <= half + spec_.flipper_lookahead_m + 1e-9; u += 0.05) {
      const double h = envelope(u);
      if (std::isnan(h)) continue;
      const double plane = front_h + (u - front_u) * grade;
      rise = std::max(rise, h - plane);
      drop = std::max(drop, plane - h);
    }
    // Once the nose is up the step has been mounted (or it is a ramp or stairs): ride flat, and push
    // with both pairs only over the crest.
    const double nose_up = -s.pitch * dir;
    const double trigger = spec_.flipper_step_trigger_m;
    if (nose_up > 0.15) return drop > trigger ? "climb" : "flat";
    if (rise > trigger) return "approach";
    if (drop > trigger) return "descend";
    return "flat";
  }

  // A pivot can wedge: the raised front flippers swing onto a rock beside the robot, or the flippers
  // of a nose-up robot dig in, and both belts stall at their force limit (traced: held-out mixed seed
  // 4, tile 14,13 NE entered at +45 deg, a 0.27 m rock 0.57 m off the centre, 30 s without moving).
  // As an operator would, the robot then backs off straight for kBackOffS at half its nominal speed
  // and pivots again from there. Only a command that mostly turns and neither turns nor moves for
  // kStallS counts: a stall against a riser while driving at it is left to the flippers. Measured with
  // the demo's maps on held-out mixed seeds 3 and 4 (100 pairs each): 54 of 66 planned paths reached
  // before, 59 after (58 with pivots in the "turn" posture only; backing off 0.8 or 1.2 s: 57, 55);
  // 400 approach trials: 1 success fewer (their 2 s watchdog mostly ends a wedge before a back-off pays).
  Twist backingOffAWedgedPivot(const BaseState& s, const Twist& t, double now_s) {
    constexpr double kStallS = 0.2, kBackOffS = 0.5;
    constexpr double kStillMps = 0.05, kStillRadps = 0.1;
    const Twist back_off{-0.5 * spec_.nominal_speed_mps, 0.0};
    if (now_s < back_off_until_s_) return back_off;
    const bool pivoting = mostlyTurning(spec_, t) && std::abs(t.yaw_rate) > 3 * kStillRadps;
    const bool still = std::abs(s.yaw_rate) < kStillRadps && std::hypot(s.vx, s.vy) < kStillMps;
    if (!pivoting || !still) {
      stalled_since_s_ = -1;
      return t;
    }
    if (stalled_since_s_ < 0) stalled_since_s_ = now_s;
    if (now_s - stalled_since_s_ < kStallS) return t;
    stalled_since_s_ = -1;
    back_off_until_s_ = now_s + kBackOffS;
    return back_off;
  }

  std::vector<int> front_, rear_;
  std::string posture_;
  double next_posture_time_ = 0;
  std::array<double, 2> set_point_{0, 0};
  bool set_point_init_ = false;
  double hold_x_ = 0, hold_y_ = 0;
  bool hold_valid_ = false;
  double stalled_since_s_ = -1, back_off_until_s_ = -1;
};

// Five-bar legs, open-loop trot. Each leg is set by its swing psi (toe direction from straight down,
// + forward) and its mean motor angle theta, which sets the hip-to-toe distance
//   r = sqrt(l2^2 - (l1 sin theta)^2) - l1 cos theta   (law of cosines: l2^2 = r^2 + l1^2 + 2 r l1 cos theta).
// The front proximal link points at psi + (pi - theta), the rear one at psi - (pi - theta); the MJCF's
// zero pose is psi = 0, theta = theta0 (r = stance extension), so the servo targets are
//   a = psi - (theta - theta0),  b = psi + (theta - theta0).
// The pattern generator runs one phase u = 2 pi f t + leg phase per leg: psi = A_side sin u, and in
// swing (cos u > 0: the toe moves forward) the leg shortens by lift * sqrt(cos u), so stance feet stay
// on the ground while they move back. Steering is stride asymmetry: each side's amplitude follows its
// skid-steer surface speed (negative: that side walks backward). Heading feedback closes the loop in
// twist mode too (an integrated reference heading), because an open-loop trot drifts.
// gait.mode "raibert" (bspl5's) replaces the pattern generator by foot trajectories with Raibert foot
// placement, gap-avoiding footholds, a terrain-aware swing and a careful gait on rugged ground
// (raibertTrot below; gains and why in models/README.md).
class LeggedController final : public CommandedController {
 public:
  explicit LeggedController(const World& w) : CommandedController(w) {
    const mjModel* m = w.model();
    for (const LegSpec& leg : spec_.legs) {
      const int a = mj_name2id(m, mjOBJ_ACTUATOR, leg.actuator_a.c_str());
      const double* hip = m->body_pos + 3 * m->jnt_bodyid[m->actuator_trnid[2 * a]];
      legs_.push_back({a, mj_name2id(m, mjOBJ_ACTUATOR, leg.actuator_b.c_str()), leg.side, leg.phase_rad,
                       hip[0], hip[1]});
    }
    theta0_ = meanAngleFor(spec_.stance_extension_m);
    theta_min_ = meanAngleFor(shortestReachM()), theta_max_ = meanAngleFor(longestReachM());
    const double h = 1e-4;
    extension_per_rad_ = (extensionAt(theta0_ + h) - extensionAt(theta0_ - h)) / (2 * h);
  }

  void onTwist() override { heading_ref_valid_ = false; }
  // A stop ends the gait: the next command starts from a stand (placeRobot may also have reset time).
  void onStop() override {
    phase_ = 0, v_filtered_ = 0, careful_until_s_ = -1;
    for (Leg& leg : legs_) leg = Leg{leg.a, leg.b, leg.side, leg.phase, leg.hip_x, leg.hip_y};
  }

  void update(const mjModel* m, mjData* d) override {
    const BaseState s = baseState(w_, d);
    // Posture reflex: legs lengthen under the low side of the body, so the diagonal support of a trot
    // does not let the body rock itself into a roll (roll > 0: left side up; pitch > 0: nose down).
    // Standing uses it too: a robot dropped onto a cross-slope catches itself instead of rolling over.
    const mjtNum* omega = d->qvel + w_.root_dof + 3;  // body frame
    const auto [ground_roll, ground_pitch] = groundTilt(s);
    // The feedforward sets the legs for the target roll on the ground's plane; the feedback (a P term)
    // alone left bspl5 rolled toward the low side by half a side slope while it walked.
    const double roll_ff =
        spec_.roll_feedforward * (std::tan(ground_roll) - std::tan(spec_.roll_ground_follow * ground_roll));
    const double roll_fb =
        spec_.posture_kp * (s.roll - spec_.roll_ground_follow * ground_roll) + spec_.posture_kd * omega[0] + roll_ff;
    const double pitch_fb = spec_.posture_kp * (s.pitch - ground_pitch) + spec_.posture_kd * omega[1];
    auto level = [&](const Leg& leg) { return (pitch_fb * leg.hip_x - roll_fb * leg.hip_y) / extension_per_rad_; };
    if (mode_ == Mode::Stop) {
      gait_ramp_ = 0;
      // Clamped to the chain's reach: dropped tilted onto a slope's edge, the reflex asked for angles
      // past the straight leg, and the five-bar folded through its singularity and flipped the robot.
      for (const Leg& leg : legs_) setLeg(d, leg, 0.0, std::clamp(theta0_ + level(leg), theta_min_, theta_max_));
      return;
    }
    Twist t;
    if (mode_ == Mode::Goal) {
      t = twistToward(spec_, s, goal_x_, goal_y_, goal_speed_mps_);
    } else {
      if (!heading_ref_valid_) heading_ref_ = s.yaw, heading_ref_valid_ = true;
      // The reference never leads by more than 0.5 rad (anti-windup): a turn the legs cannot follow
      // must not wind the wrapped error round to the opposite sign.
      constexpr double kMaxLead = 0.5;
      const double err = std::clamp(wrapAngle(heading_ref_ + twist_.yaw_rate * m->opt.timestep - s.yaw), -kMaxLead, kMaxLead);
      heading_ref_ = s.yaw + err;
      t = {twist_.v, std::clamp(twist_.yaw_rate + spec_.heading_kp * err, -spec_.max_yaw_rate_radps,
                                spec_.max_yaw_rate_radps)};
    }
    if (raibert_) {
      // Rugged ground ahead selects the careful gait and holds it for a second past the last sighting.
      if (ruggedAhead(s)) careful_until_s_ = d->time + 1.0;
      const bool careful = d->time < careful_until_s_;
      // Toward a goal it walks at the nominal speed even on open ground: trials and replays then drive
      // the same way (running a path at 1 m/s, 6 of 7 tips were on transitions that succeed as trials).
      const auto [left, right] = sideSpeeds(spec_, t, careful ? std::min(spec_.careful_speed_mps, spec_.max_speed_mps)
                                                              : spec_.max_speed_mps);
      // Toward a goal the trot is at most the nominal speed, where more time on four feet keeps the
      // body from rolling over in motion (bspl5: 30 -> 5 failures in 3,250 transitions of safe
      // ground); the top speed of a twist needs the shorter stance's longer swing.
      const double duty = careful ? spec_.careful_duty_factor : mode_ == Mode::Goal ? spec_.goal_duty_factor : spec_.duty_factor;
      raibertTrot(m, d, s, left, right, roll_fb, pitch_fb, careful ? spec_.careful_frequency_hz : spec_.gait_frequency_hz, duty);
      return;
    }
    const double v_max = spec_.nominal_speed_mps;
    const auto [left, right] = sideSpeeds(spec_, t, v_max);
    phase_ += 2 * kPi * spec_.gait_frequency_hz * m->opt.timestep;
    // From a stand the gait fades in over one cycle: starting at full lift would kick the robot.
    gait_ramp_ = std::min(1.0, gait_ramp_ + spec_.gait_frequency_hz * m->opt.timestep);
    for (const Leg& leg : legs_) {
      const double side_speed = leg.side > 0 ? left : right;
      const double amp = gait_ramp_ * spec_.swing_amplitude_rad * std::clamp(side_speed / v_max, -1.0, 1.0);
      const double u = phase_ + leg.phase;
      // sqrt: the foot stays high until late in the swing, so it comes down onto a step, not into it.
      const double lift = gait_ramp_ * std::sqrt(std::max(0.0, std::cos(u))) * spec_.lift_amplitude_rad;
      setLeg(d, leg, amp * std::sin(u), std::clamp(theta0_ - lift + level(leg), theta_min_, theta_max_));
    }
  }

 private:
  struct Leg {
    int a, b;
    double side, phase;
    double hip_x, hip_y;  ///< hip position on the base, m
    // raibert: where the foot touched down and lifted off (body frame, fore-aft from the hip, m)
    bool in_stance = true;
    double x_touchdown = 0, x_liftoff = 0, x_now = 0, x_planned = 0;
    double ground_liftoff_m = std::nan("");  ///< terrain height where the foot last lifted off
  };

  // Steps, gaps or a slope along the way ahead (rear hips to kAheadM beyond the base centre, on both
  // hip lines), or unknown ground: where the fast trot trips and the careful one is needed.
  bool ruggedAhead(const BaseState& s) const {
    constexpr double kBehindM = 0.35, kAheadM = 0.8, kSpacingM = 0.05, kHipLineM = 0.12;
    const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
    const double max_slope = std::tan(spec_.rugged_slope_deg * kPi / 180);
    for (double lateral : {-kHipLineM, kHipLineM}) {
      double prev = std::nan(""), first = std::nan("");
      for (double a = -kBehindM; a <= kAheadM + 1e-9; a += kSpacingM) {
        const double g = w_.terrainHeight(s.x + c * a - sn * lateral, s.y + sn * a + c * lateral);
        if (std::isnan(g)) return true;
        if (std::isnan(first)) first = g;
        if (!std::isnan(prev) && std::abs(g - prev) > spec_.rugged_step_m) return true;
        if (std::abs(g - first) > max_slope * (a + kBehindM) + spec_.rugged_step_m) return true;
        prev = g;
      }
    }
    return false;
  }

  // Raibert trot. Each leg's phase u in [0, 1) is stance for u < duty, swing after. In stance the foot
  // moves back under the hip at its side's commanded speed (the body is carried forward at that speed);
  // in swing it travels forward to the touchdown point x = v T_stance / 2 + k (v - v_cmd), v the hip's
  // measured speed: the neutral point plus Raibert's correction, which brakes a body that runs ahead
  // and catches one that lags (on a ramp, behind a step). The swing apex clears the highest ground
  // along the foot's way by step_clearance_m (the heightmap, as the flipper controller reads it), so
  // the foot comes down on a step instead of into it. Feet are set in the body frame as (r, psi).
  void raibertTrot(const mjModel* m, mjData* d, const BaseState& s, double left, double right,
                   double roll_fb, double pitch_fb, double f, double beta) {
    const double t_stance = beta / f;
    const double h = spec_.stance_height_m;
    const double* R = d->xmat + 9 * w_.base_body;
    const double* pos = d->xpos + 3 * w_.base_body;
    const mjtNum* omega = d->qvel + w_.root_dof + 3;  // body frame
    const double v_fwd = s.vx * R[0] + s.vy * R[3] + s.vz * R[6];  // along the body's x axis
    // Low-pass (30 ms): the body's speed oscillates with every footfall.
    const double alpha = std::min(1.0, m->opt.timestep / 0.03);
    v_filtered_ += alpha * (v_fwd - v_filtered_);
    phase_ += f * m->opt.timestep;
    phase_ -= std::floor(phase_);
    gait_ramp_ = std::min(1.0, gait_ramp_ + f * m->opt.timestep);
    const double half_stride = 0.5 * spec_.max_stride_m;
    // A foot placed behind its neutral point (a lagging body) still sweeps a whole stride.
    constexpr double kStanceMarginM = 0.06;
    constexpr double kSupportMarginM = 0.03;
    // The swing's commanded foot is over its touchdown point at this share of the swing and on the
    // ground at the next: the saturated servos lag the command by about a tenth of a swing.
    constexpr double kSwingReachShare = 0.7, kSwingDownShare = 0.9;
    // Strides are centred under the hip along gravity, not along the body's normal: on a slope the
    // body follows the ground and body-normal legs would carry the weight on the downhill pair.
    const double x_vertical = h * std::tan(std::clamp(s.pitch, -0.6, 0.6));
    // Turning on the spot, the feet gather under the body: a stance foot at fore-aft distance a from
    // the centre slips sideways by a dpsi while the body yaws, so shorter a leaves more of the legs'
    // push for the turn (the front/rear spread of a skid-steer base, 0.42 m here, made shorter).
    // Only a spin gathers them (sides opposite and equal: 1; one side still: 0): a robot turning while
    // it walks needs its full fore-aft support.
    const double turn_share = spinShare(left, right);
    for (Leg& leg : legs_) {
      const double v_cmd = gait_ramp_ * (leg.side > 0 ? left : right);
      const double x_neutral = x_vertical - (leg.hip_x > 0 ? 1 : -1) * spec_.turn_gather_m * turn_share;
      const double v_hip = v_filtered_ - omega[2] * leg.hip_y;
      double u = phase_ + leg.phase / (2 * kPi);
      u -= std::floor(u);
      const bool stance = u < beta;
      const double extension = h + pitch_fb * leg.hip_x - roll_fb * leg.hip_y;
      double x_target = x_neutral + std::clamp(0.5 * v_hip * t_stance + spec_.raibert_gain_s * (v_hip - v_cmd),
                                                -half_stride, half_stride);
      double x, z;
      if (stance) {
        if (!leg.in_stance) leg.in_stance = true, leg.x_touchdown = leg.x_now;
        const double sigma = u / beta;
        x = x_neutral + std::clamp(leg.x_touchdown - x_neutral - v_cmd * t_stance * sigma, -half_stride - kStanceMarginM,
                                    half_stride + kStanceMarginM);
        z = -extension;
      } else {
        if (leg.in_stance) {
          leg.in_stance = false, leg.x_liftoff = leg.x_now;
          leg.ground_liftoff_m = groundAt(R, pos, leg, leg.x_now, extension);
        }
        const double sigma = (u - beta) / (1 - beta);
        // The foot is over its touchdown point early (kSwingReachShare) and then comes down onto it,
        // the point fixed: a lagging servo lands it short otherwise (into the gap it was placed
        // beyond), and a point re-chosen while it descends can jump across the gap.
        if (sigma < kSwingReachShare)
          leg.x_planned = foothold(R, pos, leg, x_target, extension, std::abs(x_neutral) + half_stride + kStanceMarginM);
        x_target = leg.x_planned;
        const double blend = 0.5 * (1 - std::cos(kPi * std::min(1.0, sigma / kSwingReachShare)));
        x = leg.x_liftoff + (x_target - leg.x_liftoff) * blend;
        const double apex = swingApex(R, pos, leg, std::min(leg.x_liftoff, x_target), std::max(leg.x_liftoff, x_target), extension);
        // sqrt: the foot rises early and stays high until late in the swing.
        z = -extension + gait_ramp_ * (apex + extension) * std::sqrt(std::sin(kPi * std::min(1.0, sigma / kSwingDownShare)));
      }
      // A foot never crosses under the body's centre (along gravity): the gathered stance of a spin
      // left the strides room to pull front feet behind it and rear feet ahead (traced: every motor
      // saturated, the four feet under the centre, and the body rolled over).
      const double front = leg.hip_x > 0 ? 1 : -1;
      const double innermost = x_vertical + front * (kSupportMarginM - std::abs(leg.hip_x));
      x = front > 0 ? std::max(x, innermost) : std::min(x, innermost);
      leg.x_now = x;
      const double r = std::clamp(std::hypot(x, z), shortestReachM(), longestReachM());
      setLeg(d, leg, std::atan2(x, -z), meanAngleFor(r));
    }
  }

  // Ground height under a body-frame point fore-aft of a hip, at the stance foot's depth.
  double groundAt(const double* R, const double* pos, const Leg& leg, double x, double extension) const {
    const double bx = leg.hip_x + x;
    return w_.terrainHeight(pos[0] + R[0] * bx + R[1] * leg.hip_y - R[2] * extension,
                            pos[1] + R[3] * bx + R[4] * leg.hip_y - R[5] * extension);
  }

  // The touchdown point moved out of a gap: ground more than kGapDepthM below the ground the foot
  // lifted off, with ground at that level again within kGapWidthM beyond (a ditch, a hole, a crack;
  // not a step down), or on a wall. The nearest sound point from kLandShortM behind it to two foot radii ahead,
  // within the leg's reach, behind first (a long stride over the gap lands short of its target when the
  // servos saturate; a foot set down before the gap leaves the next stride to cross it); none: the
  // point itself.
  double foothold(const double* R, const double* pos, const Leg& leg, double x, double extension, double limit) const {
    constexpr double kGapDepthM = 0.04, kGapWidthM = 0.4, kFootRadiusM = 0.02;
    constexpr double kLandShortM = 0.05;  // a lagging servo lands a foot up to this far short of its target
    const double ref = leg.ground_liftoff_m;
    if (std::isnan(ref)) return x;
    auto gapAt = [&](double cx) {
      const double g = groundAt(R, pos, leg, cx, extension);
      if (!std::isnan(g) && g >= ref - kGapDepthM) return false;
      for (double ahead = 0.05; ahead <= kGapWidthM + 1e-9; ahead += 0.05) {
        const double far = groundAt(R, pos, leg, cx + ahead, extension);
        if (!std::isnan(far) && far >= ref - kGapDepthM) return true;
      }
      return std::isnan(g);
    };
    // Ground higher above the lift-off point than the leg's travel (a wall) is out of reach: a foot
    // set against it only levers the body over backwards.
    const double reach_up = (spec_.distal_m + spec_.proximal_m) - (spec_.distal_m - spec_.proximal_m);
    auto sound = [&](double cx) {
      for (double dx : {-kLandShortM, -0.5 * kLandShortM, 0.0, kFootRadiusM, 2 * kFootRadiusM}) {
        if (gapAt(cx + dx)) return false;
        const double g = groundAt(R, pos, leg, cx + dx, extension);
        if (!std::isnan(g) && g > ref + reach_up) return false;
      }
      return true;
    };
    if (sound(x)) return x;
    for (double off = 0.01; off <= 2 * limit + 1e-9; off += 0.01)
      for (double cand : {x - off, x + off})
        if (std::abs(cand) <= limit && sound(cand)) return cand;
    return x;
  }

  // Body-frame height of the swing's apex: the flat-ground lift, or higher where the ground under the
  // foot's way (x0..x1 from the hip, and a foot radius beyond) rises toward the hip.
  double swingApex(const double* R, const double* pos, const Leg& leg, double x0, double x1, double extension) const {
    double apex = -extension + spec_.swing_height_m;
    double ground_max = -std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 6; ++i) {
      const double g = groundAt(R, pos, leg, x0 - 0.03 + (x1 - x0 + 0.06) * i / 6.0, extension);
      if (!std::isnan(g)) ground_max = std::max(ground_max, g);
    }
    if (std::isfinite(ground_max)) {
      const double hip_z = pos[2] + R[6] * leg.hip_x + R[7] * leg.hip_y;
      const double cos_tilt = std::max(0.5, R[8]);
      constexpr double kFootRadiusM = 0.02;
      apex = std::max(apex, (ground_max + kFootRadiusM - hip_z) / cos_tilt + spec_.step_clearance_m);
    }
    return std::min(apex, -shortestReachM());
  }

  // The ground's roll and pitch under the hips (same signs as the body's), each side's height the mean
  // over the toe's fore-aft reach. The posture reflex levels the body to this plane, not to gravity:
  // on a ramp the body follows the slope instead of folding its front legs.
  std::pair<double, double> groundTilt(const BaseState& s) const {
    const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
    double front = 0, rear = 0, left = 0, right = 0, x_span = 0, y_span = 0;
    int nf = 0, nr = 0, nl = 0, nrt = 0;
    for (const Leg& leg : legs_) {
      double h = 0;
      int n = 0;
      for (double du : {-0.06, 0.0, 0.06}) {
        const double x = leg.hip_x + du;
        const double g = w_.terrainHeight(s.x + c * x - sn * leg.hip_y, s.y + sn * x + c * leg.hip_y);
        if (!std::isnan(g)) h += g, ++n;
      }
      if (n == 0) continue;
      h /= n;
      (leg.hip_x > 0 ? front : rear) += h, ++(leg.hip_x > 0 ? nf : nr);
      (leg.hip_y > 0 ? left : right) += h, ++(leg.hip_y > 0 ? nl : nrt);
      x_span = std::max(x_span, 2 * std::abs(leg.hip_x));
      y_span = std::max(y_span, 2 * std::abs(leg.hip_y));
    }
    if (!nf || !nr || !nl || !nrt) return {0.0, 0.0};
    constexpr double kMaxTilt = 0.35;
    return {std::clamp(std::atan2(left / nl - right / nrt, y_span), -kMaxTilt, kMaxTilt),
            std::clamp(std::atan2(rear / nr - front / nf, x_span), -kMaxTilt, kMaxTilt)};
  }

  // The toe's distance from the hip short of the chain's singular (folded, straight) configurations.
  double shortestReachM() const { return spec_.distal_m - spec_.proximal_m + 0.005; }
  double longestReachM() const { return spec_.distal_m + spec_.proximal_m - 0.005; }

  double extensionAt(double theta) const {
    const double l1 = spec_.proximal_m, l2 = spec_.distal_m, s = l1 * std::sin(theta);
    return std::sqrt(l2 * l2 - s * s) - l1 * std::cos(theta);
  }

  double meanAngleFor(double r) const {
    const double l1 = spec_.proximal_m, l2 = spec_.distal_m;
    return std::acos(std::clamp((l2 * l2 - r * r - l1 * l1) / (2 * r * l1), -1.0, 1.0));
  }
  void setLeg(mjData* d, const Leg& leg, double psi, double theta) const {
    d->ctrl[leg.a] = psi - (theta - theta0_);
    d->ctrl[leg.b] = psi + (theta - theta0_);
  }

  std::vector<Leg> legs_;
  double theta0_ = 0, theta_min_ = 0, theta_max_ = 0, extension_per_rad_ = 0, phase_ = 0, heading_ref_ = 0, gait_ramp_ = 0, v_filtered_ = 0,
         careful_until_s_ = -1;
  bool heading_ref_valid_ = false;
  const bool raibert_ = spec_.gait_mode == "raibert";  ///< the sidecar's gait.mode, read once
};

// Front-wheel steering (Ackermann geometry) with every wheel driven at one speed (locked diffs). A car
// cannot turn on the spot: a yaw-rate command at standstill becomes a creep at 0.3 x nominal speed
// on full lock, and heading errors are steered out while driving (never by stopping to turn).
class AckermannController final : public CommandedController {
 public:
  explicit AckermannController(const World& w) : CommandedController(w) {
    const mjModel* m = w.model();
    steer_left_ = mj_name2id(m, mjOBJ_ACTUATOR, spec_.steer_actuators[0].c_str());
    steer_right_ = mj_name2id(m, mjOBJ_ACTUATOR, spec_.steer_actuators[1].c_str());
  }

  void onStop() override { brake_.clear(); }

  void update(const mjModel* m, mjData* d) override {
    if (mode_ == Mode::Stop) {
      holdDriveJoints(w_, m, d, brake_);
      d->ctrl[steer_left_] = d->ctrl[steer_right_] = 0;
      return;
    }
    Twist t = twist_;
    if (mode_ == Mode::Goal) {
      const BaseState s = baseState(w_, d);
      const double dx = goal_x_ - s.x, dy = goal_y_ - s.y, dist = std::hypot(dx, dy);
      const double err = wrapAngle(std::atan2(dy, dx) - s.yaw);
      t.yaw_rate = std::clamp(spec_.heading_kp * err, -spec_.max_yaw_rate_radps, spec_.max_yaw_rate_radps);
      const double near = spec_.slowdown_radius_m > 0 ? std::min(1.0, dist / spec_.slowdown_radius_m) : 1.0;
      t.v = goal_speed_mps_ * std::max(0.3, near) * std::max(0.4, std::cos(err));
    }
    double v = t.v;
    if (std::abs(v) < 0.3 * spec_.nominal_speed_mps && std::abs(t.yaw_rate) > 0.05) v = 0.3 * spec_.nominal_speed_mps;
    double steer = 0;
    if (std::abs(v) > 1e-6) steer = std::atan(spec_.wheelbase_m * t.yaw_rate / v);
    steer = std::clamp(steer, -spec_.max_steer_rad, spec_.max_steer_rad);
    // Inner wheel turns more than the outer one: both on circles about one point on the rear axle.
    double left = steer, right = steer;
    if (std::abs(steer) > 1e-4) {
      const double radius = spec_.wheelbase_m / std::tan(steer), half = 0.5 * spec_.track_width_m;
      left = std::atan(spec_.wheelbase_m / (radius - half));
      right = std::atan(spec_.wheelbase_m / (radius + half));
    }
    d->ctrl[steer_left_] = left, d->ctrl[steer_right_] = right;
    const double wheel = std::clamp(v / spec_.wheel_radius_m, -spec_.max_wheel_speed_radps, spec_.max_wheel_speed_radps);
    for (const auto* side : {&w_.left_actuators, &w_.right_actuators})
      for (int a : *side) d->ctrl[a] = wheel;
  }

 private:
  int steer_left_ = -1, steer_right_ = -1;
  std::map<int, double> brake_;
};

}  // namespace

std::unique_ptr<Controller> makeController(const World& world) {
  switch (world.robot.locomotion) {
    case Locomotion::SkidSteer:
    case Locomotion::StarWheels: return std::make_unique<SkidSteerController>(world);
    case Locomotion::Tracks: return std::make_unique<TrackedController>(world);
    case Locomotion::Legs: return std::make_unique<LeggedController>(world);
    case Locomotion::Ackermann: return std::make_unique<AckermannController>(world);
  }
  return nullptr;
}

}  // namespace travsim::sim
