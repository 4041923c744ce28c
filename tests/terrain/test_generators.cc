#include "terrain/generators.h"

#include <gtest/gtest.h>

#include <cmath>

namespace travsim::terrain {
namespace {

GeneratorParams kindParams(TerrainKind kind) {
  GeneratorParams p;
  p.kind = kind;
  p.size_x_m = 6.0;
  p.size_y_m = 4.0;
  p.resolution_m = 0.05;
  return p;
}

TEST(Generators, EveryKindHasTheRequestedGeometryAndRecordsItsParameters) {
  for (TerrainKind k : allTerrainKinds()) {
    const Heightmap m = generateTerrain(kindParams(k));
    SCOPED_TRACE(terrainKindName(k));
    if (k != TerrainKind::Course && k != TerrainKind::Arena) {
      EXPECT_EQ(m.cols(), 120);
      EXPECT_EQ(m.rows(), 80);
    }
    EXPECT_DOUBLE_EQ(m.resolution(), 0.05);
    EXPECT_EQ(m.metadata.at("TRAVSIM_GENERATOR").rfind("kind=" + terrainKindName(k), 0), 0u);
    EXPECT_EQ(heightStats(m).nan_fraction, 0.0);
  }
}

TEST(Generators, SameSeedSameHeightsOtherSeedOtherHeights) {
  for (TerrainKind k : {TerrainKind::Bumps, TerrainKind::Holes, TerrainKind::Rough, TerrainKind::Rocks,
                        TerrainKind::Course, TerrainKind::Arena}) {
    SCOPED_TRACE(terrainKindName(k));
    GeneratorParams p = kindParams(k);
    p.seed = 7;
    const Heightmap a = generateTerrain(p), b = generateTerrain(p);
    EXPECT_TRUE((a.elevation_m.array() == b.elevation_m.array()).all());
    EXPECT_NE(a.metadata.at("TRAVSIM_GENERATOR").find("seed=7"), std::string::npos);
    p.seed = 8;
    const Heightmap c = generateTerrain(p);
    EXPECT_FALSE((a.elevation_m.array() == c.elevation_m.array()).all());
  }
}

TEST(Generators, RampRisesAlongTheChosenAxis) {
  GeneratorParams p = kindParams(TerrainKind::Ramp);
  p.slope_deg = 30;
  Heightmap m = generateTerrain(p);
  const double t = std::tan(30 * M_PI / 180);
  EXPECT_NEAR(m.at(0, 10) - m.at(0, 9), 0.05 * t, 1e-5);
  EXPECT_FLOAT_EQ(m.at(0, 10), m.at(79, 10));  // level across the axis
  p.axis = 'y';
  p.at_m = 1.0;
  p.ramp_length_m = 2.0;
  m = generateTerrain(p);
  EXPECT_FLOAT_EQ(m.at(79, 0), 0.0f);                              // south edge, before the foot
  EXPECT_NEAR(m.at(0, 0), 2.0 * t, 1e-5);                          // plateau at the north edge
  EXPECT_NEAR(m.at(40, 0) - m.at(41, 0), 0.05 * t, 1e-5);          // rising northward
}

TEST(Generators, StepStairsDitchBars) {
  GeneratorParams p = kindParams(TerrainKind::Step);
  p.at_m = 2.0;
  p.step_height_m = 0.2;
  Heightmap m = generateTerrain(p);
  EXPECT_FLOAT_EQ(m.at(5, 39), 0.0f);  // centre x = 1.975
  EXPECT_FLOAT_EQ(m.at(5, 40), 0.2f);  // centre x = 2.025

  p = kindParams(TerrainKind::Stairs);
  p.at_m = 1.0, p.rise_m = 0.17, p.run_m = 0.3, p.stair_count = 3;
  m = generateTerrain(p);
  EXPECT_FLOAT_EQ(m.at(0, 19), 0.0f);
  EXPECT_FLOAT_EQ(m.at(0, 20), 0.17f);
  EXPECT_FLOAT_EQ(m.at(0, 26), 0.34f);
  EXPECT_FLOAT_EQ(m.at(0, 119), 0.51f);  // landing after the last riser

  p = kindParams(TerrainKind::Ditch);
  p.ditch_width_m = 0.5, p.ditch_depth_m = 0.25;
  m = generateTerrain(p);
  EXPECT_FLOAT_EQ(heightStats(m).min_m, -0.25f);
  EXPECT_FLOAT_EQ(m.at(0, 60), -0.25f);
  EXPECT_FLOAT_EQ(m.at(0, 70), 0.0f);

  p = kindParams(TerrainKind::Bars);
  p.at_m = 0.0, p.bar_width_m = 0.1, p.bar_height_m = 0.08, p.bar_spacing_m = 1.0;
  m = generateTerrain(p);
  int raised = 0;
  for (int c = 0; c < m.cols(); ++c) raised += m.at(0, c) > 0.04f;
  EXPECT_EQ(raised, 6 * 2);  // 6 bars of 2 cells
}

TEST(Generators, RandomKindsStayWithinTheirAmplitudes) {
  GeneratorParams p = kindParams(TerrainKind::Rough);
  p.amplitude_m = 0.05;
  HeightStats s = heightStats(generateTerrain(p));
  EXPECT_LE(s.max_m, 0.05 + 1e-6);
  EXPECT_GE(s.min_m, -0.05 - 1e-6);
  EXPECT_GT(s.max_m - s.min_m, 0.02);

  p = kindParams(TerrainKind::Bumps);
  s = heightStats(generateTerrain(p));
  EXPECT_GE(s.min_m, 0.0);
  EXPECT_GT(s.max_m, 0.05);

  p = kindParams(TerrainKind::Holes);
  s = heightStats(generateTerrain(p));
  EXPECT_LE(s.max_m, 0.0);
  EXPECT_LT(s.min_m, -0.05);

  p = kindParams(TerrainKind::Rocks);
  p.rock_min_height_m = 0.1, p.rock_max_height_m = 0.2;
  s = heightStats(generateTerrain(p));
  EXPECT_GE(s.min_m, 0.0);
  EXPECT_GE(s.max_m, 0.1);
  EXPECT_LE(s.max_m, 0.4 + 1e-6);  // rocks may stack on rocks, at most two high here
}

TEST(Generators, CourseIsFixedAndDocumented) {
  GeneratorParams p;
  p.kind = TerrainKind::Course;
  const Heightmap m = generateTerrain(p);
  const auto size = courseSizeM();
  EXPECT_NEAR(m.geometry.widthM(), size[0], 0.05);
  EXPECT_NEAR(m.geometry.heightM(), 4.0, 1e-9);
  EXPECT_GE(courseSegments().size(), 10u);
  EXPECT_FLOAT_EQ(m.at(40, 10), 0.0f);  // flat start
  const HeightStats s = heightStats(m);
  EXPECT_NEAR(s.max_m, 0.6, 0.1);  // the 30 deg ramp's plateau (0.577 m) plus rocks are lower
  EXPECT_NEAR(s.min_m, -0.2, 0.06);
}

// The robot-comparison arena: its features where the documentation (terrainKindHelp) puts them.
TEST(Generators, ArenaHasItsCliffEnclosureGapTerracesRidgesAndRubble) {
  GeneratorParams p;
  p.kind = TerrainKind::Arena;
  p.size_x_m = p.size_y_m = 5;  // ignored: the arena's size is fixed
  const Heightmap m = generateTerrain(p);
  ASSERT_EQ(m.rows(), 800);
  ASSERT_EQ(m.cols(), 800);
  auto at = [&](double x, double y) { return heightAt(m, x, y); };
  const double rough = 0.03;  // the rough base's reach
  EXPECT_NEAR(at(38, 20) - at(34, 20), 1.5, 2 * rough);   // the cliff's plateau
  EXPECT_NEAR(at(17, 14.05) - at(17, 13), 1.0, 2 * rough);  // the enclosure's south wall ...
  EXPECT_NEAR(at(20, 14.05), at(20, 13), 2 * rough);        // ... and its gap
  EXPECT_NEAR(at(25.95, 20) - at(27, 20), 1.0, 2 * rough);  // east wall
  EXPECT_NEAR(at(21, 6) - at(18, 6), 0.25, 2 * rough);      // terraces: +0.25, +0.30, +0.35, then the drop
  EXPECT_NEAR(at(25, 6) - at(21, 6), 0.30, 2 * rough);
  EXPECT_NEAR(at(29, 6) - at(25, 6), 0.35, 2 * rough);
  EXPECT_NEAR(at(33, 6) - at(18, 6), 0.0, 2 * rough);
  EXPECT_NEAR(at(30, 13) - at(30, 10), -2 * std::tan(12 * M_PI / 180), 2 * rough);  // the top terrace's ramp
  EXPECT_NEAR(at(30, 16) - at(18, 16), 0.0, 2 * rough);                              // ends on the ground
  EXPECT_NEAR(at(4.5, 11) - at(4.5, 2), 6 * std::tan(12 * M_PI / 180), 2 * rough);  // ridge plateaus
  EXPECT_NEAR(at(10, 11) - at(10, 2), 6 * std::tan(25 * M_PI / 180), 2 * rough);
  EXPECT_NEAR(at(10, 7) - at(10, 6), std::tan(25 * M_PI / 180), 2 * rough);         // 25 deg of ramp
  double rubble = 0, elsewhere = 0;
  for (double x = 3.2; x < 12; x += 0.1)
    for (double y = 27.2; y < 37; y += 0.1) rubble = std::max(rubble, at(x, y) - at(2, y));
  for (double x = 3.2; x < 12; x += 0.1)
    for (double y = 20; y < 26.5; y += 0.1) elsewhere = std::max(elsewhere, at(x, y) - at(2, y));
  EXPECT_GT(rubble, 0.15);
  EXPECT_LT(elsewhere, 2 * rough);
}

TEST(Generators, RejectAbsurdAndInvalidParameters) {
  GeneratorParams p = kindParams(TerrainKind::Flat);
  p.size_x_m = p.size_y_m = 100000;
  p.resolution_m = 1.0;
  EXPECT_THROW(generateTerrain(p), TerrainError);  // 10^10 cells
  p = kindParams(TerrainKind::Flat);
  p.resolution_m = 0;
  EXPECT_THROW(generateTerrain(p), TerrainError);
  p = kindParams(TerrainKind::Ramp);
  p.slope_deg = 90;
  EXPECT_THROW(generateTerrain(p), TerrainError);
  p = kindParams(TerrainKind::Stairs);
  p.stair_count = 0;
  EXPECT_THROW(generateTerrain(p), TerrainError);
  p = kindParams(TerrainKind::Rocks);
  p.rock_min_height_m = 0.5, p.rock_max_height_m = 0.1;
  EXPECT_THROW(generateTerrain(p), TerrainError);
  EXPECT_THROW(parseTerrainKind("mountain"), TerrainError);
}

}  // namespace
}  // namespace travsim::terrain
