// Raster input and output through GDAL.
#pragma once

#include "terrain/heightmap.h"

#include <optional>
#include <string>
#include <vector>

namespace travsim::terrain {

struct RasterLoadOptions {
  int band = 1;  ///< 1-based band to read as elevation
  /// Declares a nodata value the file does not declare (e.g. -9999 inside the data).
  std::optional<double> nodata;
  /// Metres per raw unit; required for PNG (16-bit grayscale heightmaps), optional elsewhere.
  std::optional<double> height_scale_m;
  double height_offset_m = 0.0;  ///< added after scaling
  /// Cell size for rasters without a geotransform (PNG); ignored when the file has one.
  std::optional<double> resolution_m;
  /// Larger rasters are refused before any height is read (the service sets its upload limit here).
  std::int64_t max_cells = kMaxCells;
};

/// Reads the elevation band of any raster GDAL reads (GeoTIFF, ESRI ASCII grid, 16-bit PNG, ...).
///
/// Declared nodata and NaN become NaN. South-up rasters are flipped to north-up. Throws TerrainError
/// (naming the file) when the file is missing, not a file, unreadable, not a raster, truncated, has a
/// rotated geotransform or non-square pixels, a geographic (degree) CRS, fewer than 3 x 3 cells, more
/// than kMaxCells cells, no valid height, an infinite height, or a value that looks like an undeclared
/// nodata sentinel (exactly -9999, -99999, -32768 or -32767, or outside [-11 km, 9 km] once scaled:
/// pass `nodata`).
Heightmap loadRaster(const std::string& path, const RasterLoadOptions& options = {});

/// One band of a raster to write.
struct RasterBand {
  std::string name;  ///< band description (e.g. "elevation_m", "N")
  const Grid* data = nullptr;
};

/// Writes a Float32 GeoTIFF (one band per entry, NaN as nodata) with the geometry's CRS and
/// geotransform, and `metadata` as dataset metadata items. The file is written to a temporary name
/// and renamed, so a failed write never leaves a partial file under `path`. Throws TerrainError.
void writeGeoTiff(const std::string& path, const GridGeometry& geometry,
                  const std::vector<RasterBand>& bands,
                  const std::map<std::string, std::string>& metadata = {});

/// Writes the heightmap's elevation (band 1) and its extra layers (following bands, by name).
void writeHeightmap(const std::string& path, const Heightmap& map);

/// Human-readable name of a CRS given as WKT ("local" when empty).
std::string crsName(const std::string& crs_wkt);

/// The horizontal part of a compound (projected + vertical) CRS as WKT; other CRSs unchanged. For
/// rasters whose values are not heights (labels, maps): they must not claim a vertical unit.
std::string horizontalCrs(const std::string& crs_wkt);

}  // namespace travsim::terrain
