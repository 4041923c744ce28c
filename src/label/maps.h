// 8-direction traversability maps: a model's probability of a successful transition from every tile
// toward each neighbour.
//
// Geometry: one pixel per tile, so rows x cols = the terrain's tile grid (see terrain/features.h),
// resolution = tile size; the raster's north-west corner is the terrain's north-west corner, in the
// terrain's CRS. Bands N, NE, E, SE, S, SW, W, NW. NaN where the transition is unknown: the
// neighbour is off the grid, or either tile holds unknown cells.
//
// Maps of a model that knows entry turns (trained on approach trials: learn.h) add, per direction, the
// transition entered turning -45, 0 and +45 deg (bands "N@-45", "N@0", "N@+45", ..., 32 in all): what
// the approach trial with that turn measures. The first eight bands are then their mean, the map
// value averaged over the entries trials are drawn with.
#pragma once

#include "label/learn.h"
#include "terrain/heightmap.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace travsim::label {

struct TraversabilityMaps {
  std::string robot;
  double tile_m = 0;
  terrain::GridGeometry geometry;                        ///< one cell per tile
  std::array<terrain::Grid, terrain::kDirectionCount> p;  ///< P(success), in kDirections order
  double terrain_height_m = 0;  ///< the terrain's extent along y (tile centres: see TileGrid)
  /// A transition entered turning by k x 45 deg succeeds with p^(1 + (turn_exponent - 1) k) (the
  /// model's closed-loop calibration, label::Calibration; metadata TRAVSIM_TURN_EXPONENT). 1: p as it is.
  double turn_exponent = 1;
  /// Empty, or kEntryTurns sets of 8 bands: P(success) entered turning kEntryTurnSteps[i] x 45 deg
  /// (terrain::entryTurnSteps). The first leg of a path, from rest, counts as entered straight on.
  std::vector<std::array<terrain::Grid, terrain::kDirectionCount>> entry_p;
  bool hasEntries() const { return !entry_p.empty(); }
};

using terrain::kEntryTurnSteps;  // the entry turns trials measure, each with its entry features
inline constexpr int kEntryTurns = static_cast<int>(kEntryTurnSteps.size());
/// Index into entry_p of an entry turn of `steps` x 45 deg; -1 when no trial measures it (|steps| > 1).
inline int entryIndex(int steps) { return terrain::entryTurnIndex(steps); }

/// Features of every tile x 8 directions, predicted in one batch. Throws MapsError when the model
/// expects other features, terrain::TerrainError for a bad tile size.
TraversabilityMaps computeMaps(const Model& model, const terrain::Heightmap& terrain, double tile_m);

/// 8-band (32 with entries) Float32 GeoTIFF; metadata records robot, model kind, tile size and band order.
void writeMapsGeoTiff(const std::string& path, const TraversabilityMaps& maps,
                      const std::map<std::string, std::string>& metadata = {});

/// Reads maps written by writeMapsGeoTiff (8 or 32 bands, band names checked). Throws MapsError.
/// Throws MapsError naming the file, band and tile for a value outside [0, 1] (NaN is unknown), a
/// tile size that is not finite and positive, or a pixel size other than the tile size.
TraversabilityMaps loadMapsGeoTiff(const std::string& path);

/// The checks loadMapsGeoTiff applies, for maps from elsewhere (`where` names them in the message).
void checkMaps(const TraversabilityMaps& maps, const std::string& where);

}  // namespace travsim::label
