// The service's request handling from arbitrary bytes over loopback HTTP: the first line is
// "METHOD PATH", the second the Content-Type, the rest the body. One server for the whole run; after
// every request it must still answer /v1/health.
#include "fuzz_util.h"
#include "service/service.h"

#include <httplib.h>

#include <cstdlib>
#include <memory>
#include <thread>

namespace {
struct Server {
  Server() {
    travsim::service::ServiceConfig c;
    c.port = 0;
    c.data_dir = (travsim::fuzz::scratch() / "service").string();
    c.max_trials = 4, c.max_queued = 4, c.max_threads_per_job = 1;
    c.max_body_bytes = 1 << 20;
    c.max_terrain_cells = 1 << 14;
    service = std::make_unique<travsim::service::Service>(c);
    port = service->start();
    thread = std::thread([this] { service->serve(); });
    thread.detach();
  }
  std::unique_ptr<travsim::service::Service> service;
  int port = 0;
  std::thread thread;
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Server server;
  static httplib::Client client("127.0.0.1", server.port);
  client.set_read_timeout(10, 0);
  const std::string text(reinterpret_cast<const char*>(data), size);
  const size_t l1 = text.find('\n');
  const size_t l2 = l1 == std::string::npos ? std::string::npos : text.find('\n', l1 + 1);
  const std::string line = text.substr(0, l1);
  const size_t space = line.find(' ');
  const std::string method = line.substr(0, space);
  std::string path = space == std::string::npos ? "/" : line.substr(space + 1);
  if (path.empty() || path[0] != '/') path = "/" + path;
  const std::string type = l1 == std::string::npos ? "application/json" : text.substr(l1 + 1, l2 - l1 - 1);
  const std::string body = l2 == std::string::npos ? "" : text.substr(l2 + 1);
  if (method == "POST") client.Post(path.c_str(), body, type.c_str());
  else if (method == "DELETE") client.Delete(path.c_str());
  else client.Get(path.c_str());
  const auto health = client.Get("/v1/health");
  if (!health || health->status != 200) std::abort();  // the server must outlive every request
  return 0;
}
