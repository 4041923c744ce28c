#include "plan/graph.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>

namespace travsim::plan {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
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

// Search over (tile, incoming direction) states, a turn of k x 45 deg raising the edge's p to
// 1 + (turn_exponent - 1) k. The start state has no incoming direction (the first leg starts at rest).
GridPath searchWithTurns(const CostGrid& g, Tile start, Tile goal, bool use_heuristic) {
  const auto t0 = std::chrono::steady_clock::now();
  GridPath out;
  constexpr int kStates = 9;  // incoming direction 0..7, 8 = none
  const std::int32_t n = g.rows * g.cols;
  const std::int32_t s = (start.row * g.cols + start.col) * kStates + 8;
  const std::int32_t goal_node = goal.row * g.cols + goal.col;
  std::vector<double> dist(static_cast<size_t>(n) * kStates, std::numeric_limits<double>::infinity());
  std::vector<std::int32_t> parent(dist.size(), -1);
  std::vector<double> state_p(dist.size(), 1.0);  // p of the edge that entered the state
  std::vector<std::uint8_t> closed(dist.size(), 0);
  int dr[8], dc[8];
  for (int d = 0; d < 8; ++d) {
    const auto o = terrain::directionOffset(terrain::kDirections[d]);
    dr[d] = o[0], dc[d] = o[1];
  }
  auto h = [&](std::int32_t node) { return use_heuristic ? octileM(g, node, goal) : 0.0; };
  std::priority_queue<Open, std::vector<Open>, std::greater<Open>> open;
  dist[s] = 0;
  open.push({h(s / kStates), s});
  std::int32_t reached = -1;
  while (!open.empty()) {
    const Open top = open.top();
    open.pop();
    if (closed[top.node]) continue;
    closed[top.node] = 1;
    ++out.expanded;
    const std::int32_t node = top.node / kStates;
    const int in = top.node % kStates;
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
      const int steps = in == 8 ? 0 : std::min((d - in + 8) % 8, (in - d + 8) % 8);
      const double p = std::pow(static_cast<double>(g.p[k]), 1.0 + (g.turn_exponent - 1.0) * steps);
      if (p < g.min_probability || p <= 0) continue;
      const double dist_m = g.tile_m * ((dr[d] != 0 && dc[d] != 0) ? kSqrt2 : 1.0);
      const std::int32_t next = (nr * g.cols + nc) * kStates + d;
      const double nd = dist[top.node] + dist_m + g.lambda * -std::log(p);
      if (nd < dist[next]) {
        dist[next] = nd;
        parent[next] = top.node;
        state_p[next] = p;
        open.push({nd + h(next / kStates), next});
      }
    }
  }
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (reached < 0) return out;
  out.found = true;
  out.cost = dist[reached];
  std::vector<std::int32_t> states;
  for (std::int32_t v = reached; v != -1; v = parent[v]) states.push_back(v);
  std::reverse(states.begin(), states.end());
  out.success_probability = 1.0;
  for (size_t i = 0; i < states.size(); ++i) {
    const std::int32_t node = states[i] / kStates;
    out.tiles.push_back({node / g.cols, node % g.cols});
    if (i == 0) continue;
    const int d = states[i] % kStates;
    out.edge_p.push_back(state_p[states[i]]);
    out.success_probability *= state_p[states[i]];
    out.length_m += g.tile_m * ((dr[d] != 0 && dc[d] != 0) ? kSqrt2 : 1.0);
  }
  return out;
}

GridPath search(const CostGrid& g, Tile start, Tile goal, bool use_heuristic) {
  if (g.turn_exponent != 1.0) return searchWithTurns(g, start, goal, use_heuristic);
  const auto t0 = std::chrono::steady_clock::now();
  GridPath out;
  const std::int32_t n = g.rows * g.cols;
  const std::int32_t s = start.row * g.cols + start.col, t = goal.row * g.cols + goal.col;
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<std::int32_t> parent(n, -1);
  std::vector<std::uint8_t> closed(n, 0);
  std::int32_t offsets[8];
  int dr[8], dc[8];
  for (int d = 0; d < 8; ++d) {
    const auto o = terrain::directionOffset(terrain::kDirections[d]);
    dr[d] = o[0], dc[d] = o[1];
    offsets[d] = o[0] * g.cols + o[1];
  }
  auto h = [&](std::int32_t node) { return use_heuristic ? octileM(g, node, goal) : 0.0; };
  std::priority_queue<Open, std::vector<Open>, std::greater<Open>> open;
  dist[s] = 0;
  open.push({h(s), s});
  while (!open.empty()) {
    const Open top = open.top();
    open.pop();
    if (closed[top.node]) continue;
    closed[top.node] = 1;
    ++out.expanded;
    if (top.node == t) break;
    const int r = top.node / g.cols, c = top.node % g.cols;
    const float* edge = &g.cost[static_cast<size_t>(top.node) * 8];
    for (int d = 0; d < 8; ++d) {
      if (edge[d] == kInf) continue;
      const int nr = r + dr[d], nc = c + dc[d];
      if (nr < 0 || nc < 0 || nr >= g.rows || nc >= g.cols) continue;
      const std::int32_t next = top.node + offsets[d];
      const double nd = dist[top.node] + edge[d];
      if (nd < dist[next]) {
        dist[next] = nd;
        parent[next] = top.node;
        open.push({nd + h(next), next});
      }
    }
  }
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!closed[t]) return out;
  out.found = true;
  out.cost = dist[t];
  for (std::int32_t v = t; v != -1; v = parent[v]) out.tiles.push_back({v / g.cols, v % g.cols});
  std::reverse(out.tiles.begin(), out.tiles.end());
  out.success_probability = 1.0;
  for (size_t i = 1; i < out.tiles.size(); ++i) {
    const Tile a = out.tiles[i - 1], b = out.tiles[i];
    int dir = 0;
    for (int d = 0; d < 8; ++d)
      if (a.row + dr[d] == b.row && a.col + dc[d] == b.col) dir = d;
    const double p = g.p[(static_cast<size_t>(a.row) * g.cols + a.col) * 8 + dir];
    out.edge_p.push_back(p);
    out.success_probability *= p;
    out.length_m += g.tile_m * ((dr[dir] != 0 && dc[dir] != 0) ? kSqrt2 : 1.0);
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
  for (int d = 0; d < 8; ++d) {
    const auto o = terrain::directionOffset(terrain::kDirections[d]);
    const double dist = g.tile_m * ((o[0] != 0 && o[1] != 0) ? kSqrt2 : 1.0);
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) {
        const float p = maps.p[d](r, c);
        const size_t k = (static_cast<size_t>(r) * g.cols + c) * 8 + d;
        if (std::isnan(p)) continue;
        g.p[k] = p;
        if (p < model.min_probability || p <= 0) continue;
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
