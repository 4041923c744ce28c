// travsim settle | patches
#include "cli/cli_common.h"
#include "label/label.h"
#include "label/pose_map.h"
#include "terrain/terrain.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

namespace travsim::cli {
namespace {

struct SettleArgs {
  label::PoseMapConfig config;
  std::string method = "physics", out, csv;
};

void runSettle(SettleArgs& a) {
  if (a.method == "physics") a.config.method = label::PoseMethod::Physics;
  else if (a.method == "quasi-static") a.config.method = label::PoseMethod::QuasiStatic;
  else throw UsageError("--method must be physics or quasi-static; got '" + a.method + "'");
  const label::PoseMapSummary s = label::runPoseMap(a.config, a.out, a.csv, [](const label::PoseProgress& p) {
    std::cerr << "settle: " << p.done << "/" << p.total << " placements, ETA " << std::fixed << std::setprecision(0) << p.eta_s << " s";
    if (p.workers > 0) std::cerr << " (" << p.workers << " MPI worker ranks)";
    std::cerr << "\n";
  });
  std::cout << std::fixed << std::setprecision(2) << "settle (" << a.method << "): " << s.samples << " placements on a "
            << s.rows << " x " << s.cols << " grid (" << s.resumed << " resumed, " << s.skipped
            << " skipped: footprint off the terrain or on unknown cells), " << s.stable << " stable, " << s.wall_s << " s wall ("
            << (s.samples - s.resumed > 0 ? 1000 * s.wall_s / (s.samples - s.resumed) : 0.0) << " ms per placement)\n"
            << "  wrote " << a.out << " (7 bands per heading) and "
            << (a.csv.empty() ? std::filesystem::path(a.out).replace_extension(".csv").string() : a.csv) << "\n";
}

struct PatchArgs {
  std::string terrain, poses, campaign, out, size = "2,2";
  double resolution_m = 0.05;
  terrain::RasterLoadOptions load;
};

void runPatches(const PatchArgs& a) {
  if (a.poses.empty() == a.campaign.empty()) throw UsageError("give exactly one of --poses and --campaign");
  const auto size = parsePair("--size-m", a.size);
  label::PatchConfig c;
  c.size_x_m = size[0], c.size_y_m = size[1], c.resolution_m = a.resolution_m;
  if (!(c.size_x_m > 0 && c.size_y_m > 0) || c.size_x_m / c.resolution_m > 4096 || c.size_y_m / c.resolution_m > 4096)
    throw UsageError("--size-m / --resolution-m: patches must be positive and at most 4096 samples a side");
  const terrain::Heightmap map = terrain::loadRaster(a.terrain, a.load);
  std::int64_t n = 0;
  if (!a.poses.empty()) {
    // poses.tif's samples are read from the CSV settle writes beside it.
    std::string csv = a.poses;
    if (std::filesystem::path(csv).extension() != ".csv") csv = std::filesystem::path(csv).replace_extension(".csv").string();
    n = label::writePosePatches(map, label::loadPoseCsv(csv), c, a.out);
  } else {
    const std::string path = (std::filesystem::path(a.campaign) / "trials.sqlite").string();
    if (!std::filesystem::exists(path)) throw UsageError("--campaign: " + path + " does not exist");
    const label::TrialStore store = label::TrialStore::open(path);
    const auto identity = nlohmann::json::parse(store.meta("identity").value_or("{}"), nullptr, false);
    const double tile_m = identity.is_object() ? identity.value("tile_m", 0.65) : 0.65;
    n = label::writeTrialPatches(map, store.all(), tile_m, c, a.out);
  }
  std::cout << "wrote " << n << " patches (" << std::lround(c.size_x_m / c.resolution_m) << " x "
            << std::lround(c.size_y_m / c.resolution_m) << " float32 .npy) and labels.csv to " << a.out << "\n";
}

}  // namespace

void registerPoseCommands(CLI::App& app) {
  auto s = std::make_shared<SettleArgs>();
  CLI::App* settle = app.add_subcommand("settle", "Resting pose (roll, pitch, height, support) of a robot placed on every sampled cell");
  settle->add_option("--robot", s->config.robot, "Built-in robot name or model directory")->required();
  settle->add_option("--terrain", s->config.terrain_path, "Terrain raster")->required();
  settle->add_option("--stride-m", s->config.stride_m, "Sample spacing in m (default: every cell)")
      ->check(CLI::PositiveNumber);
  settle->add_option("--headings", s->config.headings, "1 (east), 4 or 8 headings per sample")->capture_default_str();
  settle->add_option("--method", s->method, "physics (drop and simulate) or quasi-static (energy minimum, no dynamics)")
      ->capture_default_str();
  settle->add_option("--threads", s->config.threads, "Worker threads")->capture_default_str();
  settle->add_option("--max-time-s", s->config.max_time_s, "Physics: settle time limit per placement")->capture_default_str();
  settle->add_option("-o,--output", s->out, "poses.tif (progress in poses.tif.sqlite: a rerun resumes)")->required();
  settle->add_option("--csv", s->csv, "CSV of every placement (default: beside the .tif)");
  addRasterLoadOptions(*settle, s->config.load);
  settle->callback([s] { runSettle(*s); });

  auto p = std::make_shared<PatchArgs>();
  CLI::App* patches = app.add_subcommand("patches", "Robot-centred height patches (.npy) with pose or trial labels, for learning");
  patches->add_option("--terrain", p->terrain, "Terrain raster")->required();
  patches->add_option("--poses", p->poses, "poses.tif or poses.csv from travsim settle");
  patches->add_option("--campaign", p->campaign, "Campaign directory (trials.sqlite)");
  patches->add_option("--size-m", p->size, "Patch extent FORWARD,LEFT in m")->capture_default_str();
  patches->add_option("--resolution-m", p->resolution_m, "Patch sample spacing in m")->capture_default_str()->check(CLI::PositiveNumber);
  patches->add_option("-o,--output", p->out, "Output directory (patches/, labels.csv)")->required();
  addRasterLoadOptions(*patches, p->load);
  patches->callback([p] { runPatches(*p); });
}

}  // namespace travsim::cli
