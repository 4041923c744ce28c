// travsim robots | envelope
#include "cli/cli_common.h"
#include "common/files.h"
#include "sim/sim.h"
#include "terrain/features.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

namespace travsim::cli {
namespace {

struct EnvelopeArgs {
  std::string robot;
  bool json = false;
  std::string family;
  std::optional<double> value;
  std::string out;
  std::string flippers;
};

nlohmann::json robotJson(const sim::RobotSpec& r) {
  return {{"name", r.name},
          {"description", r.description},
          {"locomotion", sim::locomotionName(r.locomotion)},
          {"mass_kg", r.mass_kg},
          {"nominal_speed_mps", r.nominal_speed_mps},
          {"max_yaw_rate_radps", r.max_yaw_rate_radps},
          {"footprint_m", r.footprint_m},
          {"tip_roll_rad", r.tip_roll_rad},
          {"tip_pitch_rad", r.tip_pitch_rad},
          {"timestep_s", r.timestep_s},
          {"model_dir", r.model_dir},
          {"model_hash", r.sidecar_hash}};
}

void runRobots(bool json) {
  nlohmann::json all = nlohmann::json::array();
  if (!json) {
    std::cout << std::left << std::setw(14) << "robot" << std::setw(13) << "locomotion" << std::setw(9)
              << "mass_kg" << std::setw(11) << "speed_mps" << std::setw(11) << "yaw_radps"
              << "footprint_m\n";
  }
  for (const std::string& name : sim::listRobots()) {
    const sim::RobotSpec r = sim::loadRobot(name);
    if (json) {
      all.push_back(robotJson(r));
      continue;
    }
    std::cout << std::left << std::setw(14) << r.name << std::setw(13) << sim::locomotionName(r.locomotion)
              << std::setw(9) << r.mass_kg << std::setw(11) << r.nominal_speed_mps << std::setw(11)
              << r.max_yaw_rate_radps << r.footprint_m[0] << " x " << r.footprint_m[1] << "\n";
  }
  if (json) std::cout << all.dump(2) << "\n";
  else std::cout << "(built-in robots from " << sim::modelsDir() << "; TRAVSIM_MODELS_DIR overrides)\n";
}

nlohmann::json probeJson(const sim::ProbeResult& p) {
  return {{"family", sim::probeFamilyName(p.family)},
          {"value", p.value},
          {"outcome", sim::outcomeName(p.drive.outcome)},
          {"detail", p.drive.detail},
          {"time_s", p.drive.time_s},
          {"max_abs_pitch_rad", p.drive.max_abs_pitch_rad},
          {"wall_s", p.wall_s}};
}

void printProbe(const sim::ProbeResult& p) {
  std::cerr << std::fixed << std::setprecision(2) << "  " << std::left << std::setw(6)
            << sim::probeFamilyName(p.family) << " " << std::setw(6) << p.value << " "
            << std::setw(10) << sim::outcomeName(p.drive.outcome) << " " << p.drive.time_s << " s sim, "
            << p.wall_s << " s wall" << (p.drive.detail.empty() ? "" : "  (" + p.drive.detail + ")") << "\n";
}

void runEnvelopeCmd(const EnvelopeArgs& a) {
  sim::RobotSpec robot = sim::loadRobot(a.robot);
  if (!a.flippers.empty()) {
    if (robot.locomotion != sim::Locomotion::Tracks)
      throw UsageError("--flippers: robot '" + robot.name + "' has no flippers");
    if (a.flippers != "auto" && !robot.flipper_postures_rad.count(a.flippers)) {
      std::string valid = "auto";
      for (const auto& [name, _] : robot.flipper_postures_rad) valid += ", " + name;
      throw UsageError("--flippers must be one of " + valid + "; got '" + a.flippers + "'");
    }
    robot.flipper_mode = a.flippers;
  }
  if (!a.family.empty()) {
    sim::ProbeFamily family;
    if (a.family == "ramp") family = sim::ProbeFamily::Ramp;
    else if (a.family == "step") family = sim::ProbeFamily::Step;
    else if (a.family == "ditch") family = sim::ProbeFamily::Ditch;
    else if (a.family == "flat") family = sim::ProbeFamily::Flat;
    else throw UsageError("--family must be ramp, step, ditch or flat; got '" + a.family + "'");
    if (!a.value) throw UsageError("--family needs --value");
    const sim::ProbeResult p = sim::runProbe(robot, family, *a.value);
    if (a.json) std::cout << probeJson(p).dump(2) << "\n";
    else printProbe(p);
    return;
  }
  if (a.value) throw UsageError("--value needs --family");
  if (!a.json) std::cerr << "envelope of " << robot.name << " (one line per probe):\n";
  const sim::Envelope env = sim::runEnvelope(robot, [&](const sim::ProbeResult& p) {
    if (!a.json) printProbe(p);
  });
  nlohmann::json probes = nlohmann::json::array();
  for (const auto& p : env.probes) probes.push_back(probeJson(p));
  const nlohmann::json doc{{"robot", env.robot},
                           {"model_hash", robot.sidecar_hash},
                           {"ramp_up_deg", env.ramp_up_deg},
                           {"step_m", env.step_m},
                           {"ditch_m", env.ditch_m},
                           {"flat_speed_mps", env.flat_speed_mps},
                           {"turn_rate_radps", env.turn_rate_radps},
                           {"sim_s", env.sim_s},
                           {"wall_s", env.wall_s},
                           {"probes", probes}};
  if (!a.out.empty()) writeFileAtomically(a.out, doc.dump(2) + "\n");
  if (a.json) {
    std::cout << doc.dump(2) << "\n";
    return;
  }
  std::ostringstream turn;
  if (std::isnan(env.turn_rate_radps)) turn << "none (it tipped or the simulation failed turning on the spot)";
  else turn << std::fixed << std::setprecision(2) << env.turn_rate_radps << " rad/s";
  std::cout << std::fixed << std::setprecision(2) << robot.name << ": ramp up " << env.ramp_up_deg
            << " deg, step " << env.step_m << " m, ditch " << env.ditch_m << " m, flat speed "
            << env.flat_speed_mps << " m/s, turn " << turn.str() << "  (" << env.sim_s
            << " s simulated in " << env.wall_s << " s)\n";
}

}  // namespace

struct WorldArgs {
  std::string robot, terrain, out;
  terrain::RasterLoadOptions load;
};

void runWorldCmd(const WorldArgs& a) {
  const terrain::Heightmap map = terrain::loadRaster(a.terrain, a.load);
  const sim::World world = sim::buildWorld(map, sim::loadRobot(a.robot));
  const sim::ModelPtr copy = sim::copyModel(world);  // qpos0 is ours to change, not the world's
  mjModel* m = copy.get();
  // Start the robot in the middle of the terrain, resting height, so the file runs as it is.
  const double x = 0.5 * map.geometry.widthM(), y = 0.5 * map.geometry.heightM();
  m->qpos0[world.root_qpos + 0] = x;
  m->qpos0[world.root_qpos + 1] = y;
  m->qpos0[world.root_qpos + 2] = world.maxHeightUnder(x, y, 0) + world.robot.spawn_height_m + 0.02;
  std::filesystem::path out(a.out);
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  mj_saveModel(m, a.out.c_str(), nullptr, 0);
  if (!std::filesystem::exists(a.out)) throw UsageError(a.out + ": cannot write the model");
  std::cout << "wrote " << a.out << ": " << world.robot.name << " on " << map.rows() << " x " << map.cols()
            << " cells (nq " << m->nq << ", nv " << m->nv << ", nu " << m->nu << ", timestep " << m->opt.timestep
            << " s); try mujoco-testspeed " << a.out << " 5000 2 0.01\n";
}

void registerSimCommands(CLI::App& app) {
  auto world = std::make_shared<WorldArgs>();
  CLI::App* w = app.add_subcommand(
      "world", "Write the compiled MuJoCo world (terrain + robot) as a binary MJB file, for MuJoCo's own tools");
  w->add_option("--robot", world->robot, "Built-in robot name or model directory")->required();
  w->add_option("--terrain", world->terrain, "Terrain raster")->required();
  w->add_option("-o,--output", world->out, "Output .mjb")->required();
  addRasterLoadOptions(*w, world->load);
  w->callback([world] { runWorldCmd(*world); });

  auto robots_json = std::make_shared<bool>(false);
  CLI::App* robots = app.add_subcommand("robots", "List the built-in robots with their key numbers");
  robots->add_flag("--json", *robots_json, "Print a JSON array");
  robots->callback([robots_json] { runRobots(*robots_json); });

  auto env = std::make_shared<EnvelopeArgs>();
  CLI::App* e = app.add_subcommand(
      "envelope", "Measure a robot's capability envelope on fixed terrains (ramps, steps, ditches, flat)");
  e->footer("Probe terrains and the sweep are described in src/sim/envelope.h. Progress goes to stderr.");
  e->add_option("--robot", env->robot, "Built-in robot name or model directory")->required();
  e->add_flag("--json", env->json, "Print one JSON object");
  e->add_option("--family", env->family, "Run one probe only: ramp, step, ditch or flat");
  e->add_option("--value", env->value, "Value of the single probe (deg for ramps, m otherwise)");
  e->add_option("-o,--output", env->out, "Also write the envelope as JSON to this file");
  e->add_option("--flippers", env->flippers,
                "Tracked robots: hold one flipper posture (e.g. flat) instead of the controller's choice (auto)");
  e->callback([env] { runEnvelopeCmd(*env); });
}

}  // namespace travsim::cli
