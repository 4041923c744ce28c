// travsim plan | compare | replay
#include "cli/cli_common.h"
#include "cli/frames.h"
#include "app/compare.h"
#include "common/files.h"
#include "label/label.h"
#include "plan/plan.h"
#include "terrain/terrain.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

namespace fs = std::filesystem;

namespace travsim::cli {

namespace {

struct PlanArgs {
  std::string maps, from, to, planner = "dijkstra", out;
  double time_s = 1.0;
  bool crs = false;
  plan::CostModel cost;
  unsigned seed = 1;
  double min_path_p = 0;
};

plan::Waypoint point(const label::TraversabilityMaps& maps, const std::string& flag, const std::string& text, bool crs) {
  const auto p = parsePair(flag, text);
  return crs ? plan::mapsFromCrs(maps, {p[0], p[1]}) : plan::Waypoint{p[0], p[1]};
}

void printRoute(const plan::Route& r, double requested_lambda, const std::string& out) {
  std::cout << std::fixed << std::setprecision(3) << r.robot << " " << r.planner << ": " << r.tiles.size()
            << " tiles, length " << r.length_m << " m, cost " << r.cost << ", P(success) " << r.success_probability
            << ", planning " << r.time_s * 1000 << " ms";
  if (r.lambda_used != requested_lambda) std::cout << ", found with lambda " << r.lambda_used << " m (for --min-path-p)";
  if (r.expanded) std::cout << ", " << r.expanded << " nodes expanded";
  std::cout << "\n  wrote " << out << "\n";
}

void validateCost(const plan::CostModel& c) {
  if (!(c.lambda >= 0)) throw UsageError("--lambda must be >= 0");
  if (!(c.min_probability >= 0 && c.min_probability < 1)) throw UsageError("--min-p must be in [0, 1)");
}

void runPlan(const PlanArgs& a) {
  validateCost(a.cost);
  if (!(a.time_s > 0)) throw UsageError("--time-s must be positive");
  const label::TraversabilityMaps maps = label::loadMapsGeoTiff(a.maps);
  plan::RouteRequest req;
  req.from = point(maps, "--from", a.from, a.crs);
  req.to = point(maps, "--to", a.to, a.crs);
  req.planner = plan::parsePlanner(a.planner);
  req.cost = a.cost;
  req.time_s = a.time_s;
  req.seed = a.seed;
  if (!(a.min_path_p >= 0 && a.min_path_p <= 1)) throw UsageError("--min-path-p must be in [0, 1]");
  req.min_path_probability = a.min_path_p;
  const plan::Route r = plan::planRoute(maps, req);
  if (!r.found)
    throw NoPathError("no path from --from to --to for " + maps.robot + " (planner " + a.planner + "): " + r.why_not);
  plan::writeRoute(a.out, maps, r);
  printRoute(r, a.cost.lambda, a.out);
}

struct CompareArgs {
  std::string robots, terrain, from, to, models, out, planner = "dijkstra";
  double tile_m = 0.65, time_s = 1.0;
  bool replay = false;
  plan::CostModel cost;
  terrain::RasterLoadOptions load;
};

void runCompareCmd(const CompareArgs& a) {
  validateCost(a.cost);
  app::CompareConfig c;
  std::stringstream ss(a.robots);
  for (std::string r; std::getline(ss, r, ',');)
    if (!r.empty()) c.robots.push_back(r);
  if (c.robots.empty()) throw UsageError("--robots needs at least one robot");
  const auto from = parsePair("--from", a.from), to = parsePair("--to", a.to);
  c.terrain_path = a.terrain, c.load = a.load, c.models_dir = a.models;
  c.from = {from[0], from[1]}, c.to = {to[0], to[1]};
  c.planner = a.planner, c.cost = a.cost, c.time_s = a.time_s, c.tile_m = a.tile_m, c.replay = a.replay;
  const std::vector<app::CompareRow> rows = app::runCompare(c, a.out);
  std::cout << app::compareTableMarkdown(rows) << "wrote " << a.out << "/compare.{md,csv,json}\n";
}

struct ReplayArgs {
  std::string robot, terrain, path;
  double tile_m = 0;  // 0: the path file's tile_m, else 0.65
  int repeats = 1;
  double shift_m = 1e-6;
  bool json = false;
  FrameOptions frames;
  terrain::RasterLoadOptions load;
};

void runReplay(const ReplayArgs& a) {
  const terrain::Heightmap terrain = terrain::loadRaster(a.terrain, a.load);
  std::vector<plan::Waypoint> pts = plan::readLineString(a.path);
  for (plan::Waypoint& p : pts) {  // GeoJSON holds CRS coordinates
    const auto local = terrain.geometry.fromCrs(p.x, p.y);
    p = {local[0], local[1]};
  }
  plan::ReplayOptions options;
  options.tile_m = a.tile_m > 0 ? a.tile_m : plan::readRouteTileSize(a.path).value_or(0.65);
  const sim::World world = sim::buildWorld(terrain, sim::loadRobot(a.robot));
  std::unique_ptr<FrameRecorder> recorder;
  if (!a.frames.dir.empty()) {
    recorder = std::make_unique<FrameRecorder>(world, a.frames, options.tile_m);
    options.observer = recorder->observer();
  }
  const std::vector<plan::ReplayResult> all = plan::replayRepeated(world, pts, options, a.repeats, a.shift_m);
  const plan::ReplayResult& r = all.front();
  if (recorder) recorder->finish("replay", "replay.mp4");
  const auto reached = std::count_if(all.begin(), all.end(), [](const plan::ReplayResult& x) { return x.reached; });
  if (a.json) {
    nlohmann::json j{{"robot", a.robot}, {"reached", r.reached}, {"outcome", sim::outcomeName(r.outcome)},
                     {"detail", r.detail}, {"failed_leg", r.failed_leg},
                     {"tile_m", options.tile_m},
                     {"fail_at_m", {r.fail_x_m, r.fail_y_m}}, {"time_s", r.time_s},
                     {"distance_m", r.distance_m}, {"legs", r.legs}, {"waypoints", pts.size()}};
    if (a.repeats > 1) {
      j["shift_m"] = a.shift_m, j["repeats_reached"] = reached;
      for (const plan::ReplayResult& x : all)
        j["repeats"].push_back({{"reached", x.reached}, {"outcome", sim::outcomeName(x.outcome)},
                                {"failed_leg", x.failed_leg}, {"fail_at_m", {x.fail_x_m, x.fail_y_m}},
                                {"time_s", x.time_s}});
    }
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << std::fixed << std::setprecision(2);
  if (a.repeats > 1) {
    for (size_t k = 0; k < all.size(); ++k) {
      const plan::ReplayResult& x = all[k];
      std::cout << "  repeat " << k << " (moved " << std::setprecision(1) << k * a.shift_m * 1e6 << " um east): "
                << std::setprecision(2);
      if (x.reached) std::cout << "reached in " << x.time_s << " s\n";
      else
        std::cout << sim::outcomeName(x.outcome) << " on leg " << x.failed_leg << " at (" << x.fail_x_m << ", "
                  << x.fail_y_m << ") m\n";
    }
    std::cout << a.robot << " reached the end of " << a.path << " in " << reached << " of " << all.size()
              << " repeats\n";
    return;
  }
  if (r.reached)
    std::cout << a.robot << " reached the end of " << a.path << ": " << pts.size() << " waypoints, " << r.distance_m
              << " m in " << r.time_s << " s (simulated)\n";
  else
    std::cout << a.robot << " failed on leg " << r.failed_leg << " of " << pts.size() - 1 << ": "
              << sim::outcomeName(r.outcome) << " at (" << r.fail_x_m << ", " << r.fail_y_m << ") m after " << r.time_s
              << " s" << (r.detail.empty() ? "" : " (" + r.detail + ")") << "\n";
}

}  // namespace

void registerPlanCommands(CLI::App& app) {
  auto pa = std::make_shared<PlanArgs>();
  CLI::App* p = app.add_subcommand("plan", "Plan a path over a robot's 8-direction maps");
  p->footer("Cost = distance + lambda x -ln p per transition (lambda in m per nat), so a path costs its length + lambda x "
            "-ln P(path); edges with p < min-p are impassable; --min-path-p refuses paths below that P (the planner first "
            "retries with a larger lambda). Coordinates: the terrain's "
            "local frame in m (x east from the west edge, y north from the south edge), or its CRS with --crs.\n"
            "Exit codes: 0 path written, 2 bad input (start/goal outside the map or blocked), 3 no path.");
  p->add_option("--maps", pa->maps, "Maps GeoTIFF from `travsim map`")->required();
  p->add_option("--from", pa->from, "Start X,Y")->required();
  p->add_option("--to", pa->to, "Goal X,Y")->required();
  p->add_option("--planner", pa->planner, "dijkstra, astar, rrtstar, prmstar, informedrrtstar, bitstar")->capture_default_str();
  p->add_option("--time-s", pa->time_s, "Sampling planners: planning time")->capture_default_str();
  p->add_flag("--crs", pa->crs, "--from/--to are in the raster's CRS");
  p->add_option("--lambda", pa->cost.lambda, "Risk weight: metres of detour per nat of -ln P")->capture_default_str();
  p->add_option("--min-path-p", pa->min_path_p, "No path with predicted P(success) below this (exit 3, naming the best P)")
      ->capture_default_str();
  p->add_option("--min-p", pa->cost.min_probability, "Edges below this P(success) are impassable")->capture_default_str();
  p->add_option("--seed", pa->seed, "Sampling planners' seed")->capture_default_str();
  p->add_option("-o,--output", pa->out, "Path GeoJSON (a CSV of tiles is written beside it)")->required();
  p->callback([pa] { runPlan(*pa); });

  auto ca = std::make_shared<CompareArgs>();
  CLI::App* c = app.add_subcommand("compare", "Plan the same route for several robots and tabulate (paper's Table V)");
  c->add_option("--robots", ca->robots, "Comma-separated robot names")->required();
  c->add_option("--terrain", ca->terrain, "Terrain raster")->required();
  c->add_option("--from", ca->from, "Start X,Y (local frame, m)")->required();
  c->add_option("--to", ca->to, "Goal X,Y (local frame, m)")->required();
  c->add_option("--models", ca->models, "Directory with ROBOT.json (or ROBOT_mlp.json) models")->required();
  c->add_option("--planner", ca->planner, "Planner")->capture_default_str();
  c->add_option("--tile-m", ca->tile_m, "Tile edge in m")->capture_default_str();
  c->add_option("--time-s", ca->time_s, "Sampling planners: planning time")->capture_default_str();
  c->add_option("--lambda", ca->cost.lambda, "Risk weight")->capture_default_str();
  c->add_option("--min-p", ca->cost.min_probability, "Edges below this P(success) are impassable")->capture_default_str();
  c->add_flag("--replay", ca->replay, "Also drive each robot's path in MuJoCo and report whether it reaches the goal");
  c->add_option("-o,--output", ca->out, "Output directory: compare.md/.csv/.json, paths, maps")->required();
  addRasterLoadOptions(*c, ca->load);
  c->callback([ca] { runCompareCmd(*ca); });

  auto ra = std::make_shared<ReplayArgs>();
  CLI::App* r = app.add_subcommand("replay", "Drive a robot along a path in MuJoCo and report where and how it ends");
  r->add_option("--robot", ra->robot, "Built-in robot name or model directory")->required();
  r->add_option("--terrain", ra->terrain, "Terrain raster")->required();
  r->add_option("--path", ra->path, "Path GeoJSON (terrain CRS)")->required();
  r->add_option("--tile-m", ra->tile_m, "Tile size of the maps the path was planned on: the final tolerance is 0.25 x it "
                                        "(default: the path file's tile_m, else 0.65)");
  r->add_option("--repeats", ra->repeats,
                "Replay the path this many times, repeat k with every waypoint moved k x --shift-m east: how often "
                "the simulation's chaos lets it through (frames: repeat 0 only)")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  r->add_option("--shift-m", ra->shift_m, "The repeats' step (m); the last repeat may move at most 0.01 m")
      ->capture_default_str();
  r->add_flag("--json", ra->json, "Print one JSON object");
  addFrameOptions(*r, ra->frames, "replay");
  r->footer("One continuous drive: the next waypoint within max(0.3 m, 0.25 x tile), the last within 0.25 x tile; time "
            "budget the sum of the legs' trial budgets + 3 s a leg; stuck after 4 s without 5 cm of progress.");
  addRasterLoadOptions(*r, ra->load);
  r->callback([ra] { runReplay(*ra); });
}

}  // namespace travsim::cli
