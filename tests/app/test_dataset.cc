// Labelled camera frames (`travsim render dataset`): depth is metric, labels come from the map under
// each pixel, the same seed gives the same bytes, and the sky has no depth.
#include "app/dataset.h"
#include "sim/sim.h"
#include "terrain/features.h"
#include "terrain/generators.h"
#include "terrain/raster_io.h"
#include "test_util.h"

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace travsim {
namespace {

using testing::scratchDir;

terrain::Heightmap bumpyGround() {
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Bumps;
  p.size_x_m = p.size_y_m = 8.0;
  p.seed = 4;
  return terrain::generateTerrain(p);
}

// P = 1 everywhere but on the tiles of columns 5 and 6, which no direction may leave.
label::TraversabilityMaps wallMaps(const terrain::Heightmap& t) {
  const terrain::TileGrid grid = terrain::makeTileGrid(t.geometry, 0.65);
  label::TraversabilityMaps m;
  m.robot = "summit_xl", m.tile_m = 0.65, m.terrain_height_m = t.geometry.heightM();
  m.geometry = terrain::localGeometry(grid.rows, grid.cols, 0.65);
  for (auto& band : m.p) {
    band.setConstant(grid.rows, grid.cols, 1.0f);
    band.col(5).setZero();
    band.col(6).setZero();
  }
  return m;
}

std::vector<int> readPng(const std::string& path, int* w, int* h) {
  GDALAllRegister();
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  EXPECT_NE(ds, nullptr) << path;
  if (!ds) return {};
  *w = ds->GetRasterXSize(), *h = ds->GetRasterYSize();
  std::vector<int> v(static_cast<size_t>(*w) * *h);
  EXPECT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, *w, *h, v.data(), *w, *h, GDT_Int32, 0, 0, nullptr), CE_None);
  GDALClose(ds);
  return v;
}

std::string bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Dataset, DepthAtTheImageCentreIsTheRayDistanceToTheGround) {
  const terrain::Heightmap t = bumpyGround();
  const sim::World world = sim::buildWorld(t, sim::loadRobot("summit_xl"));
  sim::DataPtr d = sim::makeData(world);
  sim::placeRobot(world, d.get(), 1.0, 1.0, 0.0);  // out of the way
  sim::Renderer renderer(world, 161, 121, sim::Quality::Fast);  // odd sizes: the centre pixel is on the axis
  for (double pitch_deg : {15.0, 30.0, 60.0}) {
    sim::PinholeCamera cam;
    cam.x_m = 4.0, cam.y_m = 2.5, cam.z_m = 1.2, cam.yaw_rad = 1.2, cam.pitch_down_rad = pitch_deg * M_PI / 180;
    const sim::DepthImage img = renderer.renderPinhole(d.get(), cam);
    const double z = img.depth_m[60 * 161 + 80];
    const mjtNum pnt[3] = {cam.x_m, cam.y_m, cam.z_m};
    const double c = std::cos(cam.pitch_down_rad);
    const mjtNum vec[3] = {c * std::cos(cam.yaw_rad), c * std::sin(cam.yaw_rad), -std::sin(cam.pitch_down_rad)};
    int geom = -1;
    const double ray = mj_ray(world.model(), d.get(), pnt, vec, nullptr, 1, -1, &geom);
    ASSERT_GT(ray, 0) << "the ray misses the terrain at pitch " << pitch_deg;
    EXPECT_EQ(geom, world.terrain_geom);
    EXPECT_NEAR(z, ray, 0.01 * ray) << "pitch " << pitch_deg << " deg";
  }
}

TEST(Dataset, PixelsOnImpassableTilesAreNotTraversableAndTheSkyHasNoDepth) {
  const terrain::Heightmap t = bumpyGround();
  const label::TraversabilityMaps maps = wallMaps(t);
  const terrain::TileGrid grid = terrain::makeTileGrid(t.geometry, 0.65);
  const auto dir = scratchDir("dataset_labels");
  app::DatasetConfig c;
  c.robot = "summit_xl", c.frames = 6, c.seed = 3, c.width = 160, c.height = 120;
  const app::DatasetSummary s = app::writeDataset(t, maps, c, dir.string());
  EXPECT_EQ(s.frames, 6);
  EXPECT_GT(s.pixels_not_traversable, 0);
  EXPECT_GT(s.pixels_traversable, 0);
  EXPECT_GT(s.pixels_sky, 0);  // 20 deg down with 45 deg of view: the horizon is in the picture

  std::ifstream in(dir / "frames.jsonl");
  int checked_wall = 0, checked_open = 0;
  for (std::string line; std::getline(in, line);) {
    const nlohmann::json f = nlohmann::json::parse(line);
    int w = 0, h = 0;
    const std::vector<int> cls = readPng((dir / f["trav"].get<std::string>()).string(), &w, &h);
    const std::vector<int> depth = readPng((dir / f["depth"].get<std::string>()).string(), &w, &h);
    ASSERT_EQ(w, 160);
    for (size_t i = 0; i < cls.size(); ++i) ASSERT_EQ(cls[i] == 4, depth[i] == 0) << "pixel " << i;  // sky <=> no depth
    // Project every tile centre (on the ground) through the stored intrinsics and extrinsics; where
    // the pixel's depth says the point is what the camera sees, its class is the tile's.
    const auto& k = f["intrinsics"];
    const auto& m = f["camera_to_world"];
    for (int r = 0; r < grid.rows; ++r)
      for (int col = 0; col < grid.cols; ++col) {
        const double wx = grid.centerX(col), wy = grid.centerY(r), wz = terrain::heightAt(t, wx, wy);
        double rel[3] = {wx - m[0][3].get<double>(), wy - m[1][3].get<double>(), wz - m[2][3].get<double>()};
        double cam[3];
        for (int a = 0; a < 3; ++a) cam[a] = m[0][a].get<double>() * rel[0] + m[1][a].get<double>() * rel[1] + m[2][a].get<double>() * rel[2];
        if (cam[2] < 0.3) continue;
        const double u = k["fx"].get<double>() * cam[0] / cam[2] + k["cx"].get<double>();
        const double v = k["fy"].get<double>() * cam[1] / cam[2] + k["cy"].get<double>();
        if (u < 1 || v < 1 || u >= w - 1 || v >= h - 1) continue;
        const size_t i = static_cast<size_t>(v) * w + static_cast<size_t>(u);
        if (std::abs(depth[i] / 1000.0 - cam[2]) > 0.05) continue;  // hidden behind a bump
        const bool wall = col == 5 || col == 6;
        EXPECT_EQ(cls[i], wall ? 2 : 1) << "frame " << f["frame"] << " tile " << r << "," << col;
        (wall ? checked_wall : checked_open)++;
      }
  }
  EXPECT_GT(checked_wall, 3);
  EXPECT_GT(checked_open, 20);
}

TEST(Dataset, TheSameSeedGivesTheSameBytesForAnyThreadCountAndBadConfigsAreRefused) {
  const terrain::Heightmap t = bumpyGround();
  const label::TraversabilityMaps maps = wallMaps(t);
  app::DatasetConfig c;
  c.robot = "tradr", c.frames = 5, c.seed = 9, c.width = 96, c.height = 72;
  const auto a = scratchDir("dataset_a"), b = scratchDir("dataset_b");
  app::writeDataset(t, maps, c, a.string());
  app::DatasetConfig three_workers = c;
  three_workers.threads = 3;  // each with its own GL context, taking frames in whatever order
  app::writeDataset(t, maps, three_workers, b.string());
  for (const char* f : {"frames.jsonl", "dataset.json"}) EXPECT_EQ(bytes(a / f), bytes(b / f)) << f;
  for (const char* sub : {"rgb", "depth", "trav", "trav_prob", "segment"})
    for (const char* frame : {"000000.png", "000001.png", "000004.png"}) {
      const auto f = std::filesystem::path(sub) / frame;
      ASSERT_TRUE(std::filesystem::exists(a / f)) << f;
      EXPECT_EQ(bytes(a / f), bytes(b / f)) << f;
    }
  EXPECT_FALSE(std::filesystem::exists(b / "rgb/000005.png"));
  c.seed = 10;
  const auto other = scratchDir("dataset_c");
  app::writeDataset(t, maps, c, other.string());
  EXPECT_NE(bytes(a / "rgb/000001.png"), bytes(other / "rgb/000001.png"));
  app::DatasetConfig bad = c;
  bad.frames = 0;
  EXPECT_THROW(app::writeDataset(t, maps, bad, other.string()), app::DatasetError);
  bad = c, bad.vfov_deg = 200;
  EXPECT_THROW(app::writeDataset(t, maps, bad, other.string()), app::DatasetError);
  bad = c, bad.camera_pitch_deg = -80;  // looking up: nothing but sky
  EXPECT_THROW(app::writeDataset(t, maps, bad, other.string()), app::DatasetError);
  label::TraversabilityMaps small = maps;
  small.geometry.cols -= 1;
  EXPECT_THROW(app::writeDataset(t, small, c, other.string()), app::DatasetError);
}

// The mosaic a report shows: three frames, RGB | classes | depth, from the files of a dataset.
TEST(Dataset, TheMosaicShowsThreeFramesInThreeColumnsAndNeedsADataset) {
  const terrain::Heightmap t = bumpyGround();
  app::DatasetConfig c;
  c.robot = "summit_xl", c.frames = 4, c.seed = 3, c.width = 160, c.height = 120;
  const auto dir = scratchDir("dataset_mosaic");
  app::writeDataset(t, wallMaps(t), c, (dir / "set").string());
  app::writeDatasetMosaic((dir / "set").string(), (dir / "mosaic.png").string(), 3, 100);
  GDALAllRegister();
  GDALDataset* png = static_cast<GDALDataset*>(GDALOpen((dir / "mosaic.png").string().c_str(), GA_ReadOnly));
  ASSERT_NE(png, nullptr);
  EXPECT_EQ(png->GetRasterXSize(), 300);
  EXPECT_EQ(png->GetRasterYSize(), 3 * 75);
  EXPECT_EQ(png->GetRasterCount(), 3);
  // The depth column's sky (top of the top row: the camera looks 20 deg down with 45 deg of view) is black.
  std::uint8_t sky_depth[3], sky_rgb[3];
  for (int b = 0; b < 3; ++b) {
    ASSERT_EQ(png->GetRasterBand(b + 1)->RasterIO(GF_Read, 250, 22, 1, 1, &sky_depth[b], 1, 1, GDT_Byte, 0, 0, nullptr), CE_None);
    ASSERT_EQ(png->GetRasterBand(b + 1)->RasterIO(GF_Read, 50, 22, 1, 1, &sky_rgb[b], 1, 1, GDT_Byte, 0, 0, nullptr), CE_None);
  }
  GDALClose(png);
  EXPECT_EQ(sky_depth[0] + sky_depth[1] + sky_depth[2], 0);
  EXPECT_GT(sky_rgb[2], sky_rgb[0]);  // the sky in the picture is blue
  EXPECT_THROW(app::writeDatasetMosaic(dir.string(), (dir / "none.png").string()), app::DatasetError);
}

}  // namespace
}  // namespace travsim

namespace travsim {
namespace {

// The robot's own parts are labelled from MuJoCo's segmentation (a camera over the base sees them);
// frames along a path come every every_m, heading along it; geometric labels work like maps.
TEST(Dataset, RobotPixelsAreRobotGeomsAndPathsGiveAFrameEveryStep) {
  const terrain::Heightmap t = bumpyGround();
  app::DatasetConfig c;
  c.robot = "tradr", c.frames = 2, c.seed = 5, c.width = 96, c.height = 72;
  c.camera_forward_m = 0, c.camera_height_m = 0.5, c.camera_pitch_deg = 35, c.vfov_deg = 90;
  const auto dir = scratchDir("dataset_robot");
  const app::DatasetSummary s = app::writeDataset(t, wallMaps(t), c, dir.string());
  EXPECT_GT(s.pixels_robot, 0);
  const nlohmann::json ds = nlohmann::json::parse(bytes(dir / "dataset.json"));
  int w = 0, h = 0;
  const std::vector<int> cls = readPng((dir / "trav/000000.png").string(), &w, &h);
  const std::vector<int> seg = readPng((dir / "segment/000000.png").string(), &w, &h);
  for (size_t i = 0; i < cls.size(); ++i) {
    if (seg[i] == 0) {
      EXPECT_EQ(cls[i], 4) << i;
      continue;
    }
    const std::string kind = ds["segment_geoms"][seg[i] - 1]["kind"];
    EXPECT_EQ(kind == "robot", cls[i] == 5) << "pixel " << i << " segment " << seg[i];
  }

  app::DatasetConfig along = c;
  along.path_m = {{1.0, 1.0}, {6.0, 1.0}, {6.0, 4.0}};  // 8 m
  along.every_m = 1.0;
  const app::DatasetSummary p = app::writeDataset(t, wallMaps(t), along, scratchDir("dataset_path").string());
  EXPECT_EQ(p.frames, 9);

  app::DatasetConfig during = c;  // the frames of a trial: the robot moves from frame to frame
  during.trial = app::DatasetConfig::Trial{5, 5, terrain::Direction::E, 0.3};
  during.every_s = 0.5;
  const auto tdir = scratchDir("dataset_trial");
  const app::DatasetSummary tr = app::writeDataset(t, wallMaps(t), during, tdir.string());
  EXPECT_GE(tr.frames, 3);
  std::ifstream frames(tdir / "frames.jsonl");
  std::vector<double> xs;
  for (std::string line; std::getline(frames, line);) xs.push_back(nlohmann::json::parse(line)["robot_pose"]["x_m"].get<double>());
  ASSERT_EQ(static_cast<int>(xs.size()), tr.frames);
  EXPECT_GT(xs.back() - xs.front(), 0.3) << "heading east, the robot drove on";
  during.path_m = along.path_m;
  EXPECT_THROW(app::writeDataset(t, wallMaps(t), during, tdir.string()), app::DatasetError);

  terrain::Heightmap labels = t;  // geometric-labels mode: west half 1, east half 0
  for (int r = 0; r < labels.rows(); ++r)
    for (int col = 0; col < labels.cols(); ++col) labels.elevation_m(r, col) = col < labels.cols() / 2 ? 1.0f : 0.0f;
  const app::DatasetSummary g = app::writeDatasetFromLabels(t, labels, c, scratchDir("dataset_geo").string());
  EXPECT_GT(g.pixels_traversable + g.pixels_not_traversable, 0);
  terrain::Heightmap wrong = labels;
  wrong.elevation_m.resize(10, 10);
  wrong.geometry.rows = wrong.geometry.cols = 10;
  EXPECT_THROW(app::writeDatasetFromLabels(t, wrong, c, scratchDir("dataset_bad").string()), app::DatasetError);
}

}  // namespace
}  // namespace travsim

namespace travsim {
namespace {

// The camera comes from the flags, else the robot's sidecar "camera" block, else the defaults.
TEST(Dataset, TheCameraComesFromTheFlagsThenTheRobotsCameraBlock) {
  const auto robot_dir = scratchDir("dataset_robot_camera") / "summit_cam";
  std::filesystem::copy(sim::loadRobot("summit_xl").model_dir, robot_dir, std::filesystem::copy_options::recursive);
  nlohmann::json side = nlohmann::json::parse(bytes(robot_dir / "robot.json"));
  side["camera"] = {{"height_m", 1.1}, {"pitch_deg", 40}};
  std::ofstream(robot_dir / "robot.json") << side.dump(2);
  const terrain::Heightmap t = bumpyGround();
  app::DatasetConfig c;
  c.robot = robot_dir.string(), c.frames = 1, c.width = 64, c.height = 48;
  const auto a = scratchDir("dataset_cam_a");
  app::writeDataset(t, wallMaps(t), c, a.string());
  const nlohmann::json from_robot = nlohmann::json::parse(bytes(a / "dataset.json"))["camera"];
  EXPECT_DOUBLE_EQ(from_robot["height_m"].get<double>(), 1.1);
  EXPECT_DOUBLE_EQ(from_robot["pitch_down_deg"].get<double>(), 40);
  EXPECT_DOUBLE_EQ(from_robot["vfov_deg"].get<double>(), 45);  // not in the block: the default
  EXPECT_DOUBLE_EQ(from_robot["forward_m"].get<double>(), 0.5 * sim::loadRobot("summit_xl").footprint_m[0]);
  c.camera_height_m = 0.6;
  const auto b = scratchDir("dataset_cam_b");
  app::writeDataset(t, wallMaps(t), c, b.string());
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(bytes(b / "dataset.json"))["camera"]["height_m"].get<double>(), 0.6);
  side["camera"] = {{"pitch_deg", 95}};
  std::ofstream(robot_dir / "robot.json") << side.dump(2);
  EXPECT_THROW(sim::loadRobot(robot_dir.string()), sim::RobotError);
}

}  // namespace
}  // namespace travsim

namespace travsim {
namespace {

TEST(DatasetCli, BadInputIsExitTwoWithAMessage) {
  const auto dir = scratchDir("dataset_cli");
  const terrain::Heightmap t = bumpyGround();
  terrain::writeHeightmap((dir / "t.tif").string(), t);
  label::writeMapsGeoTiff((dir / "maps.tif").string(), wallMaps(t));
  const std::string base = "render dataset --robot summit_xl --terrain " + (dir / "t.tif").string() + " -o " + (dir / "ds").string();
  const std::string maps = " --maps " + (dir / "maps.tif").string();
  std::ofstream(dir / "away.geojson") << R"({"type":"LineString","coordinates":[[1,1],[40,40]]})";
  std::ofstream(dir / "still.geojson") << R"({"type":"LineString","coordinates":[[3,3],[3,3]]})";
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"", "give exactly one of --maps and --labels"},
           {maps + " --camera-pitch-deg -80 --frames 3", "every frame saw only sky"},
           {maps + " --frames 0", "--frames must be in [1, 1000000]"},
           {maps + " --path " + (dir / "away.geojson").string(), "the path leaves the terrain"},
           {maps + " --path " + (dir / "still.geojson").string(), "no frame to render"},
           {maps + " --trial 1,1", "--trial and --dir go together"}}) {
    const auto r = testing::runTravsim(base + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << ": " << r.output;
  }
  const auto ok = testing::runTravsim(base + maps + " --frames 2 --width 64 --height 48");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "ds" / "frames.jsonl"));
}

}  // namespace
}  // namespace travsim
