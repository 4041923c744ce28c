// Terrain throughput: features of a 1024 x 1024 raster (0.65 m tiles at 0.05 m) and geometric labels.
#include "terrain/terrain.h"

#include <benchmark/benchmark.h>

#include <map>
#include <string>

namespace {

using namespace travsim::terrain;

const Heightmap& roughMegacell() {
  static const Heightmap map = [] {
    GeneratorParams p;
    p.kind = TerrainKind::Rough;
    p.size_x_m = p.size_y_m = 1024 * 0.05;
    p.resolution_m = 0.05;
    p.seed = 1;
    return generateTerrain(p);
  }();
  return map;
}

void BM_TransitionFeatures1024(benchmark::State& state) {
  const Heightmap& map = roughMegacell();
  for (auto _ : state) benchmark::DoNotOptimize(computeAllTransitionFeatures(map, 0.65, Footprint{0.90, 0.43}));
  state.SetItemsProcessed(state.iterations() * map.elevation_m.size());
}
BENCHMARK(BM_TransitionFeatures1024)->Unit(benchmark::kMillisecond);

// Transitions per second on the rasters users bring: 5 cm (generated), 0.5 m (a drone DSM, 1 m
// tiles) and 2 m (a national DEM, 4 m tiles), 512 x 512 cells each, summit_xl's footprint.
void BM_FeaturesPerCellSize(benchmark::State& state) {
  const double cell = state.range(0) / 100.0;
  const double tile = cell <= 0.05 ? 0.65 : 2 * cell;
  static std::map<int, Heightmap> maps;
  if (!maps.count(state.range(0))) {
    GeneratorParams p;
    p.kind = TerrainKind::Rough;
    p.size_x_m = p.size_y_m = 512 * cell;
    p.resolution_m = cell;
    p.wavelength_m = std::max(2.0, 20 * cell);  // terrain features a few cells wide at every scale
    p.amplitude_m = std::max(0.1, 2 * cell);
    p.seed = 1;
    maps[state.range(0)] = generateTerrain(p);
  }
  const Heightmap& map = maps[state.range(0)];
  size_t transitions = 0;
  for (auto _ : state) {
    const auto f = computeAllTransitionFeatures(map, tile, Footprint{0.90, 0.43});
    transitions = f.size();
    benchmark::DoNotOptimize(f);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(transitions));
  state.SetLabel(std::to_string(transitions) + " transitions, " + std::to_string(tile).substr(0, 4) + " m tiles");
}
BENCHMARK(BM_FeaturesPerCellSize)->Arg(5)->Arg(50)->Arg(200)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GeometricLabels1024(benchmark::State& state) {
  const Heightmap& map = roughMegacell();
  for (auto _ : state) benchmark::DoNotOptimize(geometricLabels(map));
  state.SetItemsProcessed(state.iterations() * map.elevation_m.size());
}
BENCHMARK(BM_GeometricLabels1024)->Unit(benchmark::kMillisecond);

void BM_GenerateRough1024(benchmark::State& state) {
  GeneratorParams p;
  p.kind = TerrainKind::Rough;
  p.size_x_m = p.size_y_m = 1024 * 0.05;
  for (auto _ : state) benchmark::DoNotOptimize(generateTerrain(p));
}
BENCHMARK(BM_GenerateRough1024)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
