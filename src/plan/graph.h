// Shortest paths over 8-direction traversability maps.
//
// Graph: one node per tile; an edge from a tile to each of its 8 neighbours, weighted from the robot's
// map as   cost = d + lambda x (-ln p),   d = tile size (x sqrt 2 on diagonals) in m, p = P(success)
// of that transition, lambda in metres per nat of risk. Edges with p < min_probability (or unknown p)
// are impassable. A path's cost is therefore exactly  length + lambda x (-ln P(path)),  with P(path)
// the product of its edge p (the probability that every transition succeeds): lambda is the detour, in
// metres, worth one nat of failure log-probability (lambda = 10: a 1 m detour that lifts P from 0.90
// to 0.99 is taken). The cost is never below the distance, so the octile distance is an admissible A*
// heuristic. With maps that hold entry turns (label::TraversabilityMaps::entry_p) or a turn exponent
// E > 1 the nodes are (tile, incoming direction): an edge's p is then the map's value for the turn the
// path makes onto it, straight on or 45 deg either way, the entries trials measure (a path that would turn
// sharper at a tile is not taken: nothing measured it), or the averaged p; entered turning by k x 45
// deg it then weighs p^(1 + (E - 1) k), in both the cost and P(path) (CostModel::turn_exponent). The
// first edge counts as entered straight on (a path starts at rest).
#pragma once

#include "label/maps.h"
#include "terrain/features.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace travsim::plan {

struct CostModel {
  double lambda = 10.0;           ///< m per nat: weight of the risk term
  double min_probability = 0.5;   ///< edges below this are impassable
  /// A transition entered turning by k x 45 deg from the previous one has p^(1 + (turn_exponent - 1) k):
  /// an 8-direction map holds one value per tile and direction, averaged over the entries trials are
  /// drawn with, while replays fail mostly where a path turns (README: Paths). Unset: the maps' own
  /// (label::TraversabilityMaps::turn_exponent, from the model's calibration); 1: p as it is.
  std::optional<double> turn_exponent;
};

using Tile = terrain::TileIndex;

struct Waypoint {
  double x = 0, y = 0;
};

/// What every planner returns: the graph planners fill tiles and edge_p (points are the tile
/// centres, filled by planRoute); the sampling planners fill points and the tiles they cross.
struct PlannedPath {
  bool found = false;
  std::vector<Tile> tiles;       ///< start ... goal: distinct tiles crossed, in order
  std::vector<Waypoint> points;  ///< terrain local frame, m
  std::vector<double> edge_p;    ///< P(success) of each transition (tiles.size() - 1)
  double cost = 0, length_m = 0, success_probability = 0;
  std::int64_t expanded = 0;     ///< graph planners: nodes taken from the open list
  double time_s = 0;             ///< planning time
};
using GridPath = PlannedPath;

/// Edge weights of every tile x direction, precomputed once per map (infinity = impassable: below
/// min_probability for every entry).
struct CostGrid {
  int rows = 0, cols = 0;
  double tile_m = 0;
  std::vector<float> cost;  ///< [(row * cols + col) * 8 + dir]
  std::vector<float> p;     ///< same layout
  /// Empty, or p per entry turn: [((row * cols + col) * 8 + dir) * label::kEntryTurns + entry]
  std::vector<float> entry_p;
  double lambda = 10.0, min_probability = 0.5, turn_exponent = 1.0;  ///< the CostModel it was made with
};
CostGrid makeCostGrid(const label::TraversabilityMaps& maps, const CostModel& model);

/// The direction of a step between neighbouring tiles; nullopt when they are not neighbours.
std::optional<terrain::Direction> stepDirection(Tile from, Tile to);

/// True when no outgoing edge of the tile is passable.
bool isBlocked(const CostGrid& grid, Tile t);

GridPath dijkstra(const CostGrid& grid, Tile start, Tile goal);
GridPath astar(const CostGrid& grid, Tile start, Tile goal);

}  // namespace travsim::plan
