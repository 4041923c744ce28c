// A robot directory from arbitrary bytes: robot.json, then "\n--MJCF--\n", then the MJCF it names
// (model.xml). Loaded and compiled into a world on a small flat terrain, as `travsim trial` does.
#include "fuzz_util.h"
#include "sim/sim.h"
#include "terrain/terrain.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace travsim;
  static const terrain::Heightmap flat = [] {
    terrain::GeneratorParams p;
    p.kind = terrain::TerrainKind::Flat;
    p.size_x_m = p.size_y_m = 3;
    p.resolution_m = 0.1;
    return terrain::generateTerrain(p);
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string sep = "\n--MJCF--\n";
  const size_t at = text.find(sep);
  const std::string json = text.substr(0, at);
  const std::string xml = at == std::string::npos ? "" : text.substr(at + sep.size());
  const auto dir = fuzz::scratch() / "robot";
  std::filesystem::create_directories(dir);
  fuzz::writeInput("robot/robot.json", reinterpret_cast<const uint8_t*>(json.data()), json.size());
  fuzz::writeInput("robot/model.xml", reinterpret_cast<const uint8_t*>(xml.data()), xml.size());
  try {
    const sim::RobotSpec robot = sim::loadRobot(dir.string());
    const sim::World world = sim::buildWorld(flat, robot);
    sim::DataPtr d = sim::makeData(world);
  } catch (const std::exception&) {
  }
  return 0;
}
