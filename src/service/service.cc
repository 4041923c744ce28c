#include "service/service.h"

#include "app/train_map.h"
#include "common/files.h"
#include "label/label.h"
#include "label/pose_map.h"
#include "plan/route.h"
#include "service/job_store.h"
#include "sim/robot.h"
#include "terrain/terrain.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;
using nlohmann::json;

namespace travsim::service {
namespace {

/// A request the service refuses: HTTP status and a message that names the field.
struct HttpError : std::runtime_error {
  HttpError(int status, const std::string& msg) : std::runtime_error(msg), status(status) {}
  int status;
};

double unixNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

void sendJson(httplib::Response& res, int status, const json& body) {
  res.status = status;
  // Replace, not throw, on invalid UTF-8: messages quote the client's path and fields, and a throw from
  // the error handler (outside every route's guard) ended the server (found by fuzz_service).
  res.set_content(body.dump(2, ' ', false, json::error_handler_t::replace) + "\n", "application/json");
}

void sendError(httplib::Response& res, int status, const std::string& msg) { sendJson(res, status, {{"error", msg}}); }

// Typed access to a JSON request object; every error names the field by its path.
class Fields {
 public:
  Fields(const json& obj, std::string where) : obj_(obj), where_(std::move(where)) {
    if (!obj_.is_object()) throw HttpError(400, where_ + " must be a JSON object");
  }
  void only(const std::set<std::string>& known) const {
    for (const auto& [k, _] : obj_.items())
      if (!known.count(k)) {
        std::string list;
        for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
        throw HttpError(400, path(k) + ": unknown field (known: " + list + ")");
      }
  }
  bool has(const std::string& k) const { return obj_.contains(k) && !obj_[k].is_null(); }
  std::string text(const std::string& k, const std::optional<std::string>& fallback = {}) const {
    if (!has(k)) {
      if (fallback) return *fallback;
      throw HttpError(400, path(k) + ": required");
    }
    if (!obj_[k].is_string()) throw HttpError(400, path(k) + ": must be a string");
    return obj_[k].get<std::string>();
  }
  double number(const std::string& k, double fallback, double lo, double hi) const {
    if (!has(k)) return fallback;
    if (!obj_[k].is_number()) throw HttpError(400, path(k) + ": must be a number");
    const double v = obj_[k].get<double>();
    if (!(v >= lo && v <= hi)) {
      std::ostringstream m;
      m << path(k) << ": " << v << " is outside [" << lo << ", " << hi << "]";
      throw HttpError(400, m.str());
    }
    return v;
  }
  std::int64_t integer(const std::string& k, std::int64_t fallback, std::int64_t lo, std::int64_t hi) const {
    if (!has(k)) return fallback;
    if (!obj_[k].is_number_integer() && !obj_[k].is_number_unsigned())
      throw HttpError(400, path(k) + ": must be an integer");
    const auto v = obj_[k].get<std::int64_t>();
    if (v < lo || v > hi)
      throw HttpError(400, path(k) + ": " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                               std::to_string(hi) + "]");
    return v;
  }
  std::array<double, 2> pair(const std::string& k, std::optional<std::array<double, 2>> fallback = {}) const {
    if (!has(k)) {
      if (fallback) return *fallback;
      throw HttpError(400, path(k) + ": required");
    }
    const json& v = obj_[k];
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      throw HttpError(400, path(k) + ": must be [x, y] in metres");
    return {v[0].get<double>(), v[1].get<double>()};
  }
  std::string path(const std::string& k) const { return where_.empty() ? k : where_ + "." + k; }

 private:
  const json& obj_;
  std::string where_;
};

json parseBody(const std::string& text) {
  if (text.empty()) throw HttpError(400, "empty body: expected a JSON object");
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw HttpError(400, std::string("malformed JSON: ") + e.what());
  }
}

// The job kinds, in one table: their names in the API and the files a finished job exposes (name in
// the API -> path under the job directory).
enum class JobKind { Campaign, Map, Plan, Settle };

struct JobKindInfo {
  JobKind kind;
  const char* name;
  std::vector<std::pair<std::string, std::string>> files;
};

const std::vector<JobKindInfo>& jobKinds() {
  static const std::vector<JobKindInfo> kinds = {
      {JobKind::Campaign, "campaign", {{"trials.csv", "campaign/trials.csv"}, {"manifest.json", "campaign/manifest.json"}}},
      {JobKind::Map, "map", {{"model.json", "model.json"}, {"maps.tif", "maps.tif"}, {"maps.png", "maps.png"}}},
      {JobKind::Plan, "plan", {{"path.geojson", "path.geojson"}, {"path.csv", "path.csv"}}},
      {JobKind::Settle, "settle", {{"poses.tif", "poses.tif"}, {"poses.csv", "poses.csv"}}},
  };
  return kinds;
}

std::optional<JobKind> parseJobKind(const std::string& name) {
  for (const JobKindInfo& k : jobKinds())
    if (name == k.name) return k.kind;
  return std::nullopt;
}

std::string jobKindList() {
  std::string list;
  for (const JobKindInfo& k : jobKinds()) list += (list.empty() ? "" : ", ") + std::string(k.name);
  return list;
}

std::vector<std::pair<std::string, std::string>> resultFiles(const std::string& kind) {
  for (const JobKindInfo& k : jobKinds())
    if (kind == k.name) return k.files;
  return {};
}

std::string contentType(const std::string& name) {
  const std::string ext = fs::path(name).extension().string();
  if (ext == ".csv") return "text/csv";
  if (ext == ".json") return "application/json";
  if (ext == ".geojson") return "application/geo+json";
  if (ext == ".tif") return "image/tiff";
  if (ext == ".png") return "image/png";
  return "application/octet-stream";
}

// One thread per connection, up to a cap; beyond it connections wait in line. httplib's pool of 8
// threads let 8 idle sockets hold every handler until their read timeout: a denial of service for the
// price of a few connect() calls.
class ConnectionThreads : public httplib::TaskQueue {
 public:
  explicit ConnectionThreads(size_t max_threads) : max_(std::max<size_t>(1, max_threads)) {}
  ~ConnectionThreads() override { shutdown(); }

  void enqueue(std::function<void()> fn) override {
    std::lock_guard lock(mutex_);
    reapFinished();
    if (threads_.size() >= max_) {
      waiting_.push_back(std::move(fn));
      return;
    }
    std::thread t([this, fn = std::move(fn)]() mutable { serve(std::move(fn)); });
    const auto id = t.get_id();
    threads_.emplace(id, std::move(t));
  }

  void shutdown() override {
    std::map<std::thread::id, std::thread> all;
    {
      std::unique_lock lock(mutex_);
      idle_.wait(lock, [&] { return finished_.size() == threads_.size(); });
      all.swap(threads_);
      finished_.clear();
    }
    for (auto& [_, t] : all) t.join();
  }

 private:
  void serve(std::function<void()> fn) {
    for (;;) {
      fn();
      std::lock_guard lock(mutex_);
      if (waiting_.empty()) {
        finished_.push_back(std::this_thread::get_id());
        idle_.notify_all();
        return;
      }
      fn = std::move(waiting_.front());
      waiting_.pop_front();
    }
  }
  void reapFinished() {  // with mutex_ held
    for (const auto id : finished_) {
      auto it = threads_.find(id);
      it->second.join();
      threads_.erase(it);
    }
    finished_.clear();
  }

  const size_t max_;
  std::mutex mutex_;
  std::condition_variable idle_;
  std::map<std::thread::id, std::thread> threads_;
  std::vector<std::thread::id> finished_;
  std::deque<std::function<void()>> waiting_;
};

// The body, read through httplib's content reader so the limit holds while reading for every transfer
// encoding: httplib checks Content-Length only, so a chunked upload was read whole before any check.
// Up to another `limit` bytes past it are read and dropped, so a client that sends its whole body before
// reading the answer gets the 413 rather than a reset; beyond that the connection is cut.
std::string readBody(const httplib::Request& req, const httplib::ContentReader& reader, size_t limit) {
  const std::string too_large = "request body too large (the limit is " + std::to_string(limit) + " bytes)";
  const size_t give_up = limit > std::numeric_limits<size_t>::max() / 2 ? limit : 2 * limit;
  if (req.has_header("Content-Length")) {
    const std::string n = req.get_header_value("Content-Length");
    if (n.size() > 18 || std::stoull("0" + n) > give_up) throw HttpError(413, too_large);
  }
  std::string body;
  size_t received = 0;
  const bool ok = reader([&](const char* data, size_t n) {
    received += n;
    if (received <= limit) body.append(data, n);
    else std::string().swap(body);
    return received <= give_up;
  });
  if (received > limit) throw HttpError(413, too_large);
  if (!ok) throw HttpError(400, "the request body could not be read (truncated or malformed transfer encoding)");
  return body;
}

}  // namespace

namespace {
// Held for the server's life: a second server on the same --data would requeue the first one's running
// jobs and hand out the same job ids. flock, so a killed server's lock goes with its process.
int lockDataDir(const fs::path& dir) {
  std::string holder;
  const int fd = lockFileExclusive((dir / "service.lock").string(), &holder);
  if (fd < 0)
    throw ServiceError("data directory " + dir.string() + " is in use by another travsim serve (pid " + holder +
                       "); stop it or choose another --data");
  return fd;
}
}  // namespace

struct Service::Impl {
  ServiceConfig config;
  fs::path dir;
  int lock_fd = -1;
  JobStore store;
  httplib::Server http;
  int bound_port = 0;
  int listen_fd = -1;  ///< httplib's listening socket, to widen its backlog of 5

  std::mutex queue_mutex;
  std::condition_variable queue_cv;
  std::map<std::string, std::shared_ptr<std::atomic<bool>>> cancel_flags;  ///< running jobs
  std::set<std::string> cancelled_by_user;  ///< running jobs a DELETE asked to stop (vs. a shutdown)
  std::vector<std::thread> workers;
  std::atomic<bool> stopping{false};
  std::atomic<bool> started{false};

  explicit Impl(ServiceConfig c)
      : config(std::move(c)), dir(prepareDir(config.data_dir)), lock_fd(lockDataDir(dir)), store((dir / "service.sqlite").string()) {
    // httplib's default sets SO_REUSEPORT, which lets a second server share the port and the kernel split
    // connections between them (a tokenless one next to a protected one): bind exclusively.
    http.set_socket_options([this](socket_t sock) {
      int yes = 1;
      ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
      listen_fd = sock;
    });
    // A job left running was interrupted (killed server): run it again; campaigns resume.
    for (Job j : store.all())
      if (j.state == JobState::Running) {
        j.state = JobState::Queued;
        store.update(j);
        std::cerr << "serve: " << j.id << " was interrupted; requeued (a campaign resumes from its store)\n";
      }
    configureServer();
    routes();
  }

  static fs::path prepareDir(const std::string& d) {
    if (d.empty()) throw ServiceError("--data: a data directory is required");
    std::error_code ec;
    fs::create_directories(fs::path(d) / "terrains", ec);
    fs::create_directories(fs::path(d) / "jobs", ec);
    if (ec) throw ServiceError(d + ": cannot create the data directory: " + ec.message());
    return fs::absolute(d);
  }

  fs::path terrainFile(const std::string& id) const { return dir / "terrains" / (id + ".tif"); }
  fs::path jobDir(const std::string& id) const { return dir / "jobs" / id; }

  // ---------------------------------------------------------------- HTTP
  // Connections, timeouts and authentication: what holds for every endpoint.
  void configureServer() {
    // No payload limit in httplib itself: it would drain an oversized Content-Length body whole; readBody
    // enforces config.max_body_bytes instead.
    http.new_task_queue = [n = config.max_connections] { return new ConnectionThreads(static_cast<size_t>(n)); };
    const auto timeout = std::chrono::duration<double>(config.read_timeout_s);
    http.set_read_timeout(std::chrono::duration_cast<std::chrono::microseconds>(timeout));
    http.set_write_timeout(std::chrono::duration_cast<std::chrono::microseconds>(timeout));
    http.set_keep_alive_timeout(std::max<time_t>(1, static_cast<time_t>(config.read_timeout_s)));
    // Headers and body go out in separate writes: with Nagle on, each response waits for the
    // client's delayed ACK (40 ms on Linux).
    http.set_tcp_nodelay(true);
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (config.token.empty() || req.path == "/v1/health") return httplib::Server::HandlerResponse::Unhandled;
      const std::string auth = req.get_header_value("Authorization");
      const std::string expected = "Bearer " + config.token;
      // Constant-time comparison: the token is a secret.
      unsigned char diff = auth.size() == expected.size() ? 0 : 1;
      for (size_t i = 0; i < auth.size() && i < expected.size(); ++i) diff |= auth[i] ^ expected[i];
      if (diff == 0) return httplib::Server::HandlerResponse::Unhandled;
      res.set_header("WWW-Authenticate", "Bearer");
      sendError(res, 401, auth.empty() ? "missing bearer token (Authorization: Bearer TOKEN)" : "wrong bearer token");
      return httplib::Server::HandlerResponse::Handled;
    });
    http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
      if (!res.body.empty()) return;
      if (res.status == 404) sendError(res, 404, "no such endpoint: " + req.method + " " + req.path);
      else if (res.status == 413) sendError(res, 413, "request body too large");
      else sendError(res, res.status, "request failed");
    });
  }

  // The endpoints (docs/openapi.yaml). Every handler's exceptions become a JSON error with a status.
  void routes() {
    auto guard = [](auto handler) {
      return [handler](const httplib::Request& req, httplib::Response& res) {
        try {
          handler(req, res);
        } catch (const HttpError& e) {
          sendError(res, e.status, scrub(e.what()));
        } catch (const std::exception& e) {
          sendError(res, 500, "internal error: " + scrub(e.what()));
        }
      };
    };
    http.Get("/v1/health", guard([this](const httplib::Request&, httplib::Response& res) {
      sendJson(res, 200, {{"status", "ok"}, {"workers", config.workers},
                          {"queued", store.countIn(JobState::Queued)}, {"running", store.countIn(JobState::Running)}});
    }));
    http.Get("/v1/robots", guard([](const httplib::Request&, httplib::Response& res) {
      json list = json::array();
      for (const std::string& name : sim::listRobots()) {
        const sim::RobotSpec r = sim::loadRobot(name);
        list.push_back({{"name", r.name}, {"description", r.description}, {"locomotion", sim::locomotionName(r.locomotion)},
                        {"mass_kg", r.mass_kg}, {"nominal_speed_mps", r.nominal_speed_mps},
                        {"footprint_m", r.footprint_m}});
      }
      sendJson(res, 200, {{"robots", list}});
    }));
    // POST bodies go through readBody (the limit holds while reading), hence the content-reader form.
    auto guardBody = [this](auto handler) {
      return [this, handler](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
        try {
          handler(req, readBody(req, reader, config.max_body_bytes), res);
        } catch (const HttpError& e) {
          sendError(res, e.status, scrub(e.what()));
        } catch (const std::exception& e) {
          sendError(res, 500, "internal error: " + scrub(e.what()));
        }
      };
    };
    http.Post("/v1/terrains", guardBody([this](const httplib::Request& req, const std::string& b, httplib::Response& res) {
      postTerrain(req, b, res);
    }));
    http.Get(R"(/v1/terrains/([A-Za-z0-9_-]+))", guard([this](const httplib::Request& req, httplib::Response& res) {
      const auto t = store.terrain(req.matches[1]);
      if (!t) throw HttpError(404, "unknown terrain '" + std::string(req.matches[1]) + "'");
      sendJson(res, 200, terrainJson(*t));
    }));
    http.Post("/v1/jobs", guardBody([this](const httplib::Request&, const std::string& b, httplib::Response& res) {
      postJob(b, res);
    }));
    http.Get("/v1/jobs", guard([this](const httplib::Request&, httplib::Response& res) {
      json list = json::array();
      for (const Job& j : store.all()) list.push_back(j.toJson());
      sendJson(res, 200, {{"jobs", list}});
    }));
    http.Get(R"(/v1/jobs/([A-Za-z0-9_-]+))", guard([this](const httplib::Request& req, httplib::Response& res) {
      sendJson(res, 200, job(req.matches[1]).toJson());
    }));
    http.Delete(R"(/v1/jobs/([A-Za-z0-9_-]+))", guard([this](const httplib::Request& req, httplib::Response& res) {
      cancel(req.matches[1], res);
    }));
    http.Get(R"(/v1/jobs/([A-Za-z0-9_-]+)/result)", guard([this](const httplib::Request& req, httplib::Response& res) {
      const Job j = finishedJob(req.matches[1]);
      json files = json::array();
      for (const auto& [name, rel] : resultFiles(j.kind)) {
        const fs::path p = jobDir(j.id) / rel;
        if (fs::exists(p))
          files.push_back({{"name", name}, {"bytes", fs::file_size(p)}, {"url", "/v1/jobs/" + j.id + "/result/" + name}});
      }
      sendJson(res, 200, {{"id", j.id}, {"kind", j.kind}, {"files", files}});
    }));
    http.Get(R"(/v1/jobs/([A-Za-z0-9_-]+)/result/([A-Za-z0-9_.-]+))",
             guard([this](const httplib::Request& req, httplib::Response& res) {
               const Job j = finishedJob(req.matches[1]);
               const std::string name = req.matches[2];
               for (const auto& [n, rel] : resultFiles(j.kind))
                 if (n == name) {
                   std::ifstream in(jobDir(j.id) / rel, std::ios::binary);
                   if (!in) throw HttpError(404, j.id + " has no file '" + name + "'");
                   std::stringstream s;
                   s << in.rdbuf();
                   res.status = 200;
                   res.set_content(s.str(), contentType(name).c_str());
                   return;
                 }
               throw HttpError(404, j.id + " (" + j.kind + ") has no result file '" + name + "'");
             }));
  }

  Job job(const std::string& id) const {
    const auto j = store.get(id);
    if (!j) throw HttpError(404, "unknown job '" + id + "'");
    return *j;
  }
  Job finishedJob(const std::string& id) const {
    const Job j = job(id);
    if (j.state != JobState::Done)
      throw HttpError(409, j.id + " is " + jobStateName(j.state) + "; results exist once it is done");
    return j;
  }

  static json terrainJson(const TerrainRecord& t) {
    return {{"id", t.id}, {"rows", t.rows}, {"cols", t.cols}, {"resolution_m", t.resolution_m}, {"source", t.source}};
  }

  // Messages go to clients, who need not know where the server keeps its files: absolute paths become
  // file names, the upload's temporary name "the upload", and CLI flags the API's parameters.
  static std::string scrub(std::string msg) {
    static const std::regex upload(R"(\S*\.upload-[0-9]+\.tif)");
    static const std::regex absolute(R"((^|[\s'"(])/(?!v1/)(?:[^\s:'"()]*/)?([^\s:'"()/]+))");
    static const std::pair<const char*, const char*> flags[] = {
        {"--input-resolution-m", "the resolution_m query parameter"},
        {"--height-scale", "the height_scale_m query parameter"},
        {"--nodata", "the nodata query parameter"},
    };
    msg = std::regex_replace(msg, upload, "the upload");
    msg = std::regex_replace(msg, absolute, "$1$2");
    for (const auto& [flag, param] : flags)
      for (size_t at; (at = msg.find(flag)) != std::string::npos;) msg.replace(at, std::strlen(flag), param);
    return msg;
  }

  // Raw uploads: GDAL reads the bytes; rasters without georeferencing (PNG) take the load options as
  // query parameters, e.g. POST /v1/terrains?resolution_m=0.05&height_scale_m=0.001.
  static terrain::RasterLoadOptions uploadOptions(const httplib::Request& req) {
    terrain::RasterLoadOptions o;
    auto number = [&](const char* name) -> std::optional<double> {
      if (!req.has_param(name)) return std::nullopt;
      const std::string text = req.get_param_value(name);
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !std::isfinite(v))
        throw HttpError(400, std::string(name) + ": '" + text + "' is not a finite number");
      return v;
    };
    for (const auto& [k, _] : req.params)
      if (k != "resolution_m" && k != "height_scale_m" && k != "nodata")
        throw HttpError(400, k + ": unknown query parameter (known: height_scale_m, nodata, resolution_m)");
    o.resolution_m = number("resolution_m");
    o.height_scale_m = number("height_scale_m");
    o.nodata = number("nodata");
    return o;
  }

  void postTerrain(const httplib::Request& req, const std::string& body_text, httplib::Response& res) {
    const std::string type = req.get_header_value("Content-Type");
    terrain::Heightmap map;
    std::string source;
    const fs::path tmp = dir / "terrains" / (".upload-" + std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id())) + ".tif");
    if (type.rfind("application/json", 0) == 0) {
      if (!req.params.empty()) throw HttpError(400, "query parameters apply to raw raster uploads, not to generator specs");
      const json body = parseBody(body_text);
      const Fields f(body, "");
      f.only({"kind", "size_m", "resolution_m", "seed"});
      terrain::GeneratorParams p;
      try {
        p.kind = terrain::parseTerrainKind(f.text("kind"));
      } catch (const terrain::TerrainError& e) {
        throw HttpError(400, std::string("kind: ") + e.what());
      }
      const auto size = f.pair("size_m", std::array<double, 2>{20, 20});
      p.size_x_m = size[0], p.size_y_m = size[1];
      p.resolution_m = f.number("resolution_m", 0.05, 0.005, 10);
      p.seed = static_cast<std::uint64_t>(f.integer("seed", 0, 0, std::numeric_limits<std::int64_t>::max()));
      if (size[0] <= 0 || size[1] <= 0 ||
          std::ceil(size[0] / p.resolution_m) * std::ceil(size[1] / p.resolution_m) > config.max_terrain_cells)
        throw HttpError(400, "size_m: the grid would exceed " + std::to_string(config.max_terrain_cells) + " cells");
      try {
        map = terrain::generateTerrain(p);
      } catch (const terrain::TerrainError& e) {
        throw HttpError(400, e.what());
      }
      source = terrain::describeGenerator(p);
      terrain::writeHeightmap(tmp.string(), map);
    } else {
      if (body_text.empty()) throw HttpError(400, "empty body: send a GeoTIFF (Content-Type: image/tiff) or a generator spec (application/json)");
      terrain::RasterLoadOptions options = uploadOptions(req);
      options.max_cells = config.max_terrain_cells;  // refused before GDAL reads a byte of heights
      {
        std::ofstream out(tmp, std::ios::binary);
        out.write(body_text.data(), static_cast<std::streamsize>(body_text.size()));
        if (!out) throw HttpError(507, "cannot store the upload");
      }
      try {
        map = terrain::loadRaster(tmp.string(), options);
      } catch (const std::exception& e) {
        fs::remove(tmp);
        throw HttpError(400, std::string("not a usable terrain raster: ") + e.what());
      }
      if (static_cast<std::int64_t>(map.geometry.rows) * map.geometry.cols > config.max_terrain_cells) {
        fs::remove(tmp);
        throw HttpError(400, "terrain has " + std::to_string(static_cast<std::int64_t>(map.geometry.rows) * map.geometry.cols) +
                                 " cells; the limit is " + std::to_string(config.max_terrain_cells));
      }
      source = "upload";
    }
    TerrainRecord t;
    t.id = label::terrainHash(map);
    t.rows = map.geometry.rows, t.cols = map.geometry.cols;
    t.resolution_m = map.geometry.resolution_m;
    t.source = source;
    t.created = unixNow();
    const bool known = store.terrain(t.id).has_value();
    if (known) {
      fs::remove(tmp);
    } else {
      fs::rename(tmp, terrainFile(t.id));
      store.addTerrain(t);
    }
    sendJson(res, known ? 200 : 201, terrainJson(known ? *store.terrain(t.id) : t));
  }

  // campaign: robot, terrain, trials (within what the terrain offers), seed, tile size, threads.
  json campaignParameters(Job& j, const Fields& f, const Fields& p) const {
    json out = json::object();
    j.robot = checkRobot(f.text("robot"));
    j.terrain = checkTerrain(f.text("terrain"));
    p.only({"trials", "seed", "tile_m", "threads"});
    out["trials"] = p.integer("trials", 200, 1, config.max_trials);
    out["seed"] = p.integer("seed", 0, 0, std::numeric_limits<std::int64_t>::max());
    out["tile_m"] = p.number("tile_m", 0.65, 0.05, 100);
    out["threads"] = p.integer("threads", 1, 1, config.max_threads_per_job);
    label::CampaignConfig c = campaignConfig(j.robot, j.terrain, out);
    try {
      label::plannedTrialCount(c);  // trials beyond the terrain's transitions fail here, not in the queue
    } catch (const std::exception& e) {
      throw HttpError(400, std::string("parameters: ") + e.what());
    }
    return out;
  }

  // map: the campaign it trains on (same robot), model kind and size, repeats, seed, tile size.
  json mapParameters(Job& j, const Fields& f, const Fields& p) const {
    json out = json::object();
    j.terrain = checkTerrain(f.text("terrain"));
    p.only({"campaign_job", "model", "repeats", "hidden", "max_depth", "seed", "tile_m"});
    const Job campaign = referencedJob(p, "campaign_job", "campaign");
    j.robot = campaign.robot;
    if (f.has("robot") && checkRobot(f.text("robot")) != j.robot)
      throw HttpError(400, "robot: '" + f.text("robot") + "' differs from " + campaign.id + "'s robot '" + j.robot + "'");
    j.depends_on = campaign.id;
    out["campaign_job"] = campaign.id;
    const std::string model = p.text("model", std::string("mlp"));
    try {
      label::parseModelKind(model);
    } catch (const std::exception& e) {
      throw HttpError(400, "parameters.model: " + std::string(e.what()));
    }
    out["model"] = model;
    out["repeats"] = p.integer("repeats", 10, 1, 1000);
    out["hidden"] = p.integer("hidden", 10, 2, 500);  // OpenCV's MLP needs 2 or more
    out["max_depth"] = p.integer("max_depth", 8, 1, 100);
    out["seed"] = p.integer("seed", 0, 0, std::numeric_limits<std::int64_t>::max());
    out["tile_m"] = p.number("tile_m", campaign.parameters.value("tile_m", 0.65), 0.05, 100);
    return out;
  }

  // plan: the map job it plans on, start and goal, planner, cost, time, seed.
  json planParameters(Job& j, const Fields& f, const Fields& p) const {
    json out = json::object();
    p.only({"map_job", "start", "goal", "planner", "lambda", "min_probability", "time_s", "seed"});
    const Job map = referencedJob(p, "map_job", "map");
    j.robot = map.robot, j.terrain = map.terrain;
    if (f.has("terrain") && f.text("terrain") != j.terrain)
      throw HttpError(400, "terrain: differs from " + map.id + "'s terrain '" + j.terrain + "'");
    j.depends_on = map.id;
    out["map_job"] = map.id;
    const auto start = p.pair("start"), goal = p.pair("goal");
    out["start"] = start, out["goal"] = goal;
    const std::string planner = p.text("planner", std::string("astar"));
    try {
      plan::parsePlanner(planner);
    } catch (const std::exception& e) {
      throw HttpError(400, "parameters.planner: " + std::string(e.what()));
    }
    out["planner"] = planner;
    out["lambda"] = p.number("lambda", 10.0, 0, 1e6);
    out["min_probability"] = p.number("min_probability", 0.5, 0, 1);
    out["time_s"] = p.number("time_s", 1.0, 0.01, 600);
    out["seed"] = p.integer("seed", 1, 0, std::numeric_limits<std::uint32_t>::max());
    return out;
  }

  // settle: robot, terrain, stride, headings, method, threads, time limit.
  json settleParameters(Job& j, const Fields& f, const Fields& p) const {
    json out = json::object();
    j.robot = checkRobot(f.text("robot"));
    j.terrain = checkTerrain(f.text("terrain"));
    p.only({"stride_m", "headings", "method", "threads", "max_time_s"});
    const TerrainRecord t = *store.terrain(j.terrain);
    const double stride = p.number("stride_m", t.resolution_m, t.resolution_m * 0.999, 1e4);
    const std::int64_t headings = p.integer("headings", 1, 1, 8);
    if (headings != 1 && headings != 4 && headings != 8) throw HttpError(400, "parameters.headings: must be 1, 4 or 8");
    const std::string method = p.text("method", std::string("physics"));
    if (method != "physics" && method != "quasi-static")
      throw HttpError(400, "parameters.method: '" + method + "' is neither physics nor quasi-static");
    const double placements = std::floor(t.rows * t.resolution_m / stride) * std::floor(t.cols * t.resolution_m / stride) * headings;
    if (placements > 50e6) throw HttpError(400, "parameters.stride_m: more than 50 million placements; use a larger stride");
    out["stride_m"] = stride, out["headings"] = headings, out["method"] = method;
    out["threads"] = p.integer("threads", 1, 1, config.max_threads_per_job);
    out["max_time_s"] = p.number("max_time_s", 2.0, 0.01, 60);
    return out;
  }

  // Validates a job request up front and fills in every default, so the stored parameters are the
  // ones the job runs with.
  void postJob(const std::string& body_text, httplib::Response& res) {
    const json body = parseBody(body_text);
    const Fields f(body, "");
    f.only({"kind", "robot", "terrain", "parameters"});
    Job j;
    j.kind = f.text("kind");
    const json params = f.has("parameters") ? body["parameters"] : json::object();
    const Fields p(params, "parameters");
    json out = json::object();
    const auto kind = parseJobKind(j.kind);
    if (!kind) throw HttpError(400, "kind: '" + j.kind + "' is not one of " + jobKindList());
    switch (*kind) {
      case JobKind::Campaign: out = campaignParameters(j, f, p); break;
      case JobKind::Map: out = mapParameters(j, f, p); break;
      case JobKind::Plan: out = planParameters(j, f, p); break;
      case JobKind::Settle: out = settleParameters(j, f, p); break;
    }
    if (store.countIn(JobState::Queued) >= config.max_queued)
      throw HttpError(503, "the queue is full (" + std::to_string(config.max_queued) + " jobs waiting); retry later");
    j.parameters = out;
    j.created = unixNow();
    j = store.add(j);
    queue_cv.notify_all();
    res.set_header("Location", "/v1/jobs/" + j.id);
    sendJson(res, 201, j.toJson());
  }

  std::string checkRobot(const std::string& name) const {
    if (name.find('/') != std::string::npos || name.find("..") != std::string::npos)
      throw HttpError(400, "robot: give a built-in robot name (GET /v1/robots), not a path");
    try {
      return sim::loadRobot(name).name;
    } catch (const std::exception& e) {
      throw HttpError(400, std::string("robot: ") + e.what());
    }
  }
  std::string checkTerrain(const std::string& id) const {
    if (!store.terrain(id)) throw HttpError(400, "terrain: unknown terrain id '" + id + "' (POST /v1/terrains first)");
    return id;
  }
  Job referencedJob(const Fields& p, const std::string& field, const std::string& kind) const {
    const std::string id = p.text(field);
    const auto j = store.get(id);
    if (!j) throw HttpError(400, p.path(field) + ": unknown job '" + id + "'");
    if (j->kind != kind) throw HttpError(400, p.path(field) + ": " + id + " is a " + j->kind + " job, not a " + kind + " job");
    if (j->state == JobState::Failed || j->state == JobState::Cancelled)
      throw HttpError(400, p.path(field) + ": " + id + " is " + jobStateName(j->state));
    return *j;
  }

  label::CampaignConfig campaignConfig(const std::string& robot, const std::string& terrain, const json& p) const {
    label::CampaignConfig c;
    c.robot = robot;
    c.terrain_path = terrainFile(terrain).string();
    c.tile_m = p.at("tile_m").get<double>();
    c.seed = p.at("seed").get<std::uint64_t>();
    c.selection = label::CampaignConfig::Selection::Count;
    c.trials = p.at("trials").get<std::int64_t>();
    c.threads = p.at("threads").get<int>();
    c.command = "travsim serve";
    return c;
  }

  void cancel(const std::string& id, httplib::Response& res) {
    std::lock_guard lock(queue_mutex);
    Job j = job(id);
    if (isFinal(j.state)) throw HttpError(409, j.id + " is already " + jobStateName(j.state));
    if (j.state == JobState::Queued) {
      j.state = JobState::Cancelled;
      j.finished = unixNow();
      store.update(j);
      sendJson(res, 200, j.toJson());
      return;
    }
    if (const auto it = cancel_flags.find(id); it != cancel_flags.end()) {
      cancelled_by_user.insert(id);
      it->second->store(true);
    }
    json body = j.toJson();
    body["cancelling"] = true;
    sendJson(res, 202, body);
  }

  // ---------------------------------------------------------------- workers
  // The oldest queued job whose dependency is done; dependents of failed jobs fail here.
  std::optional<Job> takeNext() {
    for (Job j : store.all()) {
      if (j.state != JobState::Queued) continue;
      if (!j.depends_on.empty()) {
        const auto dep = store.get(j.depends_on);
        if (!dep || dep->state == JobState::Failed || dep->state == JobState::Cancelled) {
          j.state = JobState::Failed;
          j.error = "it needs " + j.depends_on + ", which is " + (dep ? jobStateName(dep->state) : "missing");
          j.finished = unixNow();
          store.update(j);
          continue;
        }
        if (dep->state != JobState::Done) continue;
      }
      j.state = JobState::Running;
      if (j.started == 0) j.started = unixNow();
      store.update(j);
      return j;
    }
    return std::nullopt;
  }

  void workerLoop() {
    while (!stopping) {
      std::optional<Job> next;
      std::shared_ptr<std::atomic<bool>> flag;
      {
        std::unique_lock lock(queue_mutex);
        queue_cv.wait_for(lock, std::chrono::milliseconds(500), [&] { return stopping.load() || (next = takeNext()); });
        if (stopping || !next) continue;
        flag = std::make_shared<std::atomic<bool>>(false);
        cancel_flags[next->id] = flag;
      }
      Job j = *next;
      std::string error;
      try {
        runJob(j, *flag);
      } catch (const std::exception& e) {
        error = e.what();
      }
      std::lock_guard lock(queue_mutex);
      cancel_flags.erase(j.id);
      const bool user_cancel = cancelled_by_user.erase(j.id) > 0;
      Job now = store.get(j.id).value_or(j);
      if (flag->load() && !user_cancel) {
        now.state = JobState::Queued;  // paused by shutdown: resumes at the next start
      } else if (flag->load()) {
        now.state = JobState::Cancelled, now.finished = unixNow();
      } else if (!error.empty()) {
        now.state = JobState::Failed, now.error = error, now.finished = unixNow();
      } else {
        now.state = JobState::Done, now.finished = unixNow(), now.progress = 1, now.eta_s = 0;
      }
      store.update(now);
      std::cerr << "serve: " << now.id << " (" << now.kind << ", " << now.robot << ") " << jobStateName(now.state)
                << (error.empty() ? "" : ": " + error) << "\n";
      queue_cv.notify_all();
    }
  }

  void runCampaignJob(const Job& j, const fs::path& out, const std::atomic<bool>& cancel) {
    const json& p = j.parameters;
    auto last_persist = std::chrono::steady_clock::now();
    label::runCampaign(campaignConfig(j.robot, j.terrain, p), (out / "campaign").string(), /*resume=*/true,
                       [&](const label::CampaignProgress& prog) {
                         store.setProgress(j.id, prog.done, prog.total, prog.eta_s);
                         const auto now = std::chrono::steady_clock::now();
                         if (now - last_persist > std::chrono::seconds(1)) {
                           last_persist = now;
                           if (const auto cur = store.get(j.id)) store.update(*cur);
                         }
                       },
                       &cancel);
  }

  void runMapJob(const Job& j, const fs::path& out, const std::atomic<bool>& cancel) {
    const json& p = j.parameters;
    store.setProgress(j.id, 0, 3, -1);
    const label::Dataset data = label::loadDataset((jobDir(p.at("campaign_job").get<std::string>()) / "campaign").string());
    label::TrainParams tp;
    tp.kind = label::parseModelKind(p.at("model").get<std::string>());
    tp.hidden = p.at("hidden").get<int>();
    tp.max_depth = p.at("max_depth").get<int>();
    tp.seed = p.at("seed").get<std::uint64_t>();
    if (cancel) return;
    const label::Model model = app::trainAndSave(data, tp, p.at("repeats").get<int>(), 0.2, (out / "model.json").string());
    store.setProgress(j.id, 2, 3, -1);
    if (cancel) return;
    const terrain::Heightmap map = terrain::loadRaster(terrainFile(j.terrain).string());
    app::mapAndSave(model, "model.json", map, p.at("tile_m").get<double>(), (out / "maps.tif").string(),
                    (out / "maps.png").string());
    store.setProgress(j.id, 3, 3, 0);
  }

  void runPlanJob(const Job& j, const fs::path& out) {
    const json& p = j.parameters;
    const label::TraversabilityMaps maps =
        label::loadMapsGeoTiff((jobDir(p.at("map_job").get<std::string>()) / "maps.tif").string());
    plan::RouteRequest r;
    const auto start = p.at("start").get<std::array<double, 2>>(), goal = p.at("goal").get<std::array<double, 2>>();
    r.from = {start[0], start[1]}, r.to = {goal[0], goal[1]};
    r.planner = plan::parsePlanner(p.at("planner").get<std::string>());
    r.cost.lambda = p.at("lambda").get<double>();
    r.cost.min_probability = p.at("min_probability").get<double>();
    r.time_s = p.at("time_s").get<double>();
    r.seed = p.at("seed").get<unsigned>();
    const plan::Route route = plan::planRoute(maps, r);
    if (!route.found) throw std::runtime_error("no path from the start to the goal on these maps");
    plan::writeRoute((out / "path.geojson").string(), maps, route);
    store.setProgress(j.id, 1, 1, 0);
  }

  void runSettleJob(const Job& j, const fs::path& out, const std::atomic<bool>& cancel) {
    const json& p = j.parameters;
    label::PoseMapConfig c;
    c.robot = j.robot;
    c.terrain_path = terrainFile(j.terrain).string();
    c.stride_m = p.at("stride_m").get<double>();
    c.headings = p.at("headings").get<int>();
    c.method = p.at("method").get<std::string>() == "physics" ? label::PoseMethod::Physics : label::PoseMethod::QuasiStatic;
    c.threads = p.at("threads").get<int>();
    c.max_time_s = p.at("max_time_s").get<double>();
    label::runPoseMap(c, (out / "poses.tif").string(), (out / "poses.csv").string(),
                      [&](const label::PoseProgress& prog) { store.setProgress(j.id, prog.done, prog.total, prog.eta_s); }, &cancel);
  }

  void runJob(const Job& j, const std::atomic<bool>& cancel) {
    const fs::path out = jobDir(j.id);
    fs::create_directories(out);
    const auto kind = parseJobKind(j.kind);
    if (!kind) throw std::runtime_error("unknown job kind '" + j.kind + "'");
    switch (*kind) {
      case JobKind::Campaign: return runCampaignJob(j, out, cancel);
      case JobKind::Map: return runMapJob(j, out, cancel);
      case JobKind::Plan: return runPlanJob(j, out);
      case JobKind::Settle: return runSettleJob(j, out, cancel);
    }
  }
};

Service::Service(ServiceConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {}

Service::~Service() {
  stop();
  if (impl_ && impl_->lock_fd >= 0) ::close(impl_->lock_fd);
}

int Service::start() {
  Impl& s = *impl_;
  if (s.config.port == 0) {
    s.bound_port = s.http.bind_to_any_port(s.config.host.c_str());
    if (s.bound_port <= 0) throw ServiceError("cannot listen on " + s.config.host + " (any port)");
  } else {
    if (!s.http.bind_to_port(s.config.host.c_str(), s.config.port))
      throw ServiceError("cannot listen on " + s.config.host + ":" + std::to_string(s.config.port) +
                         " (address in use by another program, or not an address of this machine)");
    s.bound_port = s.config.port;
  }
  // httplib listens with a backlog of 5; a burst of connects beyond it would wait on SYN retries.
  if (s.listen_fd >= 0) ::listen(s.listen_fd, SOMAXCONN);
  {
    std::ofstream out(s.dir / "service.json");
    out << json{{"host", s.config.host}, {"port", s.bound_port}, {"pid", static_cast<long long>(::getpid())}}.dump() << "\n";
  }
  for (int i = 0; i < std::max(1, s.config.workers); ++i) s.workers.emplace_back([&s] { s.workerLoop(); });
  s.started = true;
  return s.bound_port;
}

void Service::serve() { impl_->http.listen_after_bind(); }

void Service::stop() {
  Impl& s = *impl_;
  if (s.stopping.exchange(true)) return;
  s.http.stop();
  {
    std::lock_guard lock(s.queue_mutex);
    for (auto& [_, flag] : s.cancel_flags) flag->store(true);
  }
  s.queue_cv.notify_all();
  for (std::thread& t : s.workers) t.join();
  s.workers.clear();
}

int Service::port() const { return impl_->bound_port; }

}  // namespace travsim::service
