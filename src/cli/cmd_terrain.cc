// travsim terrain generate | info | features | labels | convert
#include "cli/cli_common.h"
#include "label/figures.h"
#include "label/maps.h"
#include "sim/robot.h"
#include "terrain/terrain.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <set>

namespace travsim::cli {
namespace {

using terrain::TerrainKind;

struct GenerateArgs {
  terrain::GeneratorParams params;
  std::string kind = "course";
  std::string size = "10,10";
  std::string axis = "x";
  std::string rock_height, rock_size;
  std::string out, preview;
};

struct FileArgs {
  std::string file;
  terrain::RasterLoadOptions load;
  bool json = false;
  double tile_m = 0.65;
  std::string out;
  std::optional<double> resolution_m;
  terrain::GeometricLabelParams labels;
  std::string preview;
  std::string robot, footprint;  // features: whose footprint
};

// Which generator flags each kind reads, so that a flag the kind ignores is an error, not a surprise.
const std::map<std::string, std::set<TerrainKind>>& flagKinds() {
  using K = TerrainKind;
  static const std::map<std::string, std::set<K>> table{
      {"--size-m", {K::Flat, K::Ramp, K::Step, K::Stairs, K::Ditch, K::Bars, K::Bumps, K::Holes, K::Rough, K::Rocks, K::Mixed}},
      {"--axis", {K::Ramp, K::Step, K::Stairs, K::Ditch, K::Bars}},
      {"--at-m", {K::Ramp, K::Step, K::Stairs, K::Ditch, K::Bars}},
      {"--slope-deg", {K::Ramp}},
      {"--ramp-length-m", {K::Ramp}},
      {"--step-height-m", {K::Step}},
      {"--rise-m", {K::Stairs}},
      {"--run-m", {K::Stairs}},
      {"--count", {K::Stairs}},
      {"--ditch-width-m", {K::Ditch}},
      {"--ditch-depth-m", {K::Ditch}},
      {"--bar-width-m", {K::Bars}},
      {"--bar-height-m", {K::Bars}},
      {"--bar-spacing-m", {K::Bars}},
      {"--amplitude-m", {K::Bumps, K::Holes, K::Rough}},
      {"--radius-m", {K::Bumps, K::Holes}},
      {"--density", {K::Bumps, K::Holes}},
      {"--wavelength-m", {K::Rough}},
      {"--octaves", {K::Rough}},
      {"--rock-height-m", {K::Rocks}},
      {"--rock-size-m", {K::Rocks}},
      {"--rock-density", {K::Rocks}},
  };
  return table;
}

std::string kindsHelp() {
  std::string s = "Terrain kind:";
  for (TerrainKind k : terrain::allTerrainKinds())
    s += "\n  " + terrain::terrainKindName(k) + ": " + terrain::terrainKindHelp(k);
  s += "\nCourse segments along +x:";
  for (const std::string& seg : terrain::courseSegments()) s += "\n  " + seg;
  return s;
}

void runGenerate(CLI::App& cmd, GenerateArgs& a) {
  terrain::GeneratorParams& p = a.params;
  p.kind = terrain::parseTerrainKind(a.kind);
  for (const auto& [flag, kinds] : flagKinds()) {
    if (cmd.count(flag) > 0 && !kinds.count(p.kind)) {
      throw UsageError("terrain generate: " + flag + " does not apply to --kind " + a.kind);
    }
  }
  const auto size = parsePair("--size-m", a.size);
  p.size_x_m = size[0];
  p.size_y_m = size[1];
  if (a.axis != "x" && a.axis != "y") throw UsageError("--axis must be x or y, got '" + a.axis + "'");
  p.axis = a.axis[0];
  if (!a.rock_height.empty()) {
    const auto h = parsePair("--rock-height-m", a.rock_height);
    p.rock_min_height_m = h[0], p.rock_max_height_m = h[1];
  }
  if (!a.rock_size.empty()) {
    const auto s = parsePair("--rock-size-m", a.rock_size);
    p.rock_min_size_m = s[0], p.rock_max_size_m = s[1];
  }
  const terrain::Heightmap map = terrain::generateTerrain(p);
  terrain::writeHeightmap(a.out, map);
  if (!a.preview.empty()) label::writeHillshadePng(a.preview, map);
  std::cout << "wrote " << a.out << (a.preview.empty() ? "" : " and " + a.preview) << ": " << map.cols() << " x " << map.rows() << " cells (width x height) at "
            << map.resolution() << " m (" << map.geometry.widthM() << " x " << map.geometry.heightM()
            << " m); " << map.metadata.at("TRAVSIM_GENERATOR") << "\n";
}

void runInfo(const FileArgs& a) {
  const terrain::Heightmap map = terrain::loadRaster(a.file, a.load);
  const terrain::HeightStats s = terrain::heightStats(map);
  const terrain::GridGeometry& g = map.geometry;
  if (a.json) {
    nlohmann::json j{{"file", a.file},
                     {"rows", g.rows},
                     {"cols", g.cols},
                     {"resolution_m", g.resolution_m},
                     {"width_m", g.widthM()},
                     {"height_m", g.heightM()},
                     {"min_m", s.min_m},
                     {"max_m", s.max_m},
                     {"mean_m", s.mean_m},
                     {"nan_fraction", s.nan_fraction},
                     {"crs", terrain::crsName(g.crs_wkt)},
                     {"geotransform", g.geotransform},
                     {"metadata", map.metadata}};
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << std::setprecision(6) << "file:         " << a.file << "\n"
            << "size:         " << g.rows << " rows x " << g.cols << " cols\n"
            << "resolution:   " << g.resolution_m << " m\n"
            << "extent:       " << g.widthM() << " x " << g.heightM() << " m (x east, y north)\n"
            << "height:       min " << s.min_m << " m, max " << s.max_m << " m, mean " << s.mean_m
            << " m\n"
            << "unknown:      " << 100.0 * s.nan_fraction << " % of cells\n"
            << "crs:          " << terrain::crsName(g.crs_wkt) << "\n";
  for (const auto& [key, value] : map.metadata) std::cout << key << ": " << value << "\n";
}

void runFeatures(const FileArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const terrain::Heightmap map = terrain::loadRaster(a.file, a.load);
  const terrain::TileGrid grid = terrain::makeTileGrid(map.geometry, a.tile_m);
  terrain::Footprint fp{a.tile_m, a.tile_m};
  std::string whose = "one tile";
  if (!a.robot.empty()) {
    fp = sim::footprintOf(sim::loadRobot(a.robot));
    whose = a.robot + "'s";
  } else if (!a.footprint.empty()) {
    const auto lw = parsePair("--footprint-m", a.footprint);
    // The rule robot.json follows: a footprint is a robot's, and no robot here is over 20 m.
    if (!(lw[0] > 0 && lw[0] <= 20 && lw[1] > 0 && lw[1] <= 20))
      throw UsageError("--footprint-m: each side must be in (0, 20] m; got '" + a.footprint + "'");
    fp = {lw[0], lw[1]};
    whose = "the given";
  }
  const auto features = terrain::computeAllTransitionFeatures(map, a.tile_m, fp);
  terrain::writeFeaturesCsv(a.out, grid, features);
  size_t invalid = 0;
  for (const auto& f : features) invalid += !f.valid;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "wrote " << a.out << ": " << grid.rows << " x " << grid.cols << " tiles of "
            << a.tile_m << " m, " << features.size() << " transitions (" << invalid
            << " touch unknown cells and are marked invalid), footprint features for " << whose << " "
            << fp.length_m << " x " << fp.width_m << " m footprint, in " << std::setprecision(3) << secs << " s\n";
}

void runLabels(const FileArgs& a) {
  const terrain::Heightmap map = terrain::loadRaster(a.file, a.load);
  const terrain::GeometricLabels labels = terrain::geometricLabels(map, a.labels);
  std::map<std::string, std::string> meta = map.metadata;
  meta["TRAVSIM_LABELS"] = "geometric: 13-cell plane fit; traversable_rad=" +
                           std::to_string(a.labels.traversable_rad) +
                           " untraversable_rad=" + std::to_string(a.labels.untraversable_rad) +
                           "; 1 traversable, 0 not, NaN unknown";
  terrain::GridGeometry geometry = map.geometry;
  geometry.crs_wkt = terrain::horizontalCrs(geometry.crs_wkt);  // class codes have no vertical unit
  terrain::writeGeoTiff(a.out, geometry, {{"label", &labels.label}}, meta);
  std::int64_t yes = 0, no = 0, unknown = 0;
  for (Eigen::Index i = 0; i < labels.label.size(); ++i) {
    const float v = labels.label.data()[i];
    if (std::isnan(v)) ++unknown;
    else if (v > 0.5f) ++yes;
    else ++no;
  }
  const double n = static_cast<double>(labels.label.size());
  std::cout << std::setprecision(4) << "wrote " << a.out << ": traversable " << 100 * yes / n
            << " %, not traversable " << 100 * no / n << " %, unknown " << 100 * unknown / n
            << " %\n";
}

void runConvert(const FileArgs& a) {
  terrain::Heightmap map = terrain::loadRaster(a.file, a.load);
  if (a.resolution_m) map = terrain::resample(map, *a.resolution_m);
  terrain::writeHeightmap(a.out, map);
  if (!a.preview.empty()) label::writeHillshadePng(a.preview, map);
  std::cout << "wrote " << a.out << (a.preview.empty() ? "" : " and " + a.preview) << ": " << map.cols() << " x " << map.rows() << " cells (width x height) at "
            << map.resolution() << " m\n";
}

}  // namespace

void registerTerrainCommands(CLI::App& app) {
  CLI::App* terrain_cmd = app.add_subcommand("terrain", "Make, inspect and analyse heightmaps");
  terrain_cmd->require_subcommand(1);

  // generate
  auto gen = std::make_shared<GenerateArgs>();
  terrain::GeneratorParams& p = gen->params;
  CLI::App* g = terrain_cmd->add_subcommand(
      "generate", "Write a seeded procedural terrain as a Float32 GeoTIFF (local frame, metres)");
  g->footer(kindsHelp());
  g->add_option("--kind", gen->kind, "Terrain kind (see below)")->required();
  g->add_option("--size-m", gen->size, "Extent W,H in m (x east, y north)")->capture_default_str();
  g->add_option("--resolution-m", p.resolution_m, "Cell edge in m")->capture_default_str();
  g->add_option("--seed", p.seed, "Seed of the random kinds (recorded in the file)")->capture_default_str();
  g->add_option("--base-m", p.base_m, "Elevation of the flat ground")->capture_default_str();
  g->add_option("--axis", gen->axis, "Axis the feature rises or repeats along: x or y")->capture_default_str();
  g->add_option("--at-m", p.at_m, "Feature position along the axis in m (ramp: 0; others: middle)");
  g->add_option("--slope-deg", p.slope_deg, "ramp: slope in degrees")->capture_default_str();
  g->add_option("--ramp-length-m", p.ramp_length_m, "ramp: horizontal run before the plateau (default: to the edge)");
  g->add_option("--step-height-m", p.step_height_m, "step: height (negative: down)")->capture_default_str();
  g->add_option("--rise-m", p.rise_m, "stairs: rise per step")->capture_default_str();
  g->add_option("--run-m", p.run_m, "stairs: tread depth")->capture_default_str();
  g->add_option("--count", p.stair_count, "stairs: number of risers")->capture_default_str();
  g->add_option("--ditch-width-m", p.ditch_width_m, "ditch: width")->capture_default_str();
  g->add_option("--ditch-depth-m", p.ditch_depth_m, "ditch: depth")->capture_default_str();
  g->add_option("--bar-width-m", p.bar_width_m, "bars: width")->capture_default_str();
  g->add_option("--bar-height-m", p.bar_height_m, "bars: height")->capture_default_str();
  g->add_option("--bar-spacing-m", p.bar_spacing_m, "bars: centre-to-centre spacing")->capture_default_str();
  g->add_option("--amplitude-m", p.amplitude_m, "bumps/holes: peak (0.10); rough: peak (0.05)");
  g->add_option("--radius-m", p.radius_m, "bumps/holes: Gaussian sigma")->capture_default_str();
  g->add_option("--density", p.density_per_m2, "bumps/holes: count per m2")->capture_default_str();
  g->add_option("--wavelength-m", p.wavelength_m, "rough: coarsest wavelength")->capture_default_str();
  g->add_option("--octaves", p.octaves, "rough: octaves")->capture_default_str();
  g->add_option("--rock-height-m", gen->rock_height, "rocks: height range MIN,MAX (default 0.05,0.30)");
  g->add_option("--rock-size-m", gen->rock_size, "rocks: size range MIN,MAX (default 0.10,0.50)");
  g->add_option("--rock-density", p.rock_density_per_m2, "rocks: count per m2")->capture_default_str();
  g->add_option("-o,--output", gen->out, "Output GeoTIFF")->required();
  g->add_option("--preview", gen->preview, "Also write a PNG hillshade preview");
  g->callback([g, gen] { runGenerate(*g, *gen); });

  // info
  auto info = std::make_shared<FileArgs>();
  CLI::App* i = terrain_cmd->add_subcommand("info", "Size, resolution, extent, heights and CRS of a raster");
  i->add_option("file", info->file, "Raster (GeoTIFF, ESRI ASCII grid, 16-bit PNG, ...)")->required();
  i->add_flag("--json", info->json, "Print one JSON object");
  addRasterLoadOptions(*i, info->load);
  i->callback([info] { runInfo(*info); });

  // features
  auto feat = std::make_shared<FileArgs>();
  CLI::App* f = terrain_cmd->add_subcommand(
      "features", "Per tile x 8 directions: height difference, slope, roughness, max height (CSV)");
  f->footer("Columns: row,col,dir, the features (height_diff_m, slope_rad, roughness_m, max_height_m, "
            "max_step_m, nan_fraction, corridor_*, cross_slope_rad, start/target_tilt_rad, footprint_*), "
            "valid,x_m,y_m. Formulas in src/terrain/features.h. The footprint_* columns depend on the robot: "
            "give --robot or --footprint-m (default: one tile square).");
  f->add_option("file", feat->file, "Raster")->required();
  f->add_option("--tile-m", feat->tile_m, "Tile edge in m")->capture_default_str();
  f->add_option("-o,--output", feat->out, "Output CSV")->required();
  auto* frobot = f->add_option("--robot", feat->robot, "Robot (name or model directory) whose footprint to use");
  f->add_option("--footprint-m", feat->footprint, "Footprint LENGTH,WIDTH in m (instead of --robot)")
      ->excludes(frobot);
  addRasterLoadOptions(*f, feat->load);
  f->callback([feat] { runFeatures(*feat); });

  // labels
  auto lab = std::make_shared<FileArgs>();
  CLI::App* l = terrain_cmd->add_subcommand(
      "labels", "Geometric labels from a 13-cell plane fit: 1 traversable, 0 not, NaN unknown");
  l->add_option("file", lab->file, "Raster")->required();
  l->add_option("--traversable-rad", lab->labels.traversable_rad, "Slope below which a cell is traversable")
      ->capture_default_str();
  l->add_option("--untraversable-rad", lab->labels.untraversable_rad,
                "Slope above which a cell is not traversable")
      ->capture_default_str();
  l->add_option("-o,--output", lab->out, "Output GeoTIFF (Float32)")->required();
  addRasterLoadOptions(*l, lab->load);
  l->callback([lab] { runLabels(*lab); });

  // convert
  auto conv = std::make_shared<FileArgs>();
  CLI::App* c = terrain_cmd->add_subcommand(
      "convert", "Read any raster, optionally resample, write a Float32 GeoTIFF");
  c->add_option("input", conv->file, "Input raster")->required();
  c->add_option("output", conv->out, "Output GeoTIFF")->required();
  c->add_option("--resolution-m", conv->resolution_m,
                "Resample to this cell edge (area average when coarsening, bilinear when refining)");
  c->add_option("--preview", conv->preview, "Also write a PNG hillshade preview");
  addRasterLoadOptions(*c, conv->load);
  c->callback([conv] { runConvert(*conv); });
}

}  // namespace travsim::cli
