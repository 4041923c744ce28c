#include "plan/route.h"
#include "common/files.h"
#include "common/units.h"

#include "sim/sim.h"
#include "terrain/features.h"
#include "terrain/raster_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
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

namespace {
std::string belowRequired(const char* what, double p, double required) {
  std::ostringstream o;
  o.precision(3);
  o << what << " has P(success) " << p << ", below the required " << required;
  return o.str();
}
}  // namespace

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
  r.lambda_used = req.cost.lambda;
  if (req.planner == Planner::Dijkstra || req.planner == Planner::AStar) {
    auto search = [&](const CostGrid& g) { return req.planner == Planner::Dijkstra ? dijkstra(g, s, t) : astar(g, s, t); };
    GridPath p = search(grid);
    r.time_s = p.time_s;
    r.expanded = p.expanded;
    if (p.found && p.success_probability < req.min_path_probability) {
      // Trade length for safety in steps; a huge lambda makes the cost -ln P(path) (+ a tie-break on length).
      GridPath best = p;
      for (double k : {4.0, 16.0, 64.0, 1e6}) {
        CostModel stricter = req.cost;
        stricter.lambda = std::max(req.cost.lambda, 1e-3) * k;
        const GridPath q = search(makeCostGrid(maps, stricter));
        r.time_s += q.time_s;
        r.expanded += q.expanded;
        if (q.found && q.success_probability > best.success_probability) best = q;
        if (q.found && q.success_probability >= req.min_path_probability) {
          r.lambda_used = stricter.lambda;
          break;
        }
      }
      p = best;
    }
    r.found = p.found && p.success_probability >= req.min_path_probability;
    r.best_success_probability = p.found ? p.success_probability : 0;
    if (!p.found) {
      std::ostringstream o;
      o << "no chain of passable transitions (p >= " << req.cost.min_probability << ") joins start and goal";
      r.why_not = o.str();
      return r;
    }
    r.transitions = pathTransitions(maps, p.tiles, p.edge_p);
    if (!r.found) {
      r.why_not = belowRequired("the safest path", p.success_probability, req.min_path_probability) +
                  "; its riskiest transitions: " + describeTransitions(riskiestTransitions(r.transitions, 3));
      return r;
    }
    r.tiles = p.tiles;
    r.edge_p = p.edge_p;
    r.length_m = p.length_m;
    // With the caller's lambda whichever found the path, so costs compare across requests.
    r.cost = p.length_m - req.cost.lambda * std::log(std::max(p.success_probability, 1e-300));  // no -inf on underflow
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
  r.found = c.found && c.success_probability >= req.min_path_probability;
  r.time_s = c.time_s;
  r.best_success_probability = c.found ? c.success_probability : 0;
  if (!c.found) {
    r.why_not = "the sampling planner found no passable path in " + std::to_string(req.time_s) + " s";
    return r;
  }
  if (!r.found) {
    r.why_not = belowRequired("the sampled path", c.success_probability, req.min_path_probability);
    return r;
  }
  r.points = c.points;
  r.tiles = c.tiles;
  r.cost = c.cost;
  r.length_m = c.length_m;
  r.success_probability = c.success_probability;
  return r;
}

std::vector<PathTransition> pathTransitions(const label::TraversabilityMaps& maps, const std::vector<Tile>& tiles,
                                            const std::vector<double>& edge_p) {
  std::vector<PathTransition> out;
  if (tiles.size() < 2 || edge_p.size() + 1 != tiles.size()) return out;
  const MapFrame frame = mapFrame(maps);
  std::optional<terrain::Direction> previous;
  for (size_t i = 0; i + 1 < tiles.size(); ++i) {
    const auto dir = stepDirection(tiles[i], tiles[i + 1]);
    if (!dir) return {};
    PathTransition t;
    t.step = static_cast<int>(i);
    t.from = tiles[i];
    t.dir = *dir;
    t.entry_turn_deg = previous ? 45 * terrain::entryTurnSteps(*previous, *dir) : 0;
    t.p = edge_p[i];
    t.x_m = frame.centerX(tiles[i].col);
    t.y_m = frame.centerY(tiles[i].row);
    out.push_back(t);
    previous = dir;
  }
  return out;
}

std::vector<PathTransition> riskiestTransitions(std::vector<PathTransition> transitions, size_t count) {
  std::stable_sort(transitions.begin(), transitions.end(),
                   [](const PathTransition& a, const PathTransition& b) { return a.p < b.p; });
  if (transitions.size() > count) transitions.resize(count);
  return transitions;
}

std::string describeTransitions(const std::vector<PathTransition>& transitions) {
  std::ostringstream o;
  o << std::fixed;
  for (size_t i = 0; i < transitions.size(); ++i) {
    const PathTransition& t = transitions[i];
    o << (i ? "; " : "") << "p " << std::setprecision(3) << t.p << " leaving (" << std::setprecision(2) << t.x_m << ", "
      << t.y_m << ") m toward " << terrain::directionName(t.dir);
    if (t.entry_turn_deg != 0) o << ", entered at " << std::showpos << t.entry_turn_deg << std::noshowpos << " deg";
  }
  return o.str();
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
                 {"tile_m", maps.tile_m},
                 {"crs", terrain::crsName(maps.geometry.crs_wkt)}}}};
  writeFileAtomically(path, feature.dump(2) + "\n");
  // Each row also says how the path leaves the tile (the last row: nothing) and P of the path so far.
  std::string csv = "step,row,col,x_m,y_m,dir,entry_turn_deg,p,path_p\n";
  char buf[192];
  const bool weighed = route.transitions.size() + 1 == route.tiles.size();
  double path_p = 1;
  for (size_t i = 0; i < route.tiles.size(); ++i) {
    const Tile t = route.tiles[i];
    std::snprintf(buf, sizeof buf, "%zu,%d,%d,%.4f,%.4f", i, t.row, t.col, (t.col + 0.5) * maps.tile_m,
                  maps.terrain_height_m - (t.row + 0.5) * maps.tile_m);
    csv += buf;
    if (weighed && i < route.transitions.size()) {
      const PathTransition& e = route.transitions[i];
      path_p *= e.p;
      std::snprintf(buf, sizeof buf, ",%s,%d,%.6f,%.6f\n", terrain::directionName(e.dir), e.entry_turn_deg, e.p, path_p);
      csv += buf;
    } else {
      csv += ",,,,\n";
    }
  }
  std::string csv_path = path;
  const auto dot = csv_path.rfind('.');
  csv_path = (dot == std::string::npos ? csv_path : csv_path.substr(0, dot)) + ".csv";
  writeFileAtomically(csv_path, csv);
}

std::optional<double> readRouteTileSize(const std::string& path) {
  std::ifstream in(path);
  const json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::nullopt;
  const json* props = j.contains("properties") ? &j["properties"] : nullptr;
  if (j.value("type", "") == "FeatureCollection" && j.contains("features") && j["features"].is_array() &&
      !j["features"].empty() && j["features"][0].is_object() && j["features"][0].contains("properties"))
    props = &j["features"][0]["properties"];
  if (!props || !props->is_object() || !props->contains("tile_m") || !(*props)["tile_m"].is_number()) return std::nullopt;
  const double t = (*props)["tile_m"].get<double>();
  if (!(t > 0 && t < 1000)) return std::nullopt;
  return t;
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

ReplayResult replayRoute(const sim::World& world, const std::vector<Waypoint>& pts, const ReplayOptions& options) {
  if (pts.size() < 2) throw PlanInputError("replay: a path needs at least two points");
  if (!(options.tile_m > 0)) throw PlanInputError("replay: the tile size must be positive");
  for (const Waypoint& w : pts)
    if (!world.insideTerrain(w.x, w.y)) {
      std::ostringstream o;
      o << "replay: waypoint (" << w.x << ", " << w.y << ") m is outside the terrain";
      throw PlanInputError(o.str());
    }
  const sim::RobotSpec& robot = world.robot;
  sim::DataPtr d = sim::makeData(world);
  auto controller = sim::makeController(world);
  ReplayResult r;
  auto fail = [&](size_t leg, const sim::DriveResult& dr) {
    r.outcome = dr.outcome;
    r.detail = dr.detail;
    r.failed_leg = static_cast<int>(leg);
    r.fail_x_m = dr.end.x;
    r.fail_y_m = dr.end.y;
    return r;
  };
  sim::placeRobotOnGround(world, d.get(), pts[0].x, pts[0].y, std::atan2(pts[1].y - pts[0].y, pts[1].x - pts[0].x), 0.02);
  double settle_s = 0;
  if (!sim::settle(world, d.get(), *controller, 2.0, &settle_s, options.observer)) {
    sim::DriveResult dr;
    dr.outcome = sim::Outcome::SimError;
    dr.detail = "MuJoCo instability while settling";
    dr.end = sim::baseState(world, d.get());
    return fail(1, dr);
  }
  r.time_s = settle_s;
  // One continuous drive: stopping at every tile (as a centre trial starts) and 0.16 m at every
  // waypoint were measured and reached fewer paths (README: replay), the long robots weaving between
  // tile centres. Every leg, the last too, ends within legGoalToleranceM of its tile centre, as an
  // approach trial does, and slows into every corner (ReplayOptions::corner_speed_fraction) so that
  // the next leg starts nearer the way its trial starts, from rest. The path's budget is the sum of
  // its transitions' trial budgets plus 3 s a leg for the turns; the 4 s no-progress watchdog ends a
  // robot that is stuck.
  double budget_s = 0;
  for (size_t i = 1; i < pts.size(); ++i) {
    sim::DriveSpec spec;
    spec.goal_x_m = pts[i].x;
    spec.goal_y_m = pts[i].y;
    spec.follow_line = true;
    spec.observer = options.observer;
    spec.line_from_x_m = pts[i - 1].x;
    spec.line_from_y_m = pts[i - 1].y;
    budget_s += 3.0 * std::hypot(pts[i].x - pts[i - 1].x, pts[i].y - pts[i - 1].y) / robot.nominal_speed_mps + 3.0;
    spec.time_limit_s = budget_s;
    spec.goal_tolerance_m = sim::legGoalToleranceM(options.tile_m);
    if (i + 1 < pts.size()) {
      const double in = std::atan2(pts[i].y - pts[i - 1].y, pts[i].x - pts[i - 1].x);
      const double out = std::atan2(pts[i + 1].y - pts[i].y, pts[i + 1].x - pts[i].x);
      if (std::abs(std::remainder(out - in, 2 * kPi)) > 1e-3 && options.corner_speed_fraction < 1.0)
        spec.arrive_speed_mps = options.corner_speed_fraction * robot.nominal_speed_mps;
    }
    const sim::DriveResult dr = sim::driveToGoal(world, d.get(), *controller, spec);
    r.time_s += dr.time_s;
    r.distance_m += dr.distance_m;
    budget_s -= dr.time_s;
    if (dr.outcome != sim::Outcome::Success) return fail(i, dr);
    ++r.legs;
  }
  r.reached = true;
  return r;
}

std::vector<ReplayResult> replayRepeated(const sim::World& world, const std::vector<Waypoint>& pts,
                                         const ReplayOptions& options, int repeats, double shift_m) {
  if (repeats < 1) throw PlanInputError("replay: repeats must be at least 1");
  // A centimetre is still below a map's 0.05 m cells; beyond it the repeats are other paths.
  if (!(shift_m > 0 && (repeats - 1) * shift_m <= 0.01 + 1e-12))
    throw PlanInputError("replay: the repeats' shift must be positive and move the last repeat at most 0.01 m");
  std::vector<ReplayResult> out;
  ReplayOptions quiet = options;
  quiet.observer = nullptr;
  for (int k = 0; k < repeats; ++k) {
    std::vector<Waypoint> moved = pts;
    for (Waypoint& p : moved) p.x += k * shift_m;
    out.push_back(replayRoute(world, moved, k == 0 ? options : quiet));
  }
  return out;
}

ReplayResult replayRoute(const std::string& robot_name, const terrain::Heightmap& terrain, const std::vector<Waypoint>& pts,
                         const ReplayOptions& options) {
  if (pts.size() < 2) throw PlanInputError("replay: a path needs at least two points");
  const sim::World world = sim::buildWorld(terrain, sim::loadRobot(robot_name));
  return replayRoute(world, pts, options);
}

}  // namespace travsim::plan
