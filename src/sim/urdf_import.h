// Bring your own robot: a URDF (parsed with urdfdom, meshes converted with assimp) becomes a travsim
// model directory — MJCF + robot.json — that every command takes as --robot DIR.
//
// What the importer does that MuJoCo's own URDF loader does not: a free joint at the root (MuJoCo
// welds the root to the world), fixed joints kept as welded child bodies (not merged away, so link
// names survive), every mesh converted to binary STL with a unique name (MuJoCo names meshes by file
// stem, so two "wheel.dae" files in different folders would collide silently), and wheel detection:
// continuous joints whose child link is a cylinder, a sphere or a round mesh get velocity actuators,
// and the sidecar gets the wheel radius, track width and speed limits they imply.
#pragma once

#include "sim/robot.h"

#include <map>
#include <string>
#include <vector>

namespace travsim::sim {

/// Unusable URDF input: a xacro file, a missing mesh, an unsupported joint, no wheels. Exit code 2.
class UrdfImportError : public RobotError {
 public:
  using RobotError::RobotError;
};

enum class DriveKind { Skid, Diff };

struct UrdfImportOptions {
  std::map<std::string, std::string> package_roots;  ///< package name -> directory, for package://
  DriveKind drive = DriveKind::Skid;  ///< skid: every wheel driven; diff: the largest wheel each side
  double nominal_speed_mps = 0.5;
  std::string name;  ///< model name; default: the URDF's robot name
};

struct ImportedWheel {
  std::string joint;
  double radius_m = 0;
  double x_m = 0, y_m = 0, z_m = 0;  ///< position in the base frame
  bool driven = false;
  bool left = false;
  double effort_limit_nm = 0;      ///< URDF <limit effort>, 0 when absent
  double velocity_limit_radps = 0;  ///< URDF <limit velocity>, 0 when absent
};

struct UrdfImportReport {
  std::string model_dir, name;
  double mass_kg = 0;
  int links = 0, joints = 0, meshes = 0;
  std::vector<ImportedWheel> wheels;
  std::vector<std::string> notes;  ///< what was assumed (defaults the user may edit)
};

/// Writes OUT_DIR/{NAME.xml, robot.json, meshes/*.stl}. Throws UrdfImportError (bad input) or
/// RobotError (unwritable output).
UrdfImportReport importUrdf(const std::string& urdf_path, const std::string& out_dir, const UrdfImportOptions& options);

/// The check run: the robot settles on flat ground and drives 1 m ahead.
/// Then a mini-envelope, so a user sees at once whether the robot is plausible: flat speed and
/// on-the-spot turn rate (as `travsim envelope` measures them) and a 10 degree ramp.
struct ImportCheck {
  bool settled = false, drove = false;
  double settle_s = 0, base_height_m = 0, distance_m = 0, time_s = 0;
  std::string detail;
  double flat_speed_mps = 0, turn_rate_radps = 0;
  bool ramp10_passed = false;
  std::string ramp10_detail;
};
ImportCheck checkImportedRobot(const std::string& model_dir);

}  // namespace travsim::sim
