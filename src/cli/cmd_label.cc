// travsim trial | campaign | export | merge
#include "common/units.h"
#include "app/trial.h"
#include "cli/cli_common.h"
#include "cli/frames.h"
#include "label/label.h"
#include "sim/sim.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <unistd.h>

namespace travsim::cli {
namespace {


struct TrialArgs {
  std::string robot, terrain, tile, dir;
  double tile_m = 0.65;
  bool json = false;
  std::uint64_t seed = 0;
  double approach_m = 0;
  std::optional<double> approach_turn_deg;
  FrameOptions frames;
  terrain::RasterLoadOptions load;
};

void runTrialCmd(const TrialArgs& a) {
  const auto tile = parseTile(a.tile);
  const terrain::Direction dir = terrain::parseDirection(a.dir);
  const terrain::Heightmap map = terrain::loadRaster(a.terrain, a.load);
  const sim::RobotSpec robot = sim::loadRobot(a.robot);
  const terrain::TileGrid grid = terrain::makeTileGrid(map.geometry, a.tile_m);
  const sim::World world = sim::buildWorld(map, robot);
  std::string why;
  if (!sim::transitionPlaceable(world, grid, tile[0], tile[1], dir, &why)) throw UsageError("trial: " + why);
  sim::TrialSpec spec;
  spec.row = tile[0], spec.col = tile[1], spec.dir = dir, spec.seed = a.seed;
  spec.approach_m = a.approach_m;
  spec.approach_turn_rad = a.approach_turn_deg ? degToRad(*a.approach_turn_deg) : sim::approachTurnFromSeed(a.seed);
  std::unique_ptr<FrameRecorder> recorder;
  if (!a.frames.dir.empty()) {
    recorder = std::make_unique<FrameRecorder>(world, a.frames, a.tile_m);
    spec.observer = recorder->observer();
  }
  const nlohmann::json j = app::runTrialReport(world, grid, spec);
  if (recorder) recorder->finish("trial", "trial.mp4");
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << std::fixed << std::setprecision(3) << robot.name << " tile (" << tile[0] << ", " << tile[1] << ") "
            << terrain::directionName(dir) << ": " << j["outcome"].get<std::string>()
            << (j["detail"].get<std::string>().empty() ? "" : " (" + j["detail"].get<std::string>() + ")") << "\n  settle "
            << j["settle_s"].get<double>() << " s, drive " << j["time_s"].get<double>() << " s, " << j["distance_m"].get<double>()
            << " m, max |roll| " << j["max_abs_roll_rad"].get<double>() << " rad, max |pitch| "
            << j["max_abs_pitch_rad"].get<double>() << " rad, mean power " << j["mean_power_w"].get<double>() << " W\n  end ("
            << j["end"][0].get<double>() << ", " << j["end"][1].get<double>() << ", " << j["end"][2].get<double>() << ") m, yaw "
            << j["end"][3].get<double>() << " rad; " << j["wall_s"].get<double>() << " s wall\n";
}

struct CampaignArgs {
  label::CampaignConfig config;
  std::optional<std::int64_t> trials;
  std::optional<double> fraction;
  bool all = false, resume = false;
  std::string shard, out;
};

std::string formatDuration(double s) {
  std::ostringstream o;
  if (s >= 3600) o << static_cast<int>(s / 3600) << " h " << static_cast<int>(std::fmod(s, 3600) / 60) << " min";
  else if (s >= 60) o << static_cast<int>(s / 60) << " min " << static_cast<int>(std::fmod(s, 60)) << " s";
  else o << static_cast<int>(std::ceil(s)) << " s";
  return o.str();
}

void runCampaignCmd(CampaignArgs& a, const std::string& command) {
  label::CampaignConfig& c = a.config;
  const int chosen = (a.trials ? 1 : 0) + (a.fraction ? 1 : 0) + (a.all ? 1 : 0);
  if (chosen != 1) throw UsageError("campaign: give exactly one of --trials N, --fraction F, --all");
  if (a.trials) c.selection = label::CampaignConfig::Selection::Count, c.trials = *a.trials;
  if (a.fraction) c.selection = label::CampaignConfig::Selection::Fraction, c.fraction = *a.fraction;
  if (a.all) c.selection = label::CampaignConfig::Selection::All;
  if (!a.shard.empty()) {
    int k = 0, n = 0;
    char extra = 0;
    if (std::sscanf(a.shard.c_str(), "%d/%d%c", &k, &n, &extra) != 2 || k < 1 || n < 1 || k > n)
      throw UsageError("--shard expects K/N with 1 <= K <= N; got '" + a.shard + "'");
    c.shard_index = k - 1, c.shard_count = n;
  }
  c.command = command;
  const bool tty = ::isatty(STDERR_FILENO);
  double last_line = -1e9;
  auto progress = [&](const label::CampaignProgress& p) {
    const double frac = p.total > 0 ? static_cast<double>(p.done) / p.total : 1.0;
    const double ok = p.done > 0 && p.outcomes.count(sim::Outcome::Success)
                          ? 100.0 * p.outcomes.at(sim::Outcome::Success) / p.done
                          : 0.0;
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << p.done << "/" << p.total << " trials, " << p.trials_per_s
         << " trials/s, ETA " << formatDuration(p.eta_s) << ", success " << ok << " %";
    if (p.workers > 0) line << " (" << p.workers << " MPI worker ranks)";
    if (tty) {
      const int width = 30, filled = static_cast<int>(frac * width);
      std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << line.str()
                << "   " << std::flush;
    } else if (p.elapsed_s - last_line >= 5.0 || p.done == p.total) {
      last_line = p.elapsed_s;
      std::cerr << "campaign: " << line.str() << "\n";
    }
  };
  const label::CampaignSummary s = label::runCampaign(c, a.out, a.resume, progress);
  if (tty) std::cerr << "\n";
  const auto& p = s.progress;
  std::cout << "campaign " << s.dir << ": " << p.done << "/" << p.total << " trials in this shard ("
            << p.resumed << " resumed) of " << s.planned << " planned from " << s.candidates
            << " placeable transitions\n  outcomes:";
  for (const auto& [o, n] : p.outcomes) std::cout << " " << sim::outcomeName(o) << " " << n;
  std::cout << std::fixed << std::setprecision(2) << "\n  " << s.wall_s << " s wall, " << p.trials_per_s
            << " trials/s, " << s.sim_s << " s simulated (" << (s.wall_s > 0 ? s.sim_s / s.wall_s : 0)
            << "x real time), " << (s.wall_s > 0 ? s.sim_steps / s.wall_s : 0) << " steps/s\n";
}

}  // namespace

void registerLabelCommands(CLI::App& app) {
  auto trial = std::make_shared<TrialArgs>();
  CLI::App* t = app.add_subcommand("trial", "Run one traversal trial: tile ROW,COL toward one of its 8 neighbours");
  t->footer("Success: the base within 0.25 x tile size of the target tile's centre within 3 x distance / "
            "nominal speed after settling. Outcomes: success, stuck, tipped, off_map, sim_error.");
  t->add_option("--robot", trial->robot, "Built-in robot name or model directory")->required();
  t->add_option("--terrain", trial->terrain, "Terrain raster")->required();
  t->add_option("--tile", trial->tile, "Start tile ROW,COL (row 0 = north edge)")->required();
  t->add_option("--dir", trial->dir, "Direction: N, NE, E, SE, S, SW, W, NW")->required();
  t->add_option("--tile-m", trial->tile_m, "Tile edge in m")->capture_default_str();
  t->add_option("--seed", trial->seed, "Trial seed (recorded)")->capture_default_str();
  t->add_option("--approach-m", trial->approach_m,
                "Approach trial: start this far behind the tile's centre, as a path follower enters it (0: at the centre)")
      ->capture_default_str();
  t->add_option("--approach-turn-deg", trial->approach_turn_deg,
                "Approach heading minus the direction's heading (default: -45, 0 or +45 from --seed, as in campaigns)");
  t->add_flag("--json", trial->json, "Print one JSON object");
  addFrameOptions(*t, trial->frames, "trial");
  addRasterLoadOptions(*t, trial->load);
  t->callback([trial] { runTrialCmd(*trial); });

  auto camp = std::make_shared<CampaignArgs>();
  CLI::App* c = app.add_subcommand("campaign", "Run many trials in parallel into a crash-safe, resumable store");
  c->footer("Writes DIR/trials.sqlite (source of truth), DIR/trials.csv, DIR/manifest.json. Sampling is seeded "
            "and uniform over placeable transitions without repeats; results do not depend on --threads.");
  c->add_option("--robot", camp->config.robot, "Built-in robot name or model directory")->required();
  c->add_option("--terrain", camp->config.terrain_path, "Terrain raster")->required();
  c->add_option("--trials", camp->trials, "Number of trials");
  c->add_option("--fraction", camp->fraction, "Fraction of all placeable transitions, (0, 1]");
  c->add_flag("--all", camp->all, "Every placeable transition");
  c->add_option("--seed", camp->config.seed, "Campaign seed")->capture_default_str();
  c->add_option("--threads", camp->config.threads, "Worker threads")->capture_default_str();
  c->add_option("--tile-m", camp->config.tile_m, "Tile edge in m")->capture_default_str();
  c->add_option("--shard", camp->shard, "Run part K of N of the plan (K/N)");
  c->add_flag("--resume", camp->resume, "Continue the campaign in DIR, skipping finished trials");
  c->add_option("--timestep-s", camp->config.timestep_s, "Override the robot's MuJoCo time step");
  c->add_option("--jitter-m", camp->config.jitter_m, "Seeded spawn position jitter (+-, m)")->capture_default_str();
  c->add_option("--jitter-deg", camp->config.jitter_deg, "Seeded spawn heading jitter (+-, deg)")->capture_default_str();
  c->add_option("--approach-m", camp->config.approach_m,
                "Approach trials: start this far behind the tile's centre, heading in with a seeded turn of -45, 0 or +45 deg (0: at the centre facing the neighbour)")
      ->capture_default_str();
  c->add_option("-o,--output", camp->out, "Campaign directory")->required();
  addRasterLoadOptions(*c, camp->config.load);
  c->callback([camp] { runCampaignCmd(*camp, commandLine()); });

  auto export_dir = std::make_shared<std::string>();
  CLI::App* e = app.add_subcommand("export", "Rewrite DIR/trials.csv from DIR/trials.sqlite");
  e->add_option("dir", *export_dir, "Campaign directory")->required();
  e->callback([export_dir] {
    const auto n = label::exportCampaign(*export_dir);
    std::cout << "wrote " << *export_dir << "/trials.csv: " << n << " trials\n";
  });

  auto merge_in = std::make_shared<std::vector<std::string>>();
  auto merge_out = std::make_shared<std::string>();
  CLI::App* m = app.add_subcommand("merge", "Join the shard directories of one campaign");
  m->add_option("dirs", *merge_in, "Shard directories")->required();
  m->add_option("-o,--output", *merge_out, "New campaign directory")->required();
  m->callback([merge_in, merge_out] {
    const auto n = label::mergeCampaigns(*merge_in, *merge_out);
    std::cout << "merged " << merge_in->size() << " shards into " << *merge_out << ": " << n << " trials\n";
  });
}


}  // namespace travsim::cli
