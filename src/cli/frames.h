// PNG frames (and an MP4 where ffmpeg exists) of a simulated run, for `trial` and `replay`.
#pragma once

#include "sim/sim.h"

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <string>

namespace travsim::cli {

struct FrameOptions {
  std::string dir;  ///< empty: no frames
  double fps = 30;  ///< frames per simulated second
  int width = 640, height = 480;
};

/// Adds --frames, --fps, --width, --height; `what` names the run in the help ("trial", "replay").
void addFrameOptions(CLI::App& cmd, FrameOptions& options, const std::string& what);

/// Renders every 1 / fps simulated seconds from a copy of the state, so recording never changes the
/// run's numbers. Chase camera, fast quality.
class FrameRecorder {
 public:
  /// Throws UsageError for an fps outside (0, 240]; creates the directory.
  FrameRecorder(const sim::World& world, const FrameOptions& options, double tile_m);
  /// For DriveSpec / TrialSpec / ReplayOptions::observer; valid while this recorder lives.
  std::function<void(const mjData*)> observer();
  /// Prints how many frames went where and joins them into DIR/`movie` with ffmpeg if it is installed.
  void finish(const std::string& what, const std::string& movie) const;

 private:
  const sim::World& world_;
  FrameOptions options_;
  std::unique_ptr<sim::Renderer> renderer_;
  sim::DataPtr scratch_;
  int frames_ = 0;
  double next_frame_s_ = 0;
};

}  // namespace travsim::cli
