#include "app/train_map.h"

namespace travsim::app {

label::Model trainAndSave(const label::Dataset& data, const label::TrainParams& params, int repeats,
                          double test_fraction, const std::string& model_file,
                          const std::vector<std::pair<int, label::Evaluation>>& sweep) {
  const label::Evaluation evaluation = label::evaluateBySplits(data, params, repeats, test_fraction);
  label::Model model = label::trainModel(data, params, evaluation);
  model.sweep = sweep;
  label::saveModel(model, model_file);
  return model;
}

label::TraversabilityMaps mapAndSave(const label::Model& model, const std::string& model_name,
                                     const terrain::Heightmap& terrain, double tile_m, const std::string& maps_tif,
                                     const std::string& png) {
  label::TraversabilityMaps maps = label::computeMaps(model, terrain, tile_m);
  label::writeMapsGeoTiff(maps_tif, maps, {{"TRAVSIM_MODEL", model_name}, {"TRAVSIM_MODEL_KIND", label::modelKindName(model.kind)}});
  if (!png.empty()) label::writeMapsPng(png, maps, &terrain);
  return maps;
}

}  // namespace travsim::app
