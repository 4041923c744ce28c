// Off-screen rendering in CI (no DISPLAY): real OSMesa, real MuJoCo renderer.
#include "sim/sim.h"
#include "terrain/generators.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>

namespace travsim::sim {
namespace {

terrain::Heightmap flat() {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = 6.0;
  return terrain::generateTerrain(p);
}

double variance(const Image& img) {
  double sum = 0, sq = 0;
  for (std::uint8_t v : img.rgb) sum += v, sq += double(v) * v;
  const double n = static_cast<double>(img.rgb.size());
  return sq / n - (sum / n) * (sum / n);
}

TEST(Render, ChaseSceneShowsTheRobotAndChangesWithTheTerrain) {
  World world = buildWorld(flat(), loadRobot("summit_xl"));
  DataPtr d = makeData(world);
  placeRobot(world, d.get(), 3.0, 3.0, 0.3);
  Renderer renderer(world, 320, 240, Quality::Fast);
  CameraSpec chase;
  const Image a = renderer.render(d.get(), chase);
  ASSERT_EQ(a.rgb.size(), 320u * 240u * 3u);
  EXPECT_GT(variance(a), 100.0);  // not blank
  // summit_xl's chassis is red-orange (0.85, 0.22, 0.1): it fills the middle of a chase view.
  int red = 0, total = 0;
  for (int y = 100; y < 140; ++y)
    for (int x = 140; x < 180; ++x) {
      const std::uint8_t* p = &a.rgb[(static_cast<size_t>(y) * 320 + x) * 3];
      red += p[0] > 60 && p[0] > 2 * p[1] && p[0] > 2 * p[2];  // red hue, lit or in shade
      ++total;
    }
  EXPECT_GT(red, total / 3) << red << " of " << total << " centre pixels are the robot's colour";

  terrain::Heightmap bumpy = flat();
  for (int r = 0; r < bumpy.rows(); ++r)
    for (int c = 0; c < bumpy.cols(); ++c) bumpy.elevation_m(r, c) = 0.3f * std::sin(c * 0.2f) * std::cos(r * 0.15f);
  uploadTerrain(world, bumpy);
  renderer.terrainChanged();
  placeRobot(world, d.get(), 3.0, 3.0, 0.3);
  const Image b = renderer.render(d.get(), chase);
  size_t differing = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) differing += std::abs(int(a.rgb[i]) - int(b.rgb[i])) > 10;
  EXPECT_GT(differing, a.rgb.size() / 10);
}

// The ground shows what a reader needs to read a scene: a line on every tile edge (so tiles can be
// counted), lighter colours on higher ground, and a sky above the horizon.
TEST(Render, GroundShowsTileEdgesHeightAndASky) {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Ramp;
  p.size_x_m = p.size_y_m = 6.5;
  p.slope_deg = 20, p.at_m = 3.25, p.ramp_length_m = 0.6;  // low west half, high east half
  const World world = buildWorld(terrain::generateTerrain(p), loadRobot("summit_xl"));
  DataPtr d = makeData(world);
  placeRobot(world, d.get(), 1.0, 1.0, 0.0);
  Renderer renderer(world, 640, 480, Quality::Fast, 0.65);
  CameraSpec top;
  top.kind = CameraKind::Top;
  const Image img = renderer.render(d.get(), top);
  auto brightness = [&](int x, int y) {
    const std::uint8_t* q = &img.rgb[(static_cast<size_t>(y) * img.width + x) * 3];
    return q[0] + q[1] + q[2];
  };
  // A row across the northern, unobstructed part of the western (flat) half: 5 tiles of 0.65 m.
  const int y = img.height / 3;
  std::vector<int> row;
  for (int x = 0; x < img.width; ++x) row.push_back(brightness(x, y));
  const int x_lo = img.width / 8, x_hi = img.width * 9 / 20;  // inside the terrain, west of the ramp
  std::vector<int> sorted(row.begin() + x_lo, row.begin() + x_hi);
  std::sort(sorted.begin(), sorted.end());
  const int typical = sorted[sorted.size() / 2];
  int lines = 0;
  for (int x = x_lo + 1; x < x_hi; ++x) lines += row[x] < 0.8 * typical && row[x - 1] >= 0.8 * typical;
  const double span_m = (x_hi - x_lo) * 1.1 * 6.5 / img.width;  // the top camera frames 1.1 x the terrain
  EXPECT_NEAR(lines, span_m / 0.65, 1.5) << "dark tile lines across " << span_m << " m";
  // East (high, after the ramp) is lighter than west (low).
  long west = 0, east = 0;
  for (int x = img.width / 5; x < img.width * 2 / 5; ++x) west += brightness(x, y);
  for (int x = img.width * 3 / 4; x < img.width * 17 / 20; ++x) east += brightness(x, y);
  EXPECT_GT(east / double(img.width * 1 / 10), 1.15 * west / double(img.width / 5));

  // A chase view looks over the terrain into the sky: the top row is blue, not black.
  const Image chase = renderer.render(d.get(), CameraSpec{});
  const std::uint8_t* sky = &chase.rgb[(static_cast<size_t>(2) * chase.width + chase.width / 2) * 3];
  EXPECT_GT(sky[2], 150) << "sky pixel " << int(sky[0]) << "," << int(sky[1]) << "," << int(sky[2]);
  EXPECT_GT(sky[2], sky[0]);
  writePng((testing::scratchDir("render_ground") / "top.png").string(), img);
}

TEST(Render, FastFramesRate) {
  const World world = buildWorld(flat(), loadRobot("asguard"));
  DataPtr d = makeData(world);
  placeRobot(world, d.get(), 3.0, 3.0, 0.0);
  Renderer renderer(world, 640, 480, Quality::Fast);
  CameraSpec chase;
  renderer.render(d.get(), chase);
  const auto t0 = std::chrono::steady_clock::now();
  const int frames = 10;
  for (int i = 0; i < frames; ++i) renderer.render(d.get(), chase);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "640x480 fast frames: " << frames / s << " fps\n";  // reported, never asserted
  const auto dir = testing::scratchDir("render_png");
  writePng((dir / "f.png").string(), renderer.render(d.get(), chase));
  EXPECT_GT(std::filesystem::file_size(dir / "f.png"), 1000u);
  EXPECT_THROW(Renderer(world, 4, 4), SimError);
}

}  // namespace
}  // namespace travsim::sim
