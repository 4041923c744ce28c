// Routes for users: start/goal handling, path files, robot comparison and replay in simulation.
#pragma once

#include "common/errors.h"

#include "plan/continuous.h"
#include "plan/graph.h"
#include "sim/drive.h"
#include "terrain/heightmap.h"

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace travsim::plan {

/// Start or goal unusable (outside the map, on a blocked tile): exit code 2.
class PlanInputError : public InputError {
 public:
  using InputError::InputError;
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
  /// No path whose predicted success probability is below this (0: any path). When the cheapest path
  /// falls short, the graph planners retry with lambda x 4, x 16, x 64 and then maximise P alone, and
  /// take the first that clears it; otherwise found = false and best_success_probability says what
  /// the safest path would have had.
  double min_path_probability = 0;
};

/// One transition of a graph path as the planner weighed it: where a path's risk sits.
struct PathTransition {
  int step = 0;  ///< 0: leaving the first tile
  Tile from;
  terrain::Direction dir = terrain::Direction::N;
  int entry_turn_deg = 0;  ///< the turn onto it (terrain::entryTurnSteps x 45; the first edge 0)
  double p = 0;            ///< P(success), the turn exponent applied (PlannedPath::edge_p)
  double x_m = 0, y_m = 0; ///< centre of `from`, terrain local frame
};

/// The transitions of a graph path (empty when edge_p does not hold one p per transition).
std::vector<PathTransition> pathTransitions(const label::TraversabilityMaps& maps, const std::vector<Tile>& tiles,
                                            const std::vector<double>& edge_p);
/// The `count` lowest-p transitions, lowest first (ties: the earlier step first).
std::vector<PathTransition> riskiestTransitions(std::vector<PathTransition> transitions, size_t count);
/// "p 0.950 leaving (10.72, 6.67) m toward NE, entered at -45 deg; p 0.983 ..." (the maps' NE@-45 band)
std::string describeTransitions(const std::vector<PathTransition>& transitions);

/// One planned route: tile centres (graph planners) or planner states, scored the same way.
/// A planned path with what it was planned for and with.
struct Route : PlannedPath {
  std::string robot, planner;
  double lambda_used = 0;     ///< the risk weight the path was found with (see min_path_probability)
  /// Safest path's P when none cleared min_path_probability (found = false); else success_probability.
  double best_success_probability = 0;
  std::string why_not;        ///< when found = false: what stopped it
  /// Graph planners: the path's transitions (found), or the refused safest path's (found = false,
  /// tiles empty), so a refusal can say which transitions cost the path its P.
  std::vector<PathTransition> transitions;
};

/// Plans on the maps. Throws PlanInputError when start/goal are outside the map or blocked.
Route planRoute(const label::TraversabilityMaps& maps, const RouteRequest& request);

/// CRS <-> local frame of the maps (their geotransform; generated terrains: identical).
Waypoint mapsToCrs(const label::TraversabilityMaps& maps, Waypoint local);
Waypoint mapsFromCrs(const label::TraversabilityMaps& maps, Waypoint crs);

/// GeoJSON Feature with a LineString in the maps' CRS and the route's numbers as properties, plus a
/// CSV of tiles next to it (same name, .csv: step,row,col,x_m,y_m and, from route.transitions, how the
/// path leaves each tile: dir,entry_turn_deg,p,path_p). Atomic writes.
void writeRoute(const std::string& geojson_path, const label::TraversabilityMaps& maps, const Route& route);

/// The `tile_m` property of a path file written by writeRoute, if it has one.
std::optional<double> readRouteTileSize(const std::string& geojson_path);

/// Reads the LineString of a GeoJSON Feature / FeatureCollection / geometry (CRS coordinates).
std::vector<Waypoint> readLineString(const std::string& geojson_path);

/// Drives the robot along the waypoints (terrain local frame) in one continuous drive: placed at the
/// first point like a trial (facing the second, tilted like the ground, settled with braked drives),
/// it follows each leg's line in turn, switching within sim::legGoalToleranceM (max(0.3 m, 0.25 x
/// tile)) of a waypoint and ending within the same distance of the last, as an approach trial ends. Time budget: the sum of the legs' trial budgets
/// (3 x leg / nominal speed) plus 3 s a leg, unused time carrying over; the no-progress watchdog (4 s)
/// ends a stuck robot.
struct ReplayOptions {
  double tile_m = 0.65;  ///< the maps' tile size: sets the goal tolerance
  /// Into a tile where the path turns, arrive at no more than this fraction of the nominal speed
  /// (sim::DriveSpec::arrive_speed_mps); 1: no slowing.
  double corner_speed_fraction = 0.5;
  /// Called after every step, the settle too, with the current state (read only). May be empty.
  std::function<void(const mjData*)> observer;
};
struct ReplayResult {
  bool reached = false;
  sim::Outcome outcome = sim::Outcome::Success;
  std::string detail;
  int failed_leg = -1;              ///< 1-based index of the point it was heading to when it failed
  double fail_x_m = 0, fail_y_m = 0;
  double time_s = 0, distance_m = 0;
  int legs = 0;                     ///< legs completed
};
ReplayResult replayRoute(const sim::World& world, const std::vector<Waypoint>& points, const ReplayOptions& options);
/// How robust one path is: the replay run `repeats` times, repeat k with every waypoint moved
/// k x shift_m east (repeat 0 is replayRoute's own; (repeats - 1) x shift_m at most 0.01 m). Shifts far below what a map resolves (a micrometre)
/// leave the path the same and let the simulation's chaos show: a bspl5 path that reached its goal
/// failed 6 of 6 times moved 0.5-5 mm (README, How much one draw is worth). The observer sees repeat 0
/// only.
std::vector<ReplayResult> replayRepeated(const sim::World& world, const std::vector<Waypoint>& points,
                                         const ReplayOptions& options, int repeats, double shift_m);
/// Convenience: builds the robot's world on the terrain first.
ReplayResult replayRoute(const std::string& robot, const terrain::Heightmap& terrain, const std::vector<Waypoint>& points,
                         const ReplayOptions& options = {});

}  // namespace travsim::plan
