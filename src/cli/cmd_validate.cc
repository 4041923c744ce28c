// travsim validate: plan seeded start/goal pairs on a robot's maps and drive every path in MuJoCo.
#include "app/calibrate.h"
#include "app/validate.h"
#include "cli/cli_common.h"
#include "label/label.h"
#include "terrain/terrain.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>
#include <unistd.h>

namespace travsim::cli {
namespace {

void printSummary(const std::string& what, const app::ValidateSummary& s) {
  std::printf("%s: reached %d of %d planned paths (%.1f %%), mean predicted P %.3f, path ECE %.3f, transition ECE %.3f; "
              "%d of %d pairs got a path",
              what.c_str(), s.reached, s.planned, 100 * s.reach_rate, s.mean_predicted_p, s.paths.ece, s.transitions.ece,
              s.planned, s.pairs);
  if (s.failing_transitions > 0) {
    std::printf("; %d failures on %d transitions (%d on one)", s.planned - s.reached, s.failing_transitions,
                s.most_failures_on_one_transition);
    // Against the maps' own P: small says this terrain fell short beyond chance (validate.md).
    std::printf(", chance of so few %s", app::chanceText(s.chance_of_at_most_reached).c_str());
  }
  std::printf("; %.1f s (%.2f pairs/s)\n", s.wall_s, s.wall_s > 0 ? s.pairs / s.wall_s : 0);
}

}  // namespace

void registerValidateCommands(CLI::App& app) {
  struct Args {
    std::string robot, model, maps, out;
    std::vector<std::string> terrains;
    double tile_m = 0.65;
    double turn_exponent = 0;  // 0: the maps' own
    app::ValidateConfig config;
    terrain::RasterLoadOptions load;
  };
  auto a = std::make_shared<Args>();
  a->config.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  CLI::App* v = app.add_subcommand("validate", "Closed-loop check of a model or maps: plan random pairs, replay each path in MuJoCo");
  v->footer("Writes DIR/validate.json, validate.md, pairs.csv, validate.png. Pair k depends only on --seed and k: the same "
            "pairs.csv with any --threads. With several terrains (--model only): each terrain's files in DIR/NAME (NAME = "
            "the file's stem), the same as a run on it alone, and DIR/validate.json, validate.md pooling them. "
            "Exit codes: 0 done, 2 bad input.");
  v->add_option("--terrain", a->terrains, "Terrain raster(s) the paths are driven on (repeat, or list, for several)")->required();
  v->add_option("--model", a->model, "Model file: the maps are computed on the terrain");
  v->add_option("--maps", a->maps, "Maps GeoTIFF of this terrain (instead of --model)");
  v->add_option("--robot", a->robot, "Robot (default: the model's or the maps')");
  v->add_option("--tile-m", a->tile_m, "Tile edge in m (with --model)")->capture_default_str();
  v->add_option("--pairs", a->config.pairs, "Start/goal pairs")->capture_default_str()->check(CLI::Range(1, 100000));
  v->add_option("--min-distance-m", a->config.min_distance_m, "Least straight-line distance between start and goal")
      ->capture_default_str();
  v->add_option("--seed", a->config.seed, "Seed of the pairs")->capture_default_str();
  v->add_option("--threads", a->config.threads, "Replays run at once (same numbers with any count)")
      ->check(CLI::Range(1, 256));
  v->add_option("--lambda", a->config.cost.lambda, "Risk weight: metres of detour per nat of -ln P")->capture_default_str();
  v->add_option("--min-p", a->config.cost.min_probability, "Edges below this P(success) are impassable")->capture_default_str();
  v->add_option("--turn-exponent", a->turn_exponent,
                "An edge entered turning k x 45 deg counts as p^(1 + (E - 1) k) (default: the model's or maps' own; 1: p as it is)")
      ->check(CLI::Range(1.0, 1000.0));
  v->add_option("--min-path-p", a->config.min_path_probability, "Refuse paths with predicted P below this")->capture_default_str();
  v->add_option("--trial-repeats", a->config.trial_repeats,
                "A failed path's failing transition: this many jittered trials besides its labelling one (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  v->add_option("-o,--output", a->out, "Output directory")->required();
  addRasterLoadOptions(*v, a->load);
  v->callback([a] {
    if (a->model.empty() == a->maps.empty()) throw UsageError("validate: give exactly one of --model and --maps");
    if (!(a->config.cost.lambda >= 0)) throw UsageError("--lambda must be >= 0");
    if (!(a->config.cost.min_probability >= 0 && a->config.cost.min_probability < 1)) throw UsageError("--min-p must be in [0, 1)");
    if (!(a->config.min_path_probability >= 0 && a->config.min_path_probability <= 1))
      throw UsageError("--min-path-p must be in [0, 1]");
    if (!(a->config.min_distance_m >= 0)) throw UsageError("--min-distance-m must be >= 0");
    if (!a->maps.empty() && a->terrains.size() > 1)
      throw UsageError("validate: --maps belong to one terrain; give --model to validate on " + std::to_string(a->terrains.size()) +
                       " terrains");
    if (a->turn_exponent >= 1) a->config.cost.turn_exponent = a->turn_exponent;
    const bool tty = isatty(STDERR_FILENO);
    const bool several = a->terrains.size() > 1;
    const std::vector<std::string> names = app::validationNames(a->terrains);
    auto progress = [&](std::size_t k, int done, int total) {
      if (tty) std::fprintf(stderr, "\rvalidate on %s: %d / %d pairs", names[k].c_str(), done, total);
      else if (done == total || done % 10 == 0) std::fprintf(stderr, "validate on %s: %d / %d pairs\n", names[k].c_str(), done, total);
      if (tty && done == total) std::fprintf(stderr, "\n");
    };
    auto write = [&](std::size_t k, const terrain::Heightmap& terrain, const app::ValidateResult& r) {
      const std::string dir = several ? (std::filesystem::path(a->out) / names[k]).string() : a->out;
      app::writeValidation(dir, terrain, r, a->config, r.summary.robot + " on " + a->terrains[k]);
      printSummary(several ? names[k] : r.summary.robot, r.summary);
    };
    if (!a->maps.empty()) {
      const terrain::Heightmap terrain = terrain::loadRaster(a->terrains.front(), a->load);
      const label::TraversabilityMaps maps = label::loadMapsGeoTiff(a->maps);
      write(0, terrain, app::runValidation(a->robot.empty() ? maps.robot : a->robot, terrain, maps, a->config,
                                           [&](int done, int total) { progress(0, done, total); }));
    } else {
      const app::ValidationSet set = app::validateOnTerrains(label::loadModel(a->model), a->robot, a->terrains, a->load,
                                                             a->tile_m, a->config, write, progress);
      if (several) {
        app::writeValidationSet(a->out, set, a->config, set.pooled.robot + " on " + std::to_string(a->terrains.size()) + " terrains");
        printSummary(set.pooled.robot + ", all terrains", set.pooled);
      }
    }
    std::printf("wrote %s/validate.{json,md}%s\n", a->out.c_str(), several ? " and a folder per terrain" : ", validate.png, pairs.csv");
  });

  struct CalArgs {
    std::string model, terrain, out, rows_csv;
    app::CalibrateConfig config;
    terrain::RasterLoadOptions load;
  };
  auto c = std::make_shared<CalArgs>();
  c->config.paths.threads = a->config.threads;
  c->config.paths.pairs = 60;
  CLI::App* cal = app.add_subcommand(
      "calibrate", "Closed-loop calibration: replay planned paths on a terrain and fit the model's P to the transitions driven");
  cal->footer("Fits a power calibration (p' = exp(-(a (-ln p)^k + b))) on the raw P of every transition driven along the replayed paths (success up to a "
              "failure, the failure; the rest untried), round 1 planned with the raw model, later rounds with the fit so "
              "far, rows pooled; writes the model with calibration.source = closed_loop. Use the training terrain (or "
              "another one no check uses). Exit codes: 0 done, 2 bad input or nothing to fit on.");
  cal->add_option("--model", c->model, "Model file")->required();
  cal->add_option("--terrain", c->terrain, "Terrain raster the paths are driven on")->required();
  cal->add_option("--tile-m", c->config.tile_m, "Tile edge in m")->capture_default_str();
  cal->add_option("--rounds", c->config.rounds, "Rounds of planning and driving")->capture_default_str()->check(CLI::Range(1, 20));
  cal->add_option("--pairs", c->config.paths.pairs, "Start/goal pairs a round")->capture_default_str()->check(CLI::Range(1, 100000));
  cal->add_option("--min-distance-m", c->config.paths.min_distance_m, "Least straight-line distance between start and goal")
      ->capture_default_str();
  cal->add_option("--seed", c->config.paths.seed, "Seed of round 1's pairs (round k: seed + k - 1)")->capture_default_str();
  cal->add_option("--threads", c->config.paths.threads, "Replays run at once (same numbers with any count)")->check(CLI::Range(1, 256));
  cal->add_option("--lambda", c->config.paths.cost.lambda, "Risk weight: metres of detour per nat of -ln P")->capture_default_str();
  cal->add_option("--min-p", c->config.paths.cost.min_probability, "Edges below this P(success) are impassable")->capture_default_str();
  cal->add_option("--min-path-p", c->config.paths.min_path_probability,
                  "Rounds 2 on plan only paths with calibrated P at least this (the threshold the maps will be used with)")
      ->capture_default_str();
  cal->add_flag("--fit-turns", c->config.fit_turns,
                "Also fit how much harder a transition is entered turning (the turn exponent the planner then applies)");
  cal->add_option("-o,--output", c->out, "Calibrated model file (JSON)")->required();
  cal->add_option("--rows-csv", c->rows_csv, "Also write the fit's rows (round,raw_p,turn_steps,success) to this CSV");
  addRasterLoadOptions(*cal, c->load);
  cal->callback([c] {
    if (!(c->config.paths.cost.lambda >= 0)) throw UsageError("--lambda must be >= 0");
    if (!(c->config.paths.cost.min_probability >= 0 && c->config.paths.cost.min_probability < 1))
      throw UsageError("--min-p must be in [0, 1)");
    if (!(c->config.paths.min_distance_m >= 0)) throw UsageError("--min-distance-m must be >= 0");
    const terrain::Heightmap terrain = terrain::loadRaster(c->terrain, c->load);
    const label::Model model = label::loadModel(c->model);
    const app::CalibrateResult r = app::calibrateClosedLoop(model, terrain, c->terrain, c->config,
                                                            [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); });
    label::saveModel(r.model, c->out);
    if (!c->rows_csv.empty()) app::writeDrivenTransitionsCsv(c->rows_csv, r.driven);
    std::printf("%s: closed-loop calibration p' = exp(-(%.3f (-ln p)^%.2f + %.4f)) on %lld driven transitions (%lld failed); their ECE %.3f raw, "
                "%.3f calibrated\nwrote %s\n",
                model.robot.c_str(), r.model.calibration.a, r.model.calibration.k, r.model.calibration.b, static_cast<long long>(r.rows),
                static_cast<long long>(r.failures), r.ece_raw, r.ece, c->out.c_str());
  });
}

}  // namespace travsim::cli
