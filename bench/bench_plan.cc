// Dijkstra on a 1024 x 1024 8-connected cost grid, beside Boost Graph Library's
// dijkstra_shortest_paths on the same graph and costs; A*; and RRT* / PRM* for 1 s on a 128 x 128 map
// with their cost relative to the Dijkstra optimum (printed once, scored with the same cost field).
#include "plan/plan.h"

#include <benchmark/benchmark.h>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/dijkstra_shortest_paths.hpp>

#include <cmath>
#include <cstdio>
#include <random>

namespace {

using namespace travsim;

label::TraversabilityMaps randomMaps(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  label::TraversabilityMaps m;
  m.tile_m = 0.65;
  m.terrain_height_m = n * 0.65;
  m.geometry = terrain::localGeometry(n, n, 0.65);
  for (auto& band : m.p) {
    band.resize(n, n);
    for (int i = 0; i < n * n; ++i) band.data()[i] = u(rng) < 0.1f ? 0.2f : 0.5f + 0.5f * u(rng);
  }
  return m;
}

const plan::CostGrid& grid1024() {
  static const plan::CostGrid g = plan::makeCostGrid(randomMaps(1024, 1), {});
  return g;
}

void BM_Dijkstra1024(benchmark::State& state) {
  const plan::CostGrid& g = grid1024();
  std::int64_t expanded = 0;
  for (auto _ : state) {
    const plan::GridPath p = plan::dijkstra(g, {0, 0}, {1023, 1023});
    expanded = p.expanded;
    benchmark::DoNotOptimize(p.cost);
  }
  state.counters["expanded"] = static_cast<double>(expanded);
}
BENCHMARK(BM_Dijkstra1024)->Unit(benchmark::kMillisecond);

void BM_AStar1024(benchmark::State& state) {
  const plan::CostGrid& g = grid1024();
  std::int64_t expanded = 0;
  for (auto _ : state) {
    const plan::GridPath p = plan::astar(g, {0, 0}, {1023, 1023});
    expanded = p.expanded;
    benchmark::DoNotOptimize(p.cost);
  }
  state.counters["expanded"] = static_cast<double>(expanded);
}
BENCHMARK(BM_AStar1024)->Unit(benchmark::kMillisecond);

// BGL on the same directed graph and weights; building the graph is outside the timed loop.
void BM_BoostDijkstra1024(benchmark::State& state) {
  using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS, boost::no_property,
                                      boost::property<boost::edge_weight_t, float>>;
  const plan::CostGrid& g = grid1024();
  const int n = g.rows;
  static Graph* graph = nullptr;
  if (!graph) {
    graph = new Graph(static_cast<size_t>(n) * n);
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c)
        for (int d = 0; d < 8; ++d) {
          const float w = g.cost[(static_cast<size_t>(r) * n + c) * 8 + d];
          const auto o = terrain::directionOffset(terrain::kDirections[d]);
          const int nr = r + o[0], nc = c + o[1];
          if (!std::isfinite(w) || nr < 0 || nc < 0 || nr >= n || nc >= n) continue;
          boost::add_edge(r * n + c, nr * n + nc, w, *graph);
        }
  }
  std::vector<float> dist(boost::num_vertices(*graph));
  std::vector<size_t> pred(boost::num_vertices(*graph));
  double plan_cost = plan::dijkstra(g, {0, 0}, {n - 1, n - 1}).cost;
  for (auto _ : state) {
    boost::dijkstra_shortest_paths(*graph, 0,
                                   boost::predecessor_map(pred.data()).distance_map(dist.data()));
    benchmark::DoNotOptimize(dist.back());
  }
  state.counters["cost_rel_travsim"] = dist.back() / plan_cost;
}
BENCHMARK(BM_BoostDijkstra1024)->Unit(benchmark::kMillisecond);

void BM_SamplingVsOptimum(benchmark::State& state) {
  const auto maps = randomMaps(128, 2);
  const plan::CostModel model;
  const plan::CostGrid g = plan::makeCostGrid(maps, model);
  const plan::MapFrame f = plan::mapFrame(maps);
  const plan::GridPath opt = plan::dijkstra(g, {120, 5}, {8, 120});
  std::vector<plan::Waypoint> centres;
  for (const plan::Tile& t : opt.tiles) centres.push_back({f.centerX(t.col), f.centerY(t.row)});
  const double opt_cost = plan::scorePolyline(g, f, model, centres).cost;
  const auto sampler = static_cast<plan::Sampler>(state.range(0));
  double cost = 0;
  for (auto _ : state) {
    const plan::ContinuousPath p = plan::planSampling(g, f, model, sampler, centres.front(), centres.back(), 1.0, 3);
    cost = p.found ? p.cost : std::nan("");
  }
  state.SetLabel(plan::samplerName(sampler));
  state.counters["cost_rel_dijkstra"] = cost / opt_cost;
}
BENCHMARK(BM_SamplingVsOptimum)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
