// travsim train | evaluate | map
#include "cli/cli_common.h"
#include "app/train_map.h"
#include "label/label.h"
#include "terrain/terrain.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

namespace travsim::cli {
namespace {

struct TrainArgs {
  std::string data, model = "mlp", sweep, out;
  label::TrainParams params;
  int repeats = 100, sweep_repeats = 10;
  double test_fraction = 0.2;
  bool json = false;
};

std::string fmt(const label::Metric& m) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f ± %.3f", m.mean, m.std);
  return buf;
}

nlohmann::json evalJson(const label::Evaluation& e) {
  auto m = [](const label::Metric& x) { return nlohmann::json{{"mean", x.mean}, {"std", x.std}}; };
  return {{"accuracy", m(e.accuracy)}, {"sensitivity", m(e.sensitivity)}, {"specificity", m(e.specificity)},
          {"roc_auc", m(e.auc)}, {"repeats", e.repeats}, {"samples", e.samples}};
}

void printEvaluation(const std::string& what, const label::Evaluation& e) {
  if (e.repeats == 1) {
    std::cout << std::fixed << std::setprecision(3) << what << ": accuracy " << e.accuracy.mean << ", sensitivity "
              << e.sensitivity.mean << ", specificity " << e.specificity.mean << ", ROC AUC " << e.auc.mean << "  ("
              << e.samples << " samples)\n";
    return;
  }
  std::cout << what << ": accuracy " << fmt(e.accuracy) << ", sensitivity " << fmt(e.sensitivity)
            << ", specificity " << fmt(e.specificity) << ", ROC AUC " << fmt(e.auc) << "  (" << e.repeats
            << (e.repeats == 1 ? " evaluation" : " random splits") << ", " << e.samples << " samples)\n";
}

void runTrain(TrainArgs& a) {
  a.params.kind = label::parseModelKind(a.model);
  const auto t0 = std::chrono::steady_clock::now();
  const label::Dataset data = label::loadDataset(a.data);
  std::cerr << "train: " << data.x.size() << " trials of " << data.robot << " (" << data.positives()
            << " successes; excluded " << data.excluded_sim_error << " sim_error, " << data.excluded_invalid
            << " with unknown features)\n";
  std::vector<std::pair<int, label::Evaluation>> curve;
  if (!a.sweep.empty()) {
    const auto eq = a.sweep.find('=');
    const std::string what = a.sweep.substr(0, eq);
    int lo = 0, hi = 0, step = 1;
    char extra = 0;
    const std::string range = eq == std::string::npos ? "" : a.sweep.substr(eq + 1);
    const int n = std::sscanf(range.c_str(), "%d:%d:%d%c", &lo, &hi, &step, &extra);
    if ((what != "hidden" && what != "depth") || (n != 2 && n != 3) || lo < 1 || hi < lo || step < 1)
      throw UsageError("--sweep expects hidden=LO:HI[:STEP] or depth=LO:HI[:STEP]; got '" + a.sweep + "'");
    if ((what == "hidden") != (a.params.kind == label::ModelKind::Mlp))
      throw UsageError("--sweep " + what + " does not apply to --model " + a.model);
    double best = -1;
    int best_v = lo;
    for (int v = lo; v <= hi; v += step) {
      label::TrainParams p = a.params;
      (what == "hidden" ? p.hidden : p.max_depth) = v;
      const label::Evaluation e = label::evaluateBySplits(data, p, a.sweep_repeats, a.test_fraction);
      curve.emplace_back(v, e);
      std::cerr << "  " << what << " " << std::setw(3) << v << ": accuracy " << fmt(e.accuracy) << "\n";
      if (e.accuracy.mean > best) best = e.accuracy.mean, best_v = v;
    }
    (what == "hidden" ? a.params.hidden : a.params.max_depth) = best_v;
    std::cerr << "  best " << what << " = " << best_v << "\n";
  }
  const label::Model model = app::trainAndSave(data, a.params, a.repeats, a.test_fraction, a.out, curve);
  const label::Evaluation& eval = model.evaluation;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (a.json) {
    std::cout << nlohmann::json{{"model", a.out}, {"robot", model.robot}, {"kind", a.model},
                                {"hidden", a.params.hidden}, {"max_depth", a.params.max_depth},
                                {"metrics", evalJson(eval)}, {"wall_s", secs}}
                     .dump(2)
              << "\n";
    return;
  }
  std::ostringstream what;
  what << "wrote " << a.out << " (" << a.model;
  if (a.params.kind == label::ModelKind::Mlp) what << ", " << a.params.hidden << " hidden";
  else what << ", depth " << a.params.max_depth;
  what << ", " << std::fixed << std::setprecision(1) << secs << " s)";
  printEvaluation(what.str(), eval);
}

struct EvaluateArgs {
  std::string model, data;
  bool json = false;
};

void runEvaluate(const EvaluateArgs& a) {
  const label::Model model = label::loadModel(a.model);
  const label::Dataset data = label::loadDataset(a.data);
  const label::Evaluation e = label::evaluateModel(model, data);
  std::vector<double> p = model.predictRaw(data.x);
  const label::Reliability raw = label::reliability(p, data.y);
  for (double& v : p) v = model.calibration.apply(v);
  const label::Reliability rel = label::reliability(p, data.y);
  if (a.json) {
    nlohmann::json bins = nlohmann::json::array();
    for (const auto& b : rel.bins)
      bins.push_back({{"lo", b.lo}, {"hi", b.hi}, {"count", b.count}, {"mean_predicted", b.mean_predicted}, {"observed", b.observed}});
    std::cout << nlohmann::json{{"model", a.model}, {"data", a.data}, {"robot", model.robot}, {"metrics", evalJson(e)},
                                {"excluded_sim_error", data.excluded_sim_error},
                                {"calibrated", !model.calibration.empty()},
                                {"reliability", {{"ece", rel.ece}, {"brier", rel.brier}, {"mean_predicted", rel.mean_predicted},
                                                 {"observed", rel.observed}, {"bins", bins}}},
                                {"raw_reliability", {{"ece", raw.ece}, {"brier", raw.brier}}}}
                     .dump(2)
              << "\n";
    return;
  }
  printEvaluation(model.robot + " " + label::modelKindName(model.kind) + " on " + a.data, e);
  std::printf("reliability (%s, %lld transitions): ECE %.3f, Brier %.3f (raw outputs: ECE %.3f, Brier %.3f)\n",
              model.calibration.empty() ? "uncalibrated model" : "calibrated", static_cast<long long>(rel.count), rel.ece,
              rel.brier, raw.ece, raw.brier);
  std::printf("  %-11s %8s %10s %9s\n", "predicted", "count", "mean p", "observed");
  for (const auto& b : rel.bins) {
    if (b.count == 0) continue;
    std::printf("  %.1f - %.1f   %8lld %10.3f %9.3f\n", b.lo, b.hi, static_cast<long long>(b.count), b.mean_predicted, b.observed);
  }
}

struct MapArgs {
  std::string model, terrain, out, png;
  double tile_m = 0.65;
  terrain::RasterLoadOptions load;
};

void runMap(const MapArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const label::Model model = label::loadModel(a.model);
  const terrain::Heightmap map = terrain::loadRaster(a.terrain, a.load);
  if (const auto warning = label::resolutionMismatch(model, map)) std::cerr << "map: warning: " << *warning << "\n";
  const label::TraversabilityMaps maps = app::mapAndSave(model, a.model, map, a.tile_m, a.out, a.png);
  double sum = 0;
  std::int64_t known = 0;
  for (const auto& band : maps.p)
    for (Eigen::Index i = 0; i < band.size(); ++i)
      if (!std::isnan(band.data()[i])) sum += band.data()[i], ++known;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << std::fixed << std::setprecision(3) << "wrote " << a.out << (a.png.empty() ? "" : " and " + a.png)
            << ": " << maps.geometry.rows << " x " << maps.geometry.cols << " tiles x 8 directions for "
            << model.robot << ", mean P(success) " << (known ? sum / known : 0) << " over " << known
            << " known transitions, " << secs << " s\n";
}

}  // namespace

void registerLearnCommands(CLI::App& app) {
  auto train = std::make_shared<TrainArgs>();
  CLI::App* t = app.add_subcommand("train", "Train a traversability model (MLP, tree, forest) on a campaign");
  t->footer("Metrics are mean ± std over --repeats seeded random splits. sim_error trials are excluded and counted.");
  t->add_option("--data", train->data, "Campaign directory or trials.csv")->required();
  t->add_option("--model", train->model, "mlp, tree or forest")->capture_default_str();
  t->add_option("--hidden", train->params.hidden, "MLP hidden neurons")->capture_default_str()->check(CLI::Range(2, 10000));
  t->add_option("--max-depth", train->params.max_depth, "Tree/forest depth")->capture_default_str()->check(CLI::Range(1, 64));
  t->add_option("--min-samples", train->params.min_samples, "Tree/forest: smallest node split")->capture_default_str()->check(CLI::Range(1, 100000));
  t->add_option("--cv-folds", train->params.cv_folds, "Tree: cross-validated pruning folds (0: none)")->capture_default_str()->check(CLI::Range(0, 50));
  t->add_option("--iterations", train->params.mlp_iterations, "MLP: RPROP iterations")->capture_default_str()->check(CLI::Range(1, 100000));
  t->add_option("--trees", train->params.forest_trees, "Forest: number of trees")->capture_default_str()->check(CLI::Range(1, 10000));
  t->add_option("--repeats", train->repeats, "Random train/test splits for the metrics")->capture_default_str()->check(CLI::Range(1, 100000));
  t->add_option("--test-fraction", train->test_fraction, "Held-out share of each split")->capture_default_str();
  t->add_flag("--balance", train->params.balance, "Oversample the minority class when training");
  t->add_option("--seed", train->params.seed, "Seed of the splits and of OpenCV's initialisation")->capture_default_str();
  t->add_option("--threads", train->params.threads, "Random splits trained at once (same numbers with any count)")
      ->capture_default_str()->check(CLI::Range(1, 256));
  t->add_option("--sweep", train->sweep, "hidden=LO:HI[:STEP] or depth=LO:HI[:STEP]: print the curve, keep the best");
  t->add_option("--sweep-repeats", train->sweep_repeats, "Splits per sweep setting")->capture_default_str()->check(CLI::Range(1, 100000));
  t->add_option("--calibration-folds", train->params.calibration_folds,
                "Folds of out-of-fold predictions for the Platt calibration stored in the model (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 50));
  t->add_flag("--json", train->json, "Print the metrics as JSON");
  t->add_option("-o,--output", train->out, "Model file (JSON)")->required();
  t->callback([train] { runTrain(*train); });

  auto ev = std::make_shared<EvaluateArgs>();
  CLI::App* e = app.add_subcommand("evaluate", "Evaluate a model on another campaign (e.g. another terrain)");
  e->add_option("--model", ev->model, "Model file")->required();
  e->add_option("--data", ev->data, "Campaign directory or trials.csv")->required();
  e->add_flag("--json", ev->json, "Print one JSON object");
  e->callback([ev] { runEvaluate(*ev); });

  auto mp = std::make_shared<MapArgs>();
  CLI::App* m = app.add_subcommand("map", "Predict P(success) for every tile x 8 directions of a terrain");
  m->footer("maps.tif: 8 Float32 bands N,NE,E,SE,S,SW,W,NW, one pixel per tile, georeferenced like the terrain's "
            "north-west corner, NaN = unknown. --png: the 8 maps as a compass around a hillshade.");
  m->add_option("--model", mp->model, "Model file")->required();
  m->add_option("--terrain", mp->terrain, "Terrain raster")->required();
  m->add_option("--tile-m", mp->tile_m, "Tile edge in m")->capture_default_str();
  m->add_option("-o,--output", mp->out, "Maps GeoTIFF")->required();
  m->add_option("--png", mp->png, "Also write the compass figure");
  addRasterLoadOptions(*m, mp->load);
  m->callback([mp] { runMap(*mp); });
}

}  // namespace travsim::cli
