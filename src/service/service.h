// The labelling service: an HTTP job API over campaigns, maps and plans (`travsim serve`).
//
// Data directory layout (everything the service knows survives a restart):
//   DIR/service.sqlite      jobs and terrains (SQLite, WAL): the source of truth for job state
//   DIR/service.json        the address the running server listens on (written after bind)
//   DIR/terrains/ID.tif     uploaded or generated terrains; ID is the FNV-1a hash of the heights
//   DIR/jobs/ID/            one folder per job: campaign/ (a resumable campaign store), model.json,
//                           maps.tif, maps.png, path.geojson
// Jobs run on a fixed pool of workers in submission order; a job that names another job (a map job
// its campaign, a plan job its map) waits until that one is done and fails if it failed. A server
// killed mid-job finds the job `running` in the store at the next start and runs it again: campaigns
// resume from their trial store, so no finished trial is lost or repeated.
// The API is described in docs/openapi.yaml.
#pragma once

#include "common/errors.h"

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

namespace travsim::service {

class ServiceError : public InputError {
 public:
  using InputError::InputError;
};

struct ServiceConfig {
  std::string host = "127.0.0.1";  ///< loopback by default: exposing it is a decision
  int port = 8080;                 ///< 0: any free port (see Service::port())
  std::string data_dir;
  int workers = 1;                 ///< jobs run at once
  std::string token;               ///< bearer token; empty: no authentication
  std::size_t max_body_bytes = 64u << 20;  ///< larger requests get 413
  int max_queued = 64;             ///< queued jobs beyond this get 503
  std::int64_t max_trials = 200000;
  int max_threads_per_job = 64;
  std::int64_t max_terrain_cells = 16LL << 20;  ///< uploads and generators beyond this get 400
  /// Connections served at once, one thread each; more wait in line. Sized so that hundreds of idle
  /// sockets cannot take every handler (httplib's own pool has 8).
  int max_connections = 1024;
  /// A connection that sends nothing for this long is closed (also the keep-alive idle limit).
  double read_timeout_s = 5.0;
};

/// Owns the store, the workers and the HTTP server.
class Service {
 public:
  /// Opens (creating) the data directory and its store, requeues jobs a killed server left running.
  /// Throws ServiceError naming the path when the directory or store is unusable.
  explicit Service(ServiceConfig config);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  /// Binds the listening socket (throws ServiceError when the address is taken or invalid) and
  /// starts the workers. Returns the bound port.
  int start();
  /// Serves until stop(); call start() first.
  void serve();
  /// Stops accepting requests, asks running jobs to pause (they stay queued for the next start) and
  /// joins the workers. Safe from any thread, more than once.
  void stop();
  int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace travsim::service
