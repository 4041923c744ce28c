#include "terrain/heightmap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace travsim::terrain {
namespace {

Heightmap planeMap(int rows, int cols, double res, double gx, double gy) {
  Heightmap m;
  m.geometry = localGeometry(rows, cols, res);
  m.elevation_m.resize(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      m.elevation_m(r, c) =
          static_cast<float>(gx * m.geometry.cellCenterX(c) + gy * m.geometry.cellCenterY(r));
  return m;
}

TEST(GridGeometry, RowZeroIsTheNorthEdge) {
  const GridGeometry g = localGeometry(4, 6, 0.5);
  EXPECT_DOUBLE_EQ(g.cellCenterY(0), 1.75);  // top row, 2 m tall grid
  EXPECT_DOUBLE_EQ(g.cellCenterY(3), 0.25);
  EXPECT_DOUBLE_EQ(g.cellCenterX(0), 0.25);
  EXPECT_DOUBLE_EQ(g.widthM(), 3.0);
  EXPECT_DOUBLE_EQ(g.heightM(), 2.0);
}

TEST(GridGeometry, CrsRoundTrip) {
  GridGeometry g = localGeometry(10, 20, 2.0);
  g.geotransform = {500000.0, 2.0, 0.0, 4000020.0, 0.0, -2.0};
  const auto crs = g.toCrs(0.0, 0.0);  // south-west corner
  EXPECT_DOUBLE_EQ(crs[0], 500000.0);
  EXPECT_DOUBLE_EQ(crs[1], 4000000.0);
  const auto back = g.fromCrs(500013.0, 4000007.0);
  EXPECT_NEAR(back[0], 13.0, 1e-9);
  EXPECT_NEAR(back[1], 7.0, 1e-9);
}

TEST(GridGeometry, RejectsDegenerateAndAbsurdGrids) {
  EXPECT_THROW(localGeometry(10, 10, 0.0), TerrainError);
  EXPECT_THROW(localGeometry(10, 10, -1.0), TerrainError);
  EXPECT_THROW(localGeometry(10, 10, std::nan("")), TerrainError);
  EXPECT_THROW(localGeometry(0, 10, 1.0), TerrainError);
  EXPECT_THROW(localGeometry(100000, 100000, 1.0), TerrainError);
}

TEST(Heightmap, MissingLayerNamesIt) {
  Heightmap m = planeMap(3, 3, 1.0, 0, 0);
  try {
    m.layer("slope");
    FAIL();
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("slope"), std::string::npos);
  }
}

TEST(Heightmap, StatsIgnoreUnknownCells) {
  Heightmap m = planeMap(2, 2, 1.0, 0, 0);
  m.elevation_m << 1, 3, std::numeric_limits<float>::quiet_NaN(), 5;
  const HeightStats s = heightStats(m);
  EXPECT_DOUBLE_EQ(s.min_m, 1);
  EXPECT_DOUBLE_EQ(s.max_m, 5);
  EXPECT_DOUBLE_EQ(s.mean_m, 3);
  EXPECT_DOUBLE_EQ(s.nan_fraction, 0.25);
}

TEST(Resample, CoarseningAveragesByArea) {
  Heightmap m = planeMap(4, 4, 0.5, 0, 0);
  m.elevation_m << 1, 2, 0, 0,  //
      3, 4, 0, 0,               //
      0, 0, 8, 8,               //
      0, 0, 8, 8;
  const Heightmap c = resample(m, 1.0);
  ASSERT_EQ(c.rows(), 2);
  ASSERT_EQ(c.cols(), 2);
  EXPECT_FLOAT_EQ(c.at(0, 0), 2.5f);
  EXPECT_FLOAT_EQ(c.at(1, 1), 8.0f);
  EXPECT_DOUBLE_EQ(c.geometry.geotransform[1], 1.0);
}

TEST(Resample, RefiningKeepsAPlaneExactly) {
  const Heightmap m = planeMap(20, 30, 0.2, 0.3, -0.1);
  const Heightmap f = resample(m, 0.05);
  ASSERT_EQ(f.rows(), 80);
  ASSERT_EQ(f.cols(), 120);
  // Interior cells (away from the clamped border half-cell) lie on the same plane.
  for (int r = 4; r < f.rows() - 4; r += 7)
    for (int c = 4; c < f.cols() - 4; c += 5) {
      const double expect = 0.3 * f.geometry.cellCenterX(c) - 0.1 * f.geometry.cellCenterY(r);
      EXPECT_NEAR(f.at(r, c), expect, 1e-5) << r << "," << c;
    }
}

TEST(Resample, UnknownCellsAreNeverAveragedAway) {
  Heightmap m = planeMap(4, 4, 0.5, 0, 0);
  m.elevation_m(0, 0) = std::numeric_limits<float>::quiet_NaN();
  const Heightmap c = resample(m, 1.0);
  EXPECT_TRUE(std::isnan(c.at(0, 0)));
  EXPECT_FALSE(std::isnan(c.at(0, 1)));
  const Heightmap f = resample(m, 0.25);
  EXPECT_TRUE(std::isnan(f.at(0, 0)));
  EXPECT_FALSE(std::isnan(f.at(7, 7)));
}

TEST(Resample, RejectsBadResolution) {
  const Heightmap m = planeMap(4, 4, 0.5, 0, 0);
  EXPECT_THROW(resample(m, 0), TerrainError);
  EXPECT_THROW(resample(m, -0.1), TerrainError);
  EXPECT_THROW(resample(m, 1e-6), TerrainError);  // 4e12 cells
}

}  // namespace
}  // namespace travsim::terrain
