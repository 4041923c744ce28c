#include "label/maps.h"

#include "sim/robot.h"
#include "terrain/features.h"
#include "terrain/raster_io.h"

#include <gdal_priv.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <iomanip>
#include <sstream>

namespace travsim::label {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// N..NW, then with entries N@-45..NW@-45, N@0.., N@+45..
std::vector<std::string> mapsBandNames(bool entries) {
  std::vector<std::string> names;
  for (terrain::Direction d : terrain::kDirections) names.push_back(terrain::directionName(d));
  if (entries)
    for (int steps : kEntryTurnSteps)
      for (terrain::Direction d : terrain::kDirections)
        names.push_back(std::string(terrain::directionName(d)) + "@" + (steps > 0 ? "+" : "") + std::to_string(45 * steps));
  return names;
}

// Band i in mapsBandNames order (Maps: TraversabilityMaps, const or not).
template <class Maps>
auto& bandAt(Maps& maps, size_t i) {
  const size_t set = i / terrain::kDirectionCount, d = i % terrain::kDirectionCount;
  return set == 0 ? maps.p[d] : maps.entry_p[set - 1][d];
}

}  // namespace

TraversabilityMaps computeMaps(const Model& model, const terrain::Heightmap& terrain, double tile_m) {
  const bool entries = model.knowsEntryTurns();
  if (model.feature_names != modelFeatureNames(entries))
    throw MapsError("the model expects features this version of travsim does not compute");
  const terrain::TileGrid grid = terrain::makeTileGrid(terrain.geometry, tile_m);
  const auto features = terrain::computeAllTransitionFeatures(terrain, tile_m, model.footprint);
  TraversabilityMaps maps;
  maps.robot = model.robot;
  maps.tile_m = tile_m;
  maps.turn_exponent = model.calibration.empty() ? 1.0 : model.calibration.turn_exponent;
  maps.terrain_height_m = terrain.geometry.heightM();
  terrain::GridGeometry& g = maps.geometry;
  g.rows = grid.rows;
  g.cols = grid.cols;
  g.resolution_m = tile_m;
  g.crs_wkt = terrain.geometry.crs_wkt;
  const double crs_per_m = terrain.geometry.geotransform[1] / terrain.geometry.resolution_m;
  g.geotransform = {terrain.geometry.geotransform[0], tile_m * crs_per_m, 0.0, terrain.geometry.geotransform[3], 0.0,
                    -tile_m * crs_per_m};
  for (auto& band : maps.p) band.setConstant(grid.rows, grid.cols, kNaN);
  if (entries) {
    maps.entry_p.resize(kEntryTurns);
    for (auto& set : maps.entry_p)
      for (auto& band : set) band.setConstant(grid.rows, grid.cols, kNaN);
  }
  // With entry turns, one row per transition and entry (kEntryTurnSteps order).
  const int per_transition = entries ? kEntryTurns : 1;
  std::vector<std::vector<double>> rows;
  std::vector<const terrain::TransitionFeatures*> where;
  rows.reserve(features.size() * per_transition);
  for (const auto& f : features) {
    if (!f.valid) continue;
    if (entries)
      for (int steps : kEntryTurnSteps) rows.push_back(modelInputs(f.values(), f.dir, steps));
    else
      rows.push_back(modelInputs(f.values(), f.dir));
    where.push_back(&f);
  }
  const std::vector<double> p = model.predict(rows);
  // A robot whose footprint hangs over the terrain's edge was never tried there (campaigns cannot
  // place it): such transitions are unknown, not extrapolated.
  std::array<double, 2> footprint{0, 0};
  try {
    footprint = sim::loadRobot(model.robot).footprint_m;
  } catch (const sim::RobotError&) {
  }
  const double W = terrain.geometry.widthM(), H = terrain.geometry.heightM();
  auto inside = [&](int row, int col, double yaw) {
    const double x = grid.centerX(col), y = grid.centerY(row), c = std::cos(yaw), s = std::sin(yaw);
    for (double u : {-0.5, 0.5})
      for (double v : {-0.5, 0.5}) {
        const double px = x + c * u * footprint[0] - s * v * footprint[1];
        const double py = y + s * u * footprint[0] + c * v * footprint[1];
        if (px < 0 || py < 0 || px > W || py > H) return false;
      }
    return true;
  };
  for (size_t i = 0; i < where.size(); ++i) {
    const terrain::TransitionFeatures& f = *where[i];
    const auto off = terrain::directionOffset(f.dir);
    const double yaw = terrain::directionYawRad(f.dir);
    const bool placeable = inside(f.row, f.col, yaw) && inside(f.row + off[0], f.col + off[1], yaw);
    const int d = static_cast<int>(f.dir);
    double mean = 0;
    for (int e = 0; e < per_transition; ++e) {
      const double q = p[i * per_transition + e];
      mean += q / per_transition;
      if (entries) maps.entry_p[e][d](f.row, f.col) = placeable ? static_cast<float>(q) : kNaN;
    }
    maps.p[d](f.row, f.col) = placeable ? static_cast<float>(mean) : kNaN;
  }
  return maps;
}

void writeMapsGeoTiff(const std::string& path, const TraversabilityMaps& maps,
                      const std::map<std::string, std::string>& metadata) {
  std::vector<terrain::RasterBand> bands;
  const auto names = mapsBandNames(maps.hasEntries());
  for (size_t i = 0; i < names.size(); ++i) bands.push_back({names[i], &bandAt(maps, i)});
  std::map<std::string, std::string> meta = metadata;
  meta["TRAVSIM_MAPS"] = maps.hasEntries()
                             ? "P(successful transition) per tile toward bands N,NE,E,SE,S,SW,W,NW (the mean over "
                               "entries), then each direction entered turning -45, 0, +45 deg (N@-45 ...); NaN unknown"
                             : "P(successful transition) per tile toward bands N,NE,E,SE,S,SW,W,NW; NaN unknown";
  meta["TRAVSIM_ROBOT"] = maps.robot;
  meta["TRAVSIM_TILE_M"] = std::to_string(maps.tile_m);
  meta["TRAVSIM_TERRAIN_HEIGHT_M"] = std::to_string(maps.terrain_height_m);
  meta["TRAVSIM_TURN_EXPONENT"] = std::to_string(maps.turn_exponent);
  terrain::GridGeometry geometry = maps.geometry;
  geometry.crs_wkt = terrain::horizontalCrs(geometry.crs_wkt);  // probabilities have no vertical unit
  terrain::writeGeoTiff(path, geometry, bands, meta);
}

// A maps file that lies (P > 1 sent Dijkstra into unbounded allocation and RRT* into a crash; a
// resampled file planned a different path with exit 0) is refused, naming the first bad value.
void checkMaps(const TraversabilityMaps& maps, const std::string& path) {
  std::ostringstream m;
  m << path << ": ";
  if (!(std::isfinite(maps.tile_m) && maps.tile_m > 0 && maps.tile_m <= 1000)) {
    m << "TRAVSIM_TILE_M " << maps.tile_m << " is not a tile size in metres";
    throw MapsError(m.str());
  }
  if (!(std::isfinite(maps.turn_exponent) && maps.turn_exponent >= 1 && maps.turn_exponent <= 1000)) {
    m << "TRAVSIM_TURN_EXPONENT " << maps.turn_exponent << " must be in [1, 1000]";
    throw MapsError(m.str());
  }
  const double cell = maps.geometry.resolution_m;
  if (std::abs(cell - maps.tile_m) > 1e-6 * maps.tile_m) {
    m << "the pixel size " << cell << " m differs from the tile size " << maps.tile_m
      << " m in its metadata (resampled after travsim wrote it?): make the maps again with travsim map";
    throw MapsError(m.str());
  }
  if (maps.hasEntries() && maps.entry_p.size() != static_cast<size_t>(kEntryTurns)) {
    m << maps.entry_p.size() << " sets of entry-turn bands, expected " << kEntryTurns;
    throw MapsError(m.str());
  }
  const auto names = mapsBandNames(maps.hasEntries());
  for (size_t i = 0; i < names.size(); ++i) {
    const terrain::Grid& band = bandAt(maps, i);
    if (band.rows() != maps.geometry.rows || band.cols() != maps.geometry.cols) {
      m << "band " << names[i] << " is " << band.rows() << " x " << band.cols() << " tiles, the maps "
        << maps.geometry.rows << " x " << maps.geometry.cols;
      throw MapsError(m.str());
    }
    for (int r = 0; r < band.rows(); ++r)
      for (int c = 0; c < band.cols(); ++c) {
        const float v = band(r, c);
        if (std::isnan(v) || (v >= 0 && v <= 1)) continue;
        m << "band " << names[i] << ", tile row " << r << " col " << c << ": P(success) " << v
          << " is outside [0, 1] (a probability, or NaN for unknown)";
        throw MapsError(m.str());
      }
  }
}

TraversabilityMaps loadMapsGeoTiff(const std::string& path) {
  if (!std::filesystem::exists(path)) throw MapsError(path + ": no such file");
  GDALAllRegister();
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  if (!ds) throw MapsError(path + ": not a raster");
  const bool entries = ds->GetRasterCount() == terrain::kDirectionCount * (1 + kEntryTurns);
  const auto names = mapsBandNames(entries);
  bool names_ok = ds->GetRasterCount() == static_cast<int>(names.size());
  for (size_t b = 0; names_ok && b < names.size(); ++b)
    names_ok = ds->GetRasterBand(static_cast<int>(b) + 1)->GetDescription() == names[b];
  const char* robot = ds->GetMetadataItem("TRAVSIM_ROBOT");
  const char* tile = ds->GetMetadataItem("TRAVSIM_TILE_M");
  const char* height = ds->GetMetadataItem("TRAVSIM_TERRAIN_HEIGHT_M");
  const char* turn = ds->GetMetadataItem("TRAVSIM_TURN_EXPONENT");  // absent: maps from before entry turns
  TraversabilityMaps maps;
  maps.turn_exponent = turn ? std::atof(turn) : 1.0;
  maps.robot = robot ? robot : "";
  maps.tile_m = tile ? std::atof(tile) : 0;
  maps.terrain_height_m = height ? std::atof(height) : 0;
  GDALClose(ds);
  if (!names_ok || !robot || !tile)
    throw MapsError(path + ": not a travsim maps file (need 8 bands N..NW, or 32 with entry turns N@-45..NW@+45, "
                    "and TRAVSIM_ROBOT / TRAVSIM_TILE_M metadata)");
  if (entries) maps.entry_p.resize(kEntryTurns);
  for (size_t i = 0; i < names.size(); ++i) {
    terrain::RasterLoadOptions opts;
    opts.band = static_cast<int>(i) + 1;
    terrain::Heightmap band = terrain::loadRaster(path, opts);  // NaN where unknown, georeferenced
    if (i == 0) maps.geometry = band.geometry;
    bandAt(maps, i) = std::move(band.elevation_m);
  }
  checkMaps(maps, path);
  return maps;
}

}  // namespace travsim::label
