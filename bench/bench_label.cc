// Learning and map throughput: 100 repeats of MLP training on 2,000 samples (one core), and the
// 8-direction maps of a 1024 x 1024-cell terrain. Pass --data DIR (a campaign of >= 2,000 trials, e.g.
// out/demo/campaign_summit_xl); without it a 2,000-trial summit_xl campaign is run first (~1 min).
#include "label/label.h"
#include "terrain/terrain.h"

#include <benchmark/benchmark.h>

#include <cstring>
#include <filesystem>

namespace {

using namespace travsim;

std::string g_data;

const label::Dataset& dataset() {
  static const label::Dataset data = [] {
    if (g_data.empty()) {
      const std::string dir = (std::filesystem::temp_directory_path() / "travsim_bench_label").string();
      terrain::GeneratorParams p;
      p.kind = terrain::TerrainKind::Mixed;
      p.size_x_m = p.size_y_m = 20;
      p.seed = 1;
      std::filesystem::create_directories(dir);
      terrain::writeHeightmap(dir + "/mixed.tif", terrain::generateTerrain(p));
      label::CampaignConfig c;
      c.robot = "summit_xl";
      c.terrain_path = dir + "/mixed.tif";
      c.trials = 2000;
      c.seed = 1;
      c.threads = 2;
      try {
        label::runCampaign(c, dir + "/campaign", true);
      } catch (const label::LabelError&) {  // left by an older travsim: start over
        std::filesystem::remove_all(dir + "/campaign");
        label::runCampaign(c, dir + "/campaign", true);
      }
      g_data = dir + "/campaign";
    }
    label::Dataset d = label::loadDataset(g_data);
    d.x.resize(std::min<size_t>(d.x.size(), 2000));
    d.y.resize(d.x.size());
    return d;
  }();
  return data;
}

void BM_MlpHundredRepeats(benchmark::State& state) {
  const label::Dataset& d = dataset();
  label::TrainParams p;
  p.kind = label::ModelKind::Mlp;
  p.threads = 1;  // the figure is per core
  for (auto _ : state) benchmark::DoNotOptimize(label::evaluateBySplits(d, p, 100, 0.2));
  state.counters["samples"] = static_cast<double>(d.x.size());
}
BENCHMARK(BM_MlpHundredRepeats)->Unit(benchmark::kSecond)->Iterations(1);

void BM_Maps1024(benchmark::State& state) {
  const label::Dataset& d = dataset();
  label::TrainParams p;
  p.kind = label::ModelKind::Mlp;
  const label::Model model = label::trainModel(d, p, {});
  terrain::GeneratorParams g;
  g.kind = terrain::TerrainKind::Mixed;
  g.size_x_m = g.size_y_m = 1024 * 0.05;
  g.seed = 7;
  const terrain::Heightmap terrain = terrain::generateTerrain(g);
  for (auto _ : state) benchmark::DoNotOptimize(label::computeMaps(model, terrain, 0.65));
}
BENCHMARK(BM_Maps1024)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--data") == 0) g_data = argv[i + 1];
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
