// One trial as the CLI's `trial --json` reports it: outcome, drive statistics, poses and the
// transition's features. The CLI and the Python module call the same function, so the two agree.
#pragma once

#include "common/errors.h"
#include "sim/sim.h"
#include "terrain/features.h"

#include <nlohmann/json.hpp>

namespace travsim::app {

/// The transition cannot be tried (tile off the grid, footprint off the known ground).
class TrialInputError : public InputError {
 public:
  using InputError::InputError;
};

/// Runs the trial `spec` (its observer included) on `map`'s world and returns the report. `wall_s`
/// is the one field that differs between two runs. Throws TrialInputError naming what is wrong.
nlohmann::json runTrialReport(const sim::World& world, const terrain::TileGrid& grid, const sim::TrialSpec& spec);

}  // namespace travsim::app
