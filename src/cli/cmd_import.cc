// travsim import-urdf
#include "cli/cli_common.h"
#include "sim/urdf_import.h"

#include <iomanip>
#include <iostream>
#include <memory>

namespace travsim::cli {
namespace {

struct ImportArgs {
  std::string urdf, out, drive = "skid", name;
  std::vector<std::string> package_roots;
  double speed_mps = 0.5;
  bool check = true;
};

void runImport(const ImportArgs& a) {
  sim::UrdfImportOptions o;
  if (a.drive == "skid") o.drive = sim::DriveKind::Skid;
  else if (a.drive == "diff") o.drive = sim::DriveKind::Diff;
  else throw UsageError("--drive must be skid or diff; got '" + a.drive + "'");
  for (const std::string& pr : a.package_roots) {
    const auto eq = pr.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == pr.size())
      throw UsageError("--package-root expects NAME=DIR; got '" + pr + "'");
    o.package_roots[pr.substr(0, eq)] = pr.substr(eq + 1);
  }
  o.nominal_speed_mps = a.speed_mps;
  o.name = a.name;
  const sim::UrdfImportReport r = sim::importUrdf(a.urdf, a.out, o);
  std::cout << "imported " << r.name << " into " << r.model_dir << ": " << r.links << " links, " << r.joints << " joints, "
            << r.meshes << " meshes converted to binary STL, " << std::setprecision(4) << r.mass_kg << " kg\n";
  for (const auto& w : r.wheels)
    std::cout << "  wheel " << w.joint << ": r " << w.radius_m << " m at (" << w.x_m << ", " << w.y_m << ") m, "
              << (w.left ? "left" : "right") << (w.driven ? ", driven" : ", passive") << "\n";
  for (const std::string& n : r.notes) std::cout << "  note: " << n << "\n";
  std::cout << "  edit " << r.model_dir << "/robot.json for speeds, limits and gains; use --robot " << r.model_dir << "\n";
  if (!a.check) return;
  const sim::ImportCheck c = sim::checkImportedRobot(r.model_dir);
  std::cout << std::fixed << std::setprecision(3) << "check: settled " << (c.settled ? "yes" : "no") << " in " << c.settle_s
            << " s (base " << c.base_height_m << " m above flat ground); drove " << c.distance_m << " m in " << c.time_s
            << " s toward a goal 1 m ahead: " << c.detail << "\n";
  if (c.settled)
    std::cout << "mini-envelope: flat speed " << c.flat_speed_mps << " m/s (nominal " << a.speed_mps << "), turn "
              << c.turn_rate_radps << " rad/s on the spot, 10 deg ramp " << (c.ramp10_passed ? "climbed" : "failed: " + c.ramp10_detail)
              << "\n  compare with the real robot's datasheet; `travsim envelope --robot " << r.model_dir
              << "` measures ramps, steps and ditches (README: Importing a real robot)\n";
  if (!c.settled || !c.drove)
    throw std::runtime_error("the imported robot did not pass its check run (files are kept in " + r.model_dir +
                             "; see the numbers above and adjust robot.json)");
}

}  // namespace

void registerImportCommands(CLI::App& app) {
  auto a = std::make_shared<ImportArgs>();
  CLI::App* cmd = app.add_subcommand("import-urdf", "Turn a URDF (with COLLADA/STL/OBJ meshes) into a travsim robot model directory");
  cmd->add_option("urdf", a->urdf, "The URDF file (expand xacro files first)")->required();
  cmd->add_option("-o,--output", a->out, "Model directory to write (NAME.xml, robot.json, meshes/)")->required();
  cmd->add_option("--package-root", a->package_roots, "NAME=DIR for package://NAME/... mesh paths (repeatable)");
  cmd->add_option("--drive", a->drive, "skid: every wheel driven; diff: the largest wheel on each side")->capture_default_str();
  cmd->add_option("--speed-mps", a->speed_mps, "Nominal forward speed written to the sidecar")
      ->capture_default_str()->check(CLI::Range(0.01, 20.0));
  cmd->add_option("--name", a->name, "Model name (default: the URDF's robot name)");
  cmd->add_flag("!--no-check", a->check, "Skip the check run (settle, then drive 1 m on flat ground)");
  cmd->callback([a] { runImport(*a); });
}

}  // namespace travsim::cli
