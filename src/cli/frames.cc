#include "cli/frames.h"

#include "cli/cli_common.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

namespace travsim::cli {

void addFrameOptions(CLI::App& cmd, FrameOptions& options, const std::string& what) {
  cmd.add_option("--frames", options.dir,
                 "Write the " + what + " as PNG frames into this directory (and " + what + ".mp4 with ffmpeg)");
  cmd.add_option("--fps", options.fps, "Frames per simulated second")->capture_default_str();
  cmd.add_option("--width", options.width, "Frame width (px)")->capture_default_str()->check(CLI::Range(16, 4096));
  cmd.add_option("--height", options.height, "Frame height (px)")->capture_default_str()->check(CLI::Range(16, 4096));
}

FrameRecorder::FrameRecorder(const sim::World& world, const FrameOptions& options, double tile_m)
    : world_(world), options_(options) {
  if (!(options.fps > 0 && options.fps <= 240)) throw UsageError("--fps must be in (0, 240]");
  std::filesystem::create_directories(options.dir);
  renderer_ = std::make_unique<sim::Renderer>(world, options.width, options.height, sim::Quality::Fast, tile_m);
  scratch_ = sim::makeData(world);
}

std::function<void(const mjData*)> FrameRecorder::observer() {
  return [this](const mjData* d) {
    if (d->time + 1e-9 < next_frame_s_) return;
    next_frame_s_ += 1.0 / options_.fps;
    mj_copyData(scratch_.get(), world_.model(), d);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", frames_++);
    sim::writePng((std::filesystem::path(options_.dir) / name).string(), renderer_->render(scratch_.get(), {}));
  };
}

void FrameRecorder::finish(const std::string& what, const std::string& movie) const {
  std::cerr << what << ": " << frames_ << " frames in " << options_.dir << " at " << options_.fps << " fps";
  if (std::system("command -v ffmpeg > /dev/null 2>&1") == 0) {
    const std::string cmd = "ffmpeg -y -loglevel error -framerate " + std::to_string(options_.fps) + " -i '" +
                            options_.dir + "/frame_%05d.png' -pix_fmt yuv420p '" + options_.dir + "/" + movie + "'";
    std::cerr << (std::system(cmd.c_str()) == 0 ? ", and " + movie : std::string(", (ffmpeg failed: no MP4)"));
  }
  std::cerr << "\n";
}

}  // namespace travsim::cli
