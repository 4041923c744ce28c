#include "plan/graph.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>

namespace travsim::plan {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr double kSqrt2 = 1.41421356237309504880;

struct Open {
  double f;
  std::int32_t node;
  bool operator>(const Open& o) const { return f > o.f || (f == o.f && node > o.node); }
};

// The octile distance from a tile to the goal: A*'s admissible heuristic (no edge costs less than its length).
double octileM(const CostGrid& g, std::int32_t node, Tile goal) {
  const int r = node / g.cols, c = node % g.cols;
  const double a = std::abs(r - goal.row), b = std::abs(c - goal.col);
  return g.tile_m * (std::max(a, b) + (kSqrt2 - 1) * std::min(a, b));
}

// Dijkstra (A* with the heuristic) over one state per tile, or, with entry-turn maps or a turn
// exponent, one per (tile, incoming direction): an edge then weighs its entry's p (no turn sharper
// than 45 deg), raised to 1 + (turn_exponent - 1) k for a turn of k x 45 deg. The start has no
// incoming direction (the first leg starts at rest, as straight on).
GridPath search(const CostGrid& g, Tile start, Tile goal, bool use_heuristic) {
  const auto t0 = std::chrono::steady_clock::now();
  GridPath out;
  const bool entries = !g.entry_p.empty();
  const bool turns = entries || g.turn_exponent != 1.0;
  const int states = turns ? 9 : 1;  // incoming direction 0..7, 8 = none
  const int no_entry = turns ? 8 : 0;
  const std::int32_t n = g.rows * g.cols;
  const std::int32_t s = (start.row * g.cols + start.col) * states + no_entry;
  const std::int32_t goal_node = goal.row * g.cols + goal.col;
  std::vector<double> dist(static_cast<size_t>(n) * states, std::numeric_limits<double>::infinity());
  std::vector<std::int32_t> parent(dist.size(), -1);
  std::vector<double> entry_p(dist.size(), 1.0);  // p of the edge that entered the state
  std::vector<std::uint8_t> closed(dist.size(), 0);
  int dr[8], dc[8];
  for (int d = 0; d < 8; ++d) {
    const auto o = terrain::directionOffset(terrain::kDirections[d]);
    dr[d] = o[0], dc[d] = o[1];
  }
  auto h = [&](std::int32_t node) { return use_heuristic ? octileM(g, node, goal) : 0.0; };
  std::priority_queue<Open, std::vector<Open>, std::greater<Open>> open;
  dist[s] = 0;
  open.push({h(s / states), s});
  std::int32_t reached = -1;
  while (!open.empty()) {
    const Open top = open.top();
    open.pop();
    if (closed[top.node]) continue;
    closed[top.node] = 1;
    ++out.expanded;
    const std::int32_t node = top.node / states;
    const int in = turns ? top.node % states : no_entry;
    if (node == goal_node) {
      reached = top.node;
      break;
    }
    const int r = node / g.cols, c = node % g.cols;
    for (int d = 0; d < 8; ++d) {
      const size_t k = static_cast<size_t>(node) * 8 + d;
      if (g.cost[k] == kInf) continue;
      const int nr = r + dr[d], nc = c + dc[d];
      if (nr < 0 || nc < 0 || nr >= g.rows || nc >= g.cols) continue;
      double p = g.p[k], weight = g.cost[k];
      if (turns) {
        const int signed_steps =
            in == no_entry ? 0 : terrain::entryTurnSteps(terrain::kDirections[in], terrain::kDirections[d]);
        if (entries) {
          const int e = label::entryIndex(signed_steps);
          if (e < 0) continue;
          p = g.entry_p[k * label::kEntryTurns + static_cast<size_t>(e)];
          if (std::isnan(p)) continue;
        }
        p = std::pow(p, 1.0 + (g.turn_exponent - 1.0) * std::abs(signed_steps));
        if (p < g.min_probability || p <= 0) continue;
        weight = g.tile_m * ((dr[d] != 0 && dc[d] != 0) ? kSqrt2 : 1.0) + g.lambda * -std::log(p);
      }
      const std::int32_t next = (nr * g.cols + nc) * states + (turns ? d : 0);
      const double nd = dist[top.node] + weight;
      if (nd < dist[next]) {
        dist[next] = nd;
        parent[next] = top.node;
        entry_p[next] = p;
        open.push({nd + h(next / states), next});
      }
    }
  }
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (reached < 0) return out;
  out.found = true;
  out.cost = dist[reached];
  std::vector<std::int32_t> path;
  for (std::int32_t v = reached; v != -1; v = parent[v]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  out.success_probability = 1.0;
  for (size_t i = 0; i < path.size(); ++i) {
    const std::int32_t node = path[i] / states;
    out.tiles.push_back({node / g.cols, node % g.cols});
    if (i == 0) continue;
    const Tile a = out.tiles[i - 1], b = out.tiles[i];
    out.edge_p.push_back(entry_p[path[i]]);
    out.success_probability *= entry_p[path[i]];
    out.length_m += g.tile_m * ((a.row != b.row && a.col != b.col) ? kSqrt2 : 1.0);
  }
  return out;
}

}  // namespace

CostGrid makeCostGrid(const label::TraversabilityMaps& maps, const CostModel& model) {
  CostGrid g;
  g.rows = maps.geometry.rows;
  g.cols = maps.geometry.cols;
  g.tile_m = maps.tile_m;
  g.lambda = model.lambda, g.min_probability = model.min_probability;
  g.turn_exponent = model.turn_exponent.value_or(maps.turn_exponent);
  g.cost.assign(static_cast<size_t>(g.rows) * g.cols * 8, kInf);
  g.p.assign(g.cost.size(), 0.0f);
  if (maps.hasEntries()) g.entry_p.assign(g.cost.size() * label::kEntryTurns, kNaNf);
  for (int d = 0; d < 8; ++d) {
    const auto o = terrain::directionOffset(terrain::kDirections[d]);
    const double dist = g.tile_m * ((o[0] != 0 && o[1] != 0) ? kSqrt2 : 1.0);
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) {
        const float p = maps.p[d](r, c);
        const size_t k = (static_cast<size_t>(r) * g.cols + c) * 8 + d;
        if (std::isnan(p)) continue;
        g.p[k] = p;
        float best = p;  // passable when some entry is
        if (maps.hasEntries())
          for (int e = 0; e < label::kEntryTurns; ++e) {
            const float q = maps.entry_p[static_cast<size_t>(e)][d](r, c);
            g.entry_p[k * label::kEntryTurns + static_cast<size_t>(e)] = q;
            if (q > best) best = q;
          }
        if (best < model.min_probability || best <= 0) continue;
        g.cost[k] = static_cast<float>(dist + model.lambda * -std::log(p));
      }
  }
  return g;
}

std::optional<terrain::Direction> stepDirection(Tile from, Tile to) {
  for (terrain::Direction d : terrain::kDirections) {
    const auto o = terrain::directionOffset(d);
    if (from.row + o[0] == to.row && from.col + o[1] == to.col) return d;
  }
  return std::nullopt;
}

bool isBlocked(const CostGrid& g, Tile t) {
  const float* e = &g.cost[(static_cast<size_t>(t.row) * g.cols + t.col) * 8];
  return std::all_of(e, e + 8, [](float c) { return c == kInf; });
}

GridPath dijkstra(const CostGrid& grid, Tile start, Tile goal) { return search(grid, start, goal, false); }
GridPath astar(const CostGrid& grid, Tile start, Tile goal) { return search(grid, start, goal, true); }

}  // namespace travsim::plan
