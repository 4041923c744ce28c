// Routes for users: start/goal handling, path files, robot comparison and replay in simulation.
#pragma once

#include "plan/continuous.h"
#include "plan/graph.h"
#include "sim/drive.h"
#include "terrain/heightmap.h"

#include <stdexcept>
#include <string>
#include <vector>

namespace travsim::plan {

/// Start or goal unusable (outside the map, on a blocked tile): exit code 2.
class PlanInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Planner { Dijkstra, AStar, RrtStar, PrmStar, InformedRrtStar, BitStar };
Planner parsePlanner(const std::string& name);  ///< throws PlanInputError listing the planners
const char* plannerName(Planner p);

struct RouteRequest {
  Waypoint from, to;  ///< terrain local frame, m
  Planner planner = Planner::Dijkstra;
  CostModel cost;
  double time_s = 1.0;  ///< sampling planners
  unsigned seed = 1;
};

/// One planned route: tile centres (graph planners) or planner states, scored the same way.
struct Route {
  bool found = false;
  std::string robot, planner;
  std::vector<Waypoint> points;
  std::vector<Tile> tiles;
  double cost = 0, length_m = 0, success_probability = 0, time_s = 0;
  std::int64_t expanded = 0;  ///< graph planners
};

/// Plans on the maps. Throws PlanInputError when start/goal are outside the map or blocked.
Route planRoute(const label::TraversabilityMaps& maps, const RouteRequest& request);

/// CRS <-> local frame of the maps (their geotransform; generated terrains: identical).
Waypoint mapsToCrs(const label::TraversabilityMaps& maps, Waypoint local);
Waypoint mapsFromCrs(const label::TraversabilityMaps& maps, Waypoint crs);

/// GeoJSON Feature with a LineString in the maps' CRS and the route's numbers as properties, plus a
/// CSV of tiles (row,col,x_m,y_m) next to it (same name, .csv). Atomic writes.
void writeRoute(const std::string& geojson_path, const label::TraversabilityMaps& maps, const Route& route);

/// Reads the LineString of a GeoJSON Feature / FeatureCollection / geometry (CRS coordinates).
std::vector<Waypoint> readLineString(const std::string& geojson_path);

/// Drives the robot along the waypoints in MuJoCo (terrain local frame).
struct ReplayResult {
  bool reached = false;
  sim::Outcome outcome = sim::Outcome::Success;
  std::string detail;
  int failed_leg = -1;              ///< index of the waypoint it was heading to when it failed
  double fail_x_m = 0, fail_y_m = 0;
  double time_s = 0, distance_m = 0;
  int legs = 0;
};
ReplayResult replayRoute(const std::string& robot, const terrain::Heightmap& terrain, const std::vector<Waypoint>& points);

}  // namespace travsim::plan
