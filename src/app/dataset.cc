#include "app/dataset.h"

#include "common/files.h"
#include "common/hash.h"
#include "label/label.h"
#include "common/units.h"
#include "sim/sim.h"
#include "terrain/features.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>
#include <cstdio>
#include <functional>
#include <filesystem>
#include <fstream>

namespace travsim::app {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// Frame k's seed: every random choice of that frame (place, heading, sun, exposure) comes from it.
std::uint64_t frameSeed(std::uint64_t seed, std::size_t k) { return mix64(seed ^ mix64(static_cast<std::uint64_t>(k) + 1)); }
double unit(std::uint64_t seed, int k) { return static_cast<double>(mix64(seed * 0x2545f4914f6cdd1dULL + k) >> 11) * 0x1.0p-53; }

// The direction of the 8 nearest to a heading.
terrain::Direction directionOfHeading(double yaw_rad) {
  double best = 1e9;
  terrain::Direction out = terrain::Direction::E;
  for (terrain::Direction d : terrain::kDirections) {
    const double e = std::abs(std::remainder(yaw_rad - terrain::directionYawRad(d), 2 * kPi));
    if (e < best) best = e, out = d;
  }
  return out;
}


// What labels a pixel: P(success) (or a 0/1 label) at a ground point seen looking along `heading`;
// NaN unknown. `stands` are the tiles frames may be taken on.
struct Labeller {
  std::function<double(double x_m, double y_m, terrain::Direction away)> at;
  std::vector<terrain::TileIndex> stands;
  double tile_m = 0.65;
  json source;
};

// The config with every camera field filled: flags, else the robot's sidecar, else the defaults.
DatasetConfig withCamera(DatasetConfig c, const sim::RobotSpec& robot) {
  if (!c.camera_forward_m) c.camera_forward_m = robot.camera_forward_m >= 0 ? robot.camera_forward_m : 0.5 * robot.footprint_m[0];
  if (!c.camera_height_m) c.camera_height_m = robot.camera_height_m;
  if (!c.camera_pitch_deg) c.camera_pitch_deg = robot.camera_pitch_deg;
  if (!c.vfov_deg) c.vfov_deg = robot.camera_vfov_deg;
  return c;
}

void checkConfig(const DatasetConfig& c) {
  if (c.frames < 1 || c.frames > 1000000) throw DatasetError("render dataset: --frames must be in [1, 1000000]");
  if (c.width < 16 || c.height < 16 || c.width > 4096 || c.height > 4096)
    throw DatasetError("render dataset: image size must be 16..4096 a side");
  if (!(*c.vfov_deg > 1 && *c.vfov_deg < 170)) throw DatasetError("render dataset: --vfov-deg must be in (1, 170)");
  if (!(*c.camera_height_m >= 0 && *c.camera_height_m <= 10)) throw DatasetError("render dataset: --camera-height-m must be in [0, 10]");
  if (!(std::abs(*c.camera_pitch_deg) <= 89)) throw DatasetError("render dataset: --camera-pitch-deg must be in [-89, 89]");
  if (!(*c.camera_forward_m >= -10 && *c.camera_forward_m <= 10)) throw DatasetError("render dataset: --camera-forward-m must be in [-10, 10]");
  if (!(c.threshold > 0 && c.threshold <= 1)) throw DatasetError("render dataset: --threshold must be in (0, 1]");
  if (!c.path_m.empty() && !(c.every_m >= 0.01 && c.every_m <= 100)) throw DatasetError("render dataset: --every-m must be in [0.01, 100]");
  if (!c.path_m.empty() && c.path_m.size() < 2) throw DatasetError("render dataset: a path needs at least two points");
  if (!c.path_m.empty() && c.trial) throw DatasetError("render dataset: give a path or a trial, not both");
  if (c.trial && !(c.every_s >= 0.01 && c.every_s <= 10)) throw DatasetError("render dataset: --every-s must be in [0.01, 10]");
}

struct FramePose {
  double x = 0, y = 0, yaw = 0;
  std::uint64_t seed = 0;
  std::vector<double> qpos;  ///< a trial's state: the robot as it was (else placed at x, y, yaw)
};

// Every `every` metres along the polyline, heading along the segment.
std::vector<FramePose> posesAlongPath(const std::vector<std::array<double, 2>>& path, double every, std::uint64_t seed) {
  std::vector<FramePose> out;
  double carried = 0;
  for (size_t i = 1; i < path.size(); ++i) {
    const double dx = path[i][0] - path[i - 1][0], dy = path[i][1] - path[i - 1][1], len = std::hypot(dx, dy);
    if (len <= 0) continue;
    double s = carried;  // distance along this segment of the next frame
    for (; s <= len + 1e-9; s += every)
      out.push_back({path[i - 1][0] + dx * s / len, path[i - 1][1] + dy * s / len, std::atan2(dy, dx),
                     frameSeed(seed, out.size()), {}});
    carried = s - len;
  }
  return out;
}

DatasetSummary writeFrames(const terrain::Heightmap& terrain, const Labeller& lab, const DatasetConfig& config,
                           const std::string& out_dir) {
  const sim::RobotSpec robot = sim::loadRobot(config.robot);
  const DatasetConfig c = withCamera(config, robot);
  checkConfig(c);
  const terrain::TileGrid grid = terrain::makeTileGrid(terrain.geometry, lab.tile_m);
  const sim::World world = sim::buildWorld(terrain, robot);
  sim::DataPtr d = sim::makeData(world);
  sim::Renderer renderer(world, c.width, c.height, sim::Quality::Fast, lab.tile_m);
  const double forward = *c.camera_forward_m, pitch = degToRad(*c.camera_pitch_deg);

  std::vector<FramePose> poses;
  if (c.trial) {
    std::string why;
    if (!sim::transitionPlaceable(world, grid, c.trial->row, c.trial->col, c.trial->dir, &why))
      throw DatasetError("render dataset: trial: " + why);
    sim::TrialSpec spec;
    spec.row = c.trial->row, spec.col = c.trial->col, spec.dir = c.trial->dir, spec.seed = c.seed;
    spec.approach_m = c.trial->approach_m, spec.approach_turn_rad = sim::approachTurnFromSeed(c.seed);
    double next_s = 0;
    const mjModel* m = world.model();
    spec.observer = [&](const mjData* s) {
      if (s->time + 1e-9 < next_s) return;
      next_s += c.every_s;
      FramePose p;
      p.seed = frameSeed(c.seed, poses.size());
      p.qpos.assign(s->qpos, s->qpos + m->nq);
      poses.push_back(std::move(p));
    };
    sim::runTrial(world, d.get(), grid, spec);
  } else if (!c.path_m.empty()) {
    poses = posesAlongPath(c.path_m, c.every_m, c.seed);
    for (const FramePose& p : poses)
      if (!world.insideTerrain(p.x, p.y)) throw DatasetError("render dataset: the path leaves the terrain");
  } else {
    if (lab.stands.empty()) throw DatasetError("render dataset: the labels know no tile of this terrain");
    for (int k = 0; k < c.frames; ++k) {
      const std::uint64_t frame_seed = frameSeed(c.seed, static_cast<std::size_t>(k));
      const terrain::TileIndex at = lab.stands[static_cast<size_t>(unit(frame_seed, 0) * lab.stands.size()) % lab.stands.size()];
      poses.push_back({grid.centerX(at.col) + (unit(frame_seed, 1) - 0.5) * 0.5 * grid.tile_m,
                       grid.centerY(at.row) + (unit(frame_seed, 2) - 0.5) * 0.5 * grid.tile_m,
                       (2 * unit(frame_seed, 3) - 1) * kPi, frame_seed, {}});
    }
  }
  if (poses.empty()) throw DatasetError("render dataset: no frame to render (a path without length?)");
  for (const char* sub : {"rgb", "depth", "trav", "trav_prob", "segment"}) fs::create_directories(fs::path(out_dir) / sub);
  const std::string terrain_id = label::terrainHash(terrain);
  // Every frame depends on its own pose and seed only, so workers (each with its own GL context and
  // mjData) take frames in any order and the files are the same for any thread count.
  std::vector<std::string> lines(poses.size());
  std::vector<DatasetSummary> sums(poses.size());
  const int workers = std::clamp(c.threads, 1, static_cast<int>(poses.size()));
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&](sim::Renderer& renderer, mjData* d) {
    const size_t n = static_cast<size_t>(c.width) * c.height;
    std::vector<std::uint16_t> depth_mm(n), segment(n);
    std::vector<std::uint8_t> cls(n), prob(n);
    for (size_t k = next++; k < poses.size() && !failed; k = next++) {
      DatasetSummary& sum = sums[k];
      const FramePose& pose = poses[k];
      const std::uint64_t frame_seed = pose.seed;
      // Domain randomisation (dataset.json lists the ranges): sun, intensity, exposure.
      const double sun_az = 2 * kPi * unit(frame_seed, 4), sun_el = degToRad(25 + 45 * unit(frame_seed, 5));
      const double intensity = 0.55 + 0.4 * unit(frame_seed, 6), exposure = 0.85 + 0.3 * unit(frame_seed, 7);
      const double toward[3] = {-std::cos(sun_el) * std::cos(sun_az), -std::cos(sun_el) * std::sin(sun_az), -std::sin(sun_el)};
      renderer.setSun(toward, intensity);
      if (pose.qpos.empty()) {
        sim::placeRobotOnGround(world, d, pose.x, pose.y, pose.yaw);
      } else {
        std::copy(pose.qpos.begin(), pose.qpos.end(), d->qpos);  // the picture needs positions only
      }
      mj_forward(world.model(), d);
      const sim::BaseState b = sim::baseState(world, d);
      sim::PinholeCamera cam;
      cam.x_m = b.x + forward * std::cos(b.yaw), cam.y_m = b.y + forward * std::sin(b.yaw), cam.z_m = b.z + *c.camera_height_m;
      cam.yaw_rad = b.yaw, cam.pitch_down_rad = pitch, cam.vfov_deg = *c.vfov_deg;
      sim::DepthImage img = renderer.renderPinhole(d, cam, true);
      std::array<std::uint8_t, 256> exposed;
      for (int v = 0; v < 256; ++v) exposed[static_cast<size_t>(v)] = static_cast<std::uint8_t>(std::clamp(std::lround(v * exposure), 0L, 255L));
      for (std::uint8_t& v : img.rgb.rgb) v = exposed[v];
      // Camera axes (OpenCV): x right, y down, z forward.
      const double cp = std::cos(pitch), sp = std::sin(pitch), cy = std::cos(cam.yaw_rad), sy = std::sin(cam.yaw_rad);
      const double fwd[3] = {cp * cy, cp * sy, -sp}, right[3] = {sy, -cy, 0}, down[3] = {-sp * cy, -sp * sy, -cp};
      const terrain::Direction away = directionOfHeading(cam.yaw_rad);
      for (int v = 0; v < c.height; ++v)
        for (int u = 0; u < c.width; ++u) {
          const size_t i = static_cast<size_t>(v) * c.width + u;
          const double z = img.depth_m[i];
          segment[i] = static_cast<std::uint16_t>(img.geom[i] + 1);
          depth_mm[i] = static_cast<std::uint16_t>(std::clamp(std::lround(z * 1000.0), 0L, 65535L));
          prob[i] = 255;
          if (z <= 0) {
            cls[i] = static_cast<std::uint8_t>(PixelClass::Sky), ++sum.pixels_sky;
            continue;
          }
          const double xn = (u + 0.5 - img.cx) / img.fx, yn = (v + 0.5 - img.cy) / img.fy;
          double p[3];
          for (int a = 0; a < 3; ++a) p[a] = (a == 0 ? cam.x_m : a == 1 ? cam.y_m : cam.z_m) + z * (fwd[a] + xn * right[a] + yn * down[a]);
          // MuJoCo's segmentation says what the pixel shows: the hfield (ground and rocks) or a robot part.
          if (img.geom[i] >= 0 && img.geom[i] != world.terrain_geom) {
            cls[i] = static_cast<std::uint8_t>(PixelClass::Robot), ++sum.pixels_robot;
            continue;
          }
          const double pr = lab.at(p[0], p[1], away);
          if (std::isnan(pr)) {
            cls[i] = static_cast<std::uint8_t>(PixelClass::Unknown), ++sum.pixels_unknown;
            continue;
          }
          prob[i] = static_cast<std::uint8_t>(std::lround(254 * pr));
          if (pr >= c.threshold) cls[i] = static_cast<std::uint8_t>(PixelClass::Traversable), ++sum.pixels_traversable;
          else cls[i] = static_cast<std::uint8_t>(PixelClass::NotTraversable), ++sum.pixels_not_traversable;
        }
      char name[32];
      std::snprintf(name, sizeof name, "%06zu.png", k);
      const fs::path root(out_dir);
      sim::writePng((root / "rgb" / name).string(), img.rgb, 1);
      // zlib level 1: level 6 made a 640 x 480 frame 13 % slower (6.9 against 7.8 frames/s).
      sim::writeGrayPng((root / "depth" / name).string(), depth_mm, c.width, c.height, 1);
      sim::writeGrayPng((root / "trav" / name).string(), cls, c.width, c.height, 1);
      sim::writeGrayPng((root / "trav_prob" / name).string(), prob, c.width, c.height, 1);
      sim::writeGrayPng((root / "segment" / name).string(), segment, c.width, c.height, 1);
      const json to_world = json::array({json::array({right[0], down[0], fwd[0], cam.x_m}), json::array({right[1], down[1], fwd[1], cam.y_m}),
                                         json::array({right[2], down[2], fwd[2], cam.z_m}), json::array({0, 0, 0, 1})});
      lines[k] = json{{"frame", k},
                      {"rgb", std::string("rgb/") + name},
                      {"depth", std::string("depth/") + name},
                      {"trav", std::string("trav/") + name},
                      {"trav_prob", std::string("trav_prob/") + name},
                      {"segment", std::string("segment/") + name},
                      {"sun", {{"azimuth_deg", sun_az * 180 / kPi}, {"elevation_deg", sun_el * 180 / kPi}, {"intensity", intensity}}},
                      {"exposure", exposure},
                      {"width", c.width},
                      {"height", c.height},
                      {"intrinsics", {{"fx", img.fx}, {"fy", img.fy}, {"cx", img.cx}, {"cy", img.cy}}},
                      {"camera_to_world", to_world},
                      {"label_direction", terrain::directionName(away)},
                      {"robot_pose", {{"x_m", b.x}, {"y_m", b.y}, {"z_m", b.z}, {"yaw_rad", b.yaw}, {"roll_rad", b.roll}, {"pitch_rad", b.pitch}}},
                      {"terrain", terrain_id},
                      {"seed", frame_seed}}
                     .dump() +
                "\n";
      sum.frames = 1;
    }
  };
  auto guarded = [&](sim::Renderer* renderer, mjData* d) {
    try {
      if (renderer) return work(*renderer, d);
      sim::Renderer own(world, c.width, c.height, sim::Quality::Fast, lab.tile_m);
      sim::DataPtr own_data = sim::makeData(world);
      work(own, own_data.get());
    } catch (...) {
      failed = true;
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(guarded, nullptr, nullptr);
  guarded(&renderer, d.get());
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  DatasetSummary sum;
  std::string frames_jsonl;
  for (size_t k = 0; k < poses.size(); ++k) {
    frames_jsonl += lines[k];
    sum.frames += sums[k].frames;
    sum.pixels_traversable += sums[k].pixels_traversable, sum.pixels_not_traversable += sums[k].pixels_not_traversable;
    sum.pixels_unknown += sums[k].pixels_unknown, sum.pixels_sky += sums[k].pixels_sky, sum.pixels_robot += sums[k].pixels_robot;
  }
  const std::int64_t ground = sum.pixels_traversable + sum.pixels_not_traversable + sum.pixels_unknown + sum.pixels_robot;
  if (ground == 0)
    throw DatasetError("render dataset: every frame saw only sky (camera pitch " + std::to_string(*c.camera_pitch_deg) +
                       " deg, vertical view " + std::to_string(*c.vfov_deg) + " deg): point the camera down (--camera-pitch-deg)");
  writeFileAtomically((fs::path(out_dir) / "frames.jsonl").string(), frames_jsonl);
  json geoms = json::array();
  const mjModel* m = world.model();
  for (int g = 0; g < m->ngeom; ++g) {
    const char* gname = mj_id2name(m, mjOBJ_GEOM, g);
    const char* bname = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g]);
    geoms.push_back({{"segment_id", g + 1}, {"geom", gname ? gname : ""}, {"body", bname ? bname : ""},
                     {"kind", g == world.terrain_geom ? "terrain" : "robot"}});
  }
  const json dataset{
      {"robot", world.robot.name},
      {"segment_geoms", geoms},
      {"randomisation", {{"sun_azimuth_deg", {0, 360}}, {"sun_elevation_deg", {25, 70}}, {"sun_intensity", {0.55, 0.95}},
                         {"exposure", {0.85, 1.15}}, {"per", "frame, from the frame's seed"}}},
      {"labels", lab.source},
      {"frames", sum.frames},
      {"seed", c.seed},
      {"classes", {{{"id", 0}, {"name", "unused"}},
                   {{"id", 1}, {"name", "traversable"}, {"rgb", {60, 160, 60}}},
                   {{"id", 2}, {"name", "not_traversable"}, {"rgb", {200, 50, 40}}},
                   {{"id", 3}, {"name", "unknown"}, {"rgb", {120, 120, 120}}},
                   {{"id", 4}, {"name", "sky"}, {"rgb", {110, 160, 230}}},
                   {{"id", 5}, {"name", "robot"}, {"rgb", {240, 200, 30}}}}},
      {"label_rule", "a pixel's 3-D point (depth unprojected) lies in a tile; its class is traversable when the map's P(success) "
                     "for leaving that tile toward the neighbour nearest the camera's heading is >= threshold, else not "
                     "traversable; unknown off the map or where P is NaN; sky where nothing was hit; robot where the point is "
                     "a robot geom in MuJoCo's segmentation render"},
      {"threshold", c.threshold},
      {"trav_prob", "round(254 x P); 255 where the pixel has no probability"},
      {"depth", "uint16 millimetres along the optical axis; 0 = no return"},
      {"camera", {{"forward_m", forward}, {"height_m", *c.camera_height_m}, {"pitch_down_deg", *c.camera_pitch_deg}, {"vfov_deg", *c.vfov_deg},
                  {"width", c.width}, {"height", c.height}, {"axes", "x right, y down, z forward (OpenCV)"}}},
      {"terrain", {{"id", terrain_id}, {"crs_wkt", terrain.geometry.crs_wkt}, {"geotransform", terrain.geometry.geotransform},
                   {"frame", "local: x east from the west edge, y north from the south edge, m"}}},
      {"pixels", {{"traversable", sum.pixels_traversable}, {"not_traversable", sum.pixels_not_traversable},
                  {"unknown", sum.pixels_unknown}, {"sky", sum.pixels_sky}, {"robot", sum.pixels_robot}}}};
  writeFileAtomically((fs::path(out_dir) / "dataset.json").string(), dataset.dump(2) + "\n");
  return sum;
}

}  // namespace

DatasetSummary writeDataset(const terrain::Heightmap& terrain, const label::TraversabilityMaps& maps,
                            const DatasetConfig& c, const std::string& out_dir) {
  const terrain::TileGrid grid = terrain::makeTileGrid(terrain.geometry, maps.tile_m);
  if (grid.rows != maps.geometry.rows || grid.cols != maps.geometry.cols)
    throw DatasetError("render dataset: the maps' " + std::to_string(maps.geometry.rows) + " x " +
                       std::to_string(maps.geometry.cols) + " tiles do not fit this terrain's " + std::to_string(grid.rows) +
                       " x " + std::to_string(grid.cols) + " at " + std::to_string(maps.tile_m) + " m");
  Labeller lab;
  lab.tile_m = maps.tile_m;
  lab.source = {{"kind", "maps"}, {"robot", maps.robot}, {"tile_m", maps.tile_m}};
  lab.at = [&maps, grid](double x, double y, terrain::Direction away) {
    const terrain::TileIndex t = grid.tileAt(x, y);
    return grid.contains(t) ? static_cast<double>(maps.p[static_cast<size_t>(away)](t.row, t.col)) : std::nan("");
  };
  for (int r = 0; r < grid.rows; ++r)
    for (int col = 0; col < grid.cols; ++col) {
      bool known = false;
      for (const auto& band : maps.p) known |= !std::isnan(band(r, col));
      if (known) lab.stands.push_back({r, col});
    }
  return writeFrames(terrain, lab, c, out_dir);
}

DatasetSummary writeDatasetFromLabels(const terrain::Heightmap& terrain, const terrain::Heightmap& labels,
                                      const DatasetConfig& c, const std::string& out_dir) {
  const auto& g = labels.geometry;
  if (g.rows != terrain.geometry.rows || g.cols != terrain.geometry.cols)
    throw DatasetError("render dataset: the labels' " + std::to_string(g.rows) + " x " + std::to_string(g.cols) +
                       " cells do not match the terrain's " + std::to_string(terrain.geometry.rows) + " x " +
                       std::to_string(terrain.geometry.cols));
  Labeller lab;
  lab.source = {{"kind", "geometric labels"}, {"values", "1 traversable, 0 not, NaN unknown, per terrain cell"}};
  lab.at = [&labels](double x, double y, terrain::Direction) {
    const auto& lg = labels.geometry;
    const int col = static_cast<int>(std::floor(x / lg.resolution_m)), row = static_cast<int>(std::floor(lg.rows - y / lg.resolution_m));
    return row >= 0 && col >= 0 && row < lg.rows && col < lg.cols ? static_cast<double>(labels.elevation_m(row, col)) : std::nan("");
  };
  const terrain::TileGrid grid = terrain::makeTileGrid(terrain.geometry, lab.tile_m);
  for (int r = 0; r < grid.rows; ++r)
    for (int col = 0; col < grid.cols; ++col)
      if (!std::isnan(lab.at(grid.centerX(col), grid.centerY(r), terrain::Direction::N))) lab.stands.push_back({r, col});
  return writeFrames(terrain, lab, c, out_dir);
}

void writeDatasetMosaic(const std::string& dataset_dir, const std::string& png_path, int frames, int cell_width) {
  const fs::path root(dataset_dir);
  std::ifstream meta_in(root / "dataset.json");
  if (!meta_in) throw DatasetError(dataset_dir + ": no dataset.json (not a travsim render dataset output)");
  json meta;
  std::vector<json> index;
  std::array<cv::Vec3b, 256> palette{};  // BGR per class id
  try {
    meta = json::parse(meta_in);
    std::ifstream lines(root / "frames.jsonl");
    for (std::string line; std::getline(lines, line);)
      if (!line.empty()) {
        index.push_back(json::parse(line));
        for (const char* key : {"rgb", "trav", "depth"}) index.back().at(key).get<std::string>();
      }
    for (const json& k : meta.at("classes"))
      if (k.contains("rgb")) palette[k.at("id").get<size_t>() & 255] = {k["rgb"][2].get<std::uint8_t>(), k["rgb"][1].get<std::uint8_t>(), k["rgb"][0].get<std::uint8_t>()};
  } catch (const json::exception& e) {
    throw DatasetError(dataset_dir + ": dataset.json or frames.jsonl is not what render dataset writes: " + e.what());
  }
  if (index.empty()) throw DatasetError(dataset_dir + ": frames.jsonl lists no frame");
  if (frames < 1 || cell_width < 16 || cell_width > 4096) throw DatasetError("dataset mosaic: frames >= 1 and a cell 16..4096 px wide");
  const int rows = std::min<int>(frames, static_cast<int>(index.size()));
  cv::Mat mosaic;
  for (int r = 0; r < rows; ++r) {
    const json& f = index[static_cast<size_t>(r) * index.size() / rows];
    auto read = [&](const char* key, int flags) {
      const std::string file = (root / f.at(key).get<std::string>()).string();
      cv::Mat m = cv::imread(file, flags);
      if (m.empty()) throw DatasetError(file + ": cannot be read");
      return m;
    };
    const cv::Mat rgb = read("rgb", cv::IMREAD_COLOR), cls = read("trav", cv::IMREAD_UNCHANGED), depth = read("depth", cv::IMREAD_UNCHANGED);
    cv::Mat grey, labelled(rgb.size(), CV_8UC3);
    cv::cvtColor(rgb, grey, cv::COLOR_BGR2GRAY);
    for (int y = 0; y < rgb.rows; ++y)
      for (int x = 0; x < rgb.cols; ++x) {
        const cv::Vec3b c = palette[cls.at<std::uint8_t>(y, x)];
        const int g = grey.at<std::uint8_t>(y, x);
        for (int a = 0; a < 3; ++a) labelled.at<cv::Vec3b>(y, x)[a] = static_cast<std::uint8_t>((2 * c[a] + g) / 3);
      }
    double far_mm = 1;
    cv::minMaxLoc(depth, nullptr, &far_mm);
    cv::Mat depth8, depth_colour;
    depth.convertTo(depth8, CV_8U, 255.0 / std::max(far_mm, 1.0));
    cv::applyColorMap(255 - depth8, depth_colour, cv::COLORMAP_TURBO);
    depth_colour.setTo(cv::Scalar(0, 0, 0), depth == 0);
    const int cell_height = cell_width * rgb.rows / rgb.cols;
    std::vector<cv::Mat> cells;
    for (const cv::Mat* m : std::array<const cv::Mat*, 3>{&rgb, &labelled, &depth_colour}) {
      cv::Mat small;
      cv::resize(*m, small, {cell_width, cell_height}, 0, 0, cv::INTER_AREA);
      cells.push_back(small);
    }
    cv::Mat row;
    cv::hconcat(cells, row);
    if (mosaic.empty()) mosaic = row;
    else cv::vconcat(mosaic, row, mosaic);
  }
  for (int col = 0; col < 3; ++col)
    cv::putText(mosaic, std::array<const char*, 3>{"RGB", "traversability (robot's maps)", "depth"}[static_cast<size_t>(col)],
                {col * cell_width + 6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  std::vector<std::uint8_t> rgb_bytes(mosaic.total() * 3);
  cv::Mat as_rgb(mosaic.rows, mosaic.cols, CV_8UC3, rgb_bytes.data());
  cv::cvtColor(mosaic, as_rgb, cv::COLOR_BGR2RGB);
  sim::writePng(png_path, sim::Image{mosaic.cols, mosaic.rows, std::move(rgb_bytes)});
}

}  // namespace travsim::app
