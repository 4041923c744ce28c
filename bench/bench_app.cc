// Closed-loop validation speed: pairs planned and replayed in MuJoCo per second. Labelled camera
// frames (render dataset) per second at 640 x 480.
#include "app/dataset.h"
#include "app/validate.h"
#include "terrain/terrain.h"

#include <benchmark/benchmark.h>

#include <cmath>

namespace {

using namespace travsim;

// A flat 20 x 20 m terrain and maps that rate every inner transition 0.99: every path is driven to
// its goal, so the figure is the cost of full-length replays (a failed replay ends sooner).
void BM_ValidateFlat20m(benchmark::State& state) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 20.15;
  p.resolution_m = 0.05;
  const terrain::Heightmap flat = terrain::generateTerrain(p);
  label::TraversabilityMaps maps;
  maps.robot = "summit_xl";
  maps.tile_m = 0.65;
  const int n = 31;
  maps.terrain_height_m = flat.geometry.heightM();
  maps.geometry = terrain::localGeometry(n, n, maps.tile_m);
  for (int d = 0; d < 8; ++d) {
    const auto o = terrain::directionOffset(terrain::kDirections[d]);
    maps.p[d].resize(n, n);
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) {
        const int tr = r + o[0], tc = c + o[1];
        const bool inner = r > 0 && c > 0 && r < n - 1 && c < n - 1 && tr > 0 && tc > 0 && tr < n - 1 && tc < n - 1;
        maps.p[d](r, c) = inner ? 0.99f : std::nanf("");
      }
  }
  app::ValidateConfig cfg;
  cfg.pairs = 8;
  cfg.min_distance_m = 8;
  cfg.threads = static_cast<int>(state.range(0));
  int pairs = 0;
  for (auto _ : state) {
    const app::ValidateResult r = app::runValidation("summit_xl", flat, maps, cfg);
    benchmark::DoNotOptimize(r.summary.reached);
    pairs += cfg.pairs;
  }
  state.counters["pairs_per_s"] = benchmark::Counter(pairs, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ValidateFlat20m)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

// Frames of `render dataset` on a mixed 20 x 20 m terrain with maps of P 0.9 everywhere: two renders
// (picture, segmentation), the per-pixel labelling and five PNG files a frame.
void BM_DatasetFrames640x480(benchmark::State& state) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Mixed;
  p.size_x_m = p.size_y_m = 20.0;
  p.seed = 2;
  const terrain::Heightmap t = terrain::generateTerrain(p);
  const terrain::TileGrid grid = terrain::makeTileGrid(t.geometry, 0.65);
  label::TraversabilityMaps maps;
  maps.robot = "summit_xl", maps.tile_m = 0.65, maps.terrain_height_m = t.geometry.heightM();
  maps.geometry = terrain::localGeometry(grid.rows, grid.cols, 0.65);
  for (auto& band : maps.p) band.setConstant(grid.rows, grid.cols, 0.9f);
  app::DatasetConfig c;
  c.robot = "summit_xl", c.frames = static_cast<int>(state.range(0)), c.width = 640, c.height = 480;
  c.threads = static_cast<int>(state.range(1));
  const std::string out = "/tmp/travsim_bench_dataset";
  int frames = 0;
  for (auto _ : state) frames += app::writeDataset(t, maps, c, out).frames;
  state.counters["frames_per_s"] = benchmark::Counter(frames, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DatasetFrames640x480)->Args({20, 1})->Args({100, 2})->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
