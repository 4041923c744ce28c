// Real-time factor (simulated s / wall s) of each robot driving on rough 256 x 256-cell terrain
// (12.8 m at 0.05 m, fractal noise 0.05 m peak), on 1 and 2 threads sharing one mjModel.
// Run with --save-mjb DIR to also write each compiled world for `mujoco-testspeed DIR/ROBOT.mjb`.
#include "sim/sim.h"
#include "terrain/generators.h"

#include <benchmark/benchmark.h>

#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace {

using namespace travsim;

terrain::Heightmap roughTerrain() {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Rough;
  p.size_x_m = p.size_y_m = 256 * 0.05;
  p.resolution_m = 0.05;
  p.amplitude_m = 0.05;
  p.wavelength_m = 2.0;
  p.seed = 5;
  return terrain::generateTerrain(p);
}

const sim::World& world(const std::string& robot) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<sim::World>> worlds;
  std::lock_guard<std::mutex> lock(mutex);
  auto& w = worlds[robot];
  if (!w) w = std::make_unique<sim::World>(sim::buildWorld(roughTerrain(), sim::loadRobot(robot)));
  return *w;
}

// Each iteration: place the robot, settle, then drive 4 simulated seconds toward a far goal.
void BM_Drive(benchmark::State& state, const std::string& robot) {
  const sim::World& w = world(robot);
  sim::DataPtr d = sim::makeData(w);
  auto controller = sim::makeController(w);
  double simulated = 0;
  int round = 0;
  for (auto _ : state) {
    const double y = 3.0 + (round++ % 7);  // different ground each round, same for every run
    sim::placeRobot(w, d.get(), 2.0, y, 0.0);
    const double t0 = d->time;
    sim::settle(w, d.get(), *controller, 1.0, nullptr);
    sim::DriveSpec spec;
    spec.goal_x_m = 11.0;
    spec.goal_y_m = y;
    spec.time_limit_s = 4.0;
    spec.progress_window_s = 100;
    sim::driveToGoal(w, d.get(), *controller, spec);
    simulated += d->time - t0;
  }
  state.counters["rtf"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}

void saveWorlds(const std::string& dir) {
  for (const char* robot : {"summit_xl", "asguard", "asguard_coop", "tradr", "bspl5", "trx4"}) {
    const sim::World& w = world(robot);
    const sim::ModelPtr copy = sim::copyModel(w);  // qpos0 is ours to change, not the world's
    mjModel* m = copy.get();
    // testspeed starts from qpos0: put the robot in the middle of the terrain, just above it.
    m->qpos0[w.root_qpos + 0] = 6.4;
    m->qpos0[w.root_qpos + 1] = 6.4;
    m->qpos0[w.root_qpos + 2] = w.maxHeightUnder(6.4, 6.4, 0) + w.robot.spawn_height_m + 0.02;
    const std::string path = dir + "/" + robot + ".mjb";
    mj_saveModel(m, path.c_str(), nullptr, 0);
  }
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--save-mjb") == 0) {
      saveWorlds(argv[i + 1]);
      return 0;
    }
  for (const char* robot : {"summit_xl", "asguard", "asguard_coop", "tradr", "bspl5", "trx4"}) {
    benchmark::RegisterBenchmark((std::string("BM_Drive/") + robot).c_str(), BM_Drive, std::string(robot))
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Threads(1)
        ->Threads(2);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
