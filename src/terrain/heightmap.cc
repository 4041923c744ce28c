#include "terrain/heightmap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace travsim::terrain {

std::array<double, 2> GridGeometry::toCrs(double x_m, double y_m) const {
  // Local y is measured from the south edge; the geotransform counts rows from the north edge.
  const double col = x_m / resolution_m;
  const double row = rows - y_m / resolution_m;
  return {geotransform[0] + col * geotransform[1], geotransform[3] + row * geotransform[5]};
}

std::array<double, 2> GridGeometry::fromCrs(double crs_x, double crs_y) const {
  const double col = (crs_x - geotransform[0]) / geotransform[1];
  const double row = (crs_y - geotransform[3]) / geotransform[5];
  return {col * resolution_m, (rows - row) * resolution_m};
}

bool GridGeometry::sameShape(const GridGeometry& other) const {
  return rows == other.rows && cols == other.cols &&
         std::abs(resolution_m - other.resolution_m) <= 1e-9 * resolution_m;
}

GridGeometry localGeometry(int rows, int cols, double resolution_m) {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) {
    std::ostringstream msg;
    msg << "resolution must be a positive number of metres, got " << resolution_m;
    throw TerrainError(msg.str());
  }
  if (rows < 1 || cols < 1) {
    std::ostringstream msg;
    msg << "grid of " << rows << " x " << cols << " cells is empty";
    throw TerrainError(msg.str());
  }
  if (static_cast<std::int64_t>(rows) * cols > kMaxCells) {
    std::ostringstream msg;
    msg << "grid of " << rows << " x " << cols << " cells exceeds the limit of " << kMaxCells
        << " cells";
    throw TerrainError(msg.str());
  }
  GridGeometry g;
  g.rows = rows;
  g.cols = cols;
  g.resolution_m = resolution_m;
  g.geotransform = {0.0, resolution_m, 0.0, rows * resolution_m, 0.0, -resolution_m};
  return g;
}

const Grid& Heightmap::layer(const std::string& name) const {
  auto it = layers.find(name);
  if (it == layers.end()) throw std::out_of_range("no heightmap layer '" + name + "'");
  return it->second;
}

HeightStats heightStats(const Heightmap& map) {
  HeightStats s;
  double sum = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const float* data = map.elevation_m.data();
  const std::int64_t n = map.elevation_m.size();
  for (std::int64_t i = 0; i < n; ++i) {
    const float v = data[i];
    if (std::isnan(v)) continue;
    ++s.valid_cells;
    sum += v;
    lo = std::min<double>(lo, v);
    hi = std::max<double>(hi, v);
  }
  s.nan_fraction = n > 0 ? 1.0 - static_cast<double>(s.valid_cells) / n : 1.0;
  if (s.valid_cells > 0) {
    s.min_m = lo;
    s.max_m = hi;
    s.mean_m = sum / s.valid_cells;
  } else {
    s.min_m = s.max_m = s.mean_m = std::numeric_limits<double>::quiet_NaN();
  }
  return s;
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Area-weighted average of the input cells overlapping each output cell.
Grid coarsen(const Grid& in, double in_res, int out_rows, int out_cols, double out_res) {
  Grid out(out_rows, out_cols);
  const double ratio = out_res / in_res;  // output cell edge in input cells
  for (int r = 0; r < out_rows; ++r) {
    const double r0 = r * ratio, r1 = std::min<double>((r + 1) * ratio, in.rows());
    for (int c = 0; c < out_cols; ++c) {
      const double c0 = c * ratio, c1 = std::min<double>((c + 1) * ratio, in.cols());
      double sum = 0, weight = 0;
      bool unknown = false;
      for (int ir = static_cast<int>(r0); ir < r1 && !unknown; ++ir) {
        const double wr = std::min<double>(ir + 1, r1) - std::max<double>(ir, r0);
        if (wr <= 1e-12) continue;
        for (int ic = static_cast<int>(c0); ic < c1; ++ic) {
          const double wc = std::min<double>(ic + 1, c1) - std::max<double>(ic, c0);
          if (wc <= 1e-12) continue;
          const float v = in(ir, ic);
          if (std::isnan(v)) {
            unknown = true;
            break;
          }
          sum += wr * wc * v;
          weight += wr * wc;
        }
      }
      out(r, c) = (unknown || weight <= 0) ? kNaN : static_cast<float>(sum / weight);
    }
  }
  return out;
}

// Bilinear interpolation between input cell centres; clamped at the borders.
Grid refine(const Grid& in, double in_res, int out_rows, int out_cols, double out_res) {
  Grid out(out_rows, out_cols);
  const int last_r = static_cast<int>(in.rows()) - 1, last_c = static_cast<int>(in.cols()) - 1;
  for (int r = 0; r < out_rows; ++r) {
    const double fr = std::clamp((r + 0.5) * out_res / in_res - 0.5, 0.0, double(last_r));
    const int r0 = std::min(static_cast<int>(fr), std::max(last_r - 1, 0));
    const int r1 = std::min(r0 + 1, last_r);
    const double tr = fr - r0;
    for (int c = 0; c < out_cols; ++c) {
      const double fc = std::clamp((c + 0.5) * out_res / in_res - 0.5, 0.0, double(last_c));
      const int c0 = std::min(static_cast<int>(fc), std::max(last_c - 1, 0));
      const int c1 = std::min(c0 + 1, last_c);
      const double tc = fc - c0;
      const float a = in(r0, c0), b = in(r0, c1), d = in(r1, c0), e = in(r1, c1);
      if (std::isnan(a) || std::isnan(b) || std::isnan(d) || std::isnan(e)) {
        out(r, c) = kNaN;
        continue;
      }
      out(r, c) = static_cast<float>((1 - tr) * ((1 - tc) * a + tc * b) + tr * ((1 - tc) * d + tc * e));
    }
  }
  return out;
}

}  // namespace

Heightmap resample(const Heightmap& map, double resolution_m) {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) {
    std::ostringstream msg;
    msg << "resample: resolution must be a positive number of metres, got " << resolution_m;
    throw TerrainError(msg.str());
  }
  const GridGeometry& g = map.geometry;
  const int rows = std::max(1, static_cast<int>(std::lround(g.heightM() / resolution_m)));
  const int cols = std::max(1, static_cast<int>(std::lround(g.widthM() / resolution_m)));
  if (static_cast<double>(rows) * cols > static_cast<double>(kMaxCells)) {
    std::ostringstream msg;
    msg << "resample to " << resolution_m << " m gives " << rows << " x " << cols
        << " cells, over the limit of " << kMaxCells;
    throw TerrainError(msg.str());
  }
  Heightmap out;
  out.geometry = g;
  out.geometry.rows = rows;
  out.geometry.cols = cols;
  out.geometry.resolution_m = resolution_m;
  // Keep the north-west corner; pixel size in CRS units scales with the metric resolution.
  const double scale = resolution_m / g.resolution_m;
  out.geometry.geotransform[1] = g.geotransform[1] * scale;
  out.geometry.geotransform[5] = g.geotransform[5] * scale;
  out.elevation_m = resolution_m >= g.resolution_m
                        ? coarsen(map.elevation_m, g.resolution_m, rows, cols, resolution_m)
                        : refine(map.elevation_m, g.resolution_m, rows, cols, resolution_m);
  out.metadata = map.metadata;
  std::ostringstream note;
  note << (resolution_m >= g.resolution_m ? "area average" : "bilinear") << " from "
       << g.resolution_m << " m";
  out.metadata["TRAVSIM_RESAMPLED"] = note.str();
  return out;
}

}  // namespace travsim::terrain
