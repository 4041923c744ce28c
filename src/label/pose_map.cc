#include "label/pose_map.h"

#include "common/cluster.h"

#include "common/parallel.h"
#include "common/units.h"

#include "label/campaign.h"

#include "sim/controller.h"
#include "terrain/raster_io.h"

#include <nlohmann/json.hpp>
#include <sqlite3.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <set>
#include <tuple>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;
using nlohmann::json;

namespace travsim::label {
namespace {


double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The footprint at (x, y, yaw) lies inside the terrain over known cells.
bool placeable(const sim::World& w, double x, double y, double yaw) {
  const double hl = 0.5 * w.robot.footprint_m[0], hw = 0.5 * w.robot.footprint_m[1];
  const double step = std::max(w.terrain.geometry.resolution_m, 0.02);
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (double u = -hl; u <= hl + 1e-9; u += step)
    for (double v = -hw; v <= hw + 1e-9; v += step)
      if (std::isnan(w.terrainHeight(x + c * u - s * v, y + s * u + c * v))) return false;
  return true;
}

class PoseStore {
 public:
  PoseStore(const std::string& path, const std::string& ident) : path_(path) {
    if (sqlite3_open(path.c_str(), &db_) != SQLITE_OK) throw PoseMapError(path + ": cannot open: " + sqlite3_errmsg(db_));
    exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;"
         "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);"
         "CREATE TABLE IF NOT EXISTS poses (row INTEGER, col INTEGER, heading INTEGER, roll REAL, pitch REAL, height REAL,"
         " contacts INTEGER, spread REAL, stable INTEGER, settle_s REAL, slide_m REAL, PRIMARY KEY (row, col, heading));");
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db_, "SELECT value FROM meta WHERE key = 'ident'", -1, &st, nullptr);
    if (sqlite3_step(st) == SQLITE_ROW) {
      const std::string old = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
      sqlite3_finalize(st);
      if (old != ident)
        throw PoseMapError(path + " holds poses of another run (" + old + "); remove it or choose another output");
    } else {
      sqlite3_finalize(st);
      sqlite3_prepare_v2(db_, "INSERT INTO meta VALUES ('ident', ?1)", -1, &st, nullptr);
      sqlite3_bind_text(st, 1, ident.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_step(st);
      sqlite3_finalize(st);
    }
  }
  ~PoseStore() { sqlite3_close(db_); }

  std::vector<PoseSample> all() const {
    std::vector<PoseSample> out;
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db_, "SELECT row, col, heading, roll, pitch, height, contacts, spread, stable, settle_s, slide_m FROM poses", -1, &st, nullptr);
    while (sqlite3_step(st) == SQLITE_ROW) {
      PoseSample p;
      p.row = sqlite3_column_int(st, 0), p.col = sqlite3_column_int(st, 1), p.heading_deg = sqlite3_column_int(st, 2);
      p.pose.roll_rad = sqlite3_column_double(st, 3), p.pose.pitch_rad = sqlite3_column_double(st, 4);
      p.pose.height_m = sqlite3_column_double(st, 5), p.pose.contacts = sqlite3_column_int(st, 6);
      p.pose.spread_m = sqlite3_column_double(st, 7), p.pose.stable = sqlite3_column_int(st, 8) != 0;
      p.pose.settle_s = sqlite3_column_double(st, 9), p.pose.slide_m = sqlite3_column_double(st, 10);
      out.push_back(p);
    }
    sqlite3_finalize(st);
    return out;
  }
  void insert(const std::vector<PoseSample>& batch) {
    exec("BEGIN");
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db_, "INSERT OR REPLACE INTO poses VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)", -1, &st, nullptr);
    for (const PoseSample& p : batch) {
      sqlite3_reset(st);
      sqlite3_bind_int(st, 1, p.row), sqlite3_bind_int(st, 2, p.col), sqlite3_bind_int(st, 3, static_cast<int>(std::lround(p.heading_deg)));
      sqlite3_bind_double(st, 4, p.pose.roll_rad), sqlite3_bind_double(st, 5, p.pose.pitch_rad);
      sqlite3_bind_double(st, 6, p.pose.height_m), sqlite3_bind_int(st, 7, p.pose.contacts);
      sqlite3_bind_double(st, 8, p.pose.spread_m), sqlite3_bind_int(st, 9, p.pose.stable);
      sqlite3_bind_double(st, 10, p.pose.settle_s), sqlite3_bind_double(st, 11, p.pose.slide_m);
      if (sqlite3_step(st) != SQLITE_DONE) {
        const std::string msg = sqlite3_errmsg(db_);
        sqlite3_finalize(st);
        throw PoseMapError(path_ + ": " + msg);
      }
    }
    sqlite3_finalize(st);
    exec("COMMIT");
  }

 private:
  void exec(const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string msg = err ? err : "?";
      sqlite3_free(err);
      throw PoseMapError(path_ + ": " + msg);
    }
  }
  sqlite3* db_ = nullptr;
  std::string path_;
};

std::string methodName(PoseMethod m) { return m == PoseMethod::Physics ? "physics" : "quasi-static"; }

std::vector<float> patchAt(const terrain::Heightmap& t, double x, double y, double yaw, const PatchConfig& c, int* rows, int* cols) {
  *rows = std::max(1, static_cast<int>(std::lround(c.size_x_m / c.resolution_m)));
  *cols = std::max(1, static_cast<int>(std::lround(c.size_y_m / c.resolution_m)));
  const double centre = terrain::heightAt(t, x, y);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  std::vector<float> out(static_cast<size_t>(*rows) * *cols);
  for (int i = 0; i < *rows; ++i)
    for (int j = 0; j < *cols; ++j) {
      const double fwd = 0.5 * c.size_x_m - (i + 0.5) * c.resolution_m;  // row 0: front
      const double left = 0.5 * c.size_y_m - (j + 0.5) * c.resolution_m;  // column 0: left
      const double h = terrain::heightAt(t, x + cy * fwd - sy * left, y + sy * fwd + cy * left);
      out[static_cast<size_t>(i) * *cols + j] = static_cast<float>(h - centre);
    }
  return out;
}

}  // namespace

namespace {

// The sample grid: every cell centre at `stride`, at each heading, that the robot can be placed on;
// samples already in the store count as resumed.
std::vector<PoseSample> planSamples(const PoseMapConfig& config, const sim::World& world, const terrain::Heightmap& map,
                                    double stride, int rows, int cols, const PoseStore& store, PoseMapSummary& summary) {
  std::set<std::tuple<int, int, int>> have;
  for (const PoseSample& p : store.all()) have.insert({p.row, p.col, static_cast<int>(std::lround(p.heading_deg))});
  summary.rows = rows, summary.cols = cols;
  std::vector<PoseSample> todo;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      for (int k = 0; k < config.headings; ++k) {
        PoseSample s;
        s.row = i, s.col = j;
        s.x_m = (j + 0.5) * stride, s.y_m = map.geometry.heightM() - (i + 0.5) * stride;
        s.heading_deg = 360.0 / config.headings * k;
        if (!placeable(world, s.x_m, s.y_m, degToRad(s.heading_deg))) {
          ++summary.skipped;
          continue;
        }
        if (have.count({i, j, static_cast<int>(std::lround(s.heading_deg))})) {
          ++summary.resumed;
          continue;
        }
        todo.push_back(s);
      }
  return todo;
}

// One placement settled; `data` is the calling worker's (made on first use).
PoseSample settleSample(const PoseMapConfig& config, const sim::World& world, const sim::SupportGeometry& support,
                        sim::DataPtr& data, PoseSample s) {
  const double yaw = degToRad(s.heading_deg);
  if (config.method == PoseMethod::Physics) {
    if (!data) data = sim::makeData(world);
    // A fresh controller per placement: no state carries from one sample to the next.
    auto controller = sim::makeController(world);
    s.pose = sim::settlePhysics(world, data.get(), *controller, s.x_m, s.y_m, yaw, config.max_time_s);
  } else {
    s.pose = sim::settleQuasiStatic(world, support, s.x_m, s.y_m, yaw);
  }
  return s;
}

// A sample's key under MPI: its cell and heading index, which a worker turns back into the sample.
std::int64_t sampleKey(const PoseSample& s, int cols, int headings) {
  const int k = static_cast<int>(std::lround(s.heading_deg / (360.0 / headings))) % headings;
  return (static_cast<std::int64_t>(s.row) * cols + s.col) * headings + k;
}

PoseSample sampleOfKey(std::int64_t key, const terrain::Heightmap& map, double stride, int cols, int headings) {
  PoseSample s;
  const std::int64_t cell = key / headings;
  s.row = static_cast<int>(cell / cols), s.col = static_cast<int>(cell % cols);
  s.x_m = (s.col + 0.5) * stride, s.y_m = map.geometry.heightM() - (s.row + 0.5) * stride;
  s.heading_deg = 360.0 / headings * static_cast<double>(key % headings);
  return s;
}

std::string encodeSample(const PoseSample& s) {
  cluster::ByteWriter w;
  w.put(s.row).put(s.col).put(s.x_m).put(s.y_m).put(s.heading_deg);
  const sim::PoseResult& p = s.pose;
  w.put(p.roll_rad).put(p.pitch_rad).put(p.height_m).put(p.contacts).put(p.spread_m).put(static_cast<std::int32_t>(p.stable));
  w.put(p.settle_s).put(p.slide_m);
  return w.take();
}

PoseSample decodeSample(const std::string& bytes) {
  cluster::ByteReader in(bytes);
  PoseSample s;
  s.row = in.get<int>(), s.col = in.get<int>(), s.x_m = in.get<double>(), s.y_m = in.get<double>(), s.heading_deg = in.get<double>();
  sim::PoseResult& p = s.pose;
  p.roll_rad = in.get<double>(), p.pitch_rad = in.get<double>(), p.height_m = in.get<double>(), p.contacts = in.get<int>();
  p.spread_m = in.get<double>(), p.stable = in.get<std::int32_t>() != 0, p.settle_s = in.get<double>(), p.slide_m = in.get<double>();
  if (!in.done()) throw cluster::ClusterError("settle: a placement result has trailing bytes");
  return s;
}

json poseConfigJson(const PoseMapConfig& c) {
  return {{"robot", c.robot}, {"terrain_path", c.terrain_path}, {"load", json::parse(loadOptionsJson(c.load))}, {"stride_m", c.stride_m},
          {"headings", c.headings}, {"method", methodName(c.method)}, {"threads", c.threads}, {"max_time_s", c.max_time_s}};
}

// Progress with the ETA from this run's rate (resumed placements do not count toward it).
PoseProgress poseProgress(std::int64_t finished, std::int64_t total, std::int64_t resumed,
                          std::chrono::steady_clock::time_point t0, int workers) {
  const double rate = (finished - resumed) / std::max(since(t0), 1e-9);
  return {finished, total, rate > 0 ? (total - finished) / rate : 0, workers};
}

// Under MPI: rank 0 hands the placements to the worker ranks and stores what comes back.
void settleSamplesCluster(const PoseMapConfig& config, const std::vector<PoseSample>& todo, int cols, PoseStore& store,
                          std::int64_t resumed, std::chrono::steady_clock::time_point t0,
                          const std::function<void(const PoseProgress&)>& progress, const std::atomic<bool>* cancel) {
  std::vector<std::int64_t> keys;
  for (const PoseSample& s : todo) keys.push_back(sampleKey(s, cols, config.headings));
  const std::int64_t total = static_cast<std::int64_t>(todo.size()) + resumed;
  std::int64_t finished = resumed;
  std::vector<PoseSample> pending;
  cluster::CoordinateOptions options;
  options.stop = cancel;
  cluster::coordinate(
      json{{"kind", "settle"}, {"config", poseConfigJson(config)}}.dump(), keys,
      [&](std::vector<cluster::Item>&& items) {
        for (const cluster::Item& it : items) pending.push_back(decodeSample(it.bytes));
      },
      [&] {
        if (pending.empty()) return;
        store.insert(pending);
        finished += static_cast<std::int64_t>(pending.size());
        pending.clear();
        if (progress) progress(poseProgress(finished, total, resumed, t0, cluster::size() - 1));
      },
      options);
}

// Settles every sample on the workers; finished ones go to the store in batches (kept on failure).
void settleSamples(const PoseMapConfig& config, const sim::World& world, const std::vector<PoseSample>& todo,
                   PoseStore& store, std::int64_t resumed, std::chrono::steady_clock::time_point t0,
                   const std::function<void(const PoseProgress&)>& progress, const std::atomic<bool>* cancel) {
  const std::int64_t total = static_cast<std::int64_t>(todo.size()) + resumed;
  const sim::SupportGeometry support =
      config.method == PoseMethod::QuasiStatic ? sim::supportGeometry(world) : sim::SupportGeometry{};
  std::mutex mutex;
  std::vector<PoseSample> pending;
  std::int64_t finished = resumed;
  auto flush = [&](bool force) {
    if (pending.empty() || (!force && pending.size() < 256)) return;
    store.insert(pending);
    pending.clear();
  };
  std::vector<sim::DataPtr> data(static_cast<size_t>(config.threads));  // one mjData per worker
  auto settleOne = [&](int worker, std::int64_t i) {
    const PoseSample s = settleSample(config, world, support, data[static_cast<size_t>(worker)], todo[static_cast<size_t>(i)]);
    std::lock_guard lock(mutex);
    pending.push_back(s);
    ++finished;
    flush(false);
    if (progress && (finished % 512 == 0 || finished == total)) progress(poseProgress(finished, total, resumed, t0, 0));
  };
  try {
    parallelFor(static_cast<std::int64_t>(todo.size()), config.threads, settleOne, cancel);
  } catch (...) {
    flush(true);  // keep what finished
    throw;
  }
  flush(true);
}

// poses.tif (7 bands per heading) and the CSV, from the store: every sample, in row, col, heading order.
void writePoseOutputs(const PoseMapConfig& config, const terrain::Heightmap& map, const sim::RobotSpec& robot,
                      const std::string& ident, double stride, int rows, int cols, const PoseStore& store,
                      const std::string& out_tif, std::string csv_path, PoseMapSummary& summary) {
  // Outputs from the store: every sample, in row, col, heading order.
  std::vector<PoseSample> all = store.all();
  std::sort(all.begin(), all.end(), [](const PoseSample& a, const PoseSample& b) {
    return std::tie(a.row, a.col, a.heading_deg) < std::tie(b.row, b.col, b.heading_deg);
  });
  terrain::GridGeometry g = map.geometry;
  g.rows = rows, g.cols = cols, g.resolution_m = stride;
  g.geotransform[1] = stride * (map.geometry.geotransform[1] / map.geometry.resolution_m);
  g.geotransform[5] = stride * (map.geometry.geotransform[5] / map.geometry.resolution_m);
  static const char* kBands[] = {"roll_rad", "pitch_rad", "height_m", "contacts", "spread_m", "stable", "settle_s"};
  std::vector<terrain::Grid> grids(7 * config.headings, terrain::Grid::Constant(rows, cols, std::nanf("")));
  if (csv_path.empty()) csv_path = fs::path(out_tif).replace_extension(".csv").string();
  std::ofstream csv(csv_path);
  csv << "row,col,x_m,y_m,heading_deg,roll_rad,pitch_rad,height_m,contacts,spread_m,stable,settle_s,slide_m\n";
  csv << std::setprecision(9);
  for (PoseSample& p : all) {
    p.x_m = (p.col + 0.5) * stride, p.y_m = map.geometry.heightM() - (p.row + 0.5) * stride;
    const int k = static_cast<int>(std::lround(p.heading_deg / (360.0 / config.headings))) % config.headings;
    const double v[7] = {p.pose.roll_rad, p.pose.pitch_rad, p.pose.height_m, static_cast<double>(p.pose.contacts),
                         p.pose.spread_m, p.pose.stable ? 1.0 : 0.0, p.pose.settle_s};
    for (int b = 0; b < 7; ++b) grids[7 * k + b](p.row, p.col) = static_cast<float>(v[b]);
    csv << p.row << "," << p.col << "," << p.x_m << "," << p.y_m << "," << p.heading_deg << "," << p.pose.roll_rad << ","
        << p.pose.pitch_rad << "," << p.pose.height_m << "," << p.pose.contacts << "," << p.pose.spread_m << ","
        << (p.pose.stable ? 1 : 0) << "," << p.pose.settle_s << "," << p.pose.slide_m << "\n";
    summary.stable += p.pose.stable;
  }
  if (!csv) throw PoseMapError(csv_path + ": cannot write");
  std::vector<std::string> names;
  std::vector<terrain::RasterBand> bands;
  for (int k = 0; k < config.headings; ++k)
    for (int b = 0; b < 7; ++b) {
      std::ostringstream n;
      n << kBands[b] << "@" << std::lround(360.0 / config.headings * k) << "deg";
      names.push_back(n.str());
    }
  for (size_t i = 0; i < grids.size(); ++i) bands.push_back({names[i], &grids[i]});
  terrain::writeGeoTiff(out_tif, g, bands,
                        {{"TRAVSIM_POSES", ident}, {"TRAVSIM_ROBOT", robot.name}, {"TRAVSIM_METHOD", methodName(config.method)}});
  summary.samples = static_cast<std::int64_t>(all.size());
}

}  // namespace

PoseMapSummary runPoseMap(const PoseMapConfig& config, const std::string& out_tif, std::string csv_path,
                          const std::function<void(const PoseProgress&)>& progress, const std::atomic<bool>* cancel) {
  const auto t0 = std::chrono::steady_clock::now();
  if (config.headings != 1 && config.headings != 4 && config.headings != 8)
    throw PoseMapError("--headings must be 1, 4 or 8; got " + std::to_string(config.headings));
  if (config.threads < 1 || config.threads > 256) throw PoseMapError("--threads must be in [1, 256]");
  if (!(config.max_time_s > 0 && config.max_time_s <= 60)) throw PoseMapError("--max-time-s must be in (0, 60]");
  const bool distributed = cluster::distribute("settle");
  const terrain::Heightmap map = terrain::loadRaster(config.terrain_path, config.load);
  const double stride = config.stride_m > 0 ? config.stride_m : map.geometry.resolution_m;
  if (stride < map.geometry.resolution_m * 0.999 || stride > std::min(map.geometry.widthM(), map.geometry.heightM()))
    throw PoseMapError("--stride-m " + std::to_string(stride) + " must be between the terrain's resolution and its size");
  const sim::RobotSpec robot = sim::loadRobot(config.robot);
  const sim::World world = sim::buildWorld(map, robot);
  const int rows = static_cast<int>(map.geometry.heightM() / stride + 1e-9), cols = static_cast<int>(map.geometry.widthM() / stride + 1e-9);
  if (static_cast<std::int64_t>(rows) * cols * config.headings > 50'000'000)
    throw PoseMapError("that is more than 50 million placements; use a larger --stride-m");

  std::ostringstream ident;
  ident << "robot=" << robot.name << "#" << robot.sidecar_hash << " terrain=" << terrainHash(map) << " stride_m=" << stride
        << " headings=" << config.headings << " method=" << methodName(config.method) << " max_time_s=" << config.max_time_s;
  PoseStore store(out_tif + ".sqlite", ident.str());
  PoseMapSummary summary;
  const std::vector<PoseSample> todo = planSamples(config, world, map, stride, rows, cols, store, summary);
  if (distributed) settleSamplesCluster(config, todo, cols, store, summary.resumed, t0, progress, cancel);
  else settleSamples(config, world, todo, store, summary.resumed, t0, progress, cancel);
  if (cancel && cancel->load()) {
    summary.wall_s = since(t0);
    return summary;
  }
  writePoseOutputs(config, map, robot, ident.str(), stride, rows, cols, store, out_tif, csv_path, summary);
  summary.wall_s = since(t0);
  return summary;
}

std::vector<PoseSample> loadPoseCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw PoseMapError(path + ": cannot be read (settle writes it beside poses.tif)");
  std::string line;
  std::getline(in, line);
  if (line.rfind("row,col,x_m,y_m,heading_deg,roll_rad,pitch_rad", 0) != 0) throw PoseMapError(path + ": not a poses CSV (header)");
  std::vector<PoseSample> out;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    PoseSample p;
    int stable = 0;
    if (std::sscanf(line.c_str(), "%d,%d,%lf,%lf,%lf,%lf,%lf,%lf,%d,%lf,%d,%lf,%lf", &p.row, &p.col, &p.x_m, &p.y_m, &p.heading_deg,
                    &p.pose.roll_rad, &p.pose.pitch_rad, &p.pose.height_m, &p.pose.contacts, &p.pose.spread_m, &stable,
                    &p.pose.settle_s, &p.pose.slide_m) != 13)
      throw PoseMapError(path + ":" + std::to_string(n) + ": malformed row");
    p.pose.stable = stable != 0;
    out.push_back(p);
  }
  return out;
}

int poseClass(double angle_rad) {
  const double deg = angle_rad * 180 / kPi;
  return std::clamp(static_cast<int>(std::floor((deg + 25.0) / 5.0)), 0, 9);
}

void writeNpy(const std::string& path, const std::vector<float>& data, int rows, int cols) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(rows) + ", " + std::to_string(cols) + "), }";
  // Magic (6) + version (2) + length (2) + header, padded with spaces to a multiple of 64, ending in \n.
  const size_t total = ((10 + header.size() + 1 + 63) / 64) * 64;
  header.append(total - 10 - header.size() - 1, ' ');
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  out.write("\x93NUMPY\x01\x00", 8);
  const std::uint16_t len = static_cast<std::uint16_t>(header.size());
  const char le[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  out.write(le, 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * sizeof(float)));
  if (!out) throw PoseMapError(path + ": cannot write");
}

std::vector<float> readNpy(const std::string& path, int* rows, int* cols) {
  std::ifstream in(path, std::ios::binary);
  char magic[10];
  if (!in.read(magic, 10) || std::memcmp(magic, "\x93NUMPY", 6) != 0) throw PoseMapError(path + ": not a .npy file");
  const size_t len = static_cast<unsigned char>(magic[8]) | (static_cast<unsigned char>(magic[9]) << 8);
  std::string header(len, '\0');
  in.read(header.data(), static_cast<std::streamsize>(len));
  if (header.find("'descr': '<f4'") == std::string::npos || header.find("'fortran_order': False") == std::string::npos)
    throw PoseMapError(path + ": only little-endian float32 C-order arrays are read");
  const auto at = header.find("'shape': (");
  if (at == std::string::npos || std::sscanf(header.c_str() + at + 10, "%d, %d", rows, cols) != 2 || *rows <= 0 || *cols <= 0)
    throw PoseMapError(path + ": not a 2-D array");
  std::vector<float> data(static_cast<size_t>(*rows) * *cols);
  if (!in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(data.size() * sizeof(float))))
    throw PoseMapError(path + ": truncated");
  return data;
}

std::int64_t writePosePatches(const terrain::Heightmap& terrain, const std::vector<PoseSample>& samples,
                              const PatchConfig& c, const std::string& out_dir) {
  fs::create_directories(fs::path(out_dir) / "patches");
  std::ofstream labels(fs::path(out_dir) / "labels.csv");
  labels << "file,row,col,x_m,y_m,heading_deg,roll_deg,pitch_deg,roll_class,pitch_class,stable\n" << std::setprecision(7);
  std::int64_t n = 0;
  for (const PoseSample& s : samples) {
    int rows = 0, cols = 0;
    const auto patch = patchAt(terrain, s.x_m, s.y_m, s.heading_deg * kPi / 180, c, &rows, &cols);
    char name[96];
    std::snprintf(name, sizeof name, "patches/r%05d_c%05d_h%03d.npy", s.row, s.col, static_cast<int>(std::lround(s.heading_deg)));
    writeNpy((fs::path(out_dir) / name).string(), patch, rows, cols);
    labels << name << "," << s.row << "," << s.col << "," << s.x_m << "," << s.y_m << "," << s.heading_deg << ","
           << s.pose.roll_rad * 180 / kPi << "," << s.pose.pitch_rad * 180 / kPi << "," << poseClass(s.pose.roll_rad) << ","
           << poseClass(s.pose.pitch_rad) << "," << (s.pose.stable ? 1 : 0) << "\n";
    ++n;
  }
  if (!labels) throw PoseMapError(out_dir + "/labels.csv: cannot write");
  return n;
}

std::int64_t writeTrialPatches(const terrain::Heightmap& terrain, const std::vector<TrialRecord>& trials, double tile_m,
                               const PatchConfig& c, const std::string& out_dir) {
  fs::create_directories(fs::path(out_dir) / "patches");
  const terrain::TileGrid grid = terrain::makeTileGrid(terrain.geometry, tile_m);
  std::ofstream labels(fs::path(out_dir) / "labels.csv");
  labels << "file,row,col,x_m,y_m,heading_deg,dir,outcome,success\n" << std::setprecision(7);
  std::int64_t n = 0;
  for (const TrialRecord& t : trials) {
    const double x = grid.centerX(t.col), y = grid.centerY(t.row), yaw = terrain::directionYawRad(t.dir);
    int rows = 0, cols = 0;
    const auto patch = patchAt(terrain, x, y, yaw, c, &rows, &cols);
    char name[64];
    std::snprintf(name, sizeof name, "patches/trial_%06lld.npy", static_cast<long long>(t.id));
    writeNpy((fs::path(out_dir) / name).string(), patch, rows, cols);
    labels << name << "," << t.row << "," << t.col << "," << x << "," << y << "," << yaw * 180 / kPi << ","
           << terrain::directionName(t.dir) << "," << sim::outcomeName(t.outcome) << "," << (t.outcome == sim::Outcome::Success) << "\n";
    ++n;
  }
  if (!labels) throw PoseMapError(out_dir + "/labels.csv: cannot write");
  return n;
}

cluster::WorkerJob poseMapWorkerJob(const std::string& config_json) {
  const json j = json::parse(config_json);
  PoseMapConfig c;
  c.robot = j.at("robot"), c.terrain_path = j.at("terrain_path");
  c.load = loadOptionsFromJson(j.at("load").dump());
  c.stride_m = j.at("stride_m"), c.headings = j.at("headings"), c.threads = j.at("threads"), c.max_time_s = j.at("max_time_s");
  c.method = j.at("method") == "physics" ? PoseMethod::Physics : PoseMethod::QuasiStatic;
  struct State {
    PoseMapConfig config;
    terrain::Heightmap map;
    sim::World world;
    sim::SupportGeometry support;
    double stride = 0;
    int cols = 0;
    std::vector<sim::DataPtr> data;
  };
  auto st = std::make_shared<State>();
  st->config = c;
  st->map = terrain::loadRaster(c.terrain_path, c.load);
  st->world = sim::buildWorld(st->map, sim::loadRobot(c.robot));
  if (c.method == PoseMethod::QuasiStatic) st->support = sim::supportGeometry(st->world);
  st->stride = c.stride_m > 0 ? c.stride_m : st->map.geometry.resolution_m;
  st->cols = static_cast<int>(st->map.geometry.widthM() / st->stride + 1e-9);
  st->data.resize(static_cast<size_t>(std::max(1, c.threads)));
  cluster::WorkerJob job;
  job.threads = std::max(1, c.threads);
  job.work = [st](int thread, std::int64_t key) {
    const PoseSample s = sampleOfKey(key, st->map, st->stride, st->cols, st->config.headings);
    return encodeSample(settleSample(st->config, st->world, st->support, st->data[static_cast<size_t>(thread)], s));
  };
  return job;
}

}  // namespace travsim::label
