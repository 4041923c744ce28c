#include "terrain/generators.h"
#include "terrain/geometric_labels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace travsim::terrain {
namespace {

GeometricLabels rampLabels(double slope_deg) {
  GeneratorParams p;
  p.kind = TerrainKind::Ramp;
  p.slope_deg = slope_deg;
  p.size_x_m = p.size_y_m = 3.0;
  p.resolution_m = 0.05;
  return geometricLabels(generateTerrain(p));
}

// Counts interior labels (2 cells away from the border, where the full 13-cell stencil fits).
struct Counts {
  int yes = 0, no = 0, unknown = 0;
};
Counts interior(const GeometricLabels& l) {
  Counts n;
  for (int r = 2; r < l.label.rows() - 2; ++r)
    for (int c = 2; c < l.label.cols() - 2; ++c) {
      const float v = l.label(r, c);
      if (std::isnan(v)) ++n.unknown;
      else if (v == 1.0f) ++n.yes;
      else ++n.no;
    }
  return n;
}

TEST(GeometricLabels, TwentyDegreesIsTraversable) {
  const GeometricLabels l = rampLabels(20);
  const Counts n = interior(l);
  EXPECT_EQ(n.no + n.unknown, 0);
  EXPECT_NEAR(l.slope_rad(30, 30), 20 * M_PI / 180, 1e-4);
}

TEST(GeometricLabels, SixtyDegreesIsNotTraversable) {
  const Counts n = interior(rampLabels(60));
  EXPECT_EQ(n.yes + n.unknown, 0);
}

TEST(GeometricLabels, ThirtyFiveDegreesIsUnknown) {
  const Counts n = interior(rampLabels(35));
  EXPECT_EQ(n.yes + n.no, 0);
}

TEST(GeometricLabels, BordersAndUnknownCells) {
  GeneratorParams p;
  p.kind = TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 1.0;
  Heightmap m = generateTerrain(p);
  m.elevation_m(10, 10) = std::numeric_limits<float>::quiet_NaN();
  const GeometricLabels l = geometricLabels(m);
  EXPECT_TRUE(std::isnan(l.label(10, 10)));     // unknown ground stays unknown
  EXPECT_EQ(l.label(10, 11), 1.0f);             // its neighbours fit with 12 points
  EXPECT_EQ(l.label(0, 0), 1.0f);               // a corner still has 6 points
}

TEST(GeometricLabels, ThresholdsAreValidated) {
  GeneratorParams p;
  p.kind = TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 1.0;
  const Heightmap m = generateTerrain(p);
  EXPECT_THROW(geometricLabels(m, {0.9, 0.5}), TerrainError);
  EXPECT_THROW(geometricLabels(m, {-0.1, 0.5}), TerrainError);
  EXPECT_THROW(geometricLabels(m, {0.5, 2.0}), TerrainError);
}

}  // namespace
}  // namespace travsim::terrain
