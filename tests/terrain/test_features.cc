#include "terrain/features.h"
#include "terrain/generators.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace travsim::terrain {
namespace {

constexpr double kTile = 0.65;
const Footprint kFootprint{0.90, 0.43};  // asguard's: longer than a tile

Heightmap make(TerrainKind kind, void (*tweak)(GeneratorParams&) = nullptr) {
  GeneratorParams p;
  p.kind = kind;
  p.size_x_m = 10.0;
  p.size_y_m = 10.0;
  p.resolution_m = 0.05;
  if (tweak) tweak(p);
  return generateTerrain(p);
}

TEST(Directions, NamesOffsetsAndVectors) {
  EXPECT_STREQ(directionName(Direction::NW), "NW");
  EXPECT_EQ(parseDirection("se"), Direction::SE);
  EXPECT_THROW(parseDirection("up"), TerrainError);
  EXPECT_EQ(directionOffset(Direction::N), (std::array<int, 2>{-1, 0}));  // row 0 is north
  EXPECT_EQ(directionOffset(Direction::E), (std::array<int, 2>{0, 1}));
  EXPECT_NEAR(directionVector(Direction::NE)[0], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(directionVector(Direction::NE)[1], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(directionYawRad(Direction::N), M_PI / 2, 1e-12);
}

// An entry turn is an approach trial's turn: the trial comes in on outgoing's heading + steps x 45 deg.
TEST(Directions, EntryTurnStepsAreApproachTurns) {
  EXPECT_EQ(entryTurnSteps(Direction::N, Direction::N), 0);
  EXPECT_EQ(entryTurnSteps(Direction::N, Direction::NE), 1);
  EXPECT_EQ(entryTurnSteps(Direction::NE, Direction::N), -1);
  EXPECT_EQ(entryTurnSteps(Direction::E, Direction::N), -2);
  EXPECT_EQ(entryTurnSteps(Direction::N, Direction::S), 4);
  for (Direction in : kDirections)
    for (Direction out : kDirections) {
      const int s = entryTurnSteps(in, out);
      EXPECT_EQ(std::abs(s), turnSteps(in, out));
      const double approach = directionYawRad(out) + s * M_PI / 4 - directionYawRad(in);
      EXPECT_NEAR(std::remainder(approach, 2 * M_PI), 0.0, 1e-9) << directionName(in) << " -> " << directionName(out);
    }
}

TEST(Tiles, GridAndErrors) {
  const Heightmap m = make(TerrainKind::Flat);
  const TileGrid g = makeTileGrid(m.geometry, kTile);
  EXPECT_EQ(g.rows, 15);  // 10 m / 0.65 m
  EXPECT_EQ(g.cols, 15);
  EXPECT_EQ(g.col_begin[1], 13);
  EXPECT_NEAR(g.centerX(0), 0.325, 1e-12);
  EXPECT_NEAR(g.centerY(0), 10 - 0.325, 1e-12);
  EXPECT_THROW(makeTileGrid(m.geometry, 0), TerrainError);
  EXPECT_THROW(makeTileGrid(m.geometry, -1), TerrainError);
  EXPECT_THROW(makeTileGrid(m.geometry, 0.06), TerrainError);   // one cell
  EXPECT_THROW(makeTileGrid(m.geometry, 10.5), TerrainError);   // larger than the terrain
}

TEST(Features, TwentyDegreeRamp) {
  const Heightmap m = make(TerrainKind::Ramp, [](GeneratorParams& p) { p.slope_deg = 20; });
  const auto features = computeAllTransitionFeatures(m, kTile, kFootprint);
  ASSERT_FALSE(features.empty());
  const double slope = 20 * M_PI / 180;
  int east = 0;
  for (const TransitionFeatures& f : features) {
    ASSERT_TRUE(f.valid);
    if (f.dir == Direction::E) {
      ++east;
      EXPECT_NEAR(f.slope_rad, 0.349, 0.01 * 0.349);
      EXPECT_NEAR(f.height_diff_m, 0.2366, 0.01 * 0.2366);
      EXPECT_NEAR(f.max_height_m, 0.65 * std::tan(slope) * 1.5 - 0.05 * std::tan(slope) / 2, 0.01);
    } else if (f.dir == Direction::N || f.dir == Direction::S) {
      EXPECT_NEAR(f.slope_rad, 0.0, 1e-6);
      EXPECT_NEAR(f.height_diff_m, 0.0, 1e-5);
    } else if (f.dir == Direction::W) {
      EXPECT_NEAR(f.slope_rad, -slope, 1e-4);  // downhill is negative
    } else if (f.dir == Direction::NE) {
      EXPECT_NEAR(f.slope_rad, std::atan(std::tan(slope) * std::sqrt(0.5)), 1e-4);
    }
    EXPECT_LT(f.roughness_m, 1e-6);  // a plane
    // Every tile of the ramp tilts by the full slope, whatever the direction of travel.
    EXPECT_NEAR(f.start_tilt_rad, slope, 1e-4) << directionName(f.dir);
    EXPECT_NEAR(f.target_tilt_rad, slope, 1e-4) << directionName(f.dir);
    // The footprint lies on the same plane: pitch is the slope along the motion, roll the slope across
    // (away from the edges, where heights beyond the outermost cell centres are held flat).
    const int to_row = f.row + directionOffset(f.dir)[0], to_col = f.col + directionOffset(f.dir)[1];
    if (std::min({f.row, f.col, to_row, to_col}) < 1 || std::max({f.row, f.col, to_row, to_col}) > 13) continue;
    const auto u = directionVector(f.dir);
    const double along = std::atan(std::tan(slope) * u[0]), across = std::atan(std::tan(slope) * u[1]);
    EXPECT_NEAR(f.footprint_start_pitch_rad, along, 1e-4) << directionName(f.dir);
    EXPECT_NEAR(f.footprint_target_pitch_rad, along, 1e-4);
    EXPECT_NEAR(f.footprint_path_pitch_rad, std::abs(along), 1e-4);
    EXPECT_NEAR(f.footprint_start_roll_rad, std::abs(across), 1e-4);
    EXPECT_NEAR(f.footprint_path_roll_rad, std::abs(across), 1e-4);
    EXPECT_NEAR(f.footprint_start_rise_m, 0.0, 1e-5);
    EXPECT_NEAR(f.footprint_path_rise_m, 0.0, 1e-5);
  }
  EXPECT_EQ(east, 15 * 14);
}

// The entry features see the ground a turned entry crosses: on the ramp its start footprint pitches
// along the approach heading; a rock behind and beside A is under the +45 deg entry's start only.
TEST(Features, EntryFeaturesSeeTheGroundTheTurnCrosses) {
  const double slope = 20 * M_PI / 180;
  const Heightmap ramp = make(TerrainKind::Ramp, [](GeneratorParams& p) { p.slope_deg = 20; });
  const TileGrid grid = makeTileGrid(ramp.geometry, kTile);
  const auto stats = computeTileStats(ramp, grid);
  const TransitionFeatures north = transitionFeatures(ramp, grid, stats, 7, 7, Direction::N, kFootprint);
  ASSERT_EQ(kEntryTurnSteps[0], -1);
  // Approach headings NE (uphill ahead), N (across the slope), NW (downhill ahead).
  EXPECT_NEAR(north.entry[0].pitch_rad, std::atan(std::tan(slope) * std::sqrt(0.5)), 1e-4);
  EXPECT_NEAR(north.entry[1].pitch_rad, 0.0, 1e-6);
  EXPECT_NEAR(north.entry[2].pitch_rad, -std::atan(std::tan(slope) * std::sqrt(0.5)), 1e-4);
  // Roll: the larger of the start footprint's and the mid-turn one's (heading N -+ 22.5 deg).
  EXPECT_NEAR(north.entry[0].roll_rad, std::atan(std::tan(slope) * std::cos(M_PI / 8)), 1e-4);
  EXPECT_NEAR(north.entry[1].roll_rad, slope, 1e-4);
  for (const auto& e : north.entry) EXPECT_NEAR(e.rise_m, 0.0, 1e-5);

  Heightmap flat = make(TerrainKind::Flat);
  // A 0.15 m block centred 0.4 m west and 0.4 m south of tile (7, 7)'s centre (4.875, 5.125) m, on
  // the next tiles.
  for (int r = 104; r <= 106; ++r)
    for (int c = 88; c <= 90; ++c) flat.elevation_m(r, c) = 0.2f;
  const TileGrid g = makeTileGrid(flat.geometry, kTile);
  const TransitionFeatures east = transitionFeatures(flat, g, computeTileStats(flat, g), 7, 7, Direction::E, kFootprint);
  EXPECT_NEAR(east.footprint_start_rise_m, 0.0, 1e-6);  // the straight footprints miss it
  EXPECT_NEAR(east.corridor_rise_m, 0.0, 1e-6);
  EXPECT_NEAR(east.entry[0].rise_m, 0.0, 1e-6);
  EXPECT_NEAR(east.entry[1].rise_m, 0.0, 1e-6);
  EXPECT_GT(east.entry[2].rise_m, 0.1);  // entered heading NE, the robot starts over it
  const auto names = featureNames();
  const auto values = east.values();
  ASSERT_EQ(names.size(), values.size());
  EXPECT_EQ(values[std::find(names.begin(), names.end(), "entry_p45_rise_m") - names.begin()], east.entry[2].rise_m);
}

TEST(Features, FootprintPlaneFollowsTheHeading) {
  const Heightmap m = make(TerrainKind::Ramp, [](GeneratorParams& p) { p.slope_deg = 20; });
  const double slope = 20 * M_PI / 180;
  const auto east = footprintPlane(m, 5, 5, 0.0, kFootprint);  // uphill ahead
  ASSERT_TRUE(east);
  EXPECT_NEAR(east->along_rad, slope, 1e-4);
  EXPECT_NEAR(east->across_rad, 0.0, 1e-6);
  EXPECT_NEAR(east->height_m, heightAt(m, 5, 5), 1e-4);
  const auto north = footprintPlane(m, 5, 5, M_PI / 2, kFootprint);  // uphill to the right
  ASSERT_TRUE(north);
  EXPECT_NEAR(north->along_rad, 0.0, 1e-6);
  EXPECT_NEAR(north->across_rad, -slope, 1e-4);
  EXPECT_FALSE(footprintPlane(m, -5, -5, 0.0, kFootprint));  // nothing known under it
  EXPECT_THROW(footprintPlane(m, 5, 5, 0.0, Footprint{0, 0.4}), TerrainError);
  EXPECT_THROW(computeAllTransitionFeatures(m, kTile, Footprint{0.9, -1}), TerrainError);
}

TEST(Features, StepOnATileBoundary) {
  // 7 tiles of 0.65 m = 4.55 m: the step edge is the boundary between tile cols 6 and 7.
  const Heightmap m = make(TerrainKind::Step, [](GeneratorParams& p) {
    p.step_height_m = 0.15;
    p.at_m = 4.55;
  });
  int crossing = 0;
  for (const TransitionFeatures& f : computeAllTransitionFeatures(m, kTile, kFootprint)) {
    const int to_col = f.col + directionOffset(f.dir)[1];
    if (f.col == 6 && to_col == 7) {
      ++crossing;
      EXPECT_NEAR(f.height_diff_m, 0.15, 0.005) << directionName(f.dir);
      EXPECT_NEAR(f.max_height_m, 0.15, 0.005);
      EXPECT_NEAR(f.max_step_m, 0.15, 1e-6);
      EXPECT_NEAR(f.start_tilt_rad, 0.0, 1e-6);  // both tiles are flat: the step is between them
      EXPECT_NEAR(f.target_tilt_rad, 0.0, 1e-6);
      if (f.dir == Direction::E) {
        // The 0.9 m robot centred on tile 6 already has its front on the step (x 4.55..4.675 of
        // 3.775..4.675): its ground plane pitches up (least squares of a step: 0.119 rad) and the step
        // rises above that plane; half way it straddles the edge.
        EXPECT_NEAR(f.footprint_start_pitch_rad, 0.119, 0.01);
        EXPECT_GT(f.footprint_start_rise_m, 0.05);
        EXPECT_GT(f.footprint_path_pitch_rad, 0.15);
        EXPECT_NEAR(f.footprint_path_roll_rad, 0.0, 1e-6);
      }
    } else if (f.col == 2 && to_col == 3 && f.dir == Direction::E) {
      EXPECT_NEAR(f.footprint_path_pitch_rad, 0.0, 1e-6);  // far from the step
      EXPECT_NEAR(f.footprint_path_rise_m, 0.0, 1e-6);
    } else if (f.col == 7 && to_col == 6) {
      EXPECT_NEAR(f.height_diff_m, -0.15, 0.005);
    } else if (f.col != 6 || to_col != 6) {
      if (f.col == to_col) {
        EXPECT_NEAR(f.height_diff_m, 0.0, 1e-6);
        EXPECT_NEAR(f.max_step_m, 0.0, 1e-6);
      }
    }
  }
  EXPECT_EQ(crossing, 15 + 14 + 14);  // E, NE, SE
}

TEST(Features, RoughTerrainIsRough) {
  const Heightmap m = make(TerrainKind::Rough, [](GeneratorParams& p) { p.wavelength_m = 0.5; });
  double mean_rough = 0;
  const auto features = computeAllTransitionFeatures(m, kTile, kFootprint);
  for (const TransitionFeatures& f : features) {
    EXPECT_GT(f.roughness_m, 0.0);
    mean_rough += f.roughness_m;
  }
  EXPECT_GT(mean_rough / features.size(), 1e-3);
}

// The whole-map path (cached centre planes, rows on several threads) gives every transition exactly
// what a single call gives.
TEST(Features, WholeMapEqualsOneTransitionAtATime) {
  const Heightmap m = make(TerrainKind::Rocks);
  const TileGrid grid = makeTileGrid(m.geometry, kTile);
  const auto stats = computeTileStats(m, grid);
  const auto all = computeAllTransitionFeatures(m, kTile, kFootprint);
  ASSERT_EQ(all.size(), 15u * 14 * 2 + 14u * 15 * 2 + 14u * 14 * 4);
  for (size_t i = 0; i < all.size(); i += 7) {
    const TransitionFeatures one = transitionFeatures(m, grid, stats, all[i].row, all[i].col, all[i].dir, kFootprint);
    const auto a = all[i].values(), b = one.values();
    for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]) << featureNames()[k] << " of transition " << i;
  }
  EXPECT_EQ(all[1].row, 0);  // in (row, col, dir) order
  EXPECT_EQ(all.back().row, 14);
}

TEST(Features, TilesWithUnknownCellsAreMarkedNotAveraged) {
  Heightmap m = make(TerrainKind::Flat);
  m.elevation_m(20, 20) = std::numeric_limits<float>::quiet_NaN();  // tile (1, 1)
  const TileGrid grid = makeTileGrid(m.geometry, kTile);
  const auto stats = computeTileStats(m, grid);
  EXPECT_FALSE(stats[1 * grid.cols + 1].valid);
  EXPECT_TRUE(stats[0].valid);
  const TransitionFeatures into = transitionFeatures(m, grid, stats, 1, 0, Direction::E, kFootprint);
  EXPECT_FALSE(into.valid);
  EXPECT_TRUE(std::isnan(into.height_diff_m));
  EXPECT_TRUE(std::isnan(into.footprint_start_pitch_rad));
  EXPECT_TRUE(std::isnan(into.footprint_path_rise_m));
  EXPECT_TRUE(std::isnan(into.entry[2].rise_m));
  EXPECT_GT(into.nan_fraction, 0.0);
  const TransitionFeatures away = transitionFeatures(m, grid, stats, 3, 3, Direction::E, kFootprint);
  EXPECT_TRUE(away.valid);
  EXPECT_THROW(transitionFeatures(m, grid, stats, 0, 0, Direction::N, kFootprint), TerrainError);  // off the grid
}

}  // namespace
}  // namespace travsim::terrain
