#include "sim/controller.h"

#include <algorithm>
#include <cmath>

namespace travsim::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

double wrapAngle(double a) { return std::remainder(a, 2 * kPi); }

// Skid-steer over left/right actuator groups (wheels or star wheels). For star wheels, each wheel is
// also pulled toward its phase relative to the first wheel of its side (spokes 72 deg apart), which
// keeps the diagonal gait the real robot's pattern generator produces.
class SkidSteerController final : public Controller {
 public:
  explicit SkidSteerController(const World& w) : w_(w), spec_(w.robot) {
    if (spec_.locomotion == Locomotion::StarWheels) {
      const mjModel* m = w.model.get();
      for (const auto* side : {&w.left_actuators, &w.right_actuators})
        for (int act : *side) {
          const std::string name = mj_id2name(m, mjOBJ_ACTUATOR, act);
          const auto it = spec_.phase_offsets_rad.find(name);
          phase_offset_[act] = it == spec_.phase_offsets_rad.end() ? 0.0 : it->second;
        }
    }
  }

  void setGoal(double x, double y) override {
    mode_ = Mode::Goal;
    goal_x_ = x, goal_y_ = y;
  }
  void setTwist(double v, double w) override {
    mode_ = Mode::Twist;
    twist_v_ = std::clamp(v, -spec_.nominal_speed_mps, spec_.nominal_speed_mps);
    twist_w_ = std::clamp(w, -spec_.max_yaw_rate_radps, spec_.max_yaw_rate_radps);
  }
  void stop() override {
    if (mode_ != Mode::Stop) brake_.clear();
    mode_ = Mode::Stop;
  }

  void update(const mjModel* m, mjData* d) override {
    if (mode_ == Mode::Stop) {
      brake(m, d);
      return;
    }
    double v = 0, yaw_rate = 0;
    if (mode_ == Mode::Goal) {
      const BaseState s = baseState(w_, d);
      const double dx = goal_x_ - s.x, dy = goal_y_ - s.y;
      const double dist = std::hypot(dx, dy);
      const double err = wrapAngle(std::atan2(dy, dx) - s.yaw);
      yaw_rate = std::clamp(spec_.heading_kp * err, -spec_.max_yaw_rate_radps, spec_.max_yaw_rate_radps);
      // Turn in place beyond 60 deg of error; slow down in the last slowdown radius.
      const double align = std::max(0.0, (std::cos(err) - 0.5) / 0.5);
      const double near = spec_.slowdown_radius_m > 0 ? std::min(1.0, dist / spec_.slowdown_radius_m) : 1.0;
      v = spec_.nominal_speed_mps * align * std::max(near, 0.15);
    } else if (mode_ == Mode::Twist) {
      v = twist_v_, yaw_rate = twist_w_;
    }
    const double half_track = 0.5 * spec_.track_width_m * spec_.skid_factor;
    double left = (v - yaw_rate * half_track) / spec_.wheel_radius_m;
    double right = (v + yaw_rate * half_track) / spec_.wheel_radius_m;
    const double peak = std::max(std::abs(left), std::abs(right));
    if (peak > spec_.max_wheel_speed_radps) {  // keep the curvature, lose speed
      left *= spec_.max_wheel_speed_radps / peak;
      right *= spec_.max_wheel_speed_radps / peak;
    }
    setSide(m, d, w_.left_actuators, left);
    setSide(m, d, w_.right_actuators, right);
  }

 private:
  enum class Mode { Stop, Goal, Twist };

  // Braking holds each drive joint at the angle it had when the stop began: a zero-velocity servo
  // alone lets a loaded wheel creep.
  void brake(const mjModel* m, mjData* d) {
    constexpr double kBrakeGain = 20.0;  // rad/s of command per rad of drift
    for (const auto* side : {&w_.left_actuators, &w_.right_actuators})
      for (int a : *side) {
        const double q = d->qpos[m->jnt_qposadr[m->actuator_trnid[2 * a]]];
        const auto it = brake_.emplace(a, q).first;
        d->ctrl[a] = -kBrakeGain * (q - it->second);
      }
  }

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

  const World& w_;
  const RobotSpec& spec_;
  Mode mode_ = Mode::Stop;
  double goal_x_ = 0, goal_y_ = 0, twist_v_ = 0, twist_w_ = 0;
  std::map<int, double> phase_offset_;
  std::map<int, double> brake_;  ///< actuator -> joint angle held while stopped
};

}  // namespace

std::unique_ptr<Controller> makeController(const World& world) {
  switch (world.robot.locomotion) {
    case Locomotion::SkidSteer:
    case Locomotion::StarWheels: return std::make_unique<SkidSteerController>(world);
  }
  return nullptr;
}

}  // namespace travsim::sim
