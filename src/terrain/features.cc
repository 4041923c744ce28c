#include "terrain/features.h"

#include "common/parallel.h"

#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

namespace travsim::terrain {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInvSqrt2 = 0.70710678118654752440;

// Tile index of every cell row/col (-1 in the partial strip), for membership tests on hot loops.
std::vector<int> tileIndexOfCells(const std::vector<int>& begin, int tiles, int cells) {
  std::vector<int> index(cells, -1);
  for (int t = 0; t < tiles; ++t)
    for (int i = begin[t]; i < begin[t + 1]; ++i) index[i] = t;
  return index;
}

void checkFootprint(const Footprint& fp) {
  if (!(fp.length_m > 0 && fp.width_m > 0 && std::isfinite(fp.length_m) && std::isfinite(fp.width_m))) {
    std::ostringstream msg;
    msg << "robot footprint must be positive and finite, got " << fp.length_m << " x " << fp.width_m << " m";
    throw TerrainError(msg.str());
  }
}


}  // namespace

bool footprintOverKnownGround(const Heightmap& map, double x_m, double y_m, double yaw_rad, const Footprint& footprint) {
  const GridGeometry& g = map.geometry;
  const double half_l = 0.5 * footprint.length_m, half_w = 0.5 * footprint.width_m;
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const double step = std::max(g.resolution_m, 0.02);
  for (double u = -half_l; u <= half_l + 1e-9; u += step)
    for (double v = -half_w; v <= half_w + 1e-9; v += step) {
      const double px = x_m + c * u - s * v, py = y_m + s * u + c * v;
      const bool inside = px >= 0 && py >= 0 && px <= g.widthM() && py <= g.heightM();
      if (!inside || std::isnan(heightAt(map, px, py))) return false;
    }
  return true;
}

std::optional<FootprintPlane> footprintPlane(const Heightmap& map, double x, double y, double yaw,
                                             const Footprint& footprint) {
  checkFootprint(footprint);
  const double hl = 0.5 * footprint.length_m, hw = 0.5 * footprint.width_m;
  const double c = std::cos(yaw), s = std::sin(yaw);
  // Sums of the normal equations of z = p0 + p1 u + p2 v (u forward, v left).
  double n = 0, su = 0, sv = 0, suu = 0, suv = 0, svv = 0, sh = 0, suh = 0, svh = 0;
  thread_local std::vector<std::array<double, 3>> samples;
  samples.clear();
  // One sample per raster cell (bilinear samples finer than a cell add little to the fit), never finer
  // than 5 cm, at most ~64 along a side, and at least 3 along the shorter side so the plane is defined:
  // a 2 m DEM with 4 m tiles took 97 s at a fixed 5 cm. Every built-in robot on a 5 cm raster keeps the
  // 5 cm grid, so its features are unchanged.
  const double step = std::min(std::max({0.05, map.geometry.resolution_m, std::max(footprint.length_m, footprint.width_m) / 64.0}),
                               0.5 * std::min(footprint.length_m, footprint.width_m));
  for (double u = -hl; u <= hl + 1e-9; u += step)
    for (double v = -hw; v <= hw + 1e-9; v += step) {
      const double h = heightAt(map, x + c * u - s * v, y + s * u + c * v);
      if (std::isnan(h)) continue;
      n += 1, su += u, sv += v, suu += u * u, suv += u * v, svv += v * v;
      sh += h, suh += u * h, svh += v * h;
      samples.push_back({u, v, h});
    }
  Eigen::Matrix3d A;
  A << n, su, sv, su, suu, suv, sv, suv, svv;
  const Eigen::Vector3d b(sh, suh, svh);
  if (samples.size() < 3 || std::abs(A.determinant()) < 1e-12) return std::nullopt;
  const Eigen::Vector3d p = A.ldlt().solve(b);
  double rise = -1e9;
  for (const auto& [u, v, h] : samples) rise = std::max(rise, h - (p[0] + p[1] * u + p[2] * v));
  return FootprintPlane{p[0], std::atan(p[1]), std::atan(p[2]), rise};
}

const char* directionName(Direction d) {
  static const char* const names[] = {"N", "NE", "E", "SE", "S", "SW", "W", "NW"};
  return names[static_cast<int>(d)];
}

Direction parseDirection(const std::string& name) {
  std::string upper = name;
  for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  for (Direction d : kDirections)
    if (upper == directionName(d)) return d;
  throw TerrainError("unknown direction '" + name + "' (valid: N, NE, E, SE, S, SW, W, NW)");
}

std::array<int, 2> directionOffset(Direction d) {
  static const std::array<int, 2> offsets[] = {{-1, 0}, {-1, 1}, {0, 1},  {1, 1},
                                               {1, 0},  {1, -1}, {0, -1}, {-1, -1}};
  return offsets[static_cast<int>(d)];
}

std::array<double, 2> directionVector(Direction d) {
  const auto off = directionOffset(d);
  const double dx = off[1], dy = -off[0];
  const double scale = (dx != 0 && dy != 0) ? kInvSqrt2 : 1.0;
  return {dx * scale, dy * scale};
}

int turnSteps(Direction from, Direction to) {
  const int a = static_cast<int>(from), b = static_cast<int>(to);
  return std::min((b - a + 8) % 8, (a - b + 8) % 8);
}

int entryTurnSteps(Direction incoming, Direction outgoing) {
  // Directions are numbered clockwise, headings counter-clockwise.
  const int s = (static_cast<int>(outgoing) - static_cast<int>(incoming) + 8) % 8;
  return s > 4 ? s - 8 : s;
}

double directionYawRad(Direction d) {
  const auto v = directionVector(d);
  return std::atan2(v[1], v[0]);
}

TileGrid makeTileGrid(const GridGeometry& geometry, double tile_m) {
  const double res = geometry.resolution_m;
  std::ostringstream msg;
  if (!(tile_m > 0) || !std::isfinite(tile_m)) {
    msg << "tile size must be a positive number of metres, got " << tile_m;
    throw TerrainError(msg.str());
  }
  if (tile_m < 2 * res - 1e-12) {
    msg << "tile of " << tile_m << " m spans fewer than 2 cells of " << res
        << " m; no plane can be fitted: use --tile-m " << 2 * res << " or larger, or resample the terrain finer "
        << "(terrain convert --resolution-m " << 0.5 * tile_m << ")";
    throw TerrainError(msg.str());
  }
  TileGrid grid;
  grid.tile_m = tile_m;
  grid.terrain_height_m = geometry.heightM();
  grid.rows = static_cast<int>(std::floor(geometry.heightM() / tile_m + 1e-9));
  grid.cols = static_cast<int>(std::floor(geometry.widthM() / tile_m + 1e-9));
  if (grid.rows < 1 || grid.cols < 1) {
    msg << "tile of " << tile_m << " m is larger than the terrain (" << geometry.widthM() << " x "
        << geometry.heightM() << " m)";
    throw TerrainError(msg.str());
  }
  // First cell whose centre lies at or beyond the tile edge t * tile_m (from the north/west edge).
  auto firstCell = [&](int t, int cells) {
    const double edge_cells = t * tile_m / res - 0.5;
    return std::clamp(static_cast<int>(std::ceil(edge_cells - 1e-9)), 0, cells);
  };
  for (int t = 0; t <= grid.rows; ++t) grid.row_begin.push_back(firstCell(t, geometry.rows));
  for (int t = 0; t <= grid.cols; ++t) grid.col_begin.push_back(firstCell(t, geometry.cols));
  return grid;
}

std::vector<TileStats> computeTileStats(const Heightmap& map, const TileGrid& grid) {
  std::vector<TileStats> out(static_cast<size_t>(grid.rows) * grid.cols);
  const GridGeometry& g = map.geometry;
  for (int tr = 0; tr < grid.rows; ++tr) {
    for (int tc = 0; tc < grid.cols; ++tc) {
      TileStats& s = out[static_cast<size_t>(tr) * grid.cols + tc];
      const int r0 = grid.row_begin[tr], r1 = grid.row_begin[tr + 1];
      const int c0 = grid.col_begin[tc], c1 = grid.col_begin[tc + 1];
      const double cx = grid.centerX(tc), cy = grid.centerY(tr);
      // Normal equations of z = a x + b y + c in coordinates centred on the tile.
      double sxx = 0, sxy = 0, syy = 0, sx = 0, sy = 0, sxz = 0, syz = 0, sz = 0;
      double zmax = -std::numeric_limits<double>::infinity();
      int n = 0, unknown = 0;
      for (int r = r0; r < r1; ++r) {
        const double y = g.cellCenterY(r) - cy;
        for (int c = c0; c < c1; ++c) {
          const double z = map.elevation_m(r, c);
          if (std::isnan(z)) {
            ++unknown;
            continue;
          }
          const double x = g.cellCenterX(c) - cx;
          sxx += x * x, sxy += x * y, syy += y * y, sx += x, sy += y;
          sxz += x * z, syz += y * z, sz += z;
          zmax = std::max(zmax, z);
          ++n;
        }
      }
      const int total = n + unknown;
      s.nan_fraction = total > 0 ? static_cast<double>(unknown) / total : 1.0;
      s.valid = unknown == 0 && n >= 3;
      if (!s.valid) {
        s.mean_m = s.max_m = s.grad_x = s.grad_y = s.roughness_m = kNaN;
        continue;
      }
      Eigen::Matrix3d A;
      A << sxx, sxy, sx, sxy, syy, sy, sx, sy, n;
      const Eigen::Vector3d coef = A.ldlt().solve(Eigen::Vector3d(sxz, syz, sz));
      s.grad_x = coef[0];
      s.grad_y = coef[1];
      s.mean_m = sz / n;
      s.max_m = zmax;
      const double inv_norm = 1.0 / std::sqrt(1.0 + coef[0] * coef[0] + coef[1] * coef[1]);
      double dist = 0;
      for (int r = r0; r < r1; ++r) {
        const double y = g.cellCenterY(r) - cy;
        for (int c = c0; c < c1; ++c) {
          const double x = g.cellCenterX(c) - cx;
          dist += std::abs(map.elevation_m(r, c) - (coef[0] * x + coef[1] * y + coef[2]));
        }
      }
      s.roughness_m = dist * inv_norm / n;
    }
  }
  return out;
}

const std::vector<std::string>& featureNames() {
  static const std::vector<std::string> names{"height_diff_m",   "slope_rad",       "roughness_m",
                                              "max_height_m",    "max_step_m",      "nan_fraction",
                                              "corridor_step_m", "corridor_rise_m", "corridor_dip_m",
                                              "cross_slope_rad", "start_tilt_rad",  "target_tilt_rad",
                                              "footprint_start_pitch_rad",  "footprint_start_roll_rad",
                                              "footprint_start_rise_m",     "footprint_target_pitch_rad",
                                              "footprint_target_roll_rad",  "footprint_target_rise_m",
                                              "footprint_path_pitch_rad",   "footprint_path_roll_rad",
                                              "footprint_path_rise_m",
                                              "entry_m45_pitch_rad", "entry_m45_roll_rad", "entry_m45_rise_m",
                                              "entry_0_pitch_rad",   "entry_0_roll_rad",   "entry_0_rise_m",
                                              "entry_p45_pitch_rad", "entry_p45_roll_rad", "entry_p45_rise_m"};
  return names;
}

std::vector<double> TransitionFeatures::values() const {
  return {height_diff_m, slope_rad,       roughness_m,     max_height_m,  max_step_m,
          nan_fraction,  corridor_step_m, corridor_rise_m, corridor_dip_m, cross_slope_rad,
          start_tilt_rad, target_tilt_rad,
          footprint_start_pitch_rad,  footprint_start_roll_rad,  footprint_start_rise_m,
          footprint_target_pitch_rad, footprint_target_roll_rad, footprint_target_rise_m,
          footprint_path_pitch_rad,   footprint_path_roll_rad,   footprint_path_rise_m,
          entry[0].pitch_rad, entry[0].roll_rad, entry[0].rise_m,
          entry[1].pitch_rad, entry[1].roll_rad, entry[1].rise_m,
          entry[2].pitch_rad, entry[2].roll_rad, entry[2].rise_m};
}

namespace {

// max |z_p - z_q| over cells p, q of tiles A and B with q = p + offset.
double maxStep(const Heightmap& map, const TileGrid& grid, const std::vector<int>& row_tile,
               const std::vector<int>& col_tile, int ar, int ac, int br, int bc, int dr, int dc) {
  double best = 0;
  const int rows = map.rows(), cols = map.cols();
  auto inAB = [&](int r, int c) {
    if (r < 0 || c < 0 || r >= rows || c >= cols) return false;
    const int tr = row_tile[r], tc = col_tile[c];
    return (tr == ar && tc == ac) || (tr == br && tc == bc);
  };
  for (const auto& [tr, tc] : {std::pair{ar, ac}, std::pair{br, bc}}) {
    for (int r = grid.row_begin[tr]; r < grid.row_begin[tr + 1]; ++r)
      for (int c = grid.col_begin[tc]; c < grid.col_begin[tc + 1]; ++c) {
        const int qr = r + dr, qc = c + dc;
        if (!inAB(qr, qc)) continue;
        best = std::max<double>(best, std::abs(map.elevation_m(qr, qc) - map.elevation_m(r, c)));
      }
  }
  return best;
}

// Step, rise and dip along the strip between the two tile centres (see the header).
void corridor(const Heightmap& map, const TileGrid& grid, const TileStats& a, const TileStats& b, int row, int col,
              int nrow, int ncol, Direction dir, TransitionFeatures& f) {
  const GridGeometry& g = map.geometry;
  const auto u = directionVector(dir);
  const auto off = directionOffset(dir);
  const double ax = grid.centerX(col), ay = grid.centerY(row);
  const double length = std::hypot(grid.centerX(ncol) - ax, grid.centerY(nrow) - ay);
  const double half_width = 0.5 * grid.tile_m;
  const int r0 = grid.row_begin[std::min(row, nrow)], r1 = grid.row_begin[std::max(row, nrow) + 1];
  const int c0 = grid.col_begin[std::min(col, ncol)], c1 = grid.col_begin[std::max(col, ncol) + 1];
  auto inside = [&](int r, int c) {
    if (r < r0 || r >= r1 || c < c0 || c >= c1) return false;
    const double dx = g.cellCenterX(c) - ax, dy = g.cellCenterY(r) - ay;
    const double t = dx * u[0] + dy * u[1], s = -dx * u[1] + dy * u[0];
    return t >= -1e-9 && t <= length + 1e-9 && std::abs(s) <= half_width + 1e-9;
  };
  double step = 0, hi = -std::numeric_limits<double>::infinity(), lo = -hi;
  for (int r = r0; r < r1; ++r)
    for (int c = c0; c < c1; ++c) {
      if (!inside(r, c)) continue;
      const double z = map.elevation_m(r, c);
      if (std::isnan(z)) continue;
      hi = std::max(hi, z), lo = std::min(lo, z);
      if (inside(r + off[0], c + off[1])) {
        const double q = map.elevation_m(r + off[0], c + off[1]);
        if (!std::isnan(q)) step = std::max(step, std::abs(q - z));
      }
    }
  f.corridor_step_m = step;
  f.corridor_rise_m = hi - a.mean_m;
  f.corridor_dip_m = std::min(a.mean_m, b.mean_m) - lo;
}

// Footprint planes around tile centres. For a whole map each (tile, pose) is fitted once, up front and on
// several threads: the target plane of (A, dir) is the start plane of (B, dir), and an entry's poses
// are shared by the transitions whose approach heading is the same.
class CentrePlanes {
 public:
  enum Pose { kCentre, kMidTurn, kBehind, kPoses };  // kMidTurn: heading d + 22.5 deg (ccw); kBehind: where an approach trial facing d starts
  CentrePlanes(const Heightmap& map, const TileGrid& grid, const Footprint& fp, bool cache)
      : map_(map), grid_(grid), fp_(fp), any_unknown_(map.elevation_m.array().isNaN().any()) {
    if (!cache) return;
    planes_.resize(static_cast<size_t>(grid.rows) * grid.cols * kDirectionCount * kPoses);
    parallelFor(grid.rows, defaultThreads(), [&](int, std::int64_t r) {  // each row fills only its own slots
      for (int c = 0; c < grid.cols; ++c)
        for (Direction d : kDirections)
          for (int pose = 0; pose < kPoses; ++pose) planes_[index(r, c, d, pose)] = fit(r, c, d, pose);
    });
  }
  std::optional<FootprintPlane> at(int row, int col, Direction d, int pose = kCentre) const {
    return planes_.empty() ? fit(row, col, d, pose) : planes_[index(row, col, d, pose)];
  }
  const Heightmap& map() const { return map_; }
  const Footprint& footprint() const { return fp_; }

 private:
  size_t index(int row, int col, Direction d, int pose) const {
    return ((static_cast<size_t>(row) * grid_.cols + col) * kDirectionCount + static_cast<int>(d)) * kPoses + pose;
  }
  std::optional<FootprintPlane> fit(int row, int col, Direction d, int pose) const {
    const double x = grid_.centerX(col), y = grid_.centerY(row), yaw = directionYawRad(d);
    if (pose == kMidTurn) return footprintPlane(map_, x, y, yaw + M_PI / 8, fp_);
    if (pose == kBehind) {
      const double bx = x - kEntryApproachM * std::cos(yaw), by = y - kEntryApproachM * std::sin(yaw);
      if (!footprintOverKnownGround(bx, by, yaw)) return std::nullopt;
      return footprintPlane(map_, bx, by, yaw, fp_);
    }
    return footprintPlane(map_, x, y, yaw, fp_);
  }
  // Where an approach trial can start (else it starts at the centre). On a map without unknown cells
  // only the terrain's edge can refuse a footprint, and a rectangle lies inside when its corners do.
  bool footprintOverKnownGround(double x, double y, double yaw) const {
    if (any_unknown_) return terrain::footprintOverKnownGround(map_, x, y, yaw, fp_);
    const GridGeometry& g = map_.geometry;
    const double c = std::cos(yaw), s = std::sin(yaw);
    for (double u : {-0.5, 0.5})
      for (double v : {-0.5, 0.5}) {
        const double px = x + c * u * fp_.length_m - s * v * fp_.width_m, py = y + s * u * fp_.length_m + c * v * fp_.width_m;
        if (px < 0 || py < 0 || px > g.widthM() || py > g.heightM()) return false;
      }
    return true;
  }
  const Heightmap& map_;
  const TileGrid& grid_;
  Footprint fp_;
  bool any_unknown_ = false;
  std::vector<std::optional<FootprintPlane>> planes_;
};

void footprintFeatures(const TileGrid& grid, const CentrePlanes& planes, int row, int col, int nrow, int ncol,
                       Direction dir, TransitionFeatures& f) {
  auto put = [](const std::optional<FootprintPlane>& p, double& pitch, double& roll, double& rise) {
    pitch = p ? p->along_rad : kNaN;
    roll = p ? std::abs(p->across_rad) : kNaN;
    rise = p ? p->max_rise_m : kNaN;
  };
  put(planes.at(row, col, dir), f.footprint_start_pitch_rad, f.footprint_start_roll_rad, f.footprint_start_rise_m);
  put(planes.at(nrow, ncol, dir), f.footprint_target_pitch_rad, f.footprint_target_roll_rad,
      f.footprint_target_rise_m);
  const double ax = grid.centerX(col), ay = grid.centerY(row), bx = grid.centerX(ncol), by = grid.centerY(nrow);
  double pitch = 0, roll = 0, rise = -std::numeric_limits<double>::infinity();
  for (double t : {0.25, 0.5, 0.75}) {
    const auto p = footprintPlane(planes.map(), ax + t * (bx - ax), ay + t * (by - ay), directionYawRad(dir),
                                  planes.footprint());
    if (!p) {
      pitch = roll = rise = kNaN;
      break;
    }
    pitch = std::max(pitch, std::abs(p->along_rad));
    roll = std::max(roll, std::abs(p->across_rad));
    rise = std::max(rise, p->max_rise_m);
  }
  f.footprint_path_pitch_rad = pitch, f.footprint_path_roll_rad = roll, f.footprint_path_rise_m = rise;
}

// Directions are listed clockwise (N, NE, E, ...): the one 45 deg counter-clockwise of d, k times.
Direction turnedCcw(Direction d, int k) {
  return static_cast<Direction>(((static_cast<int>(d) - k) % kDirectionCount + kDirectionCount) % kDirectionCount);
}

void entryFeatures(const CentrePlanes& planes, int row, int col, Direction dir, TransitionFeatures& f) {
  for (size_t i = 0; i < kEntryTurnSteps.size(); ++i) {
    const int steps = kEntryTurnSteps[i];
    const Direction approach = turnedCcw(dir, steps);  // the approach heading: dir + steps x 45 deg
    auto start = planes.at(row, col, approach, CentrePlanes::kBehind);
    if (!start) start = planes.at(row, col, dir);  // the trial's fallback: at the centre facing dir
    // Half way through the turn: dir + 22.5 deg is the mid-turn pose of dir, dir - 22.5 deg that of
    // the direction 45 deg clockwise.
    const auto mid = steps == 0 ? planes.at(row, col, dir)
                                : planes.at(row, col, steps > 0 ? dir : turnedCcw(dir, -1), CentrePlanes::kMidTurn);
    TransitionFeatures::EntryGround& e = f.entry[i];
    if (!start || !mid) {
      e.pitch_rad = e.roll_rad = e.rise_m = kNaN;
      continue;
    }
    e.pitch_rad = start->along_rad;
    e.roll_rad = std::max(std::abs(start->across_rad), std::abs(mid->across_rad));
    e.rise_m = std::max(start->max_rise_m, mid->max_rise_m);
  }
}

TransitionFeatures combine(const Heightmap& map, const TileGrid& grid,
                           const std::vector<TileStats>& stats, const std::vector<int>& row_tile,
                           const std::vector<int>& col_tile, const CentrePlanes& planes, int row, int col,
                           Direction dir) {
  const auto off = directionOffset(dir);
  const int nrow = row + off[0], ncol = col + off[1];
  if (!grid.contains(row, col) || !grid.contains(nrow, ncol)) {
    std::ostringstream msg;
    msg << "transition from tile (" << row << ", " << col << ") " << directionName(dir)
        << " leaves the " << grid.rows << " x " << grid.cols << " tile grid";
    throw TerrainError(msg.str());
  }
  const TileStats& a = stats[static_cast<size_t>(row) * grid.cols + col];
  const TileStats& b = stats[static_cast<size_t>(nrow) * grid.cols + ncol];
  TransitionFeatures f;
  f.row = row;
  f.col = col;
  f.dir = dir;
  f.nan_fraction = 0.5 * (a.nan_fraction + b.nan_fraction);
  f.valid = a.valid && b.valid;
  if (!f.valid) {
    f.height_diff_m = f.slope_rad = f.roughness_m = f.max_height_m = f.max_step_m = kNaN;
    f.corridor_step_m = f.corridor_rise_m = f.corridor_dip_m = f.cross_slope_rad = kNaN;
    f.start_tilt_rad = f.target_tilt_rad = kNaN;
    f.footprint_start_pitch_rad = f.footprint_start_roll_rad = f.footprint_start_rise_m = kNaN;
    f.footprint_target_pitch_rad = f.footprint_target_roll_rad = f.footprint_target_rise_m = kNaN;
    f.footprint_path_pitch_rad = f.footprint_path_roll_rad = f.footprint_path_rise_m = kNaN;
    for (auto& e : f.entry) e.pitch_rad = e.roll_rad = e.rise_m = kNaN;
    return f;
  }
  const auto u = directionVector(dir);
  f.height_diff_m = b.mean_m - a.mean_m;
  f.slope_rad = std::atan(0.5 * ((a.grad_x + b.grad_x) * u[0] + (a.grad_y + b.grad_y) * u[1]));
  f.cross_slope_rad = std::abs(std::atan(0.5 * (-(a.grad_x + b.grad_x) * u[1] + (a.grad_y + b.grad_y) * u[0])));
  f.start_tilt_rad = std::atan(std::hypot(a.grad_x, a.grad_y));
  f.target_tilt_rad = std::atan(std::hypot(b.grad_x, b.grad_y));
  f.roughness_m = 0.5 * (a.roughness_m + b.roughness_m);
  f.max_height_m = std::max(a.max_m, b.max_m) - a.mean_m;
  f.max_step_m = maxStep(map, grid, row_tile, col_tile, row, col, nrow, ncol, off[0], off[1]);
  corridor(map, grid, a, b, row, col, nrow, ncol, dir, f);
  footprintFeatures(grid, planes, row, col, nrow, ncol, dir, f);
  entryFeatures(planes, row, col, dir, f);
  return f;
}

}  // namespace

TransitionFeatures transitionFeatures(const Heightmap& map, const TileGrid& grid,
                                      const std::vector<TileStats>& stats, int row, int col,
                                      Direction dir, const Footprint& footprint) {
  checkFootprint(footprint);
  const auto row_tile = tileIndexOfCells(grid.row_begin, grid.rows, map.rows());
  const auto col_tile = tileIndexOfCells(grid.col_begin, grid.cols, map.cols());
  const CentrePlanes planes(map, grid, footprint, false);
  return combine(map, grid, stats, row_tile, col_tile, planes, row, col, dir);
}

std::vector<TransitionFeatures> computeAllTransitionFeatures(const Heightmap& map, double tile_m,
                                                             const Footprint& footprint) {
  checkFootprint(footprint);
  const TileGrid grid = makeTileGrid(map.geometry, tile_m);
  const CentrePlanes planes(map, grid, footprint, true);
  const std::vector<TileStats> stats = computeTileStats(map, grid);
  const auto row_tile = tileIndexOfCells(grid.row_begin, grid.rows, map.rows());
  const auto col_tile = tileIndexOfCells(grid.col_begin, grid.cols, map.cols());
  // Every tile row writes only its own slot: the result does not depend on the thread count.
  std::vector<std::vector<TransitionFeatures>> by_row(grid.rows);
  parallelFor(grid.rows, defaultThreads(), [&](int, std::int64_t r) {
    by_row[r].reserve(static_cast<size_t>(grid.cols) * kDirectionCount);
    for (int c = 0; c < grid.cols; ++c)
      for (Direction d : kDirections) {
        const auto off = directionOffset(d);
        if (!grid.contains(r + off[0], c + off[1])) continue;
        by_row[r].push_back(combine(map, grid, stats, row_tile, col_tile, planes, r, c, d));
      }
  });
  std::vector<TransitionFeatures> out;
  out.reserve(static_cast<size_t>(grid.rows) * grid.cols * kDirectionCount);
  for (auto& row : by_row) out.insert(out.end(), row.begin(), row.end());
  return out;
}

void writeFeaturesCsv(const std::string& path, const TileGrid& grid,
                      const std::vector<TransitionFeatures>& features) {
  std::string out = "row,col,dir";
  for (const std::string& name : featureNames()) out += "," + name;
  out += ",valid,x_m,y_m\n";
  out.reserve(out.size() + features.size() * 96);
  char buf[64];
  auto num = [&](double v) {
    if (std::isnan(v)) {
      out += ",nan";
    } else {
      std::snprintf(buf, sizeof buf, ",%.6g", v);
      out += buf;
    }
  };
  for (const TransitionFeatures& f : features) {
    out += std::to_string(f.row) + "," + std::to_string(f.col) + "," + directionName(f.dir);
    for (double v : f.values()) num(v);
    out += f.valid ? ",1" : ",0";
    std::snprintf(buf, sizeof buf, ",%.4f,%.4f\n", grid.centerX(f.col), grid.centerY(f.row));
    out += buf;
  }
  writeFileAtomically(path, out);
}

}  // namespace travsim::terrain
