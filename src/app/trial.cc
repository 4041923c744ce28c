#include "app/trial.h"

#include "common/units.h"

#include <chrono>

namespace travsim::app {

nlohmann::json runTrialReport(const sim::World& world, const terrain::TileGrid& grid, const sim::TrialSpec& spec) {
  std::string why;
  if (!sim::transitionPlaceable(world, grid, spec.row, spec.col, spec.dir, &why)) throw TrialInputError("trial: " + why);
  sim::DataPtr data = sim::makeData(world);
  const auto t0 = std::chrono::steady_clock::now();
  const sim::TrialResult r = sim::runTrial(world, data.get(), grid, spec);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const terrain::Heightmap& map = world.terrain;
  const auto features = terrain::transitionFeatures(map, grid, terrain::computeTileStats(map, grid), spec.row, spec.col,
                                                    spec.dir, sim::footprintOf(world.robot));
  nlohmann::json feats;
  const auto values = features.values();
  for (size_t i = 0; i < values.size(); ++i) feats[terrain::featureNames()[i]] = values[i];
  return {{"robot", world.robot.name},
          {"tile", {spec.row, spec.col}},
          {"dir", terrain::directionName(spec.dir)},
          {"seed", spec.seed},
          {"approach_m", spec.approach_m},
          {"approach_turn_deg", radToDeg(spec.approach_turn_rad)},
          {"outcome", sim::outcomeName(r.outcome)},
          {"detail", r.detail},
          {"settle_s", r.settle_s},
          {"time_s", r.drive.time_s},
          {"distance_m", r.drive.distance_m},
          {"max_abs_roll_rad", r.drive.max_abs_roll_rad},
          {"max_abs_pitch_rad", r.drive.max_abs_pitch_rad},
          {"mean_power_w", r.drive.mean_power_w},
          {"start", {r.start_x_m, r.start_y_m, r.start_yaw_rad}},
          {"start_wheel_phase_deg", radToDeg(r.start_wheel_phase_rad)},
          {"goal", {r.goal_x_m, r.goal_y_m}},
          {"end", {r.drive.end.x, r.drive.end.y, r.drive.end.z, r.drive.end.yaw}},
          {"features", feats},
          {"wall_s", wall}};
}

}  // namespace travsim::app
