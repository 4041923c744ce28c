// Heightmap: a regular elevation grid with named extra layers (the grid_map idea over Eigen).
//
// Grid convention, stated once for all of travsim:
//  - Storage is row-major, indexed (row, col). Row 0 is the NORTH edge (as in a north-up GeoTIFF),
//    rows increase southward; columns increase eastward.
//  - The local metric frame has x east (along columns), y north (against rows), z up, and its
//    origin at the grid's south-west CORNER. Cell (row, col) covers
//      x in [col * res, (col + 1) * res),  y in [(rows - 1 - row) * res, (rows - row) * res)
//    and its centre is at x = (col + 0.5) * res, y = (rows - row - 0.5) * res.
//  - Resolution is the square cell edge in metres. Heights are metres (float); NaN = unknown.
//  - The source raster's CRS (WKT) and north-up geotransform are kept so that outputs written back
//    line up in GIS tools; a generated terrain has an empty CRS and geotransform
//    {0, res, 0, rows * res, 0, -res}, i.e. CRS coordinates equal the local frame.
#pragma once

#include "common/errors.h"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace travsim::terrain {

/// Row-major float grid; the storage of every Heightmap layer.
using Grid = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Bad terrain input (unreadable file, degenerate raster, invalid parameter). The message names the
/// input and what is wrong; the CLI maps it to exit code 2.
class TerrainError : public InputError {
 public:
  using InputError::InputError;
};

/// Largest grid any travsim function creates or loads (cells). 10^8 float cells = 400 MB a layer.
inline constexpr std::int64_t kMaxCells = 100'000'000;

/// Size and placement of a grid. See the file comment for the frame.
struct GridGeometry {
  int rows = 0;
  int cols = 0;
  double resolution_m = 0.0;
  /// Well-known text of the source CRS; empty for generated terrains (local frame).
  std::string crs_wkt;
  /// GDAL geotransform of the north-up grid: x = gt[0] + col*gt[1], y = gt[3] + row*gt[5], gt[5] < 0.
  std::array<double, 6> geotransform{0, 1, 0, 0, 0, -1};

  double widthM() const { return cols * resolution_m; }
  double heightM() const { return rows * resolution_m; }
  double cellCenterX(int col) const { return (col + 0.5) * resolution_m; }
  double cellCenterY(int row) const { return (rows - row - 0.5) * resolution_m; }
  /// Local metric (x, y) -> CRS coordinates via the geotransform.
  std::array<double, 2> toCrs(double x_m, double y_m) const;
  /// CRS coordinates -> local metric (x, y).
  std::array<double, 2> fromCrs(double crs_x, double crs_y) const;
  bool sameShape(const GridGeometry& other) const;
};

/// Geometry of a generated grid: local frame, empty CRS. Throws TerrainError on resolution <= 0,
/// sizes < 1 cell or more than kMaxCells.
GridGeometry localGeometry(int rows, int cols, double resolution_m);

/// Elevation plus named float layers of the same shape; immutable once built, shared across threads.
struct Heightmap {
  GridGeometry geometry;
  Grid elevation_m;                   ///< rows x cols, NaN = unknown
  std::map<std::string, Grid> layers; ///< extra layers, same shape as elevation_m
  /// Free-form provenance (generator parameters and seed, source file) written to GeoTIFF metadata.
  std::map<std::string, std::string> metadata;

  int rows() const { return geometry.rows; }
  int cols() const { return geometry.cols; }
  double resolution() const { return geometry.resolution_m; }
  float at(int row, int col) const { return elevation_m(row, col); }
  /// Layer by name; throws std::out_of_range naming the missing layer.
  const Grid& layer(const std::string& name) const;
};

/// Height (m) at local (x, y), bilinear between cell centres (clamped to the outermost centres); NaN
/// outside the grid's extent or where a neighbouring cell is unknown.
/// Inline: footprint planes call it ~200 times each, a whole map's features tens of millions of times.
inline double heightAt(const Heightmap& map, double x, double y) {
  const auto& g = map.geometry;
  if (!(x >= 0 && y >= 0 && x <= g.widthM() && y <= g.heightM())) return std::numeric_limits<double>::quiet_NaN();
  const double fc = std::clamp(x / g.resolution_m - 0.5, 0.0, g.cols - 1.0);
  const double fr = std::clamp(g.rows - y / g.resolution_m - 0.5, 0.0, g.rows - 1.0);
  const int c0 = std::min(static_cast<int>(fc), g.cols - 2), r0 = std::min(static_cast<int>(fr), g.rows - 2);
  const double tc = fc - c0, tr = fr - r0;
  const auto& z = map.elevation_m;
  return (1 - tr) * ((1 - tc) * z(r0, c0) + tc * z(r0, c0 + 1)) + tr * ((1 - tc) * z(r0 + 1, c0) + tc * z(r0 + 1, c0 + 1));
}

/// Summary statistics of the elevation, ignoring NaN cells.
struct HeightStats {
  double min_m = 0, max_m = 0, mean_m = 0;
  double nan_fraction = 0;  ///< unknown cells / all cells
  std::int64_t valid_cells = 0;
};
HeightStats heightStats(const Heightmap& map);

/// Resample to another resolution over the same extent (rounded to whole cells, north-west corner
/// kept). Coarsening averages the input cells by overlap area; refining interpolates bilinearly
/// between cell centres. An output cell touched by any unknown input cell is unknown (NaN): unknown
/// ground is never averaged away. Extra layers are dropped. Throws TerrainError on resolution <= 0 or
/// a result over kMaxCells.
Heightmap resample(const Heightmap& map, double resolution_m);

}  // namespace travsim::terrain
