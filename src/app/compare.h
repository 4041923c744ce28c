// The robot comparison: each robot's model mapped onto one terrain, one path per robot between the
// same start and goal, side by side (the seed paper's table).
#pragma once

#include "plan/plan.h"
#include "terrain/raster_io.h"

#include <optional>
#include <string>
#include <vector>

namespace travsim::app {

struct CompareConfig {
  std::vector<std::string> robots;
  std::string terrain_path;
  terrain::RasterLoadOptions load;
  std::string models_dir;  ///< ROBOT.json, ROBOT_mlp.json, model_ROBOT_mlp.json or ROBOT/model.json
  plan::Waypoint from, to;  ///< terrain local frame, m
  std::string planner = "dijkstra";
  plan::CostModel cost;
  double time_s = 1.0;  ///< sampling planners
  double tile_m = 0.65;
  bool replay = false;  ///< also drive each robot's path in MuJoCo (plan::replayRoute)
};

struct CompareRow {
  std::string robot;
  plan::Route route;      ///< found = false when the robot has no path (or its start/goal is blocked)
  std::string path_file;  ///< OUT/path_ROBOT.geojson when found
  std::optional<plan::ReplayResult> replay;  ///< when replayed (config.replay and a path)
};

/// Maps every robot's model onto the terrain (OUT/maps_ROBOT.tif), plans its path (OUT/path_ROBOT.geojson)
/// and writes OUT/compare.{md,csv,json}. Throws InputError subtypes for an unknown robot, a missing
/// model or one trained for another robot.
std::vector<CompareRow> runCompare(const CompareConfig& config, const std::string& out_dir);

/// The comparison table as markdown (the rows of compare.md).
std::string compareTableMarkdown(const std::vector<CompareRow>& rows);

}  // namespace travsim::app
