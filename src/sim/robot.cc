#include "sim/robot.h"

#include "common/files.h"
#include "common/hash.h"
#include "common/units.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace travsim::sim {
namespace {

std::string readFile(const fs::path& path) {
  try {
    return travsim::readFile(path.string());
  } catch (const InputError& e) {
    throw RobotError(e.what());  // a robot's file: the robot's error type
  }
}

// Typed access to the sidecar with errors that name the file and the JSON path of the field.
class Sidecar {
 public:
  Sidecar(std::string file, json root) : file_(std::move(file)), root_(std::move(root)) {}

  const json& node(const std::string& path, bool required = true) const {
    static const json kNull;
    const json* cur = &root_;
    std::stringstream ss(path);
    std::string key;
    while (std::getline(ss, key, '.')) {
      if (!cur->is_object() || !cur->contains(key)) {
        if (!required) return kNull;
        throw RobotError(file_ + ": missing field '" + path + "'");
      }
      cur = &(*cur)[key];
    }
    return *cur;
  }
  double number(const std::string& path, double lo, double hi) const {
    const json& n = node(path);
    if (!n.is_number()) throw RobotError(file_ + ": field '" + path + "' must be a number");
    const double v = n.get<double>();
    if (!(v >= lo && v <= hi)) {
      std::ostringstream msg;
      msg << file_ << ": field '" << path << "' = " << v << " is outside [" << lo << ", " << hi << "]";
      throw RobotError(msg.str());
    }
    return v;
  }
  double numberOr(const std::string& path, double fallback, double lo, double hi) const {
    return node(path, false).is_null() ? fallback : number(path, lo, hi);
  }
  std::string string(const std::string& path) const {
    const json& n = node(path);
    if (!n.is_string()) throw RobotError(file_ + ": field '" + path + "' must be a string");
    return n.get<std::string>();
  }
  std::string stringOr(const std::string& path, const std::string& fallback) const {
    return node(path, false).is_null() ? fallback : string(path);
  }
  std::vector<std::string> strings(const std::string& path) const {
    const json& n = node(path);
    if (!n.is_array() || n.empty())
      throw RobotError(file_ + ": field '" + path + "' must be a non-empty array of strings");
    std::vector<std::string> out;
    for (const json& e : n) {
      if (!e.is_string()) throw RobotError(file_ + ": field '" + path + "' must hold strings");
      out.push_back(e.get<std::string>());
    }
    return out;
  }
  std::array<double, 2> pair(const std::string& path) const {
    const json& n = node(path);
    if (!n.is_array() || n.size() != 2 || !n[0].is_number() || !n[1].is_number())
      throw RobotError(file_ + ": field '" + path + "' must be an array of two numbers");
    return {n[0].get<double>(), n[1].get<double>()};
  }
  std::array<double, 2> pairOr(const std::string& path, const std::array<double, 2>& fallback) const {
    return node(path, false).is_null() ? fallback : pair(path);
  }

 private:
  std::string file_;
  json root_;
};

}  // namespace

const char* locomotionName(Locomotion l) {
  switch (l) {
    case Locomotion::SkidSteer: return "skid_steer";
    case Locomotion::StarWheels: return "star_wheels";
    case Locomotion::Tracks: return "tracks";
    case Locomotion::Legs: return "legs";
    case Locomotion::Ackermann: return "ackermann";
  }
  return "?";
}

std::string modelsDir() {
  if (const char* env = std::getenv("TRAVSIM_MODELS_DIR"); env && *env) return env;
  // An installed travsim (cmake --install, the .deb, or either unpacked anywhere) finds its robots
  // beside it, whatever the prefix; a build tree falls back to the source tree it was built from.
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / TRAVSIM_INSTALLED_MODELS_DIR;
    if (fs::is_directory(installed, ec)) return installed.string();
  }
  return TRAVSIM_MODELS_DIR;
}

std::vector<std::string> listRobots() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(modelsDir(), ec))
    if (entry.is_directory() && fs::exists(entry.path() / "robot.json"))
      names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

// A built-in name (a folder of modelsDir()) or a path to a model directory.
fs::path robotDir(const std::string& name_or_dir) {
  fs::path dir;
  const bool is_path = name_or_dir.find('/') != std::string::npos || name_or_dir == "." ||
                       name_or_dir == "..";
  if (is_path) {
    dir = fs::absolute(name_or_dir);
    if (!fs::is_directory(dir)) throw RobotError(name_or_dir + ": not a robot model directory");
  } else {
    dir = fs::path(modelsDir()) / name_or_dir;
    if (!fs::exists(dir / "robot.json")) {
      std::string valid;
      for (const std::string& n : listRobots()) valid += (valid.empty() ? "" : ", ") + n;
      throw RobotError("unknown robot '" + name_or_dir + "' (built-in: " + valid +
                       "; or give a model directory path)");
    }
  }
  return dir;
}

void readSteering(const Sidecar& s, const std::string& file, RobotSpec& r) {
  r.steer_actuators = s.strings("steering.actuators");
  if (r.steer_actuators.size() != 2)
    throw RobotError(file + ": field 'steering.actuators' must name the [left, right] steering servos");
  r.wheelbase_m = s.number("steering.wheelbase_m", 0.01, 20);
  r.max_steer_rad = s.number("steering.max_steer_deg", 1, 80) * kPi / 180.0;
}

void readTracks(const Sidecar& s, const std::string& file, RobotSpec& r) {
  r.belt_max_force_n = s.number("drive.max_belt_force_n", 0.1, 1e6);
  r.belt_inertia_kg = s.numberOr("drive.belt_inertia_kg", r.belt_inertia_kg, 0.1, 1e4);
  r.front_flippers = s.strings("flippers.front_actuators");
  r.rear_flippers = s.strings("flippers.rear_actuators");
  const json& postures = s.node("flippers.postures_deg");
  if (!postures.is_object() || postures.empty())
    throw RobotError(file + ": field 'flippers.postures_deg' must be an object of [front, rear] angles");
  for (const auto& [name, v] : postures.items()) {
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      throw RobotError(file + ": field 'flippers.postures_deg." + name + "' must be [front, rear] in degrees");
    constexpr double kDeg = kPi / 180.0;
    r.flipper_postures_rad[name] = {v[0].get<double>() * kDeg, v[1].get<double>() * kDeg};
  }
  for (const char* needed : {"flat", "approach", "climb", "descend"})
    if (!r.flipper_postures_rad.count(needed))
      throw RobotError(file + ": field 'flippers.postures_deg' lacks the posture '" + needed + "'");
  r.flipper_mode = s.stringOr("flippers.mode", "auto");
  if (r.flipper_mode != "auto" && !r.flipper_postures_rad.count(r.flipper_mode))
    throw RobotError(file + ": field 'flippers.mode' = '" + r.flipper_mode + "' is neither auto nor a posture");
  r.flipper_lookahead_m = s.numberOr("flippers.lookahead_m", r.flipper_lookahead_m, 0.05, 10);
  r.flipper_step_trigger_m = s.numberOr("flippers.step_trigger_m", r.flipper_step_trigger_m, 0.005, 2);
}

void readLegs(const Sidecar& s, const std::string& file, RobotSpec& r) {
  r.proximal_m = s.number("gait.proximal_m", 0.005, 5);
  r.distal_m = s.number("gait.distal_m", 0.005, 5);
  r.stance_extension_m = s.number("gait.stance_extension_m", 0.005, 10);
  if (!(r.distal_m > r.proximal_m) || r.stance_extension_m <= r.distal_m - r.proximal_m ||
      r.stance_extension_m >= r.distal_m + r.proximal_m)
    throw RobotError(file + ": field 'gait.stance_extension_m' must lie strictly between "
                     "distal_m - proximal_m and distal_m + proximal_m (distal longer than proximal)");
  r.gait_frequency_hz = s.number("gait.frequency_hz", 0.1, 20);
  r.swing_amplitude_rad = s.number("gait.swing_amplitude_rad", 0, 1.5);
  r.lift_amplitude_rad = s.number("gait.lift_amplitude_rad", 0, 1.5);
  r.posture_kp = s.numberOr("gait.posture_kp", r.posture_kp, 0, 10);
  r.posture_kd = s.numberOr("gait.posture_kd", r.posture_kd, 0, 10);
  r.roll_ground_follow = s.numberOr("gait.roll_ground_follow", r.roll_ground_follow, 0, 1);
  r.roll_feedforward = s.numberOr("gait.roll_feedforward", r.roll_feedforward, 0, 2);
  r.gait_mode = s.stringOr("gait.mode", r.gait_mode);
  if (r.gait_mode != "open_loop" && r.gait_mode != "raibert")
    throw RobotError(file + ": field 'gait.mode' = '" + r.gait_mode + "' is neither open_loop nor raibert");
  r.stance_height_m = s.numberOr("gait.stance_height_m", r.stance_extension_m,
                                 r.distal_m - r.proximal_m + 0.01, r.distal_m + r.proximal_m - 0.01);
  r.duty_factor = s.numberOr("gait.duty_factor", r.duty_factor, 0.2, 0.9);
  r.goal_duty_factor = s.numberOr("gait.goal_duty_factor", r.duty_factor, 0.2, 0.9);
  r.swing_height_m = s.numberOr("gait.swing_height_m", r.swing_height_m, 0, 1);
  r.step_clearance_m = s.numberOr("gait.step_clearance_m", r.step_clearance_m, 0, 1);
  r.raibert_gain_s = s.numberOr("gait.raibert_gain_s", r.raibert_gain_s, 0, 1);
  r.turn_gather_m = s.numberOr("gait.turn_gather_m", r.turn_gather_m, 0, 1);
  r.max_stride_m = s.numberOr("gait.max_stride_m", r.max_stride_m, 0.01, 2);
  r.careful_speed_mps = s.numberOr("gait.careful_speed_mps", r.careful_speed_mps, 0.01, 10);
  r.careful_duty_factor = s.numberOr("gait.careful_duty_factor", r.duty_factor, 0.2, 0.9);
  r.careful_frequency_hz = s.numberOr("gait.careful_frequency_hz", r.careful_frequency_hz, 0.1, 20);
  r.rugged_step_m = s.numberOr("gait.rugged_step_m", r.rugged_step_m, 0.001, 1);
  r.rugged_slope_deg = s.numberOr("gait.rugged_slope_deg", r.rugged_slope_deg, 0, 90);
  const json& legs = s.node("gait.legs");
  if (!legs.is_array() || legs.empty())
    throw RobotError(file + ": field 'gait.legs' must be a non-empty array of legs");
  for (size_t i = 0; i < legs.size(); ++i) {
    const std::string at = "gait.legs[" + std::to_string(i) + "]";
    const json& leg = legs[i];
    const bool ok = leg.is_object() && leg.value("name", json()).is_string() &&
                    leg.value("actuators", json()).is_array() && leg["actuators"].size() == 2 &&
                    leg["actuators"][0].is_string() && leg["actuators"][1].is_string() &&
                    leg.value("side", json()).is_string() && leg.value("phase_deg", json()).is_number();
    if (!ok)
      throw RobotError(file + ": field '" + at +
                       "' must be {\"name\", \"actuators\": [a, b], \"side\": \"left\"|\"right\", \"phase_deg\"}");
    LegSpec l;
    l.name = leg["name"].get<std::string>();
    l.actuator_a = leg["actuators"][0].get<std::string>();
    l.actuator_b = leg["actuators"][1].get<std::string>();
    const std::string side = leg["side"].get<std::string>();
    if (side != "left" && side != "right")
      throw RobotError(file + ": field '" + at + ".side' = '" + side + "' is neither left nor right");
    l.side = side == "left" ? 1.0 : -1.0;
    l.phase_rad = leg["phase_deg"].get<double>() * kPi / 180.0;
    r.legs.push_back(l);
  }
}

void readController(const Sidecar& s, const std::string& file, RobotSpec& r) {
  r.heading_kp = s.numberOr("controller.heading_kp", r.heading_kp, 0, 100);
  r.skid_factor = s.numberOr("controller.skid_factor", r.skid_factor, 0.1, 10);
  r.spin_skid_factor = s.numberOr("controller.spin_skid_factor", 0.0, 0.1, 100);
  r.slowdown_radius_m = s.numberOr("controller.slowdown_radius_m", r.slowdown_radius_m, 0, 100);
  r.turn_in_place_rad = s.numberOr("controller.turn_in_place_deg", 60.0, 5, 180) * kPi / 180.0;
  r.phase_kp = s.numberOr("controller.phase_kp", r.phase_kp, 0, 1000);
  const json& phases = s.node("controller.phase_offsets_deg", false);
  if (!phases.is_null()) {
    if (!phases.is_object()) throw RobotError(file + ": field 'controller.phase_offsets_deg' must be an object");
    for (const auto& [act, v] : phases.items()) {
      if (!v.is_number()) throw RobotError(file + ": field 'controller.phase_offsets_deg." + act + "' must be a number");
      r.phase_offsets_rad[act] = v.get<double>() * kPi / 180.0;
    }
  }
  if (r.locomotion == Locomotion::StarWheels && r.phase_offsets_rad.empty())
    throw RobotError(file + ": star_wheels needs 'controller.phase_offsets_deg'");
  if (!s.node("articulation", false).is_null()) {
    if (r.locomotion != Locomotion::StarWheels && r.locomotion != Locomotion::SkidSteer)
      throw RobotError(file + ": field 'articulation' needs skid_steer or star_wheels locomotion");
    r.articulation_joint = s.string("articulation.joint");
    r.rear_actuators = s.strings("articulation.rear_actuators");
    r.articulation_follow_gain = s.numberOr("articulation.follow_gain_per_s", r.articulation_follow_gain, 0, 100);
    for (const std::string& a : r.rear_actuators)
      if (std::find(r.left_actuators.begin(), r.left_actuators.end(), a) == r.left_actuators.end() &&
          std::find(r.right_actuators.begin(), r.right_actuators.end(), a) == r.right_actuators.end())
        throw RobotError(file + ": field 'articulation.rear_actuators' names '" + a + "', which is not a drive actuator");
  }
}

}  // namespace

RobotSpec loadRobot(const std::string& name_or_dir) {
  const fs::path dir = robotDir(name_or_dir);
  const fs::path sidecar_path = dir / "robot.json";
  if (!fs::exists(sidecar_path)) throw RobotError(sidecar_path.string() + ": no such file");
  const std::string text = readFile(sidecar_path);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw RobotError(sidecar_path.string() + ": malformed JSON: " + e.what());
  }
  const Sidecar s(sidecar_path.string(), root);
  const std::string file = sidecar_path.string();
  RobotSpec r;
  r.name = s.string("name");
  r.description = s.stringOr("description", "");
  r.model_dir = dir.lexically_normal().string();
  r.mjcf_path = (dir / s.string("mjcf")).lexically_normal().string();
  if (!fs::exists(r.mjcf_path)) throw RobotError(sidecar_path.string() + ": field 'mjcf' names a missing file " + r.mjcf_path);
  const std::string loco = s.string("locomotion");
  if (loco == "skid_steer") r.locomotion = Locomotion::SkidSteer;
  else if (loco == "star_wheels") r.locomotion = Locomotion::StarWheels;
  else if (loco == "tracks") r.locomotion = Locomotion::Tracks;
  else if (loco == "legs") r.locomotion = Locomotion::Legs;
  else if (loco == "ackermann") r.locomotion = Locomotion::Ackermann;
  else throw RobotError(sidecar_path.string() + ": field 'locomotion' = '" + loco + "' is not one of skid_steer, star_wheels, tracks, legs, ackermann");
  r.mass_kg = s.number("mass_kg", 0.01, 1e4);
  r.timestep_s = s.number("timestep_s", 1e-5, 0.05);
  r.nominal_speed_mps = s.number("nominal_speed_mps", 0.001, 50);
  r.max_speed_mps = s.numberOr("max_speed_mps", r.nominal_speed_mps, r.nominal_speed_mps, 50);
  r.max_yaw_rate_radps = s.number("max_yaw_rate_radps", 0.01, 50);
  // Placement rests on footprint_m, the terrain features on feature_footprint_m (default: the same).
  r.footprint_m = s.pair("footprint_m");
  r.feature_footprint_m = s.pairOr("feature_footprint_m", r.footprint_m);
  for (const auto& [field, fp] : {std::pair{"footprint_m", r.footprint_m}, std::pair{"feature_footprint_m", r.feature_footprint_m}})
    for (double side : fp)
      if (!(side >= 0.01 && side <= 20)) {
        std::ostringstream msg;
        msg << sidecar_path.string() << ": field '" << field << "' = [" << fp[0] << ", " << fp[1]
            << "]: both sides must be in [0.01, 20] m";
        throw RobotError(msg.str());
      }
  r.spawn_height_m = s.number("spawn_height_m", 0, 5);
  r.tip_roll_rad = s.number("limits.tip_roll_rad", 0.05, 3.2);
  r.tip_pitch_rad = s.number("limits.tip_pitch_rad", 0.05, 3.2);
  if (r.locomotion != Locomotion::Legs) {
    r.wheel_radius_m = s.number("drive.wheel_radius_m", 0.005, 5);
    r.max_wheel_speed_radps = s.number("drive.max_wheel_speed_radps", 0.01, 1e4);
  }
  r.track_width_m = s.number("drive.track_width_m", 0.01, 10);
  if (r.locomotion == Locomotion::SkidSteer || r.locomotion == Locomotion::StarWheels || r.locomotion == Locomotion::Ackermann) {
    r.left_actuators = s.strings("drive.left_actuators");
    r.right_actuators = s.strings("drive.right_actuators");
  }
  if (r.locomotion == Locomotion::Ackermann) readSteering(s, file, r);
  if (r.locomotion == Locomotion::Tracks) readTracks(s, file, r);
  if (r.locomotion == Locomotion::Legs) readLegs(s, file, r);
  readController(s, file, r);
  r.camera_forward_m = s.numberOr("camera.forward_m", r.camera_forward_m, -1, 10);
  r.camera_height_m = s.numberOr("camera.height_m", r.camera_height_m, 0, 10);
  r.camera_pitch_deg = s.numberOr("camera.pitch_deg", r.camera_pitch_deg, -89, 89);
  r.camera_vfov_deg = s.numberOr("camera.vfov_deg", r.camera_vfov_deg, 1, 170);
  std::ostringstream hash;
  hash << std::hex << fnv1a(readFile(r.mjcf_path), fnv1a(text));
  r.sidecar_hash = hash.str();
  return r;
}

}  // namespace travsim::sim
