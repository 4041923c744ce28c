// Off-screen rendering in CI (no DISPLAY): real OSMesa, real MuJoCo renderer.
#include "sim/sim.h"
#include "terrain/generators.h"
#include "test_util.h"

#include <gtest/gtest.h>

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
