// Real campaigns shared by tests: made once per build directory, reused by every test process.
// ctest runs each test in its own process, possibly in parallel: a lock file serialises the first run,
// later runs resume the campaign, which finds nothing left to do.
#pragma once

#include "label/label.h"
#include "terrain/terrain.h"

#include <filesystem>
#include <string>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace travsim::testing {

/// Campaign of `trials` trials of `robot` (seed 4, 2 threads) on a 14 x 14 m mixed terrain (seed 21).
/// Returns the campaign directory; the terrain is `<dir>/../mixed.tif`.
inline std::string sharedCampaign(const std::string& robot, long long trials) {
  const std::filesystem::path base = std::filesystem::path(TEST_TMP_DIR) / "shared_campaigns";
  std::filesystem::create_directories(base);
  const int lock = ::open((base / "lock").c_str(), O_CREAT | O_RDWR, 0644);
  flock(lock, LOCK_EX);
  const std::string tif = (base / "mixed.tif").string();
  if (!std::filesystem::exists(tif)) {
    terrain::GeneratorParams p;
    p.kind = terrain::TerrainKind::Mixed;
    p.size_x_m = p.size_y_m = 14.0;
    p.seed = 21;
    terrain::writeHeightmap(tif, terrain::generateTerrain(p));
  }
  label::CampaignConfig c;
  c.robot = robot;
  c.terrain_path = tif;
  c.trials = trials;
  c.seed = 4;
  c.threads = 2;
  const std::filesystem::path dir = base / (robot + "_" + std::to_string(trials));
  try {
    label::runCampaign(c, dir.string(), true);
  } catch (const label::LabelError&) {  // a cache left by an older build: start over
    std::filesystem::remove_all(dir);
    label::runCampaign(c, dir.string(), true);
  }
  flock(lock, LOCK_UN);
  ::close(lock);
  return dir.string();
}

}  // namespace travsim::testing
