// travsim refine: failure-driven retraining (plan, drive, trial the transitions along the paths, retrain).
#include "app/refine.h"
#include "cli/cli_common.h"

#include <iostream>
#include <memory>
#include <thread>

namespace travsim::cli {

void registerRefineCommands(CLI::App& app) {
  struct Args {
    app::RefineConfig config;
    std::string model_kind = "mlp", out;
  };
  auto a = std::make_shared<Args>();
  a->config.paths.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  a->config.paths.pairs = 30;
  CLI::App* r = app.add_subcommand("refine", "Failure-driven retraining: trials along the paths the model plans, then retrain");
  r->footer("Each round: plan --pairs seeded pairs on --terrain with the current model, drive them, run up to --trials of "
            "the transitions along them as new trials (failures first), retrain on everything. With --check-terrain, "
            "every round's model is validated there (never trained on). Writes DIR/refine.md, refine.json, round_K/.");
  r->add_option("--robot", a->config.robot, "Robot")->required();
  r->add_option("--terrain", a->config.terrain_path, "Training terrain (new trials run here)")->required();
  r->add_option("--campaign", a->config.campaigns, "Campaign directory the first model trains on (repeatable)")->required();
  r->add_option("--rounds", a->config.rounds, "Rounds")->capture_default_str()->check(CLI::Range(0, 100));
  r->add_option("--trials", a->config.trials_per_round, "New trials per round, at most")->capture_default_str();
  r->add_option("--pairs", a->config.paths.pairs, "Pairs planned and driven per round")->capture_default_str()->check(CLI::Range(1, 100000));
  r->add_option("--min-distance-m", a->config.paths.min_distance_m, "Least start-goal distance")->capture_default_str();
  r->add_option("--seed", a->config.paths.seed, "Seed of the pairs (round K uses seed + K) and of training")->capture_default_str();
  r->add_option("--threads", a->config.paths.threads, "Threads for replays and trials")->check(CLI::Range(1, 256));
  r->add_option("--lambda", a->config.paths.cost.lambda, "Risk weight, m per nat")->capture_default_str();
  r->add_option("--min-p", a->config.paths.cost.min_probability, "Edges below this are impassable")->capture_default_str();
  r->add_option("--min-path-p", a->config.paths.min_path_probability, "Refuse paths below this P")->capture_default_str();
  r->add_option("--check-terrain", a->config.check_terrain, "Held-out terrain validated after every round");
  r->add_option("--check-pairs", a->config.check_pairs, "Pairs on the check terrain")->capture_default_str()->check(CLI::Range(1, 100000));
  r->add_option("--model", a->model_kind, "mlp, tree or forest")->capture_default_str();
  r->add_option("--hidden", a->config.train.hidden, "MLP hidden neurons")->capture_default_str()->check(CLI::Range(1, 10000));
  r->add_option("--max-depth", a->config.train.max_depth, "Tree/forest depth")->capture_default_str()->check(CLI::Range(1, 64));
  r->add_option("--tile-m", a->config.tile_m, "Tile edge in m")->capture_default_str();
  r->add_option("-o,--output", a->out, "Output directory")->required();
  addRasterLoadOptions(*r, a->config.load);
  r->callback([a] {
    app::RefineConfig c = a->config;
    c.train.kind = label::parseModelKind(a->model_kind);
    c.train.seed = c.paths.seed;
    c.train.threads = c.paths.threads;
    if (c.trials_per_round < 1) throw UsageError("--trials must be at least 1");
    if (!(c.paths.cost.lambda >= 0)) throw UsageError("--lambda must be >= 0");
    if (!(c.paths.cost.min_probability >= 0 && c.paths.cost.min_probability < 1)) throw UsageError("--min-p must be in [0, 1)");
    const auto rounds = app::runRefine(c, a->out, [](const std::string& line) { std::cerr << "refine: " << line << "\n"; });
    std::cout << "wrote " << a->out << "/refine.md (" << rounds.size() - 1 << " rounds)\n";
  });
}

}  // namespace travsim::cli
