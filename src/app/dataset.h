// Labelled camera images: RGB, depth and per-pixel traversability from a robot-mounted camera
// (`travsim render dataset`). The label of a pixel is the robot's own map: its 3-D point (from the
// depth buffer, unprojected) falls in a tile, and the pixel takes that tile's P(success) toward the
// neighbour the camera looks at.
//
// Frames are taken at seeded positions and headings on tiles the labels know, every `every_m`
// along a path, or every `every_s` of a trial as it runs. Domain randomisation, seeded per frame: the sun's azimuth (uniform), elevation
// (25..70 deg) and intensity (0.55..0.95), and an exposure factor (0.85..1.15) on the RGB.
//
// Output (DIR): rgb/NNNNNN.png; segment/NNNNNN.png (16-bit: model geom id + 1 under each pixel from
// MuJoCo's segmentation render, 0 = nothing; dataset.json's geoms table names them); depth/NNNNNN.png (16-bit, millimetres along the optical axis, 0 = no
// return); trav/NNNNNN.png (8-bit class id, dataset.json's class table); trav_prob/NNNNNN.png (8-bit,
// round(254 x P), 255 where the pixel has no probability); frames.jsonl (one JSON object per frame:
// files, intrinsics, camera-to-world 4 x 4 in the terrain's local frame with OpenCV axes: x right, y
// down, z forward; robot pose; seed); dataset.json (classes, palette, camera, threshold rule, robot,
// maps, terrain CRS and geotransform, frame count).
#pragma once

#include "common/errors.h"
#include "label/maps.h"
#include "terrain/features.h"
#include "terrain/heightmap.h"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace travsim::app {

class DatasetError : public InputError {
 public:
  using InputError::InputError;
};

/// Class ids in trav/*.png.
enum class PixelClass : std::uint8_t { Traversable = 1, NotTraversable = 2, Unknown = 3, Sky = 4, Robot = 5 };

struct DatasetConfig {
  std::string robot;
  /// Instead of seeded positions: points along this path (terrain local frame, m), one frame every
  /// every_m, heading along the path.
  std::vector<std::array<double, 2>> path_m;
  double every_m = 0.5;
  /// Or: the frames of a trial (tile row, col toward dir, seeded by `seed`, approach_m as in
  /// campaigns), one every every_s of simulated time, the robot as the trial moved it.
  struct Trial {
    int row = 0, col = 0;
    terrain::Direction dir = terrain::Direction::N;
    double approach_m = 0.3;
  };
  std::optional<Trial> trial;
  double every_s = 0.25;
  int frames = 10;
  std::uint64_t seed = 0;
  int width = 320, height = 240;
  /// Camera mount on the robot's base: ahead of its centre and above it (m), looking down (deg), and
  /// its vertical field of view. Unset: the robot's sidecar "camera" block, else a front RGB-D
  /// camera's defaults (the footprint's front edge, 0.35 m up, 20 deg down, 45 deg: 58 deg across at 4:3).
  std::optional<double> camera_forward_m, camera_height_m, camera_pitch_deg, vfov_deg;
  double threshold = 0.5;        ///< P >= threshold: traversable
  /// Frames rendered at once, each worker with its own GL context; the files do not depend on it.
  int threads = 1;
};

struct DatasetSummary {
  int frames = 0;
  std::int64_t pixels_traversable = 0, pixels_not_traversable = 0, pixels_unknown = 0, pixels_sky = 0, pixels_robot = 0;
};

/// Renders `config.frames` frames at seeded positions and headings on tiles the maps know (or along
/// config.path_m), into `out_dir`. The same config gives byte-identical files. Throws DatasetError
/// for a bad config or maps that do not fit the terrain.
DatasetSummary writeDataset(const terrain::Heightmap& terrain, const label::TraversabilityMaps& maps,
                            const DatasetConfig& config, const std::string& out_dir);

/// The same with geometric labels (`travsim terrain labels`: 1 traversable, 0 not, NaN unknown per
/// cell) instead of maps: a pixel takes its point's cell's label.
DatasetSummary writeDatasetFromLabels(const terrain::Heightmap& terrain, const terrain::Heightmap& labels,
                                      const DatasetConfig& config, const std::string& out_dir);

/// A picture of a dataset for a reader: one row per frame (`frames` of them, spread over the set),
/// RGB | traversability classes in dataset.json's palette over the grey picture | depth (near
/// warm, far cool, black no return), each `cell_width` px wide. Throws DatasetError when `dataset_dir`
/// holds no readable dataset.
void writeDatasetMosaic(const std::string& dataset_dir, const std::string& png_path, int frames = 3, int cell_width = 320);

}  // namespace travsim::app
