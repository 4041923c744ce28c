// Tiles and the features of a transition between neighbouring tiles.
//
// Tiling: square tiles of `tile_m` anchored at the grid's north-west corner, so tile (0, 0) is the
// north-west tile and tile rows/cols run like raster rows/cols. A cell belongs to the tile its centre
// falls in; a partial strip at the south or east edge that cannot hold a whole tile is left out.
// Tile (row, col) has its centre at x = (col + 0.5) * tile_m, y = H - (row + 0.5) * tile_m, with H the
// terrain's extent along y (local frame, see heightmap.h).
//
// Per tile, a least-squares plane z = a*x + b*y + c is fitted to its cells (x, y in metres relative to
// the tile centre). For a transition from tile A to its neighbour B in direction u (unit vector in the
// x-y plane; N = +y, E = +x, diagonals at 45°):
//   height_diff_m = mean(z_B) - mean(z_A)                          (signed, uphill positive)
//   slope_rad     = atan( 0.5 * (grad_A + grad_B) · u )            (signed slope along the motion)
//   roughness_m   = 0.5 * (rough_A + rough_B), where rough_T is the mean point-to-plane distance
//                   |z - (a x + b y + c)| / sqrt(1 + a² + b²) over the cells of tile T
//   max_height_m  = max(z over A ∪ B) - mean(z_A)                  (highest point ahead, from A)
// Extras:
//   max_step_m    = max |z_p - z_q| over cells p, q of A ∪ B adjacent along u (an edge the robot meets)
//   nan_fraction  = unknown cells / cells of A ∪ B
// Corridor extras — the strip the robot actually drives over: cells whose centre lies between A's
// and B's centres along u and within tile_m / 2 of that line (for diagonals it crosses the two
// other tiles of the 2 x 2 block):
//   corridor_step_m = max |z_p - z_q| over corridor cells p, q adjacent along u
//   corridor_rise_m = max z(corridor) - mean(z_A)            (highest point on the way)
//   corridor_dip_m  = min(mean z_A, mean z_B) - min z(corridor)   (depth of a dip or ditch on the way)
//   cross_slope_rad = |atan( 0.5 * (grad_A + grad_B) · v )|, v = u turned 90° left (side slope: roll)
//   start_tilt_rad  = atan |grad_A|, target_tilt_rad = atan |grad_B|  (steepest slope of each tile's
//                     plane, whatever the direction: where a placed robot can roll over before it moves)
// Footprint extras — the ground under the robot itself, which is larger than a tile (asguard 0.90 m on
// 0.65 m tiles) and rests partly on tiles the per-tile features do not see. footprintPlane() fits a
// least-squares plane to the heights under the robot's footprint rectangle (samples every raster cell,
// at least 5 cm apart, at most ~64 and at least 3 along a side; length along the heading u) at a centre, heading u:
//   footprint_start_{pitch,roll}_rad, footprint_start_rise_m     at A's centre
//   footprint_target_{pitch,roll}_rad, footprint_target_rise_m   at B's centre
//   footprint_path_{pitch,roll}_rad, footprint_path_rise_m       the largest |pitch|, |roll|, rise of the
//                                                                footprints at 1/4, 1/2, 3/4 of the way
// pitch = atan(plane's rise per m along u) (uphill positive; |pitch| on the path), roll = |atan(rise per m
// across u)|, rise = how far the ground rises above the plane at most (a rock or edge under the robot).
// Entry extras — the ground a path's entry into A crosses, for an approach heading of u turned by
// k x 45 deg, k = -1, 0, +1 (kEntryTurnSteps; the approach trial's turn, sim::TrialSpec): the footprint
// where an approach trial starts (kEntryApproachM behind A's centre along that heading, facing along
// it; at A's centre facing u where that footprint is not over known ground, as the trial does) and the
// footprint at A's centre half way through the turn (heading u turned by k x 22.5 deg):
//   entry_{m45,0,p45}_pitch_rad   the start footprint's pitch along the approach heading (signed)
//   entry_{m45,0,p45}_roll_rad    the larger |roll| of the two footprints
//   entry_{m45,0,p45}_rise_m      the larger rise of the two
// The corridor and footprint features see only the straight strip from A to B; the demo's tradr map
// rated entries at +-45 deg 0.93-0.995 that failed as trials (a downhill start, a rock beside A).
// The footprint features depend on the robot's footprint (a Footprint argument), the others do not.
// A transition touching a tile with any unknown cell is invalid: its features are NaN, valid = false.
#pragma once

#include "common/files.h"  // writeFileAtomically, used with the writers below

#include "terrain/heightmap.h"

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace travsim::terrain {

/// The 8 directions of motion, in this order everywhere (files, bands, loops). N = +y (north).
enum class Direction { N, NE, E, SE, S, SW, W, NW };
inline constexpr int kDirectionCount = 8;
inline constexpr std::array<Direction, kDirectionCount> kDirections{
    Direction::N, Direction::NE, Direction::E, Direction::SE,
    Direction::S, Direction::SW, Direction::W, Direction::NW};

const char* directionName(Direction d);
/// Accepts N, NE, ... (any case); throws TerrainError listing the valid names.
Direction parseDirection(const std::string& name);
/// Tile (row, col) offset of the neighbour: N is (-1, 0) because row 0 is the north edge.
std::array<int, 2> directionOffset(Direction d);
/// Unit vector (x east, y north) of the motion.
std::array<double, 2> directionVector(Direction d);
/// Heading of the motion in radians, counter-clockwise from +x (E = 0, N = pi/2).
double directionYawRad(Direction d);
/// The 45 deg steps that turn heading `from` into `to`, either way round (0..4).
int turnSteps(Direction from, Direction to);
/// The turn from heading `incoming` onto `outgoing` as an approach trial's turn (sim::TrialSpec::
/// approach_turn_rad = incoming's heading - outgoing's), in 45 deg steps, -3..4: +1 when the robot comes
/// in 45 deg counter-clockwise of where it goes on.
int entryTurnSteps(Direction incoming, Direction outgoing);

/// How a grid is cut into tiles. Build with makeTileGrid.
/// A tile's row and column (row 0 north).
struct TileIndex {
  int row = 0, col = 0;
  bool operator==(const TileIndex& o) const { return row == o.row && col == o.col; }
};

/// Where the tiles are in the terrain's local frame: what a tile grid and a maps file share (the
/// planners see only this; campaigns and features also need the cells, TileGrid).
struct TileFrame {
  double tile_m = 0.65;
  int rows = 0, cols = 0;       ///< whole tiles
  double terrain_height_m = 0;  ///< extent along y, to place tile centres
  double centerX(int col) const { return (col + 0.5) * tile_m; }
  double centerY(int row) const { return terrain_height_m - (row + 0.5) * tile_m; }
  bool contains(int row, int col) const { return row >= 0 && col >= 0 && row < rows && col < cols; }
  bool contains(TileIndex t) const { return contains(t.row, t.col); }
  /// The tile holding (x, y); row/col may fall outside the grid.
  TileIndex tileAt(double x_m, double y_m) const {
    return {static_cast<int>(std::floor((terrain_height_m - y_m) / tile_m)), static_cast<int>(std::floor(x_m / tile_m))};
  }
};

struct TileGrid : TileFrame {
  std::vector<int> row_begin, col_begin;  ///< first cell of each tile row / col (size rows+1 / cols+1)
};

/// Throws TerrainError when tile_m <= 0, spans fewer than 2 cells, or exceeds the terrain.
TileGrid makeTileGrid(const GridGeometry& geometry, double tile_m);

/// The rectangle a robot covers on the ground: length along its heading, width across (m).
struct Footprint {
  double length_m = 0, width_m = 0;
};

/// Least-squares plane of the ground under a footprint centred at (x, y) with heading yaw (rad, from
/// +x counter-clockwise), from heights sampled every 5 cm over the rectangle (unknown or outside
/// samples skipped).
struct FootprintPlane {
  double height_m = 0;      ///< the plane's height at (x, y)
  double along_rad = 0;     ///< atan(rise per m along the heading): uphill ahead is positive
  double across_rad = 0;    ///< atan(rise per m to the left of the heading)
  double max_rise_m = 0;    ///< highest ground above the plane (negative when none is above it)
};
/// Empty where fewer than 3 samples are known. Throws TerrainError on a non-positive footprint.
std::optional<FootprintPlane> footprintPlane(const Heightmap& map, double x_m, double y_m, double yaw_rad,
                                             const Footprint& footprint);

/// Whether a robot of `footprint` centred at (x, y) with heading yaw can stand there: every sample of
/// the rectangle (every raster cell, at least 2 cm apart) inside the terrain and over known ground.
/// Where a trial can be placed (sim) and where an approach trial's start footprint is (entry features).
bool footprintOverKnownGround(const Heightmap& map, double x_m, double y_m, double yaw_rad, const Footprint& footprint);

/// Fitted plane and statistics of one tile.
struct TileStats {
  bool valid = false;       ///< no unknown cell
  double nan_fraction = 0;
  double mean_m = 0, max_m = 0;
  double grad_x = 0, grad_y = 0;  ///< plane slope dz/dx, dz/dy (m/m)
  double roughness_m = 0;         ///< mean point-to-plane distance
};

/// Stats of every tile, row-major (index row * grid.cols + col).
std::vector<TileStats> computeTileStats(const Heightmap& map, const TileGrid& grid);

/// The entry turns that have entry features, in 45 deg steps (the approach trial's turn), and how far
/// behind A's centre an approach trial starts (the pipeline's and the dataset's approach_m).
inline constexpr std::array<int, 3> kEntryTurnSteps{-1, 0, 1};
inline constexpr double kEntryApproachM = 0.3;
/// Index into kEntryTurnSteps of an entry turn of `steps` x 45 deg; -1 when no trial measures it.
inline int entryTurnIndex(int steps) {
  return steps >= kEntryTurnSteps.front() && steps <= kEntryTurnSteps.back() ? steps - kEntryTurnSteps.front() : -1;
}

/// Names of the feature columns, in the order of TransitionFeatures::values().
const std::vector<std::string>& featureNames();

struct TransitionFeatures {
  int row = 0, col = 0;  ///< source tile
  Direction dir = Direction::N;
  bool valid = false;
  double height_diff_m = 0, slope_rad = 0, roughness_m = 0, max_height_m = 0;
  double max_step_m = 0, nan_fraction = 0;
  double corridor_step_m = 0, corridor_rise_m = 0, corridor_dip_m = 0, cross_slope_rad = 0;
  /// Steepest slope of tile A's and tile B's fitted planes in any direction: a robot placed across a
  /// steep tile can roll over before it moves, whatever the direction of travel.
  double start_tilt_rad = 0, target_tilt_rad = 0;
  /// Ground under the robot's footprint at A, at B and on the way (see the header comment).
  double footprint_start_pitch_rad = 0, footprint_start_roll_rad = 0, footprint_start_rise_m = 0;
  double footprint_target_pitch_rad = 0, footprint_target_roll_rad = 0, footprint_target_rise_m = 0;
  double footprint_path_pitch_rad = 0, footprint_path_roll_rad = 0, footprint_path_rise_m = 0;
  /// Ground of the entry turned kEntryTurnSteps[i] x 45 deg (see the header comment).
  struct EntryGround {
    double pitch_rad = 0, roll_rad = 0, rise_m = 0;
  };
  std::array<EntryGround, kEntryTurnSteps.size()> entry{};
  /// The numeric features in featureNames() order.
  std::vector<double> values() const;
};

/// Features of one transition for a robot of `footprint`; the neighbour must exist (throws
/// TerrainError otherwise, and on a non-positive footprint).
TransitionFeatures transitionFeatures(const Heightmap& map, const TileGrid& grid,
                                      const std::vector<TileStats>& stats, int row, int col,
                                      Direction dir, const Footprint& footprint);

/// Every tile x every direction whose neighbour lies on the grid, in (row, col, dir) order.
std::vector<TransitionFeatures> computeAllTransitionFeatures(const Heightmap& map, double tile_m,
                                                             const Footprint& footprint);

/// Writes features as CSV: row,col,dir, the featureNames() columns, valid,x_m,y_m (tile centre, local
/// frame). Invalid features are "nan".
/// Atomic (temporary file + rename). Throws TerrainError.
void writeFeaturesCsv(const std::string& path, const TileGrid& grid,
                      const std::vector<TransitionFeatures>& features);


}  // namespace travsim::terrain
