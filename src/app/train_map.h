// Train -> save -> map: the chain the CLI (train, map), the pipeline and the service's map jobs share.
#pragma once

#include "label/label.h"
#include "terrain/heightmap.h"

#include <string>

namespace travsim::app {

/// Evaluates `params` over `repeats` seeded splits (test share `test_fraction`), trains on all the
/// data and writes the model to `model_file` (with the sweep that chose a setting, if any). Throws
/// InputError subtypes for unusable data or params.
label::Model trainAndSave(const label::Dataset& data, const label::TrainParams& params, int repeats,
                          double test_fraction, const std::string& model_file,
                          const std::vector<std::pair<int, label::Evaluation>>& sweep = {});

/// The model's 8-direction maps of the terrain, written to `maps_tif` (with the model's name and kind
/// in the metadata) and, when `png` is not empty, the compass figure.
label::TraversabilityMaps mapAndSave(const label::Model& model, const std::string& model_name,
                                     const terrain::Heightmap& terrain, double tile_m, const std::string& maps_tif,
                                     const std::string& png = "");

}  // namespace travsim::app
