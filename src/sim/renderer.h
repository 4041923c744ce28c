// Headless off-screen rendering: an OSMesa GL context on the CPU and MuJoCo's renderer (mjr_*).
// No display and no GPU needed; Debian's libmujoco takes its GL functions from the process, which is
// linked against libOSMesa.
#pragma once

#include "sim/world.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace travsim::sim {

enum class CameraKind { Chase, Top, Side, Free };
CameraKind parseCameraKind(const std::string& name);  ///< chase, top, side, free; throws SimError

struct CameraSpec {
  CameraKind kind = CameraKind::Chase;
  // Free camera (and overrides): where it looks, from how far, azimuth/elevation in degrees (MuJoCo's).
  double lookat[3] = {0, 0, 0};
  double distance_m = 3.0, azimuth_deg = 0, elevation_deg = -20;
};

enum class Quality { Figure, Fast };  ///< figure: shadows and reflections; fast: neither

/// RGB image, rows from the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< width * height * 3
};

/// A pinhole camera in the terrain's local frame: position, and where it looks (yaw about z from +x,
/// pitch below the horizon), vertical field of view. Square pixels, principal point at the centre.
struct PinholeCamera {
  double x_m = 0, y_m = 0, z_m = 0;
  double yaw_rad = 0, pitch_down_rad = 0;
  double vfov_deg = 45;
};

/// What a pinhole render returns besides the picture: depth along the optical axis per pixel (m,
/// rows from the top; 0 where nothing was hit: the sky) and the intrinsics in pixels.
struct DepthImage {
  Image rgb;
  std::vector<float> depth_m;  ///< width * height
  std::vector<int> geom;       ///< MuJoCo's segmentation: the model geom seen per pixel, -1 none (when asked for)
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/// Owns the GL context and MuJoCo's render context for one World; render from one thread only.
class Renderer {
 public:
  /// Throws SimError when no OSMesa context can be made or the size is out of range (16..4096).
  /// The ground is tinted by height and slope with a grid line on every tile edge, `tile_m` apart.
  Renderer(const World& world, int width, int height, Quality quality = Quality::Figure, double tile_m = 0.65);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders the world in state d. Chase/side cameras follow the robot's base; top frames the terrain.
  Image render(mjData* d, const CameraSpec& camera);
  /// Renders what `camera` sees, with the depth buffer turned into metres; with `segmentation`, a
  /// second pass of MuJoCo's segmentation render gives the geom under each pixel.
  DepthImage renderPinhole(mjData* d, const PinholeCamera& camera, bool segmentation = false);
  /// The sun (the world's directional light): direction it shines toward (normalised here) and its
  /// diffuse intensity (0..1), for the renders after this call.
  void setSun(const double direction[3], double intensity);
  /// Re-uploads the terrain after World::terrain / hfield_data changed.
  void terrainChanged();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes an 8-bit RGB PNG (OpenCV imgcodecs); creates parent directories. Throws SimError. `zlib_level`
/// 1..9 trades file size for time (6 is zlib's default; 1 is several times faster).
void writePng(const std::string& path, const Image& image, int zlib_level = 6);
/// One-band PNGs, 8 or 16 bits (labels, depth in mm), rows from the top; same rules as writePng.
void writeGrayPng(const std::string& path, const std::vector<std::uint8_t>& pixels, int width, int height, int zlib_level = 6);
void writeGrayPng(const std::string& path, const std::vector<std::uint16_t>& pixels, int width, int height, int zlib_level = 6);

}  // namespace travsim::sim
