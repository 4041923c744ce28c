#include "plan/route.h"

#include "sim/sim.h"
#include "terrain/features.h"
#include "terrain/raster_io.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

using nlohmann::json;

namespace travsim::plan {

Planner parsePlanner(const std::string& name) {
  if (name == "dijkstra") return Planner::Dijkstra;
  if (name == "astar") return Planner::AStar;
  if (name == "rrtstar") return Planner::RrtStar;
  if (name == "prmstar") return Planner::PrmStar;
  if (name == "informedrrtstar") return Planner::InformedRrtStar;
  if (name == "bitstar") return Planner::BitStar;
  throw PlanInputError("unknown planner '" + name + "' (valid: dijkstra, astar, rrtstar, prmstar, informedrrtstar, bitstar)");
}

const char* plannerName(Planner p) {
  switch (p) {
    case Planner::Dijkstra: return "dijkstra";
    case Planner::AStar: return "astar";
    case Planner::RrtStar: return "rrtstar";
    case Planner::PrmStar: return "prmstar";
    case Planner::InformedRrtStar: return "informedrrtstar";
    case Planner::BitStar: return "bitstar";
  }
  return "?";
}

Route planRoute(const label::TraversabilityMaps& maps, const RouteRequest& req) {
  const MapFrame frame = mapFrame(maps);
  const CostGrid grid = makeCostGrid(maps, req.cost);
  const Tile s = frame.tileAt(req.from.x, req.from.y), t = frame.tileAt(req.to.x, req.to.y);
  auto where = [](const char* what, Waypoint w) {
    std::ostringstream o;
    o << what << " (" << w.x << ", " << w.y << ") m";
    return o.str();
  };
  if (!frame.contains(s)) throw PlanInputError(where("start", req.from) + " is outside the map");
  if (!frame.contains(t)) throw PlanInputError(where("goal", req.to) + " is outside the map");
  if (isBlocked(grid, s))
    throw PlanInputError(where("start", req.from) + " is on a tile the robot cannot leave (untraversable or unknown)");
  bool reachable = false;  // any passable edge into the goal tile
  for (int d = 0; d < 8 && !reachable; ++d) {
    const auto o = terrain::directionOffset(terrain::kDirections[d]);
    const Tile from{t.row - o[0], t.col - o[1]};
    if (frame.contains(from) && std::isfinite(grid.cost[(static_cast<size_t>(from.row) * grid.cols + from.col) * 8 + d]))
      reachable = true;
  }
  if (!reachable && !(s == t))
    throw PlanInputError(where("goal", req.to) + " is on a tile the robot cannot enter (untraversable or unknown)");

  Route r;
  r.robot = maps.robot;
  r.planner = plannerName(req.planner);
  if (req.planner == Planner::Dijkstra || req.planner == Planner::AStar) {
    const GridPath p = req.planner == Planner::Dijkstra ? dijkstra(grid, s, t) : astar(grid, s, t);
    r.found = p.found;
    r.time_s = p.time_s;
    r.expanded = p.expanded;
    if (!p.found) return r;
    r.tiles = p.tiles;
    r.cost = p.cost;
    r.length_m = p.length_m;
    r.success_probability = p.success_probability;
    // Tile centres between the exact start and goal points (one tile: a straight line).
    r.points.push_back(req.from);
    for (size_t i = 1; i + 1 < p.tiles.size(); ++i)
      r.points.push_back({frame.centerX(p.tiles[i].col), frame.centerY(p.tiles[i].row)});
    r.points.push_back(req.to);
    return r;
  }
  const Sampler sampler = req.planner == Planner::RrtStar   ? Sampler::RrtStar
                          : req.planner == Planner::PrmStar ? Sampler::PrmStar
                          : req.planner == Planner::BitStar ? Sampler::BitStar
                                                            : Sampler::InformedRrtStar;
  const ContinuousPath c = planSampling(grid, frame, req.cost, sampler, req.from, req.to, req.time_s, req.seed);
  r.found = c.found;
  r.time_s = c.time_s;
  if (!c.found) return r;
  r.points = c.points;
  r.tiles = c.tiles;
  r.cost = c.cost;
  r.length_m = c.length_m;
  r.success_probability = c.success_probability;
  return r;
}

Waypoint mapsToCrs(const label::TraversabilityMaps& maps, Waypoint w) {
  const auto& gt = maps.geometry.geotransform;
  const double k = gt[1] / maps.tile_m;  // CRS units per metre
  return {gt[0] + w.x * k, gt[3] - (maps.terrain_height_m - w.y) * k};
}

Waypoint mapsFromCrs(const label::TraversabilityMaps& maps, Waypoint c) {
  const auto& gt = maps.geometry.geotransform;
  const double k = gt[1] / maps.tile_m;
  return {(c.x - gt[0]) / k, maps.terrain_height_m - (gt[3] - c.y) / k};
}

void writeRoute(const std::string& path, const label::TraversabilityMaps& maps, const Route& route) {
  json coords = json::array();
  for (const Waypoint& w : route.points) {
    const Waypoint c = mapsToCrs(maps, w);
    coords.push_back({c.x, c.y});
  }
  json feature{{"type", "Feature"},
               {"geometry", {{"type", "LineString"}, {"coordinates", coords}}},
               {"properties",
                {{"robot", route.robot}, {"planner", route.planner}, {"cost", route.cost},
                 {"length_m", route.length_m}, {"tiles_crossed", route.tiles.size()},
                 {"success_probability", route.success_probability}, {"planning_time_s", route.time_s},
                 {"crs", terrain::crsName(maps.geometry.crs_wkt)}}}};
  terrain::writeFileAtomically(path, feature.dump(2) + "\n");
  std::string csv = "step,row,col,x_m,y_m\n";
  char buf[128];
  for (size_t i = 0; i < route.tiles.size(); ++i) {
    const Tile t = route.tiles[i];
    std::snprintf(buf, sizeof buf, "%zu,%d,%d,%.4f,%.4f\n", i, t.row, t.col, (t.col + 0.5) * maps.tile_m,
                  maps.terrain_height_m - (t.row + 0.5) * maps.tile_m);
    csv += buf;
  }
  std::string csv_path = path;
  const auto dot = csv_path.rfind('.');
  csv_path = (dot == std::string::npos ? csv_path : csv_path.substr(0, dot)) + ".csv";
  terrain::writeFileAtomically(csv_path, csv);
}

std::vector<Waypoint> readLineString(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw PlanInputError(path + ": cannot be read");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw PlanInputError(path + ": not JSON: " + e.what());
  }
  const json* geom = &j;
  if (j.value("type", "") == "FeatureCollection" && j.contains("features") && !j["features"].empty())
    geom = &j["features"][0]["geometry"];
  else if (j.value("type", "") == "Feature")
    geom = &j["geometry"];
  if (!geom->is_object() || geom->value("type", "") != "LineString" || !geom->contains("coordinates"))
    throw PlanInputError(path + ": no LineString geometry");
  std::vector<Waypoint> pts;
  for (const json& c : (*geom)["coordinates"]) {
    if (!c.is_array() || c.size() < 2 || !c[0].is_number() || !c[1].is_number())
      throw PlanInputError(path + ": malformed coordinate " + c.dump());
    pts.push_back({c[0].get<double>(), c[1].get<double>()});
  }
  if (pts.size() < 2) throw PlanInputError(path + ": a path needs at least two points");
  return pts;
}

ReplayResult replayRoute(const std::string& robot_name, const terrain::Heightmap& terrain,
                         const std::vector<Waypoint>& pts) {
  if (pts.size() < 2) throw PlanInputError("replay: a path needs at least two points");
  const sim::RobotSpec robot = sim::loadRobot(robot_name);
  const sim::World world = sim::buildWorld(terrain, robot);
  sim::DataPtr d = sim::makeData(world);
  auto controller = sim::makeController(world);
  for (const Waypoint& w : pts)
    if (!world.insideTerrain(w.x, w.y)) {
      std::ostringstream o;
      o << "replay: waypoint (" << w.x << ", " << w.y << ") m is outside the terrain";
      throw PlanInputError(o.str());
    }
  ReplayResult r;
  placeRobot(world, d.get(), pts[0].x, pts[0].y, std::atan2(pts[1].y - pts[0].y, pts[1].x - pts[0].x), 0.05);
  double settle_s = 0;
  if (!sim::settle(world, d.get(), *controller, 2.0, &settle_s)) {
    r.outcome = sim::Outcome::SimError;
    r.detail = "MuJoCo instability while settling";
    r.failed_leg = 0;
    return r;
  }
  r.time_s = settle_s;
  for (size_t i = 1; i < pts.size(); ++i) {
    const sim::BaseState s = sim::baseState(world, d.get());
    sim::DriveSpec spec;
    spec.goal_x_m = pts[i].x;
    spec.goal_y_m = pts[i].y;
    const double leg = std::hypot(pts[i].x - s.x, pts[i].y - s.y);
    spec.time_limit_s = 3.0 * leg / robot.nominal_speed_mps + 3.0;  // + room to turn toward the leg
    spec.goal_tolerance_m = i + 1 == pts.size() ? 0.2 : 0.3;
    const sim::DriveResult dr = sim::driveToGoal(world, d.get(), *controller, spec);
    r.time_s += dr.time_s;
    r.distance_m += dr.distance_m;
    ++r.legs;
    if (dr.outcome != sim::Outcome::Success) {
      r.outcome = dr.outcome;
      r.detail = dr.detail;
      r.failed_leg = static_cast<int>(i);
      r.fail_x_m = dr.end.x;
      r.fail_y_m = dr.end.y;
      return r;
    }
  }
  r.reached = true;
  return r;
}

}  // namespace travsim::plan
