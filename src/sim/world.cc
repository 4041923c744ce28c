#include "sim/world.h"

#include "sim/tracks.h"

#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;

namespace travsim::sim {
namespace {

thread_local std::vector<std::string> t_warnings;

void throwingError(const char* msg) { throw SimError(std::string("MuJoCo error: ") + msg); }
void recordingWarning(const char* msg) {
  if (t_warnings.size() < 100) t_warnings.emplace_back(msg);
}

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotError(path + ": cannot be read");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The children of the robot file's <mujoco> element, to paste into the world document.
std::string robotBody(const RobotSpec& robot) {
  const std::string xml = readText(robot.mjcf_path);
  const auto open = xml.find("<mujoco");
  const auto open_end = open == std::string::npos ? open : xml.find('>', open);
  const auto close = xml.rfind("</mujoco>");
  if (open_end == std::string::npos || close == std::string::npos || close < open_end)
    throw RobotError(robot.mjcf_path + ": not an MJCF file (no <mujoco> ... </mujoco>)");
  return xml.substr(open_end + 1, close - open_end - 1);
}

}  // namespace

void installMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throwingError;
    mju_user_warning = recordingWarning;
  });
  installBeltCallback();
}

std::vector<std::string> takeMujocoWarnings() {
  std::vector<std::string> out;
  out.swap(t_warnings);
  return out;
}

double World::terrainHeight(double x, double y) const { return terrain::heightAt(terrain, x, y); }

bool World::insideTerrain(double x, double y) const {
  return x >= 0 && y >= 0 && x <= terrain.geometry.widthM() && y <= terrain.geometry.heightM();
}

double World::maxHeightUnder(double x, double y, double yaw) const {
  const double half_l = 0.5 * robot.footprint_m[0], half_w = 0.5 * robot.footprint_m[1];
  const double step = std::max(terrain.geometry.resolution_m, 0.02);
  const double c = std::cos(yaw), s = std::sin(yaw);
  double best = -std::numeric_limits<double>::infinity();
  for (double u = -half_l; u <= half_l + 1e-9; u += step)
    for (double v = -half_w; v <= half_w + 1e-9; v += step) {
      const double h = terrainHeight(x + c * u - s * v, y + s * u + c * v);
      if (std::isnan(h)) continue;  // parts of the footprint beyond the edge
      best = std::max(best, h);
    }
  return best;
}

World buildWorld(const terrain::Heightmap& terrain, const RobotSpec& robot, const WorldOptions& options) {
  installMujocoHandlers();
  const auto& g = terrain.geometry;
  if (g.rows < 2 || g.cols < 2) throw SimError("terrain must have at least 2 x 2 cells");
  World w;
  w.robot = robot;
  w.terrain = terrain;

  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (Eigen::Index i = 0; i < terrain.elevation_m.size(); ++i) {
    const float v = terrain.elevation_m.data()[i];
    if (!std::isnan(v)) lo = std::min<double>(lo, v), hi = std::max<double>(hi, v);
  }
  if (!std::isfinite(lo)) throw SimError("terrain has no known height");
  const double elev = std::max(hi - lo, 1e-4);
  std::ostringstream xml;
  xml.precision(9);
  auto texelsFor = [](double extent_m) { return std::clamp(static_cast<int>(std::ceil(extent_m / 0.04)), 64, 2048); };
  const int texels[2] = {texelsFor(g.widthM()), texelsFor(g.heightM())};
  const double half_x = 0.5 * (g.cols - 1) * g.resolution_m, half_y = 0.5 * (g.rows - 1) * g.resolution_m;
  xml << "<mujoco model=\"travsim_" << robot.name << "\">\n"
      << "  <compiler meshdir=\"" << robot.model_dir << "\" texturedir=\"" << robot.model_dir << "\"/>\n"
      << "  <size nconmax=\"300\" njmax=\"1000\" nstack=\"2000000\"/>\n"
      << "  <visual><map znear=\"0.01\"/><quality shadowsize=\"4096\"/></visual>\n"
      << "  <asset>\n"
      << "    <hfield name=\"terrain\" nrow=\"" << g.rows << "\" ncol=\"" << g.cols << "\" size=\""
      << half_x << " " << half_y << " " << elev << " " << std::max(0.5, 0.1 * elev) << "\"/>\n"
      // One texture over the whole terrain, about 4 cm a texel; the renderer paints it (height and
      // slope tint, tile grid: sim/renderer.h), a flat colour here costs simulation nothing.
      << "    <texture name=\"ground\" type=\"2d\" builtin=\"flat\" rgb1=\".55 .52 .45\" width=\"" << texels[0]
      << "\" height=\"" << texels[1] << "\"/>\n"
      << "    <material name=\"ground\" texture=\"ground\" texrepeat=\"1 1\"/>\n"
      << "    <texture name=\"sky\" type=\"skybox\" builtin=\"gradient\" rgb1=\".42 .6 .85\" rgb2=\".9 .93 .97\" width=\"64\" height=\"384\"/>\n"
      << "  </asset>\n"
      << "  <worldbody>\n"
      << "    <light name=\"sun\" directional=\"true\" pos=\"0 0 10\" dir=\"-0.3 -0.4 -1\" castshadow=\"true\"/>\n"
      << "    <geom name=\"terrain\" type=\"hfield\" hfield=\"terrain\" material=\"ground\" pos=\""
      << 0.5 * g.widthM() << " " << 0.5 * g.heightM() << " " << lo << "\" contype=\"1\" conaffinity=\"2\" condim=\"3\" friction=\""
      << options.terrain_friction << " 0.005 0.0001\"/>\n"
      << "  </worldbody>\n"
      << robotBody(robot) << "\n</mujoco>\n";

  // mj_loadXML reads a file: write the document next to nothing else, then remove it.
  const fs::path tmp = fs::temp_directory_path() /
                       ("travsim_world_" + std::to_string(::getpid()) + "_" +
                        std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id())) + ".xml");
  {
    std::ofstream out(tmp);
    out << xml.str();
    if (!out) throw SimError("cannot write the temporary world file " + tmp.string());
  }
  char error[1024] = "";
  mjModel* m = nullptr;
  try {
    m = mj_loadXML(tmp.c_str(), nullptr, error, sizeof error);
  } catch (...) {
    fs::remove(tmp);
    throw;
  }
  fs::remove(tmp);
  // The robot's own files are the user's input: a bad MJCF is bad input (exit 2), not a failure.
  if (!m) throw RobotError(robot.mjcf_path + ": MJCF does not compile: " + error);
  w.model_.reset(m);
  m->opt.timestep = options.timestep_s.value_or(robot.timestep_s);

  w.root_joint = -1;
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_type[j] == mjJNT_FREE) {
      w.root_joint = j;
      break;
    }
  if (w.root_joint < 0) throw RobotError(robot.mjcf_path + ": the robot has no free joint at its base (add <freejoint/> to its root body)");
  w.root_qpos = m->jnt_qposadr[w.root_joint];
  w.root_dof = m->jnt_dofadr[w.root_joint];
  w.base_body = m->jnt_bodyid[w.root_joint];
  w.terrain_geom = mj_name2id(m, mjOBJ_GEOM, "terrain");
  auto actuators = [&](const std::vector<std::string>& names) {
    std::vector<int> ids;
    for (const std::string& n : names) {
      const int id = mj_name2id(m, mjOBJ_ACTUATOR, n.c_str());
      if (id < 0) throw RobotError(robot.model_dir + "/robot.json: drive actuator '" + n + "' is not in " + robot.mjcf_path);
      ids.push_back(id);
    }
    return ids;
  };
  w.left_actuators = actuators(robot.left_actuators);
  w.right_actuators = actuators(robot.right_actuators);
  w.rear_actuators = actuators(robot.rear_actuators);
  if (!robot.articulation_joint.empty()) {
    const int j = mj_name2id(m, mjOBJ_JOINT, robot.articulation_joint.c_str());
    if (j < 0 || m->jnt_type[j] != mjJNT_HINGE)
      throw RobotError(robot.model_dir + "/robot.json: articulation joint '" + robot.articulation_joint +
                       "' is not a hinge in " + robot.mjcf_path);
    w.articulation_qpos = m->jnt_qposadr[j];
  }
  actuators(robot.front_flippers);
  actuators(robot.rear_flippers);
  for (const LegSpec& leg : robot.legs) actuators({leg.actuator_a, leg.actuator_b});
  actuators(robot.steer_actuators);
  if (robot.locomotion == Locomotion::Tracks && (!hasBelts(m) || m->opt.cone != mjCONE_ELLIPTIC))
    throw RobotError(robot.mjcf_path + ": a tracked robot needs belt geoms (user=\"1 r\" left, \"2 r\" right), "
                     "<size nuserdata=\"4\" nuser_geom=\"2\"/> and <option cone=\"elliptic\"/>");
  for (const auto& [name, _] : robot.phase_offsets_rad)
    if (mj_name2id(m, mjOBJ_ACTUATOR, name.c_str()) < 0)
      throw RobotError(robot.model_dir + "/robot.json: phase offset for unknown actuator '" + name + "'");
  uploadTerrain(w, terrain);
  return w;
}

ModelPtr copyModel(const World& world) {
  mjModel* m = mj_copyModel(nullptr, world.model());
  if (!m) throw SimError("mj_copyModel failed (out of memory?)");
  return ModelPtr(m);
}

void uploadTerrain(World& w, const terrain::Heightmap& terrain) {
  mjModel* m = w.model_.get();
  const auto& g = terrain.geometry;
  if (m->hfield_nrow[0] != g.rows || m->hfield_ncol[0] != g.cols)
    throw SimError("uploadTerrain: grid shape differs from the compiled hfield");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (Eigen::Index i = 0; i < terrain.elevation_m.size(); ++i) {
    const float v = terrain.elevation_m.data()[i];
    if (!std::isnan(v)) lo = std::min<double>(lo, v), hi = std::max<double>(hi, v);
  }
  if (!std::isfinite(lo)) throw SimError("terrain has no known height");
  double elev = m->hfield_size[2];
  const double old_lo = m->geom_pos[3 * w.terrain_geom + 2];
  if (lo < old_lo || hi > old_lo + elev) {
    // New relief outside the compiled range: rescale the hfield and its broad-phase bound.
    elev = std::max(hi - lo, 1e-4);
    m->hfield_size[2] = elev;
    m->geom_pos[3 * w.terrain_geom + 2] = lo;
    const double hx = m->hfield_size[0], hy = m->hfield_size[1], hz = elev + m->hfield_size[3];
    m->geom_rbound[w.terrain_geom] = std::sqrt(hx * hx + hy * hy + hz * hz);
  } else {
    lo = old_lo;
  }
  float* data = m->hfield_data + m->hfield_adr[0];
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const float v = terrain.elevation_m(g.rows - 1 - r, c);  // hfield row 0 is the south edge
      data[static_cast<size_t>(r) * g.cols + c] = std::isnan(v) ? 0.0f : static_cast<float>((v - lo) / elev);
    }
  w.terrain = terrain;
}

DataPtr makeData(const World& w) {
  mjData* d = mj_makeData(w.model());
  if (!d) throw SimError("mj_makeData failed (out of memory?)");
  return DataPtr(d);
}

BaseState baseState(const World& w, const mjData* d) {
  BaseState s;
  const mjtNum* q = d->qpos + w.root_qpos;
  s.x = q[0], s.y = q[1], s.z = q[2];
  const double qw = q[3], qx = q[4], qy = q[5], qz = q[6];
  s.yaw = std::atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz));
  s.pitch = std::asin(std::clamp(2 * (qw * qy - qz * qx), -1.0, 1.0));
  s.roll = std::atan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy));
  const mjtNum* v = d->qvel + w.root_dof;  // free joint: linear (world frame), then angular (body frame)
  s.vx = v[0], s.vy = v[1], s.vz = v[2];
  mjtNum omega_world[3];
  mju_rotVecQuat(omega_world, v + 3, q + 3);
  s.yaw_rate = omega_world[2];
  return s;
}

void placeRobot(const World& w, mjData* d, double x, double y, double yaw, double clearance_m) {
  const double ground = w.maxHeightUnder(x, y, yaw);
  if (!w.insideTerrain(x, y) || !std::isfinite(ground) || std::isnan(w.terrainHeight(x, y))) {
    std::ostringstream msg;
    msg << "cannot place the robot at (" << x << ", " << y << ") m: off the terrain or on unknown ground";
    throw SimError(msg.str());
  }
  const mjModel* m = w.model();
  mj_resetData(m, d);
  mjtNum* q = d->qpos + w.root_qpos;
  q[0] = x, q[1] = y, q[2] = ground + w.robot.spawn_height_m + clearance_m;
  q[3] = std::cos(0.5 * yaw), q[4] = 0, q[5] = 0, q[6] = std::sin(0.5 * yaw);
  mj_forward(m, d);
}

Eigen::Quaterniond orientationZYX(double yaw, double pitch, double roll) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
}

std::optional<GroundPlane> groundPlaneUnder(const World& w, double x, double y, double yaw) {
  const auto p = terrain::footprintPlane(w.terrain, x, y, yaw, placementFootprintOf(w.robot));
  if (!p) return std::nullopt;
  return GroundPlane{p->height_m, p->across_rad, -p->along_rad, p->max_rise_m};  // nose up is negative pitch
}

namespace {

// The plane fit sees the footprint's ground, not what sticks out of it (TRADR's flippers, a wheel
// over a rock beside the tile): a geom started 0.19 m inside the ground makes MuJoCo push it out in
// one step, which launches the robot. Lift it until no geom is inside, by the deepest penetration
// at a time (a slanted contact normal needs more than one lift; the least lift that clears it).
void liftOutOfTheGround(const World& w, mjData* d, double clearance_m) {
  const mjModel* m = w.model();
  for (int attempt = 0; attempt < 8; ++attempt) {
    double deepest = 0;
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      if (m->geom_bodyid[c.geom1] == 0 || m->geom_bodyid[c.geom2] == 0) deepest = std::max(deepest, -c.dist);
    }
    if (deepest < 1e-3) return;
    d->qpos[w.root_qpos + 2] += deepest + (attempt == 0 ? clearance_m : 0.0);
    mj_forward(m, d);
  }
}

}  // namespace

void placeRobotOnGround(const World& w, mjData* d, double x, double y, double yaw, double clearance_m) {
  placeRobot(w, d, x, y, yaw, clearance_m);
  const auto plane = groundPlaneUnder(w, x, y, yaw);
  if (!plane) return;
  mjtNum* q = d->qpos + w.root_qpos;
  q[2] = plane->height_m + w.robot.spawn_height_m / (std::cos(plane->roll_rad) * std::cos(plane->pitch_rad)) +
         std::max(0.0, plane->max_rise_m) + clearance_m;
  const Eigen::Quaterniond quat = orientationZYX(yaw, plane->pitch_rad, plane->roll_rad);
  q[3] = quat.w(), q[4] = quat.x(), q[5] = quat.y(), q[6] = quat.z();
  mj_forward(w.model(), d);
  liftOutOfTheGround(w, d, clearance_m);
}

void turnStarWheels(const World& w, mjData* d, double phase_rad, double clearance_m) {
  if (w.robot.locomotion != Locomotion::StarWheels) return;
  const mjModel* m = w.model();
  for (const auto* side : {&w.left_actuators, &w.right_actuators})
    for (int act : *side) d->qpos[m->jnt_qposadr[m->actuator_trnid[2 * act]]] += phase_rad;
  mj_forward(m, d);
  liftOutOfTheGround(w, d, clearance_m);
}

// No travsim robot drives or falls this fast on a terrain; a base that does was launched by a solver
// blow-up, and everything after it is noise.
constexpr double kMaxBaseSpeedMps = 20.0;
// Nor does a base turn 20 deg within one step (over 80 rad/s at 4 ms): a step that coarse resolves
// nothing, whatever the integrator makes of it (Euler tumbles where implicit blows up).
constexpr double kMaxBaseTurnPerStepRad = 0.35;

bool stepChecked(const World& w, mjData* d) {
  const mjModel* m = w.model();
  const mjtNum* q = d->qpos + w.root_qpos + 3;
  const Eigen::Quaterniond before(q[0], q[1], q[2], q[3]);
  mj_step(m, d);
  const Eigen::Quaterniond after(q[0], q[1], q[2], q[3]);
  if (before.angularDistance(after) > kMaxBaseTurnPerStepRad) return false;
  if (w.robot.locomotion == Locomotion::Tracks)
    updateBelts(m, d, BeltDrive{w.robot.belt_max_force_n, w.robot.belt_inertia_kg});
  if (d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_BADQVEL].number > 0 ||
      d->warning[mjWARN_BADQPOS].number > 0)
    return false;
  for (int i = 0; i < m->nv; ++i)
    if (!std::isfinite(d->qvel[i]) || std::abs(d->qvel[i]) > 1e4) return false;
  for (int i = 0; i < 3; ++i)
    if (std::abs(d->qvel[w.root_dof + i]) > kMaxBaseSpeedMps) return false;
  return true;
}

}  // namespace travsim::sim
