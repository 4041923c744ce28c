#include "app/compare.h"

#include "common/files.h"
#include "label/label.h"
#include "terrain/terrain.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace fs = std::filesystem;

namespace travsim::app {
namespace {

std::string findModel(const std::string& dir, const std::string& robot) {
  for (const std::string& name : {robot + ".json", robot + "_mlp.json", "model_" + robot + "_mlp.json", robot + "/model.json"}) {
    const fs::path p = fs::path(dir) / name;
    if (fs::exists(p)) return p.string();
  }
  throw label::ModelError("compare: no model for '" + robot + "' in " + dir + " (looked for " + robot + ".json, " +
                             robot + "_mlp.json, model_" + robot + "_mlp.json)");
}

}  // namespace

std::string replayVerdict(const std::optional<plan::ReplayResult>& r) {
  if (!r) return "not replayed";
  char text[384];
  if (r->reached)
    std::snprintf(text, sizeof text, "reached in %.1f s", r->time_s);
  else
    std::snprintf(text, sizeof text, "%s on leg %d (%s)", sim::outcomeName(r->outcome), r->failed_leg, r->detail.c_str());
  return text;
}

std::string compareTableMarkdown(const std::vector<CompareRow>& rows) {
  const bool replayed = std::any_of(rows.begin(), rows.end(), [](const CompareRow& r) { return r.replay.has_value(); });
  std::ostringstream md;
  md << "| robot | tiles crossed | length (m) | cost | P(success) | planner time (ms) |" << (replayed ? " replay |" : "")
     << "\n|---|---|---|---|---|---|" << (replayed ? "---|" : "") << "\n";
  for (const CompareRow& row : rows) {
    const plan::Route& r = row.route;
    char line[256];
    if (r.found)
      std::snprintf(line, sizeof line, "| %s | %zu | %.2f | %.2f | %.3f | %.1f |", row.robot.c_str(), r.tiles.size(),
                    r.length_m, r.cost, r.success_probability, r.time_s * 1000);
    else
      std::snprintf(line, sizeof line, "| %s | no path | - | - | 0 | %.1f |", row.robot.c_str(), r.time_s * 1000);
    md << line;
    if (replayed) md << " " << (r.found ? replayVerdict(row.replay) : "-") << " |";
    md << "\n";
  }
  return md.str();
}

std::vector<CompareRow> runCompare(const CompareConfig& c, const std::string& out_dir) {
  if (c.robots.empty()) throw label::ModelError("compare: give at least one robot");
  const terrain::Heightmap terrain = terrain::loadRaster(c.terrain_path, c.load);
  fs::create_directories(out_dir);
  std::vector<CompareRow> rows;
  for (const std::string& robot : c.robots) {
    const label::Model model = label::loadModel(findModel(c.models_dir, robot));
    if (model.robot != robot)
      throw label::ModelError("compare: the model for '" + robot + "' was trained for '" + model.robot + "'");
    const label::TraversabilityMaps maps = label::computeMaps(model, terrain, c.tile_m);
    label::writeMapsGeoTiff((fs::path(out_dir) / ("maps_" + robot + ".tif")).string(), maps);
    plan::RouteRequest req;
    req.from = c.from;
    req.to = c.to;
    req.planner = plan::parsePlanner(c.planner);
    req.cost = c.cost;
    req.time_s = c.time_s;
    CompareRow row;
    row.robot = robot;
    try {
      row.route = plan::planRoute(maps, req);
    } catch (const plan::PlanInputError&) {
      row.route.robot = robot;  // start or goal blocked for this robot: no path, not bad input
    }
    if (row.route.found) {
      row.path_file = (fs::path(out_dir) / ("path_" + robot + ".geojson")).string();
      plan::writeRoute(row.path_file, maps, row.route);
      if (c.replay) {
        plan::ReplayOptions options;
        options.tile_m = c.tile_m;
        row.replay = plan::replayRoute(robot, terrain, row.route.points, options);
      }
    }
    rows.push_back(std::move(row));
  }

  std::ostringstream csv;
  csv << "robot,found,tiles_crossed,length_m,cost,success_probability,planner_time_ms,replayed,reached,replay_outcome,"
         "failed_leg,replay_time_s\n";
  nlohmann::json list = nlohmann::json::array();
  for (const CompareRow& row : rows) {
    const plan::Route& r = row.route;
    csv << row.robot << "," << (r.found ? 1 : 0) << "," << r.tiles.size() << "," << r.length_m << "," << r.cost << ","
        << r.success_probability << "," << r.time_s * 1000 << "," << (row.replay ? 1 : 0) << ","
        << (row.replay && row.replay->reached ? 1 : 0) << "," << (row.replay ? sim::outcomeName(row.replay->outcome) : "")
        << "," << (row.replay ? row.replay->failed_leg : -1) << "," << (row.replay ? row.replay->time_s : 0.0) << "\n";
    nlohmann::json entry = {{"robot", row.robot}, {"found", r.found}, {"tiles_crossed", r.tiles.size()},
                            {"length_m", r.length_m}, {"cost", r.cost}, {"success_probability", r.success_probability},
                            {"planner_time_ms", r.time_s * 1000}, {"path", row.path_file}};
    if (row.replay)
      entry["replay"] = {{"reached", row.replay->reached}, {"outcome", sim::outcomeName(row.replay->outcome)},
                         {"detail", row.replay->detail}, {"failed_leg", row.replay->failed_leg},
                         {"time_s", row.replay->time_s}, {"distance_m", row.replay->distance_m}};
    list.push_back(std::move(entry));
  }
  std::ostringstream header;
  header << "# Robot comparison on " << c.terrain_path << "\n\nFrom (" << c.from.x << ", " << c.from.y << ") to (" << c.to.x
         << ", " << c.to.y << ") m, planner " << c.planner << ", cost = distance + " << c.cost.lambda
         << " m x -ln p, edges with p < " << c.cost.min_probability << " impassable.\n\n";
  // The seed paper's figures for its own DEM, as issue 21 quotes them, for reading the table beside.
  const std::string paper =
      "\nThe paper's Table V, on its DEM (quoted in issue 21): Coop. Asguard crosses 52 tiles, 5BSPL 82, the "
      "other robots 82-99. Expect the same ordering here, not the same numbers: another terrain, other models.\n";
  writeFileAtomically((fs::path(out_dir) / "compare.md").string(), header.str() + compareTableMarkdown(rows) + paper);
  writeFileAtomically((fs::path(out_dir) / "compare.csv").string(), csv.str());
  writeFileAtomically((fs::path(out_dir) / "compare.json").string(),
                      nlohmann::json{{"terrain", c.terrain_path}, {"from", {c.from.x, c.from.y}}, {"to", {c.to.x, c.to.y}},
                                     {"planner", c.planner}, {"lambda", c.cost.lambda},
                                     {"min_probability", c.cost.min_probability}, {"robots", list}}
                              .dump(2) + "\n");
  return rows;
}

}  // namespace travsim::app
