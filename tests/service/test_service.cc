// The labelling service over real HTTP on loopback: jobs against the CLI, bad requests, a killed
// server, and status requests under load while a campaign runs.
#include "label/label.h"
#include "service/service.h"
#include "test_util.h"

#include <arpa/inet.h>
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <cstdlib>
#include <thread>
#include <unistd.h>

namespace travsim::service {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A service on a free loopback port, serving from its own thread.
struct RunningService {
  explicit RunningService(ServiceConfig c) : service(std::move(c)) {
    port = service.start();
    thread = std::thread([this] { service.serve(); });
  }
  ~RunningService() {
    service.stop();
    thread.join();
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(30, 0);
    return c;
  }
  Service service;
  int port = 0;
  std::thread thread;
};

ServiceConfig configIn(const fs::path& dir) {
  ServiceConfig c;
  c.port = 0;
  c.data_dir = dir.string();
  c.workers = 1;
  return c;
}

json body(const httplib::Result& r) { return r ? json::parse(r->body, nullptr, false) : json(); }

std::string postJson(httplib::Client& c, const std::string& path, const json& j, int expect, const char* what) {
  const auto r = c.Post(path.c_str(), j.dump(), "application/json");
  EXPECT_TRUE(r) << what;
  if (!r) return "";
  EXPECT_EQ(r->status, expect) << what << ": " << r->body;
  return body(r).value("id", "");
}

// Polls until the job is final; returns its last status.
json waitFor(httplib::Client& c, const std::string& id, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  json s;
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    s = body(c.Get(("/v1/jobs/" + id).c_str()));
    const std::string state = s.value("state", "");
    if (state == "done" || state == "failed" || state == "cancelled") return s;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return s;
}

std::string fetch(httplib::Client& c, const std::string& id, const std::string& name) {
  const auto r = c.Get(("/v1/jobs/" + id + "/result/" + name).c_str());
  return r && r->status == 200 ? r->body : "";
}

TEST(Service, CampaignMapAndPlanJobsGiveWhatTheCliGives) {
  const fs::path dir = testing::scratchDir("service_jobs");
  RunningService s(configIn(dir / "data"));
  auto c = s.client();
  ASSERT_EQ(body(c.Get("/v1/health")).value("status", ""), "ok");
  const std::string robots = c.Get("/v1/robots")->body;
  EXPECT_NE(robots.find("\"summit_xl\""), std::string::npos);

  const std::string terrain = postJson(c, "/v1/terrains", {{"kind", "mixed"}, {"size_m", {6, 6}}, {"seed", 3}}, 201, "terrain");
  ASSERT_FALSE(terrain.empty());
  // The same terrain again is the same id (content hash).
  EXPECT_EQ(postJson(c, "/v1/terrains", {{"kind", "mixed"}, {"size_m", {6, 6}}, {"seed", 3}}, 200, "terrain again"), terrain);
  const std::string campaign = postJson(c, "/v1/jobs",
      {{"kind", "campaign"}, {"robot", "summit_xl"}, {"terrain", terrain},
       {"parameters", {{"trials", 16}, {"seed", 5}, {"threads", 2}}}}, 201, "campaign");
  // Submitted before the campaign finishes: waits for it.
  const std::string map = postJson(c, "/v1/jobs",
      {{"kind", "map"}, {"terrain", terrain}, {"parameters", {{"campaign_job", campaign}, {"repeats", 3}}}}, 201, "map");
  const std::string path = postJson(c, "/v1/jobs",
      {{"kind", "plan"}, {"parameters", {{"map_job", map}, {"start", {3.0, 3.0}}, {"goal", {3.65, 3.65}},
                                         {"min_probability", 0.0}}}}, 201, "plan");
  for (const std::string& id : {campaign, map, path})
    ASSERT_EQ(waitFor(c, id, 180).value("state", ""), "done") << id << ": " << waitFor(c, id, 0).dump();
  const json listing = body(c.Get(("/v1/jobs/" + campaign + "/result").c_str()));
  ASSERT_EQ(listing["files"].size(), 2u) << listing.dump();

  // The same work from the CLI: identical trials, identical maps.
  const std::string tif = (dir / "data" / "terrains" / (terrain + ".tif")).string();
  const auto cli = testing::runTravsim("campaign --robot summit_xl --terrain '" + tif + "' --trials 16 --seed 5 --threads 2 -o '" +
                                       (dir / "cli").string() + "'");
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_EQ(fetch(c, campaign, "trials.csv"), testing::slurp(dir / "cli" / "trials.csv"));
  ASSERT_EQ(testing::runTravsim("train --data '" + (dir / "cli").string() + "' --model mlp --repeats 3 --seed 0 -o '" +
                                (dir / "m.json").string() + "'").exit_code, 0);
  ASSERT_EQ(testing::runTravsim("map --model '" + (dir / "m.json").string() + "' --terrain '" + tif + "' -o '" +
                                (dir / "maps.tif").string() + "'").exit_code, 0);
  std::ofstream(dir / "service_maps.tif", std::ios::binary) << fetch(c, map, "maps.tif");
  const auto a = label::loadMapsGeoTiff((dir / "maps.tif").string());
  const auto b = label::loadMapsGeoTiff((dir / "service_maps.tif").string());
  for (int k = 0; k < 8; ++k) EXPECT_TRUE(a.p[k].isApprox(b.p[k]) || (a.p[k].array().isNaN() == b.p[k].array().isNaN()).all()) << k;
  for (int k = 0; k < 8; ++k)
    for (Eigen::Index i = 0; i < a.p[k].size(); ++i) {
      const float x = a.p[k].data()[i], y = b.p[k].data()[i];
      ASSERT_TRUE((std::isnan(x) && std::isnan(y)) || x == y) << "band " << k << " cell " << i;
    }
  const std::string geojson = fetch(c, path, "path.geojson");
  EXPECT_NE(geojson.find("LineString"), std::string::npos);

  // Pose labels: the same CSV as `travsim settle`.
  const std::string settle = postJson(c, "/v1/jobs",
      {{"kind", "settle"}, {"robot", "summit_xl"}, {"terrain", terrain},
       {"parameters", {{"stride_m", 1.0}, {"headings", 4}, {"method", "quasi-static"}}}}, 201, "settle");
  ASSERT_EQ(waitFor(c, settle, 120).value("state", ""), "done");
  ASSERT_EQ(testing::runTravsim("settle --robot summit_xl --terrain '" + tif + "' --stride-m 1 --headings 4 --method quasi-static -o '" +
                                (dir / "poses.tif").string() + "'").exit_code, 0);
  EXPECT_EQ(fetch(c, settle, "poses.csv"), testing::slurp(dir / "poses.csv"));
  const auto bad = c.Post("/v1/jobs", json{{"kind", "settle"}, {"robot", "summit_xl"}, {"terrain", terrain},
                                         {"parameters", {{"headings", 3}}}}.dump(), "application/json");
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(bad->body.find("parameters.headings"), std::string::npos);
}

TEST(Service, BadRequestsGetTheRight4xxAndTheServerStaysUp) {
  const fs::path dir = testing::scratchDir("service_bad");
  ServiceConfig cfg = configIn(dir);
  cfg.max_body_bytes = 1 << 20;
  RunningService s(cfg);
  auto c = s.client();
  const std::string terrain = postJson(c, "/v1/terrains", {{"kind", "flat"}, {"size_m", {4, 4}}}, 201, "terrain");
  auto expect = [&](const httplib::Result& r, int status, const std::string& text) {
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, status) << r->body;
    EXPECT_NE(body(r).value("error", "").find(text), std::string::npos) << r->body;
  };
  expect(c.Post("/v1/jobs", "{\"kind\": ", "application/json"), 400, "malformed JSON");
  expect(c.Post("/v1/jobs", json{{"kind", "campaign"}, {"robot", "hovercraft"}, {"terrain", terrain}}.dump(), "application/json"),
         400, "robot: unknown robot 'hovercraft'");
  expect(c.Post("/v1/jobs", json{{"kind", "campaign"}, {"robot", "summit_xl"}, {"terrain", terrain},
                                 {"parameters", {{"trials", 1000000000}}}}.dump(), "application/json"),
         400, "parameters.trials");
  expect(c.Post("/v1/jobs", json{{"kind", "campaign"}, {"robot", "summit_xl"}, {"terrain", terrain},
                                 {"parameters", {{"trails", 10}}}}.dump(), "application/json"),
         400, "parameters.trails: unknown field");
  expect(c.Post("/v1/jobs", json{{"kind", "campaign"}, {"robot", "summit_xl"}, {"terrain", "nope"}}.dump(), "application/json"),
         400, "terrain: unknown terrain id");
  expect(c.Post("/v1/jobs", json{{"kind", "teleport"}}.dump(), "application/json"), 400, "kind: 'teleport'");
  expect(c.Post("/v1/jobs", json{{"kind", "map"}, {"terrain", terrain}, {"parameters", {{"campaign_job", "job-999"}}}}.dump(),
                "application/json"), 400, "parameters.campaign_job: unknown job");
  expect(c.Get("/v1/jobs/job-424242"), 404, "unknown job 'job-424242'");
  expect(c.Get("/v1/nothing"), 404, "no such endpoint");
  expect(c.Post("/v1/terrains", std::string(2 << 20, 'x'), "image/tiff"), 413, "too large");
  expect(c.Post("/v1/terrains", std::string(1000, 'x'), "image/tiff"), 400, "not a usable terrain raster");
  expect(c.Post("/v1/terrains", json{{"kind", "flat"}, {"size_m", {100000, 100000}}}.dump(), "application/json"), 400, "size_m");
  EXPECT_EQ(body(c.Get("/v1/health")).value("status", ""), "ok");
}

TEST(Service, ATokenFileMeansBearerTokensOrA401) {
  const fs::path dir = testing::scratchDir("service_token");
  ServiceConfig cfg = configIn(dir);
  cfg.token = "s3cret";
  RunningService s(cfg);
  auto c = s.client();
  EXPECT_EQ(c.Get("/v1/health")->status, 200);  // health stays open for load balancers
  EXPECT_EQ(c.Get("/v1/robots")->status, 401);
  c.set_bearer_token_auth("wrong");
  EXPECT_EQ(c.Get("/v1/robots")->status, 401);
  c.set_bearer_token_auth("s3cret");
  EXPECT_EQ(c.Get("/v1/robots")->status, 200);
}

TEST(Service, CancellingAQueuedJobCancelsIt) {
  const fs::path dir = testing::scratchDir("service_cancel");
  RunningService s(configIn(dir));
  auto c = s.client();
  const std::string terrain = postJson(c, "/v1/terrains", {{"kind", "flat"}, {"size_m", {6, 6}}}, 201, "terrain");
  const json job{{"kind", "campaign"}, {"robot", "summit_xl"}, {"terrain", terrain}, {"parameters", {{"trials", 400}}}};
  const std::string first = postJson(c, "/v1/jobs", job, 201, "first");
  const std::string second = postJson(c, "/v1/jobs", job, 201, "second");
  EXPECT_EQ(c.Delete(("/v1/jobs/" + second).c_str())->status, 200);
  EXPECT_EQ(body(c.Get(("/v1/jobs/" + second).c_str())).value("state", ""), "cancelled");
  EXPECT_EQ(c.Get(("/v1/jobs/" + second + "/result").c_str())->status, 409);
  EXPECT_EQ(c.Delete(("/v1/jobs/" + first).c_str())->status / 100, 2);
  EXPECT_EQ(waitFor(c, first, 60).value("state", ""), "cancelled");
}

// Starts `travsim serve` as a child process; returns its pid and port.
std::pair<pid_t, int> startServer(const fs::path& data) {
  fs::remove(data / "service.json");
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string d = data.string(), log = (data.parent_path() / "serve.log").string();
    freopen(log.c_str(), "a", stderr);
    execl(TRAVSIM_EXE, TRAVSIM_EXE, "serve", "--listen", "127.0.0.1:0", "--data", d.c_str(), nullptr);
    _exit(127);
  }
  for (int i = 0; i < 200 && !fs::exists(data / "service.json"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const json info = json::parse(testing::slurp(data / "service.json"), nullptr, false);
  return {pid, info.is_object() ? info.value("port", 0) : 0};
}

TEST(Service, KilledMidCampaignItFinishesWithExactlyThePlannedTrialsAfterARestart) {
  const fs::path dir = testing::scratchDir("service_kill");
  fs::create_directories(dir / "data");
  auto [pid, port] = startServer(dir / "data");
  ASSERT_GT(port, 0) << testing::slurp(dir / "serve.log");
  httplib::Client c("127.0.0.1", port);
  const std::string terrain = postJson(c, "/v1/terrains", {{"kind", "mixed"}, {"size_m", {6, 6}}, {"seed", 4}}, 201, "terrain");
  const std::string job = postJson(c, "/v1/jobs",
      {{"kind", "campaign"}, {"robot", "summit_xl"}, {"terrain", terrain}, {"parameters", {{"trials", 40}, {"seed", 2}}}}, 201, "job");
  json status;
  for (int i = 0; i < 600; ++i) {
    status = body(c.Get(("/v1/jobs/" + job).c_str()));
    if (status.value("done", 0) >= 8) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GE(status.value("done", 0), 8) << status.dump();
  ASSERT_LT(status.value("done", 0), 40) << "the campaign finished before the kill; make it longer";
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);

  std::tie(pid, port) = startServer(dir / "data");
  ASSERT_GT(port, 0) << testing::slurp(dir / "serve.log");
  httplib::Client c2("127.0.0.1", port);
  c2.set_read_timeout(30, 0);
  const json done = waitFor(c2, job, 180);
  EXPECT_EQ(done.value("state", ""), "done") << done.dump();
  EXPECT_EQ(done.value("done", 0), 40);
  const std::string csv = fetch(c2, job, "trials.csv");
  kill(pid, SIGTERM);
  waitpid(pid, nullptr, 0);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 41);  // header + 40 trials, none twice
  const std::string tif = (dir / "data" / "terrains" / (terrain + ".tif")).string();
  ASSERT_EQ(testing::runTravsim("campaign --robot summit_xl --terrain '" + tif + "' --trials 40 --seed 2 -o '" +
                                (dir / "cli").string() + "'").exit_code, 0);
  EXPECT_EQ(csv, testing::slurp(dir / "cli" / "trials.csv"));
  EXPECT_NE(testing::slurp(dir / "serve.log").find("was interrupted; requeued"), std::string::npos);
}

// Status requests at a fixed rate while a campaign runs: none may fail. TRAVSIM_LOAD_S sets the
// duration (the note's figure: 30 s); the suite runs 3 s.
TEST(Service, StatusRequestsAtTwoHundredPerSecondWhileACampaignRuns) {
  const fs::path dir = testing::scratchDir("service_load");
  RunningService s(configIn(dir));
  auto c = s.client();
  const std::string terrain = postJson(c, "/v1/terrains", {{"kind", "mixed"}, {"size_m", {8, 8}}, {"seed", 5}}, 201, "terrain");
  const std::string job = postJson(c, "/v1/jobs",
      {{"kind", "campaign"}, {"robot", "summit_xl"}, {"terrain", terrain}, {"parameters", {{"trials", 600}}}}, 201, "job");
  for (int i = 0; i < 200 && body(c.Get(("/v1/jobs/" + job).c_str())).value("state", "") != "running"; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const double seconds = std::getenv("TRAVSIM_LOAD_S") ? std::atof(std::getenv("TRAVSIM_LOAD_S")) : 3.0;
  constexpr int kRate = 200;
  const int planned = static_cast<int>(seconds * kRate);
  int ok = 0, errors = 0;
  std::vector<double> latency_ms;
  httplib::Client client("127.0.0.1", s.port);
  client.set_keep_alive(true);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < planned; ++i) {
    std::this_thread::sleep_until(t0 + std::chrono::microseconds(1000000LL * i / kRate));
    const auto a = std::chrono::steady_clock::now();
    const auto r = client.Get(("/v1/jobs/" + job).c_str());
    latency_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
    if (r && r->status == 200 && body(r).value("state", "") == "running") ++ok;
    else ++errors;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::sort(latency_ms.begin(), latency_ms.end());
  std::cout << "load: " << planned << " status requests in " << wall << " s (" << planned / wall << " /s), " << errors
            << " errors, latency p50 " << latency_ms[latency_ms.size() / 2] << " ms, p99 "
            << latency_ms[latency_ms.size() * 99 / 100] << " ms, max " << latency_ms.back() << " ms; campaign at "
            << body(c.Get(("/v1/jobs/" + job).c_str())).value("done", 0) << " trials\n";
  EXPECT_EQ(errors, 0);
  EXPECT_EQ(ok, planned);
  c.Delete(("/v1/jobs/" + job).c_str());
}

}  // namespace
}  // namespace travsim::service

namespace travsim::service {
namespace {

TEST(ServiceHardening, ASecondServerOnTheSamePortOrDataDirectoryIsRefused) {
  const auto dir = testing::scratchDir("service_exclusive");
  RunningService first(configIn(dir / "a"));
  // Same port, another data directory: the bind must fail (no SO_REUSEPORT sharing).
  ServiceConfig same_port = configIn(dir / "b");
  same_port.port = first.port;
  Service second(same_port);
  EXPECT_THROW(second.start(), ServiceError);
  // Same data directory: refused before it touches the first server's jobs, naming the holder.
  try {
    Service third(configIn(dir / "a"));
    FAIL() << "a second server on the same --data started";
  } catch (const ServiceError& e) {
    EXPECT_NE(std::string(e.what()).find("in use by another travsim serve (pid " + std::to_string(::getpid())),
              std::string::npos)
        << e.what();
  }
  // The first one still answers.
  auto res = first.client().Get("/v1/health");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
}

}  // namespace
}  // namespace travsim::service

namespace travsim::service {
namespace {

// A raw loopback TCP connection to the service (no HTTP client: the tests control every byte).
int connectTo(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(ServiceHardening, TwoHundredIdleConnectionsDoNotBlockHealthOrStatus) {
  const auto dir = testing::scratchDir("service_idle");
  RunningService s(configIn(dir));
  std::vector<int> idle;
  for (int i = 0; i < 200; ++i) {
    const int fd = connectTo(s.port);
    ASSERT_GE(fd, 0) << "connection " << i << " refused";
    idle.push_back(fd);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // every idle socket is accepted and waiting
  httplib::Client c("127.0.0.1", s.port);
  c.set_connection_timeout(3, 0);
  c.set_read_timeout(3, 0);
  for (const char* path : {"/v1/health", "/v1/jobs", "/v1/health"}) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = c.Get(path);
    const double took = secondsSince(t0);
    ASSERT_TRUE(r) << path << " got no answer with 200 idle connections open";
    EXPECT_EQ(r->status, 200) << path;
    // Before the fix the answer came only when idle sockets timed out (5 s each, 8 at a time). The
    // bound says "served concurrently", not how fast: the figure goes to the log.
    EXPECT_LT(took, 2.0) << path;
    std::cout << path << " answered in " << took * 1000 << " ms beside 200 idle connections\n";
  }
  for (const int fd : idle) ::close(fd);
}

TEST(ServiceHardening, AChunkedUploadIsCutAtTheLimitWithA413) {
  const auto dir = testing::scratchDir("service_chunked");
  ServiceConfig cfg = configIn(dir);
  cfg.max_body_bytes = 1 << 20;
  RunningService s(cfg);
  const int fd = connectTo(s.port);
  ASSERT_GE(fd, 0);
  timeval tv{20, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const std::string head = "POST /v1/terrains HTTP/1.1\r\nHost: localhost\r\nContent-Type: image/tiff\r\n"
                           "Transfer-Encoding: chunked\r\n\r\n";
  ASSERT_EQ(::send(fd, head.data(), head.size(), MSG_NOSIGNAL), static_cast<ssize_t>(head.size()));
  // An endless chunked body: only a server that enforces the limit while reading ever answers.
  std::atomic<bool> stop{false};
  std::atomic<std::int64_t> sent{0};
  std::thread sender([&] {
    const std::string chunk = "10000\r\n" + std::string(0x10000, 'x') + "\r\n";
    while (!stop) {
      const ssize_t n = ::send(fd, chunk.data(), chunk.size(), MSG_NOSIGNAL);
      if (n <= 0) break;
      sent += n;
    }
  });
  std::string reply;
  char buf[4096];
  const auto t0 = std::chrono::steady_clock::now();
  while (reply.find("\r\n\r\n") == std::string::npos && secondsSince(t0) < 20) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    reply.append(buf, static_cast<size_t>(n));
  }
  stop = true;
  ::shutdown(fd, SHUT_RDWR);
  sender.join();
  ::close(fd);
  EXPECT_EQ(reply.rfind("HTTP/1.1 413", 0), 0u) << "reply: " << reply.substr(0, 200) << " after " << sent << " bytes";
  EXPECT_LT(sent.load(), 64 << 20) << "the server read far past its 1 MiB limit";
  auto res = s.client().Get("/v1/health");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
}

TEST(ServiceHardening, SubmissionChecksAndMessagesWithoutServerPaths) {
  const auto dir = testing::scratchDir("service_submission");
  RunningService s(configIn(dir));
  auto c = s.client();
  const std::string data_dir = fs::absolute(dir).string();
  auto expect = [&](const httplib::Result& r, int status, const std::string& text) {
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, status) << r->body;
    const std::string error = body(r).value("error", "");
    EXPECT_NE(error.find(text), std::string::npos) << error;
    EXPECT_EQ(error.find(data_dir), std::string::npos) << "leaks the server's path: " << error;
    EXPECT_EQ(error.find(".upload-"), std::string::npos) << error;
  };
  expect(c.Post("/v1/terrains", std::string(1000, 'x'), "image/tiff"), 400, "not a usable terrain raster");

  // A 16-bit PNG heightmap: no georeferencing, so the API takes the cell size and scale as query
  // parameters, and its message names those, not CLI flags.
  const fs::path png = dir / "h.png";
  {
    GDALAllRegister();
    GDALDataset* mem = GetGDALDriverManager()->GetDriverByName("MEM")->Create("", 40, 40, 1, GDT_UInt16, nullptr);
    std::vector<std::uint16_t> v(1600, 1000);
    ASSERT_EQ(mem->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 40, 40, v.data(), 40, 40, GDT_UInt16, 0, 0, nullptr), CE_None);
    GDALClose(GetGDALDriverManager()->GetDriverByName("PNG")->CreateCopy(png.c_str(), mem, FALSE, nullptr, nullptr, nullptr));
    GDALClose(mem);
  }
  const std::string png_bytes = testing::slurp(png);
  ASSERT_GT(png_bytes.size(), 8u);
  expect(c.Post("/v1/terrains", png_bytes, "image/png"), 400, "height_scale_m query parameter");
  expect(c.Post("/v1/terrains?height_scale_m=0.001", png_bytes, "image/png"), 400, "resolution_m query parameter");
  expect(c.Post("/v1/terrains?resolution_m=abc", png_bytes, "image/png"), 400, "resolution_m: 'abc' is not a finite number");
  expect(c.Post("/v1/terrains?cell=1", png_bytes, "image/png"), 400, "cell: unknown query parameter");
  const auto ok = c.Post("/v1/terrains?resolution_m=0.1&height_scale_m=0.001", png_bytes, "image/png");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 201) << ok->body;
  EXPECT_DOUBLE_EQ(body(ok).value("resolution_m", 0.0), 0.1);

  // Refused at submission, not accepted and failed later.
  const std::string terrain = postJson(c, "/v1/terrains", {{"kind", "flat"}, {"size_m", {4, 4}}}, 201, "terrain");
  expect(c.Post("/v1/jobs", json{{"kind", "campaign"}, {"robot", "summit_xl"}, {"terrain", terrain},
                                 {"parameters", {{"trials", 100000}}}}.dump(), "application/json"),
         400, "exceeds the");
  const std::string campaign = postJson(c, "/v1/jobs", {{"kind", "campaign"}, {"robot", "summit_xl"}, {"terrain", terrain},
                                                        {"parameters", {{"trials", 2}}}}, 201, "campaign");
  expect(c.Post("/v1/jobs", json{{"kind", "map"}, {"terrain", terrain},
                                 {"parameters", {{"campaign_job", campaign}, {"hidden", 1}}}}.dump(), "application/json"),
         400, "parameters.hidden: 1 is outside [2, 500]");
}


// Found by fuzz_service: a path that is not UTF-8 made the 404 message's JSON serialisation throw from
// httplib's error handler, which ended the server.
TEST(ServiceHardening, APathThatIsNotUtf8GetsA404AndTheServerLives) {
  const auto dir = testing::scratchDir("service_utf8");
  RunningService s(configIn(dir));
  const int fd = connectTo(s.port);
  ASSERT_GE(fd, 0);
  timeval tv{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const std::string request = "GET /v1/\xcf\xdf\xa4\xcc HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n";
  ASSERT_EQ(::send(fd, request.data(), request.size(), MSG_NOSIGNAL), static_cast<ssize_t>(request.size()));
  std::string reply;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) reply.append(buf, static_cast<size_t>(n));
  ::close(fd);
  EXPECT_EQ(reply.rfind("HTTP/1.1 404", 0), 0u) << reply;
  EXPECT_NE(reply.find("no such endpoint"), std::string::npos) << reply;
  auto res = s.client().Get("/v1/health");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
}


// Found by fuzz_service: a 282-byte TIFF upload asked GDAL for 11.8 GB (45,136 pixel-interleaved bands).
TEST(ServiceHardening, AnUploadWhoseBlocksWouldExhaustMemoryIsA400) {
  const auto dir = testing::scratchDir("service_fuzz_oom");
  RunningService s(configIn(dir));
  auto c = s.client();
  const std::string tif = testing::slurp(fs::path(TEST_DATA_DIR) / ".." / "fuzz" / "many_bands_pixel_interleaved.tif");
  ASSERT_EQ(tif.size(), 282u);
  const auto r = c.Post("/v1/terrains?resolution_m=0.1", tif, "image/tiff");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  EXPECT_NE(body(r).value("error", "").find("not a terrain travsim reads"), std::string::npos) << r->body;
}

}  // namespace
}  // namespace travsim::service
