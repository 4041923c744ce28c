// Robot controllers: one interface, one implementation per locomotion kind.
#pragma once

#include "sim/world.h"

#include <limits>
#include <memory>

namespace travsim::sim {

/// Drives a robot: toward a goal point with heading control, by an open-loop twist, or to a stop.
/// update() runs before every mj_step and writes the robot's actuator controls.
class Controller {
 public:
  virtual ~Controller() = default;
  /// Drive toward (x, y) in the terrain frame at the nominal speed, or at most max_speed_mps; slows
  /// inside the slowdown radius.
  virtual void setGoal(double x_m, double y_m, double max_speed_mps) = 0;
  void setGoal(double x_m, double y_m) { setGoal(x_m, y_m, std::numeric_limits<double>::infinity()); }
  /// Open loop: forward speed and yaw rate (clamped to the robot's limits).
  virtual void setTwist(double speed_mps, double yaw_rate_radps) = 0;
  /// Brake: zero drive speed (velocity servos hold the robot still).
  virtual void stop() = 0;
  virtual void update(const mjModel* m, mjData* d) = 0;
};

/// The controller the robot's locomotion kind calls for. The World must outlive it.
std::unique_ptr<Controller> makeController(const World& world);

}  // namespace travsim::sim
