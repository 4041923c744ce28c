// Robot descriptions: an MJCF model plus a JSON sidecar (models/<name>/robot.json).
#pragma once

#include "common/errors.h"
#include "common/units.h"

#include "terrain/features.h"

#include <array>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace travsim::sim {

/// Bad robot input: unknown name, missing or malformed sidecar/MJCF. The message names the file and
/// the field; the CLI maps it to exit code 2.
class RobotError : public InputError {
 public:
  using InputError::InputError;
};

/// How the drive actuators map to motion; selects the controller.
enum class Locomotion { SkidSteer, StarWheels, Tracks, Legs, Ackermann };

/// One five-bar leg: two coaxial hip motors (actuator a drives the front proximal link, b the rear one),
/// its side and its phase in the trot (diagonal pairs half a cycle apart).
struct LegSpec {
  std::string name;
  std::string actuator_a, actuator_b;
  double side = 1;        ///< +1 left, -1 right
  double phase_rad = 0;   ///< offset of this leg in the gait cycle
};

/// Everything travsim needs to know about a robot beyond its MJCF. Units SI.
struct RobotSpec {
  std::string name;
  std::string description;
  std::string model_dir;   ///< absolute directory of the MJCF and sidecar
  std::string mjcf_path;   ///< absolute path of the MJCF
  Locomotion locomotion = Locomotion::SkidSteer;
  double mass_kg = 0;
  double timestep_s = 0.002;
  double nominal_speed_mps = 0;   ///< forward speed the controller commands; time budgets assume it
  /// Top speed of a twist command (sidecar "max_speed_mps", default nominal); the envelope's flat
  /// speed commands it. Driving to a goal stays at the nominal speed, as trials and replays must.
  double max_speed_mps = 0;
  double max_yaw_rate_radps = 0;  ///< largest yaw rate the controller commands
  std::array<double, 2> footprint_m{0, 0};  ///< length (x), width (y): placement, spawn, map edges
  /// The rectangle the terrain features look under (default footprint_m): tradr's flippers reach
  /// beyond its folded length in its flat posture, and rocks there stop it.
  std::array<double, 2> feature_footprint_m{0, 0};
  double spawn_height_m = 0;      ///< base origin above the ground when resting on flat ground
  double tip_roll_rad = 0, tip_pitch_rad = 0;  ///< |roll| or |pitch| beyond these: tipped
  // drive
  double wheel_radius_m = 0;      ///< effective rolling radius
  double track_width_m = 0;       ///< distance between left and right wheel centre lines
  double max_wheel_speed_radps = 0;
  std::vector<std::string> left_actuators, right_actuators;
  // controller gains
  double heading_kp = 3.0;        ///< yaw-rate command per rad of heading error (1/s)
  double skid_factor = 1.5;       ///< effective track / geometric track of a skid-steer turn
  /// The same for a turn on the spot (sidecar "controller.spin_skid_factor"; 0: skid_factor): a long
  /// base scrubs far more turning about its middle than turning while it drives.
  double spin_skid_factor = 0;
  double slowdown_radius_m = 0.3; ///< speed ramps down linearly inside this distance to the goal
  /// Heading error beyond which the robot turns on the spot (sidecar "controller.turn_in_place_deg");
  /// forward speed falls with the error's cosine up to it.
  double turn_in_place_rad = 60.0 * kPi / 180.0;
  double phase_kp = 0.0;          ///< star wheels: rad/s of correction per rad of phase error
  std::map<std::string, double> phase_offsets_rad;  ///< star wheels: target phase per actuator
  /// Articulated skid-steer (sidecar "articulation"): the drive actuators of a trailing half, steered
  /// on their own toward the leading half through the yaw joint between them (models/README:
  /// asguard_coop). Empty: one rigid skid-steer base.
  std::vector<std::string> rear_actuators;
  std::string articulation_joint;          ///< hinge about z: the trailing half's yaw against the leading one
  double articulation_follow_gain = 2.0;   ///< trailing half's yaw-rate command per rad of that joint (1/s)
  // tracks: belts (see sim/tracks.h) and flippers; postures are {front, rear} angles, + = tip down
  double belt_max_force_n = 1e9;      ///< per side: the track motors' force limit at the belt
  double belt_inertia_kg = 30;        ///< belt + motor inertia reflected to the belt surface
  std::vector<std::string> front_flippers, rear_flippers;
  std::map<std::string, std::array<double, 2>> flipper_postures_rad;
  std::string flipper_mode = "auto";  ///< "auto" (controller chooses) or a posture name held throughout
  double flipper_lookahead_m = 0.7;   ///< terrain ahead of the base considered for a posture
  double flipper_step_trigger_m = 0.06;  ///< a rise or drop ahead larger than this changes the posture
  // ackermann: front-wheel steering servos (left, right), the wheels all driven at one speed
  std::vector<std::string> steer_actuators;
  double wheelbase_m = 0;
  double max_steer_rad = 0.5;
  // legs (five-bar, see sim/controller.cc): link lengths, nominal stance and the open-loop trot
  std::vector<LegSpec> legs;
  double proximal_m = 0.10, distal_m = 0.20;  ///< l1, l2
  double stance_extension_m = 0.20;  ///< hip-to-toe distance r at the MJCF's zero pose
  double gait_frequency_hz = 2.0;
  double swing_amplitude_rad = 0.3;  ///< fore-aft toe swing at full stride
  double lift_amplitude_rad = 0.35;  ///< mean-motor-angle change that lifts a swinging foot
  /// "open_loop" (the pattern generator above) or "raibert": foot trajectories in the body frame with
  /// Raibert foot placement from the measured speed and a terrain-aware swing (sim/controller.cc).
  std::string gait_mode = "open_loop";
  /// raibert: hip-to-toe distance of a stance leg on level ground; longer legs carry more (a five-bar's
  /// mean angle gains leverage as it straightens) at a higher centre of mass
  double stance_height_m = 0.20;
  double duty_factor = 0.5;        ///< raibert: share of the cycle a foot is on the ground
  /// raibert, walking toward a goal (trials, replays, probes) off the careful gait: defaults to
  /// duty_factor; commanded twists (the top speed, spins) keep duty_factor.
  double goal_duty_factor = 0.5;
  double swing_height_m = 0.06;    ///< raibert: foot lift over flat ground
  double step_clearance_m = 0.03;  ///< raibert: foot height over the highest ground along its swing
  double raibert_gain_s = 0.05;    ///< raibert: touchdown shift per m/s of speed error
  double turn_gather_m = 0.0;      ///< raibert: feet drawn in toward the body centre on an on-the-spot turn
  double max_stride_m = 0.24;      ///< raibert: fore-aft foot travel limit (touchdown to lift-off)
  /// raibert: the careful gait, chosen where the ground ahead has a rise of more than rugged_step_m
  /// between points 5 cm apart or climbs faster than rugged_slope_deg
  double careful_speed_mps = 0.4, careful_frequency_hz = 2.0, careful_duty_factor = 0.5;
  double rugged_step_m = 0.03, rugged_slope_deg = 8;
  /// The robot's camera (sidecar "camera": forward_m, height_m, pitch_deg, vfov_deg; all optional),
  /// for `render dataset`: ahead of the base centre, above the base origin, pitched down. forward < 0:
  /// the footprint's front edge.
  double camera_forward_m = -1, camera_height_m = 0.35, camera_pitch_deg = 20, camera_vfov_deg = 45;
  double posture_kp = 1.0;   ///< fraction of body roll/pitch the legs' extensions correct (m/m)
  double posture_kd = 0.05;  ///< s: the same on the roll/pitch rates
  /// Share of the ground's cross-slope the body's roll follows (1: parallel to the ground, 0: level):
  /// a level body on a side slope keeps its centre of mass over the uphill feet too.
  double roll_ground_follow = 1.0;
  /// Share of the leg-length difference that holds that roll on the ground's cross-slope, set before
  /// the posture feedback (0: feedback alone, which left bspl5 rolled by half a 15 deg side slope at
  /// posture_kp 2; 1: none on a plane).
  double roll_feedforward = 0.0;
  std::string sidecar_hash;       ///< FNV-1a of sidecar + MJCF bytes, for manifests
};

/// Directory holding the built-in robots: $TRAVSIM_MODELS_DIR if set, else PREFIX/share/travsim/models
/// when the running executable is PREFIX/bin/travsim and that folder exists, else the source tree's models/.
std::string modelsDir();

/// Names of the built-in robots (sub-directories of modelsDir() with a robot.json), sorted.
std::vector<std::string> listRobots();

/// Loads a robot by built-in name or by a path to a model directory. Throws RobotError naming the
/// file and field for an unknown robot, a missing file, malformed JSON or a missing/wrong-typed field.
RobotSpec loadRobot(const std::string& name_or_dir);

const char* locomotionName(Locomotion l);

/// The footprint the terrain features take (feature_footprint_m).
inline terrain::Footprint footprintOf(const RobotSpec& robot) {
  return {robot.feature_footprint_m[0], robot.feature_footprint_m[1]};
}

/// The footprint placement rests on (footprint_m): known ground under it, the spawn plane.
inline terrain::Footprint placementFootprintOf(const RobotSpec& robot) {
  return {robot.footprint_m[0], robot.footprint_m[1]};
}

}  // namespace travsim::sim
