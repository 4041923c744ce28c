// travsim render scene | maps | paths | dataset
#include "app/dataset.h"
#include "cli/cli_common.h"
#include "label/label.h"
#include "plan/plan.h"
#include "sim/sim.h"
#include "terrain/terrain.h"

#include <chrono>
#include <thread>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

namespace travsim::cli {
namespace {

struct SceneArgs {
  std::string robot, terrain, tile, dir, pose, camera = "chase", quality = "figure", out, lookat;
  double distance_m = 4, azimuth_deg = 45, elevation_deg = -30;
  int width = 800, height = 600;
  double tile_m = 0.65;
  bool settle = true;
  terrain::RasterLoadOptions load;
};

void runScene(const SceneArgs& a) {
  const terrain::Heightmap map = terrain::loadRaster(a.terrain, a.load);
  const sim::World world = sim::buildWorld(map, sim::loadRobot(a.robot));
  sim::DataPtr d = sim::makeData(world);
  double x = 0.5 * map.geometry.widthM(), y = 0.5 * map.geometry.heightM(), yaw = 0;
  if (!a.tile.empty() && !a.pose.empty()) throw UsageError("render scene: give --tile/--dir or --pose, not both");
  if (!a.tile.empty()) {
    const auto t = parseTile(a.tile);
    const terrain::TileGrid grid = terrain::makeTileGrid(map.geometry, a.tile_m);
    if (!grid.contains(t[0], t[1])) throw UsageError("--tile " + a.tile + " is outside the tile grid");
    x = grid.centerX(t[1]), y = grid.centerY(t[0]);
    if (!a.dir.empty()) yaw = terrain::directionYawRad(terrain::parseDirection(a.dir));
  } else if (!a.pose.empty()) {
    std::stringstream ss(a.pose);
    char c1 = 0, c2 = 0;
    if (!(ss >> x >> c1 >> y >> c2 >> yaw) || c1 != ',' || c2 != ',')
      throw UsageError("--pose expects X,Y,YAW (m, m, rad); got '" + a.pose + "'");
  }
  sim::placeRobot(world, d.get(), x, y, yaw, 0.02);
  if (a.settle) {
    auto controller = sim::makeController(world);
    sim::settle(world, d.get(), *controller, 2.0, nullptr);
  }
  const sim::Quality q = a.quality == "fast" ? sim::Quality::Fast : sim::Quality::Figure;
  if (a.quality != "fast" && a.quality != "figure") throw UsageError("--quality must be figure or fast");
  sim::Renderer renderer(world, a.width, a.height, q, a.tile_m);
  sim::CameraSpec cam;
  try {
    cam.kind = sim::parseCameraKind(a.camera);
  } catch (const sim::SimError& e) {
    throw UsageError(std::string("--camera: ") + e.what());
  }
  if (cam.kind == sim::CameraKind::Free) {
    if (a.lookat.empty()) throw UsageError("render scene: --camera free needs --lookat X,Y,Z");
    std::stringstream ss(a.lookat);
    char c1 = 0, c2 = 0;
    if (!(ss >> cam.lookat[0] >> c1 >> cam.lookat[1] >> c2 >> cam.lookat[2]) || c1 != ',' || c2 != ',')
      throw UsageError("--lookat expects X,Y,Z in m; got '" + a.lookat + "'");
    if (!(a.distance_m > 0)) throw UsageError("--distance-m must be positive");
    cam.distance_m = a.distance_m, cam.azimuth_deg = a.azimuth_deg, cam.elevation_deg = a.elevation_deg;
  } else if (!a.lookat.empty()) {
    throw UsageError("--lookat applies to --camera free only");
  }
  const auto t0 = std::chrono::steady_clock::now();
  const sim::Image img = renderer.render(d.get(), cam);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  sim::writePng(a.out, img);
  std::cout << "wrote " << a.out << ": " << a.width << " x " << a.height << ", " << a.camera << " camera, "
            << world.robot.name << " at (" << x << ", " << y << ") m, " << ms << " ms\n";
}

struct MapsArgs {
  std::string maps, terrain, out;
  terrain::RasterLoadOptions load;
};

struct PathsArgs {
  std::string terrain, labels, out;
  std::vector<std::string> paths;
  terrain::RasterLoadOptions load;
};

}  // namespace

void registerRenderCommands(CLI::App& app) {
  CLI::App* render = app.add_subcommand("render", "Headless pictures: robot scenes (MuJoCo on OSMesa), maps, paths");
  render->require_subcommand(1);

  auto sa = std::make_shared<SceneArgs>();
  CLI::App* s = render->add_subcommand("scene", "Render a robot on its terrain (off-screen, no display needed)");
  s->add_option("--robot", sa->robot, "Built-in robot name or model directory")->required();
  s->add_option("--terrain", sa->terrain, "Terrain raster")->required();
  s->add_option("--tile", sa->tile, "Place at tile ROW,COL ...");
  s->add_option("--dir", sa->dir, "... heading toward this neighbour (N, NE, ...)");
  s->add_option("--pose", sa->pose, "Or place at X,Y,YAW (m, m, rad; local frame)");
  s->add_option("--tile-m", sa->tile_m, "Tile edge in m")->capture_default_str();
  s->add_option("--camera", sa->camera, "chase, top, side or free")->capture_default_str();
  s->add_option("--lookat", sa->lookat, "free camera: point looked at, X,Y,Z (m, local frame)");
  s->add_option("--distance-m", sa->distance_m, "free camera: distance from that point")->capture_default_str();
  s->add_option("--azimuth-deg", sa->azimuth_deg, "free camera: azimuth (MuJoCo's, deg)")->capture_default_str();
  s->add_option("--elevation-deg", sa->elevation_deg, "free camera: elevation (deg, negative looks down)")->capture_default_str();
  s->add_option("--quality", sa->quality, "figure (shadows, reflections, anti-aliasing) or fast")->capture_default_str();
  s->add_option("--width", sa->width, "Image width (px)")->capture_default_str()->check(CLI::Range(16, 4096));
  s->add_option("--height", sa->height, "Image height (px)")->capture_default_str()->check(CLI::Range(16, 4096));
  s->add_option("-o,--output", sa->out, "PNG file")->required();
  addRasterLoadOptions(*s, sa->load);
  s->callback([sa] { runScene(*sa); });

  auto ma = std::make_shared<MapsArgs>();
  CLI::App* m = render->add_subcommand("maps", "The 8 maps as a compass around a hillshade, with a colour scale");
  m->add_option("maps", ma->maps, "Maps GeoTIFF from `travsim map`")->required();
  m->add_option("--terrain", ma->terrain, "Terrain raster for the hillshade");
  m->add_option("-o,--output", ma->out, "PNG file")->required();
  addRasterLoadOptions(*m, ma->load);
  m->callback([ma] {
    const label::TraversabilityMaps maps = label::loadMapsGeoTiff(ma->maps);
    std::unique_ptr<terrain::Heightmap> t;
    if (!ma->terrain.empty()) t = std::make_unique<terrain::Heightmap>(terrain::loadRaster(ma->terrain, ma->load));
    label::writeMapsPng(ma->out, maps, t.get());
    std::cout << "wrote " << ma->out << "\n";
  });

  struct DatasetArgs {
    app::DatasetConfig config;
    std::string terrain, maps, labels, path, trial, trial_dir, out, mosaic;
    double approach_m = 0.3;
    terrain::RasterLoadOptions load;
  };
  auto da = std::make_shared<DatasetArgs>();
  CLI::App* ds = render->add_subcommand(
      "dataset", "Labelled camera frames: RGB, depth and per-pixel traversability from the robot's own maps");
  ds->add_option("--robot", da->config.robot, "Built-in robot name or model directory")->required();
  ds->add_option("--terrain", da->terrain, "Terrain raster")->required();
  ds->add_option("--maps", da->maps, "The robot's maps.tif (travsim map): the labels ...");
  ds->add_option("--labels", da->labels, "... or geometric labels (travsim terrain labels: 1, 0, NaN per cell)");
  ds->add_option("--path", da->path, "Frames along this path (GeoJSON LineString, the terrain's CRS) instead of seeded places");
  ds->add_option("--every-m", da->config.every_m, "With --path: one frame every this many metres")->capture_default_str();
  ds->add_option("--trial", da->trial, "Or the frames of a trial from tile ROW,COL ...");
  ds->add_option("--dir", da->trial_dir, "... toward this neighbour (N, NE, ...), seeded by --seed");
  ds->add_option("--approach-m", da->approach_m, "With --trial: its approach distance (0: centre start)")->capture_default_str();
  ds->add_option("--every-s", da->config.every_s, "With --trial: one frame every this many simulated seconds")->capture_default_str();
  ds->add_option("--frames", da->config.frames, "Number of frames")->capture_default_str();
  ds->add_option("--seed", da->config.seed, "Seed of the camera positions and headings (recorded)")->capture_default_str();
  ds->add_option("--width", da->config.width, "Image width (px)")->capture_default_str()->check(CLI::Range(16, 4096));
  ds->add_option("--height", da->config.height, "Image height (px)")->capture_default_str()->check(CLI::Range(16, 4096));
  ds->add_option("--camera-forward-m", da->config.camera_forward_m,
                 "Camera ahead of the base centre (default: the robot's camera block, else its footprint's front edge)");
  ds->add_option("--camera-height-m", da->config.camera_height_m, "Camera above the base origin (default: the robot's, else 0.35)");
  ds->add_option("--camera-pitch-deg", da->config.camera_pitch_deg, "Camera pitch below the horizon (default: the robot's, else 20)");
  ds->add_option("--vfov-deg", da->config.vfov_deg, "Vertical field of view (default: the robot's, else 45)");
  da->config.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  ds->add_option("--threads", da->config.threads, "Frames rendered at once (the files do not depend on it)")->capture_default_str()->check(CLI::Range(1, 256));
  ds->add_option("--threshold", da->config.threshold, "P(success) from which a pixel is traversable")->capture_default_str();
  ds->add_option("-o,--output", da->out, "Output directory (rgb/, depth/, trav/, trav_prob/, frames.jsonl, dataset.json)")->required();
  ds->add_option("--mosaic", da->mosaic, "Also a PNG of three frames: RGB | classes | depth");
  ds->footer("Formats: src/app/dataset.h. Depth PNGs are 16-bit millimetres along the optical axis (0: no return).");
  addRasterLoadOptions(*ds, da->load);
  ds->callback([da] {
    if (da->maps.empty() == da->labels.empty()) throw UsageError("render dataset: give exactly one of --maps and --labels");
    const terrain::Heightmap t = terrain::loadRaster(da->terrain, da->load);
    app::DatasetConfig config = da->config;
    if (da->trial.empty() != da->trial_dir.empty()) throw UsageError("render dataset: --trial and --dir go together");
    if (!da->trial.empty()) {
      const auto tile = parseTile(da->trial);
      config.trial = app::DatasetConfig::Trial{tile[0], tile[1], terrain::parseDirection(da->trial_dir), da->approach_m};
    }
    if (!da->path.empty())
      for (const plan::Waypoint& w : plan::readLineString(da->path)) {
        const auto local = t.geometry.fromCrs(w.x, w.y);
        config.path_m.push_back({local[0], local[1]});
      }
    const auto t0 = std::chrono::steady_clock::now();
    const app::DatasetSummary s =
        da->maps.empty() ? app::writeDatasetFromLabels(t, terrain::loadRaster(da->labels), config, da->out)
                         : app::writeDataset(t, label::loadMapsGeoTiff(da->maps), config, da->out);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double all = std::max<double>(1, s.pixels_traversable + s.pixels_not_traversable + s.pixels_unknown + s.pixels_sky + s.pixels_robot);
    std::cout << "wrote " << s.frames << " frames to " << da->out << " in " << wall << " s: traversable "
              << 100 * s.pixels_traversable / all << " %, not traversable " << 100 * s.pixels_not_traversable / all
              << " %, unknown " << 100 * s.pixels_unknown / all << " %, sky " << 100 * s.pixels_sky / all << " %, robot "
              << 100 * s.pixels_robot / all << " %\n";
    if (!da->mosaic.empty()) {
      app::writeDatasetMosaic(da->out, da->mosaic);
      std::cout << "mosaic: " << da->mosaic << "\n";
    }
  });

  auto pa = std::make_shared<PathsArgs>();
  CLI::App* p = render->add_subcommand("paths", "Every path in its own colour over a hillshade, start and goal marked");
  p->add_option("--terrain", pa->terrain, "Terrain raster")->required();
  p->add_option("paths", pa->paths, "Path GeoJSON files")->required();
  p->add_option("--labels", pa->labels, "Comma-separated legend labels (default: the robots in the files)");
  p->add_option("-o,--output", pa->out, "PNG file")->required();
  addRasterLoadOptions(*p, pa->load);
  p->callback([pa] {
    const terrain::Heightmap t = terrain::loadRaster(pa->terrain, pa->load);
    std::vector<std::string> labels;
    std::stringstream ss(pa->labels);
    for (std::string l; std::getline(ss, l, ',');) labels.push_back(l);
    if (!labels.empty() && labels.size() != pa->paths.size())
      throw UsageError("--labels has " + std::to_string(labels.size()) + " names for " + std::to_string(pa->paths.size()) + " paths");
    std::vector<label::FigurePath> figure;
    for (size_t i = 0; i < pa->paths.size(); ++i) {
      label::FigurePath fp;
      fp.label = labels.empty() ? std::filesystem::path(pa->paths[i]).stem().string() : labels[i];
      for (const plan::Waypoint& w : plan::readLineString(pa->paths[i])) {
        const auto local = t.geometry.fromCrs(w.x, w.y);
        fp.points.push_back({local[0], local[1]});
      }
      figure.push_back(std::move(fp));
    }
    label::writePathsPng(pa->out, t, figure);
    std::cout << "wrote " << pa->out << "\n";
  });
}

}  // namespace travsim::cli
