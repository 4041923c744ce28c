// Pose labels over a whole terrain (`travsim settle`) and robot-centred patches for learning
// (`travsim patches`).
//
// Samples: a grid of stride S over the terrain, sample (i, j) at x = (j + 0.5) S, y = H - (i + 0.5) S
// (row 0 is the north edge, like every travsim raster); headings 1 (east), 4 (E, N, W, S) or 8 (every
// 45 deg counter-clockwise from east). A sample whose footprint leaves the terrain or covers unknown
// cells is skipped (NaN in the raster, absent from the CSV).
//
// poses.tif: Float32, one pixel per sample (resolution S, same north-west corner and CRS as the
// terrain), 7 bands per heading in heading order: roll_rad, pitch_rad, height_m, contacts, spread_m,
// stable (1/0), settle_s — named e.g. "roll_rad@0deg". poses.csv (always written, beside the .tif
// unless --csv names it): row,col,x_m,y_m,heading_deg,roll_rad,pitch_rad,height_m,contacts,spread_m,
// stable,settle_s,slide_m. Progress is kept in poses.tif.sqlite, so an interrupted run resumes (a
// different robot, terrain, stride, headings or method is refused).
#pragma once

#include "common/cluster.h"
#include "label/store.h"
#include "sim/rest_pose.h"
#include "terrain/raster_io.h"

#include <atomic>
#include <functional>
#include <string>
#include <vector>

namespace travsim::label {

enum class PoseMethod { Physics, QuasiStatic };

struct PoseMapConfig {
  std::string robot, terrain_path;
  terrain::RasterLoadOptions load;
  double stride_m = 0;  ///< 0: the terrain's resolution (every cell)
  int headings = 1;     ///< 1, 4 or 8
  PoseMethod method = PoseMethod::Physics;
  int threads = 1;
  double max_time_s = 2.0;  ///< physics: settle time limit
};

struct PoseSample {
  int row = 0, col = 0;
  double x_m = 0, y_m = 0, heading_deg = 0;
  sim::PoseResult pose;
};

struct PoseMapSummary {
  std::int64_t samples = 0, resumed = 0, skipped = 0, stable = 0;
  double wall_s = 0;
  int rows = 0, cols = 0;
};

struct PoseProgress {
  std::int64_t done = 0, total = 0;
  double eta_s = 0;
  int workers = 0;  ///< MPI worker ranks settling (0: this process's threads)
};

/// Runs (or resumes) the pose map into out_tif (+ csv_path, default out_tif with .csv). Throws
/// PoseMapError for bad config, terrain::TerrainError / sim::RobotError for bad inputs.
/// `cancel` (may be null) stops the workers after their current placement; what is finished stays
/// in the store and the outputs are not written.
PoseMapSummary runPoseMap(const PoseMapConfig& config, const std::string& out_tif, std::string csv_path,
                          const std::function<void(const PoseProgress&)>& progress = {},
                          const std::atomic<bool>* cancel = nullptr);

/// A worker rank's side of settle under MPI (common/cluster.h): the placements it is given by key.
cluster::WorkerJob poseMapWorkerJob(const std::string& config_json);

/// Reads poses.csv (as written by runPoseMap).
std::vector<PoseSample> loadPoseCsv(const std::string& path);

/// Patches: heights of a size_x (forward) x size_y (left) window centred on each sample and rotated
/// to its heading, relative to the height at the centre; NaN outside the terrain. Stored as .npy
/// (float32, C order, shape (size_x / res, size_y / res)): row 0 is the front edge, column 0 the left
/// edge. labels.csv: file,row,col,x_m,y_m,heading_deg, then roll_deg,pitch_deg,roll_class,pitch_class
/// (poses; classes are 10 bins of 5 deg over -25..25 deg, values beyond clipped into the end bins)
/// or outcome,success (campaign trials).
struct PatchConfig {
  double size_x_m = 2, size_y_m = 2, resolution_m = 0.05;
};
int poseClass(double angle_rad);
std::int64_t writePosePatches(const terrain::Heightmap& terrain, const std::vector<PoseSample>& samples,
                              const PatchConfig& config, const std::string& out_dir);
std::int64_t writeTrialPatches(const terrain::Heightmap& terrain, const std::vector<TrialRecord>& trials,
                               double tile_m, const PatchConfig& config, const std::string& out_dir);

/// A float32 .npy file (C order). Throws PoseMapError when it cannot be written.
void writeNpy(const std::string& path, const std::vector<float>& data, int rows, int cols);
/// Reads a 2-D float32 .npy written by writeNpy (or numpy). Throws PoseMapError on anything else.
std::vector<float> readNpy(const std::string& path, int* rows, int* cols);

}  // namespace travsim::label
