// A MuJoCo world: one terrain as an hfield plus one robot, with RAII owners and guarded stepping.
//
// The hfield reproduces the heightmap exactly: one hfield vertex per cell centre, so the vertex
// spacing equals the raster resolution, and the geom sits at the terrain centre with its base at the
// lowest height. MuJoCo 2.2.2 stores hfield data in [0, 1] scaled by size[2], rows running along +y
// from -size[1]; the heightmap's row 0 is the north edge, so rows are flipped. Unknown (NaN) cells
// become the lowest height: a pit, never a surface to stand on.
#pragma once

#include "sim/robot.h"
#include "terrain/heightmap.h"

#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace travsim::sim {

/// MuJoCo refused something (compile error, mju_error): the message says what.
class SimError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// Installs MuJoCo handlers once per process: errors throw SimError (the default handler exits the
/// process), warnings are recorded per thread. Called by buildWorld; safe to call again.
void installMujocoHandlers();
/// Warnings MuJoCo printed on this thread since the last call.
std::vector<std::string> takeMujocoWarnings();

struct WorldOptions {
  std::optional<double> timestep_s;  ///< overrides the robot's time step
  double terrain_friction = 1.0;
};

/// Terrain + robot, compiled once and shared read-only by every thread (one mjData per thread).
struct World {
  RobotSpec robot;
  terrain::Heightmap terrain;
  /// The compiled model, read-only: threads step it at once. A tool that needs other settings (the
  /// renderer's buffer size, an MJB's start pose) works on its own mj_copyModel.
  const mjModel* model() const { return model_.get(); }
  int root_joint = -1, root_qpos = 0, root_dof = 0, base_body = -1;
  std::vector<int> left_actuators, right_actuators;  ///< actuator ids
  std::vector<int> rear_actuators;  ///< articulated robots: the trailing half's drive actuators
  int articulation_qpos = -1;       ///< articulated robots: qpos address of the yaw joint between halves
  int terrain_geom = -1;

  /// Ground height (m) at local (x, y), bilinear between cell centres; NaN outside or on unknown cells.
  double terrainHeight(double x_m, double y_m) const;
  /// Highest ground under a robot footprint centred at (x, y) with heading yaw (m).
  double maxHeightUnder(double x_m, double y_m, double yaw_rad) const;
  bool insideTerrain(double x_m, double y_m) const;

 private:
  ModelPtr model_;
  friend World buildWorld(const terrain::Heightmap&, const RobotSpec&, const WorldOptions&);
  friend void uploadTerrain(World& world, const terrain::Heightmap& terrain);
};

/// A private copy of a world's model, for a tool that changes settings (mj_copyModel).
ModelPtr copyModel(const World& world);

/// Compiles the world. Throws RobotError (bad input) when the robot MJCF does not compile, has no free
/// joint or names missing actuators; SimError for a terrain MuJoCo cannot take.
World buildWorld(const terrain::Heightmap& terrain, const RobotSpec& robot, const WorldOptions& options = {});

/// Writes the terrain's heights into an already compiled model (same grid shape) — effective on the next step.
void uploadTerrain(World& world, const terrain::Heightmap& terrain);

DataPtr makeData(const World& world);

/// Base pose and velocity in the terrain frame. Angles ZYX (yaw about z, then pitch, then roll), rad.
struct BaseState {
  double x = 0, y = 0, z = 0;
  double roll = 0, pitch = 0, yaw = 0;
  double vx = 0, vy = 0, vz = 0;  ///< world-frame linear velocity, m/s
  double yaw_rate = 0;            ///< rad/s about world z
};
BaseState baseState(const World& world, const mjData* d);
/// Orientation of a body with BaseState's ZYX angles (rad): yaw about z, then pitch, then roll.
Eigen::Quaterniond orientationZYX(double yaw_rad, double pitch_rad, double roll_rad);

/// Resets d and places the robot's base at (x, y) with heading yaw, `clearance_m` above the highest
/// ground under its footprint. Throws SimError if (x, y) is off the terrain or on unknown ground.
void placeRobot(const World& world, mjData* d, double x_m, double y_m, double yaw_rad, double clearance_m = 0.02);

/// Least-squares plane of the ground under a footprint centred at (x, y) with heading yaw (samples
/// every 5 cm): its height at (x, y) (m), the roll and pitch of a body lying on it (rad, ZYX as in
/// BaseState) and how far the ground rises above the plane at most (m).
struct GroundPlane {
  double height_m = 0, roll_rad = 0, pitch_rad = 0, max_rise_m = 0;
};
/// Empty where fewer than 3 heights under the footprint are known.
std::optional<GroundPlane> groundPlaneUnder(const World& world, double x_m, double y_m, double yaw_rad);

/// placeRobot, then tilted like the ground plane under the footprint and lifted to `clearance_m` above
/// the ground's highest rise over that plane: dropped level onto a 30 deg slope the downhill end of a
/// robot falls 0.4 m and it tumbles, which says nothing about the slope.
void placeRobotOnGround(const World& world, mjData* d, double x_m, double y_m, double yaw_rad, double clearance_m = 0.01);

/// Star wheels: turns every drive wheel on from where it is by phase_rad (one spoke period is 72 deg),
/// keeping the wheels' pattern, and lifts the robot out of the ground if a spoke went into it. Other
/// robots: nothing. A placed robot otherwise always stands on the same spokes, and which ones decides
/// which way it turns more easily (asguard_coop on flat ground: +45 deg entries stuck, -45 deg ones
/// through; with the spokes mirrored, the other way round).
void turnStarWheels(const World& world, mjData* d, double phase_rad, double clearance_m = 0.01);

/// mj_step plus instability detection: false (and d is not to be trusted) when MuJoCo reported bad
/// qpos/qvel/qacc, a number became NaN/Inf, or the base moved faster than 20 m/s.
bool stepChecked(const World& world, mjData* d);

}  // namespace travsim::sim
