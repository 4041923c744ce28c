// travsim serve
#include "cli/cli_common.h"
#include "service/service.h"

#include <csignal>
#include <fstream>
#include <iostream>
#include <memory>
#include <pthread.h>
#include <thread>

namespace travsim::cli {
namespace {

struct ServeArgs {
  std::string listen = "127.0.0.1:8080", data, token_file;
  int workers = 1, max_queued = 64;
  double max_upload_mb = 64;
};

void runServe(const ServeArgs& a) {
  service::ServiceConfig c;
  const auto colon = a.listen.rfind(':');
  if (colon == std::string::npos || colon == 0) throw UsageError("--listen expects HOST:PORT; got '" + a.listen + "'");
  c.host = a.listen.substr(0, colon);
  try {
    size_t used = 0;
    c.port = std::stoi(a.listen.substr(colon + 1), &used);
    if (used != a.listen.size() - colon - 1 || c.port < 0 || c.port > 65535) throw std::invalid_argument("port");
  } catch (const std::exception&) {
    throw UsageError("--listen: '" + a.listen.substr(colon + 1) + "' is not a port (0-65535)");
  }
  c.data_dir = a.data;
  c.workers = a.workers;
  c.max_queued = a.max_queued;
  c.max_body_bytes = static_cast<std::size_t>(a.max_upload_mb * 1024 * 1024);
  if (!a.token_file.empty()) {
    std::ifstream in(a.token_file);
    if (!in) throw UsageError("--token-file: cannot read " + a.token_file);
    std::getline(in, c.token);
    while (!c.token.empty() && std::isspace(static_cast<unsigned char>(c.token.back()))) c.token.pop_back();
    if (c.token.empty()) throw UsageError("--token-file: " + a.token_file + " holds no token");
  }
  if (c.host != "127.0.0.1" && c.host != "localhost" && c.host != "::1" && c.token.empty())
    std::cerr << "serve: warning: listening on " << c.host << " without --token-file: anyone who reaches it can submit jobs\n";

  // SIGINT/SIGTERM are taken by a thread (sigwait), so stopping runs outside a signal handler.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  service::Service svc(c);
  const int port = svc.start();
  std::cerr << "serve: listening on http://" << c.host << ":" << port << " (data " << c.data_dir << ", "
            << c.workers << " worker" << (c.workers == 1 ? "" : "s") << (c.token.empty() ? "" : ", bearer token required")
            << ")\n";
  std::thread waiter([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    std::cerr << "serve: signal " << sig << ": stopping (running jobs pause and resume at the next start)\n";
    svc.stop();
  });
  svc.serve();
  svc.stop();
  // Wake the waiter if the server stopped by itself.
  pthread_kill(waiter.native_handle(), SIGTERM);
  waiter.join();
}

}  // namespace

void registerServeCommands(CLI::App& app) {
  auto a = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand("serve", "HTTP job API over campaigns, maps and plans (see docs/openapi.yaml)");
  cmd->add_option("--listen", a->listen, "HOST:PORT to listen on (loopback by default; port 0: any free port)")
      ->capture_default_str();
  cmd->add_option("--data", a->data, "Data directory: job store, terrains, results (created)")->required();
  cmd->add_option("--workers", a->workers, "Jobs run at once")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--token-file", a->token_file, "File whose first line is the bearer token clients must send");
  cmd->add_option("--max-queued", a->max_queued, "Queued jobs beyond this are refused (503)")
      ->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--max-upload-mb", a->max_upload_mb, "Largest request body (MiB); larger ones get 413")
      ->capture_default_str()->check(CLI::Range(0.001, 16384.0));
  cmd->callback([a] { runServe(*a); });
}

}  // namespace travsim::cli
