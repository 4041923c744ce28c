// Terrain throughput: features of a 1024 x 1024 raster (0.65 m tiles at 0.05 m) and geometric labels.
#include "terrain/terrain.h"

#include <benchmark/benchmark.h>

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
