// Seeded procedural terrains. Every generator is a pure function of its parameters and seed: the
// same GeneratorParams give the same heights to the bit on any machine (no std:: distributions).
#pragma once

#include "terrain/heightmap.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace travsim::terrain {

enum class TerrainKind { Flat, Ramp, Step, Stairs, Ditch, Bars, Bumps, Holes, Rough, Rocks, Mixed, Course, Arena };

/// All kinds, in documentation order.
const std::vector<TerrainKind>& allTerrainKinds();
std::string terrainKindName(TerrainKind kind);
/// Throws TerrainError listing the valid kinds.
TerrainKind parseTerrainKind(const std::string& name);
/// One line saying what the kind makes and which parameters it reads.
std::string terrainKindHelp(TerrainKind kind);

/// Parameters of every generator. A kind reads only the fields its help names; features lie across
/// `axis` (a step along x is a north-south edge the robot meets driving east).
struct GeneratorParams {
  TerrainKind kind = TerrainKind::Course;
  double size_x_m = 10.0;      ///< extent along x (east); ignored by `course` (fixed size)
  double size_y_m = 10.0;      ///< extent along y (north); ignored by `course`
  double resolution_m = 0.05;  ///< cell edge
  std::uint64_t seed = 0;      ///< for bumps, holes, rough, rocks and the course's patches
  double base_m = 0.0;         ///< elevation of the flat ground
  char axis = 'x';             ///< 'x' or 'y': the direction along which the feature rises/repeats
  /// Position of the feature along `axis`, metres from the west (x) or south (y) edge: the foot of a
  /// ramp, the edge of a step, the first riser, the near edge of a ditch or of the first bar.
  /// Default: 0 for ramp, the middle of the extent for the others.
  std::optional<double> at_m;
  double slope_deg = 20.0;       ///< ramp slope, [0, 85]
  std::optional<double> ramp_length_m;  ///< horizontal run of a ramp before its plateau; default: to the edge
  double step_height_m = 0.15;   ///< step (negative: a step down)
  double rise_m = 0.17;          ///< stair rise
  double run_m = 0.29;           ///< stair run (tread depth)
  int stair_count = 5;           ///< number of risers
  double ditch_width_m = 0.30;
  double ditch_depth_m = 0.20;
  double bar_width_m = 0.10;
  double bar_height_m = 0.10;
  double bar_spacing_m = 1.00;   ///< centre-to-centre
  std::optional<double> amplitude_m;  ///< bumps/holes peak (default 0.10); rough peak (default 0.05)
  double radius_m = 0.30;        ///< bumps/holes Gaussian standard deviation
  double density_per_m2 = 0.5;   ///< bumps/holes per m²; rocks per m² use rock_density_per_m2
  double wavelength_m = 2.0;     ///< rough: wavelength of the coarsest octave
  int octaves = 4;               ///< rough: octaves, each half the wavelength and amplitude
  double rock_min_height_m = 0.05;
  double rock_max_height_m = 0.30;
  double rock_min_size_m = 0.10;  ///< box edge or cylinder diameter
  double rock_max_size_m = 0.50;
  double rock_density_per_m2 = 0.3;
};

/// Size of the fixed regression course (x, y), metres.
std::array<double, 2> courseSizeM();
/// Size of the arena (the robot-comparison course in the spirit of the traversability paper's DEM), m.
constexpr double kArenaSizeM = 40.0;

/// Builds the terrain. Metadata records every parameter the kind read and the seed
/// (TRAVSIM_GENERATOR, TRAVSIM_SEED). Throws TerrainError for a parameter out of range or a grid over
/// kMaxCells.
Heightmap generateTerrain(const GeneratorParams& params);

/// Human-readable parameter string the kind read ("kind=ramp slope_deg=20 ..."), as in metadata.
std::string describeGenerator(const GeneratorParams& params);

/// The course, segment by segment along +x, for documentation ("0.0-3.0 m: flat start", ...).
std::vector<std::string> courseSegments();

}  // namespace travsim::terrain
