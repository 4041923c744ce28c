// Sampling-based planners (OMPL 1.5) over the same cost field as the graph planners, behind one
// small adapter.
//
// State space: R² in the terrain's local frame (m), bounded by the tile grid. A straight motion is
// scored by the tiles it passes through (an exact grid walk): each change from a tile to its
// neighbour is one graph edge, with the graph's cost and passability. So a path through tile centres
// costs exactly what Dijkstra charges, and no sampled path can beat the Dijkstra optimum. A motion is
// valid when all its transitions are passable; PRM*'s roadmap edges are undirected, so for it a motion
// must be passable both ways.
#pragma once

#include "plan/graph.h"

#include <string>
#include <vector>

namespace travsim::plan {

/// Tile-grid placement in the terrain's local frame (see label/maps.h).
using MapFrame = terrain::TileFrame;  ///< the maps' tiles, the same geometry as a campaign's TileGrid
MapFrame mapFrame(const label::TraversabilityMaps& maps);

/// A sampling planner's answer: points in metres; tiles crossed and probability along the polyline.
using ContinuousPath = PlannedPath;

enum class Sampler { RrtStar, PrmStar, InformedRrtStar, BitStar };
Sampler parseSampler(const std::string& name);  ///< rrtstar, prmstar, informedrrtstar, bitstar
const char* samplerName(Sampler s);

/// Plans for `time_s` seconds (timed termination: RRT* keeps improving until then) from start to goal.
ContinuousPath planSampling(const CostGrid& grid, const MapFrame& frame, const CostModel& model, Sampler sampler,
                            Waypoint start, Waypoint goal, double time_s, unsigned seed);

/// Cost, length, tiles and success probability of any polyline under the continuous cost field.
ContinuousPath scorePolyline(const CostGrid& grid, const MapFrame& frame, const CostModel& model,
                             const std::vector<Waypoint>& points);

}  // namespace travsim::plan
