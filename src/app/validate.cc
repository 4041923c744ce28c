#include "app/validate.h"

#include "common/files.h"
#include "common/parallel.h"
#include "common/units.h"
#include "label/figures.h"

#include "plan/continuous.h"
#include "plan/graph.h"
#include "sim/sim.h"
#include "terrain/features.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace fs = std::filesystem;
using nlohmann::json;

namespace travsim::app {
namespace {

// Tiles a path can start from (some passable edge out) and end on (some passable edge in).
std::vector<plan::Tile> usableTiles(const plan::CostGrid& g) {
  std::vector<std::uint8_t> enter(static_cast<size_t>(g.rows) * g.cols, 0);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      for (int d = 0; d < 8; ++d) {
        if (!std::isfinite(g.cost[(static_cast<size_t>(r) * g.cols + c) * 8 + d])) continue;
        const auto o = terrain::directionOffset(terrain::kDirections[d]);
        const int nr = r + o[0], nc = c + o[1];
        if (nr >= 0 && nc >= 0 && nr < g.rows && nc < g.cols) enter[static_cast<size_t>(nr) * g.cols + nc] = 1;
      }
  std::vector<plan::Tile> out;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (enter[static_cast<size_t>(r) * g.cols + c] && !plan::isBlocked(g, {r, c})) out.push_back({r, c});
  return out;
}

std::string fixed(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// How often the failing transitions hold when run again: a rate far below their map p says the map
// over-rated them (a one-sample label can be a lucky one), a rate near it says the path was unlucky.
std::string repeatsSentence(const ValidateSummary& s) {
  if (s.repeat_trials == 0) return "";
  return "Run again " + std::to_string(s.repeat_trials) + " times from starts within +-" + fixed(100 * kRepeatJitterM, 0) +
         " cm and +-" + fixed(kRepeatJitterDeg, 0) + " deg, the failing transitions succeeded in " +
         std::to_string(s.repeat_trials_succeeded) + " (" +
         fixed(100.0 * s.repeat_trials_succeeded / s.repeat_trials, 0) + " %), against a mean map p of " +
         fixed(s.failed_edges_mean_p) + ".\n";
}

json reliabilityJson(const label::Reliability& r) {
  json bins = json::array();
  for (const auto& b : r.bins)
    if (b.count > 0)
      bins.push_back({{"lo", b.lo}, {"hi", b.hi}, {"count", b.count}, {"mean_predicted", b.mean_predicted}, {"observed", b.observed}});
  return {{"count", r.count}, {"mean_predicted", r.mean_predicted}, {"observed", r.observed}, {"brier", r.brier},
          {"ece", r.ece}, {"bins", bins}};
}

}  // namespace

namespace {

// Pairs are drawn up front, each from its own seed: the same pairs whatever runs them.
std::vector<PairResult> drawPairs(const std::string& robot, const label::TraversabilityMaps& maps, const ValidateConfig& cfg) {
  const plan::MapFrame frame = plan::mapFrame(maps);
  // Tiles usable at any threshold (some known, non-zero edge out and in): the pairs do not depend on
  // --min-p, so two settings or two models of one robot are compared on the same pairs, and a pair the
  // maps cannot serve shows as refused.
  plan::CostModel any = cfg.cost;
  any.min_probability = 0;
  const std::vector<plan::Tile> usable = usableTiles(plan::makeCostGrid(maps, any));
  std::vector<PairResult> pairs(static_cast<size_t>(cfg.pairs));
  for (int k = 0; k < cfg.pairs; ++k) {
    PairResult& p = pairs[k];
    p.index = k;
    // Seeded like trial k of a campaign; mt19937_64's sequence is fixed by the standard.
    std::mt19937_64 rng(sim::trialSeed(cfg.seed, static_cast<std::uint64_t>(k)));
    auto draw = [&] { return usable[rng() % usable.size()]; };
    bool ok = false;
    for (int attempt = 0; attempt < 2000 && !usable.empty() && !ok; ++attempt) {
      p.start = draw();
      p.goal = draw();
      ok = std::hypot(frame.centerX(p.goal.col) - frame.centerX(p.start.col),
                      frame.centerY(p.goal.row) - frame.centerY(p.start.row)) >= cfg.min_distance_m;
    }
    if (!ok) {
      std::ostringstream o;
      o << "validate: the " << robot << " maps have no two usable tiles " << cfg.min_distance_m << " m apart ("
        << usable.size() << " tiles can be left and entered); lower --min-distance-m";
      throw plan::PlanInputError(o.str());
    }
    p.start_m = {frame.centerX(p.start.col), frame.centerY(p.start.row)};
    p.goal_m = {frame.centerX(p.goal.col), frame.centerY(p.goal.row)};
  }
  return pairs;
}

// Runs the failing transition as the trial that labels it, entered as the path entered it.
void diagnoseFailure(const sim::World& world, const label::TraversabilityMaps& maps, const ValidateConfig& cfg,
                     PairResult& p) {
  const int k = p.failed_step;
  if (k < 0 || k + 1 >= static_cast<int>(p.tiles.size())) return;
  const plan::Tile a = p.tiles[k], b = p.tiles[k + 1];
  const auto dir = plan::stepDirection(a, b);
  if (!dir) return;
  const terrain::TileGrid grid = terrain::makeTileGrid(world.terrain.geometry, maps.tile_m);
  if (!sim::transitionPlaceable(world, grid, a.row, a.col, *dir)) return;
  sim::TrialSpec spec;
  spec.row = a.row, spec.col = a.col, spec.dir = *dir;
  if (k > 0) {  // the replay starts leg 1 at rest at the first centre, as a centre trial does
    const auto in = plan::stepDirection(p.tiles[k - 1], a);
    if (!in) return;
    spec.approach_m = 0.3;
    // The approach turn exactly as a campaign's trial draws it (a multiple of 45 deg).
    const int steps = terrain::entryTurnSteps(*in, *dir);
    spec.approach_turn_rad = steps * 0.25 * kPi;
    p.entry_turn_rad = -steps * 0.25 * kPi;  // the path's turn, the other way round
  }
  spec.goal_tolerance_m = sim::legGoalToleranceM(maps.tile_m);
  sim::DataPtr d = sim::makeData(world);
  p.trial_outcome = sim::outcomeName(sim::runTrial(world, d.get(), grid, spec).outcome);
  spec.jitter_m = kRepeatJitterM, spec.jitter_rad = kRepeatJitterDeg * kPi / 180;
  const std::uint64_t pair_seed = sim::trialSeed(cfg.seed, static_cast<std::uint64_t>(p.index));
  for (int j = 0; j < cfg.trial_repeats; ++j) {  // runTrial resets d
    spec.seed = sim::trialSeed(pair_seed, static_cast<std::uint64_t>(j) + 1);
    p.trial_repeats_succeeded += sim::runTrial(world, d.get(), grid, spec).outcome == sim::Outcome::Success;
    ++p.trial_repeats;
  }
}

// Plans the pair on the maps (a Dijkstra run: milliseconds).
void planPair(const label::TraversabilityMaps& maps, const ValidateConfig& cfg, PairResult& p) {
  try {
    plan::RouteRequest req;
    req.from = p.start_m;
    req.to = p.goal_m;
    req.cost = cfg.cost;
    req.min_path_probability = cfg.min_path_probability;
    const plan::Route route = plan::planRoute(maps, req);
    p.planned = route.found;
    p.best_p = route.best_success_probability;
    if (!route.found) {
      p.why_not = route.why_not;
      return;
    }
    p.predicted_p = route.success_probability;
    p.length_m = route.length_m;
    p.tiles = route.tiles;
    p.edge_p = route.edge_p;
    p.points = route.points;
  } catch (const plan::PlanInputError& e) {
    p.why_not = e.what();
  }
}

// Drives a planned pair's path in its own mjData (replayRoute makes one).
void replayPair(const sim::World& world, const label::TraversabilityMaps& maps, const ValidateConfig& cfg, PairResult& p) {
  try {
    plan::ReplayOptions options;
    options.tile_m = maps.tile_m;
    const plan::ReplayResult rr = plan::replayRoute(world, p.points, options);
    p.reached = rr.reached;
    p.outcome = sim::outcomeName(rr.outcome);
    p.detail = rr.detail;
    p.failed_step = rr.reached ? -1 : rr.failed_leg - 1;
    p.fail_x_m = rr.fail_x_m, p.fail_y_m = rr.fail_y_m;
    p.sim_time_s = rr.time_s;
    if (!rr.reached && cfg.diagnose_failures) diagnoseFailure(world, maps, cfg, p);
  } catch (const plan::PlanInputError& e) {
    p.why_not = e.what();
  }
}

}  // namespace

std::vector<FailingTransition> failingTransitions(const std::vector<PairResult>& pairs) {
  std::vector<FailingTransition> out;
  for (const PairResult& p : pairs) {
    if (!p.planned || p.reached || p.failed_step < 0 || p.failed_step + 1 >= static_cast<int>(p.tiles.size())) continue;
    const plan::Tile a = p.tiles[static_cast<size_t>(p.failed_step)];
    const auto d = plan::stepDirection(a, p.tiles[static_cast<size_t>(p.failed_step) + 1]);
    const std::string dir = d ? terrain::directionName(*d) : "?";
    const bool first_leg = p.failed_step == 0;
    const double edge_p = p.edge_p[static_cast<size_t>(p.failed_step)];
    // A first leg's entry turn is 0 (diagnoseFailure runs it from the centre at rest).
    auto same = [&](const FailingTransition& t) {
      return t.from.row == a.row && t.from.col == a.col && t.dir == dir && t.first_leg == first_leg &&
             std::abs(t.entry_turn_rad - p.entry_turn_rad) < 1e-6;
    };
    auto it = std::find_if(out.begin(), out.end(), same);
    if (it == out.end()) {
      FailingTransition t;
      t.from = a, t.dir = dir, t.first_leg = first_leg, t.entry_turn_rad = p.entry_turn_rad;
      t.edge_p = edge_p, t.trial_outcome = p.trial_outcome;
      out.push_back(std::move(t));
      it = std::prev(out.end());
    }
    it->pairs.push_back(p.index);
    it->edge_p = std::min(it->edge_p, edge_p);
    it->trial_repeats += p.trial_repeats;
    it->trial_repeats_succeeded += p.trial_repeats_succeeded;
  }
  for (FailingTransition& t : out) std::sort(t.pairs.begin(), t.pairs.end());
  std::stable_sort(out.begin(), out.end(), [](const FailingTransition& x, const FailingTransition& y) {
    if (x.pairs.size() != y.pairs.size()) return x.pairs.size() > y.pairs.size();
    if (x.from.row != y.from.row) return x.from.row < y.from.row;
    if (x.from.col != y.from.col) return x.from.col < y.from.col;
    return x.dir < y.dir;
  });
  return out;
}

std::vector<double> reachedCountDistribution(const std::vector<PairResult>& pairs) {
  std::vector<double> pmf{1.0};
  for (const PairResult& p : pairs) {
    if (!p.planned) continue;
    const double q = std::clamp(p.predicted_p, 0.0, 1.0);
    pmf.push_back(0.0);
    for (size_t k = pmf.size() - 1; k > 0; --k) pmf[k] = pmf[k] * (1 - q) + pmf[k - 1] * q;
    pmf[0] *= 1 - q;
  }
  return pmf;
}

namespace {

// Reach rate and reliability of paths and of the transitions each driven path crossed (a failed path's
// transitions up to the failing one: those before it succeeded, that one failed).
ValidateSummary summarise(const std::string& robot, const std::vector<PairResult>& pairs) {
  ValidateSummary s;
  s.robot = robot;
  s.pairs = static_cast<int>(pairs.size());
  std::vector<double> path_p, edge_p;
  std::vector<int> path_y, edge_y;
  double failed_p_sum = 0;
  int failed_with_repeats = 0;
  for (const PairResult& p : pairs) {
    if (!p.planned) continue;
    ++s.planned;
    s.reached += p.reached;
    path_p.push_back(p.predicted_p);
    path_y.push_back(p.reached);
    const size_t driven = p.reached ? p.edge_p.size() : static_cast<size_t>(p.failed_step + 1);
    if (!p.reached && p.trial_outcome != "-") {
      if (p.trial_outcome == "success") ++s.failures_trial_succeeded;
      else ++s.failures_trial_failed;
    }
    if (!p.reached && p.trial_repeats > 0) {
      s.repeat_trials += p.trial_repeats;
      s.repeat_trials_succeeded += p.trial_repeats_succeeded;
      failed_p_sum += p.edge_p[static_cast<size_t>(p.failed_step)];
      ++failed_with_repeats;
    }
    for (size_t e = 0; e < driven && e < p.edge_p.size(); ++e) {
      edge_p.push_back(p.edge_p[e]);
      edge_y.push_back(p.reached || static_cast<int>(e) != p.failed_step);
    }
  }
  s.failed_edges_mean_p = failed_with_repeats ? failed_p_sum / failed_with_repeats : 0;
  const std::vector<FailingTransition> failing = failingTransitions(pairs);
  s.failing_transitions = static_cast<int>(failing.size());
  s.most_failures_on_one_transition = failing.empty() ? 0 : static_cast<int>(failing.front().pairs.size());
  s.planned_share = static_cast<double>(s.planned) / s.pairs;
  s.reach_rate = s.planned ? static_cast<double>(s.reached) / s.planned : 0;
  s.paths = label::reliability(path_p, path_y, 5);
  s.transitions = label::reliability(edge_p, edge_y, 10);
  s.mean_predicted_p = s.paths.mean_predicted;
  const std::vector<double> pmf = reachedCountDistribution(pairs);
  s.chance_of_at_most_reached = std::min(1.0, std::accumulate(pmf.begin(), pmf.begin() + s.reached + 1, 0.0));
  s.chance_below_reach_bar = 0;
  for (int k = 0; belowReachBar(k, s.planned); ++k) s.chance_below_reach_bar += pmf[k];
  return s;
}

}  // namespace

ValidateResult runValidation(const std::string& robot, const terrain::Heightmap& terrain,
                             const label::TraversabilityMaps& maps, const ValidateConfig& cfg,
                             const std::function<void(int, int)>& progress, const std::atomic<bool>* cancel) {
  if (cfg.pairs < 1 || cfg.pairs > 100000) throw std::invalid_argument("--pairs must be in [1, 100000]");
  if (cfg.trial_repeats < 0 || cfg.trial_repeats > 100) throw std::invalid_argument("--trial-repeats must be in [0, 100]");
  if (!(cfg.min_distance_m >= 0)) throw std::invalid_argument("--min-distance-m must be >= 0");
  if (cfg.threads < 1 || cfg.threads > 256) throw std::invalid_argument("--threads must be in [1, 256]");
  if (!(cfg.min_path_probability >= 0 && cfg.min_path_probability <= 1))
    throw std::invalid_argument("--min-path-p must be in [0, 1]");
  const auto t0 = std::chrono::steady_clock::now();
  const sim::World world = sim::buildWorld(terrain, sim::loadRobot(robot));
  if (world.robot.name != maps.robot)
    throw std::invalid_argument("the maps were made for '" + maps.robot + "', not for '" + robot + "'");

  ValidateResult result;
  result.pairs = drawPairs(robot, maps, cfg);
  parallelFor(cfg.pairs, cfg.threads, [&](int, std::int64_t k) { planPair(maps, cfg, result.pairs[static_cast<size_t>(k)]); },
              cancel);
  // Longest paths first: the threads then finish together instead of one driving the last long path
  // alone (each replay is independent, so the order changes no number).
  std::vector<size_t> order;
  for (size_t k = 0; k < result.pairs.size(); ++k)
    if (result.pairs[k].planned) order.push_back(k);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return result.pairs[a].length_m > result.pairs[b].length_m; });
  std::atomic<int> done{cfg.pairs - static_cast<int>(order.size())};
  std::mutex mutex;
  if (progress) progress(done, cfg.pairs);
  parallelFor(static_cast<std::int64_t>(order.size()), cfg.threads, [&](int, std::int64_t k) {
    replayPair(world, maps, cfg, result.pairs[order[static_cast<size_t>(k)]]);
    const int n = ++done;
    if (progress) {
      std::lock_guard lock(mutex);
      progress(n, cfg.pairs);
    }
  }, cancel);
  if (cancel && cancel->load()) throw std::runtime_error("validate: cancelled");
  result.summary = summarise(robot, result.pairs);
  result.summary.turn_exponent = cfg.cost.turn_exponent.value_or(maps.turn_exponent);
  result.summary.entry_turns = maps.hasEntries();
  result.summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

namespace {
json summaryJson(const ValidateSummary& s, const ValidateConfig& cfg) {
  return json{{"robot", s.robot},
              {"pairs", s.pairs},
                     {"planned", s.planned},
                     {"reached", s.reached},
                     {"planned_share", s.planned_share},
                     {"reach_rate", s.reach_rate},
                     {"mean_predicted_p", s.mean_predicted_p},
                     {"calibration_gap", s.mean_predicted_p - s.reach_rate},
                     {"paths", reliabilityJson(s.paths)},
                     {"transitions", reliabilityJson(s.transitions)},
                     {"failures_as_trials",
                      {{"failed", s.failures_trial_failed},
                       {"succeeded", s.failures_trial_succeeded},
                       {"repeats", s.repeat_trials},
                       {"repeats_succeeded", s.repeat_trials_succeeded},
                       {"failed_edges_mean_p", s.failed_edges_mean_p},
                       {"distinct_transitions", s.failing_transitions},
                       {"most_failures_on_one_transition", s.most_failures_on_one_transition}}},
                     {"chance_of_at_most_reached", s.chance_of_at_most_reached},
                     {"chance_below_reach_bar", s.chance_below_reach_bar},
                     {"reach_bar", kReachBar},
                     {"config",
                      {{"pairs", cfg.pairs}, {"min_distance_m", cfg.min_distance_m}, {"seed", cfg.seed},
                       {"lambda", cfg.cost.lambda}, {"min_probability", cfg.cost.min_probability},
                       {"min_path_probability", cfg.min_path_probability}, {"trial_repeats", cfg.trial_repeats},
                       {"turn_exponent", s.turn_exponent},
                       {"entry_turns", s.entry_turns}}},
                     {"wall_s", s.wall_s},
                     {"pairs_per_s", s.wall_s > 0 ? s.pairs / s.wall_s : 0}};
}
}  // namespace

std::vector<std::string> validationNames(const std::vector<std::string>& terrain_paths) {
  std::vector<std::string> names;
  for (const std::string& path : terrain_paths) {
    std::string stem = fs::path(path).stem().string();
    if (stem.empty()) stem = "terrain";
    std::string name = stem;
    for (int k = 2; std::find(names.begin(), names.end(), name) != names.end(); ++k) name = stem + "_" + std::to_string(k);
    names.push_back(name);
  }
  return names;
}

ValidateSummary poolValidations(const std::vector<ValidateResult>& results) {
  if (results.empty()) throw std::invalid_argument("no validations to pool");
  std::vector<PairResult> pairs;
  double wall_s = 0;
  for (const ValidateResult& r : results) {
    if (r.summary.robot != results.front().summary.robot)
      throw std::invalid_argument("validations of '" + results.front().summary.robot + "' and '" + r.summary.robot +
                                  "' cannot be pooled");
    pairs.insert(pairs.end(), r.pairs.begin(), r.pairs.end());
    wall_s += r.summary.wall_s;
  }
  ValidateSummary s = summarise(results.front().summary.robot, pairs);
  // The same tile on two terrains is two transitions: counted per terrain, not from the pooled pairs.
  s.failing_transitions = s.most_failures_on_one_transition = 0;
  for (const ValidateResult& r : results) {
    s.failing_transitions += r.summary.failing_transitions;
    s.most_failures_on_one_transition = std::max(s.most_failures_on_one_transition, r.summary.most_failures_on_one_transition);
  }
  s.turn_exponent = results.front().summary.turn_exponent;
  s.entry_turns = results.front().summary.entry_turns;
  s.wall_s = wall_s;
  return s;
}

ValidationSet validateOnTerrains(const label::Model& model, const std::string& robot,
                                 const std::vector<std::string>& terrain_paths, const terrain::RasterLoadOptions& load,
                                 double tile_m, const ValidateConfig& config,
                                 const std::function<void(std::size_t, const terrain::Heightmap&, const ValidateResult&)>& each,
                                 const std::function<void(std::size_t, int, int)>& progress) {
  if (terrain_paths.empty()) throw std::invalid_argument("validate: no terrain");
  ValidationSet set;
  set.names = validationNames(terrain_paths);
  for (std::size_t k = 0; k < terrain_paths.size(); ++k) {
    const terrain::Heightmap terrain = terrain::loadRaster(terrain_paths[k], load);
    const label::TraversabilityMaps maps = label::computeMaps(model, terrain, tile_m);
    set.results.push_back(runValidation(robot.empty() ? maps.robot : robot, terrain, maps, config, [&](int done, int total) {
      if (progress) progress(k, done, total);
    }));
    if (each) each(k, terrain, set.results.back());
  }
  set.pooled = poolValidations(set.results);
  return set;
}

std::string chanceText(double chance) { return chance < 0.001 ? std::string("< 0.001") : fixed(chance, 3); }

namespace {

// Whether the terrains below the bar are what the maps' own P lead one to expect: how many fall
// below it by chance, and which fall short beyond chance (the ones to open first).
std::string chanceSentence(const ValidationSet& set) {
  int below = 0, with_paths = 0;
  double expected_below = 0;
  std::vector<std::string> unlikely;
  for (size_t k = 0; k < set.results.size(); ++k) {
    const ValidateSummary& r = set.results[k].summary;
    if (r.planned == 0) continue;
    ++with_paths;
    expected_below += r.chance_below_reach_bar;
    if (belowReachBar(r.reached, r.planned)) ++below;
    if (r.chance_of_at_most_reached < 0.01)
      unlikely.push_back(set.names[k] + " (" + std::to_string(r.reached) + " of " + std::to_string(r.planned) +
                         ", chance " + chanceText(r.chance_of_at_most_reached) + ")");
  }
  std::ostringstream md;
  md << "Chance of so few: the probability of reaching no more paths than were reached if every path were "
        "reached with its predicted P, independently (paths sharing a corridor fail together, so real "
        "results spread wider). "
     << below << " of " << with_paths << " terrains with paths are below " << fixed(100 * kReachBar, 0)
     << " %; the maps' own P put " << fixed(expected_below, 1) << " there by chance. ";
  if (unlikely.empty()) md << "None falls short beyond chance (< 0.01).\n";
  for (size_t k = 0; k < unlikely.size(); ++k)
    md << (k ? ", " : "Short beyond chance (< 0.01): ") << unlikely[k] << (k + 1 == unlikely.size() ? ".\n" : "");
  return md.str();
}

}  // namespace

void writeValidationSet(const std::string& dir, const ValidationSet& set, const ValidateConfig& cfg,
                        const std::string& title) {
  if (set.names.size() != set.results.size()) throw std::invalid_argument("writeValidationSet: a name per result");
  fs::create_directories(dir);
  const ValidateSummary& s = set.pooled;
  json j = summaryJson(s, cfg);
  j["terrains"] = json::array();
  for (size_t k = 0; k < set.results.size(); ++k) {
    json t = summaryJson(set.results[k].summary, cfg);
    t.erase("config");
    t["name"] = set.names[k];
    j["terrains"].push_back(std::move(t));
  }
  writeFileAtomically((fs::path(dir) / "validate.json").string(), j.dump(2) + "\n");

  std::ostringstream md;
  md << "# Closed-loop validation: " << title << "\n\n"
     << "**" << s.robot << " reached the goal on " << s.reached << " of " << s.planned << " planned paths ("
     << fixed(100 * s.reach_rate, 1) << " %) on " << set.results.size() << " terrains; predicted "
     << fixed(100 * s.mean_predicted_p, 1) << " % on average.** " << s.planned << " of " << s.pairs << " pairs ("
     << fixed(100 * s.planned_share, 1) << " %) got a path.\n\n"
     << cfg.pairs << " seeded pairs (seed " << cfg.seed << ") on each terrain, planned and driven as in each terrain's "
     << "own `validate.md` (NAME/); gap = mean predicted P - reach rate.\n\n"
     << "| terrain | pairs | planned | reached | reach rate | mean predicted P | gap | chance of so few | ECE (paths) | failures: trial fails / trial succeeds | failing transitions (most failures on one) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto row = [&](const std::string& name, const ValidateSummary& r) {
    md << "| " << name << " | " << r.pairs << " | " << r.planned << " | " << r.reached << " | " << fixed(r.reach_rate)
       << " | " << fixed(r.mean_predicted_p) << " | " << fixed(r.mean_predicted_p - r.reach_rate) << " | "
       << chanceText(r.chance_of_at_most_reached) << " | "
       << fixed(r.paths.ece) << " | " << r.failures_trial_failed << " / " << r.failures_trial_succeeded << " | "
       << r.failing_transitions << " (" << r.most_failures_on_one_transition << ") |\n";
  };
  for (size_t k = 0; k < set.results.size(); ++k) row("[" + set.names[k] + "](" + set.names[k] + "/validate.md)", set.results[k].summary);
  row("**all**", s);
  md << "\n" << chanceSentence(set) << repeatsSentence(s);
  md << "\n## Paths, all terrains\n\n" << reliabilityTableMarkdown(s.paths, "path P") << "\n## Transitions driven, all terrains ("
     << s.transitions.count << ")\n\n" << reliabilityTableMarkdown(s.transitions, "edge p");
  writeFileAtomically((fs::path(dir) / "validate.md").string(), md.str());
}

namespace {

// Where to look first: the transitions that failed the most paths (a corridor's one bad edge).
std::string failingTransitionsMarkdown(const std::vector<FailingTransition>& failing) {
  if (failing.empty()) return "";
  std::ostringstream md;
  int failures = 0;
  for (const FailingTransition& t : failing) failures += static_cast<int>(t.pairs.size());
  md << "\n## Failing transitions\n\n" << failures << " failed paths on " << failing.size()
     << " distinct transitions, most first.\n\n"
     << "| tile (row, col) | direction | entered | failed paths | map p | as a trial | jittered repeats succeeded |\n"
        "|---|---|---|---|---|---|---|\n";
  for (const FailingTransition& t : failing) {
    md << "| " << t.from.row << ", " << t.from.col << " | " << t.dir << " | "
       << (t.first_leg ? std::string("from the centre at rest") : fixed(radToDeg(t.entry_turn_rad), 0) + " deg") << " | "
       << t.pairs.size() << " (pair";
    if (t.pairs.size() > 1) md << "s";
    for (size_t k = 0; k < t.pairs.size(); ++k) md << (k ? ", " : " ") << t.pairs[k];
    md << ") | " << fixed(t.edge_p) << " | " << t.trial_outcome << " | "
       << (t.trial_repeats ? std::to_string(t.trial_repeats_succeeded) + " of " + std::to_string(t.trial_repeats) : "-")
       << " |\n";
  }
  return md.str();
}

}  // namespace

std::string reliabilityTableMarkdown(const label::Reliability& r, const std::string& what) {
  std::ostringstream md;
  md << "| predicted " << what << " | count | mean predicted | observed |\n|---|---|---|---|\n";
  for (const auto& b : r.bins)
    if (b.count > 0)
      md << "| " << fixed(b.lo, 2) << " - " << fixed(b.hi, 2) << " | " << b.count << " | " << fixed(b.mean_predicted)
         << " | " << fixed(b.observed) << " |\n";
  return md.str();
}

std::string validationSummaryJson(const ValidateResult& result, const ValidateConfig& cfg) {
  json j = summaryJson(result.summary, cfg);
  j["failing_transitions"] = json::array();
  for (const FailingTransition& t : failingTransitions(result.pairs))
    j["failing_transitions"].push_back({{"row", t.from.row}, {"col", t.from.col}, {"dir", t.dir},
                                        {"first_leg", t.first_leg}, {"entry_turn_deg", radToDeg(t.entry_turn_rad)},
                                        {"edge_p", t.edge_p}, {"pairs", t.pairs}, {"trial_outcome", t.trial_outcome},
                                        {"trial_repeats", t.trial_repeats},
                                        {"trial_repeats_succeeded", t.trial_repeats_succeeded}});
  return j.dump(2) + "\n";
}

void writeValidation(const std::string& dir, const terrain::Heightmap& terrain, const ValidateResult& result,
                     const ValidateConfig& cfg, const std::string& title) {
  fs::create_directories(dir);
  const fs::path root(dir);
  const ValidateSummary& s = result.summary;
  std::ostringstream csv;
  csv << "pair,start_row,start_col,goal_row,goal_col,start_x_m,start_y_m,goal_x_m,goal_y_m,planned,tiles,length_m,"
         "predicted_p,best_p,reached,outcome,failed_step,failed_from_row,failed_from_col,failed_dir,failed_edge_p,"
         "fail_x_m,fail_y_m,sim_time_s,entry_turn_deg,trial_outcome,trial_repeats,trial_repeats_succeeded,detail\n";
  for (const PairResult& p : result.pairs) {
    std::string fdir = "", frow = "", fcol = "", fp = "";
    if (p.failed_step >= 0 && p.failed_step + 1 < static_cast<int>(p.tiles.size())) {
      const plan::Tile a = p.tiles[p.failed_step];
      if (const auto d = plan::stepDirection(a, p.tiles[p.failed_step + 1])) fdir = terrain::directionName(*d);
      frow = std::to_string(a.row), fcol = std::to_string(a.col), fp = fixed(p.edge_p[p.failed_step], 6);
    }
    std::string detail = p.planned ? p.detail : p.why_not;
    for (char& ch : detail)
      if (ch == ',' || ch == '"' || ch == '\n') ch = ';';
    csv << p.index << "," << p.start.row << "," << p.start.col << "," << p.goal.row << "," << p.goal.col << ","
        << fixed(p.start_m.x, 4) << "," << fixed(p.start_m.y, 4) << "," << fixed(p.goal_m.x, 4) << "," << fixed(p.goal_m.y, 4)
        << "," << p.planned << "," << p.tiles.size() << "," << fixed(p.length_m, 4) << "," << fixed(p.predicted_p, 6) << ","
        << fixed(p.best_p, 6) << "," << p.reached << "," << p.outcome << "," << p.failed_step << "," << frow << "," << fcol
        << "," << fdir << "," << fp << "," << fixed(p.fail_x_m, 4) << "," << fixed(p.fail_y_m, 4)
        << "," << fixed(p.sim_time_s, 3) << "," << (p.trial_outcome == "-" ? "" : fixed(p.entry_turn_rad * 180 / kPi, 1))
        << "," << p.trial_outcome << "," << (p.trial_repeats ? std::to_string(p.trial_repeats) : "") << ","
        << (p.trial_repeats ? std::to_string(p.trial_repeats_succeeded) : "") << "," << detail << "\n";
  }
  writeFileAtomically((root / "pairs.csv").string(), csv.str());
  writeFileAtomically((root / "validate.json").string(), validationSummaryJson(result, cfg));

  std::ostringstream md;
  md << "# Closed-loop validation: " << title << "\n\n"
     << "**" << s.robot << " reached the goal on " << s.reached << " of " << s.planned << " planned paths ("
     << fixed(100 * s.reach_rate, 1) << " %); predicted " << fixed(100 * s.mean_predicted_p, 1) << " % on average.** "
     << s.planned << " of " << s.pairs << " pairs (" << fixed(100 * s.planned_share, 1) << " %) got a path.\n\n"
     << cfg.pairs << " seeded pairs (seed " << cfg.seed << ") of tile centres at least " << cfg.min_distance_m
     << " m apart; Dijkstra with cost = distance + " << cfg.cost.lambda << " m x -ln p, edges with p < "
     << cfg.cost.min_probability << " impassable, paths with P < " << cfg.min_path_probability
     << " refused; "
     << (s.entry_turns ? "each edge weighs the map's p for the turn the path enters it with (straight on or 45 deg "
                         "either way, the first edge straight on; sharper turns are not taken)"
                       : "an edge entered turning k x 45 deg weighs p^(1 + " + fixed(s.turn_exponent - 1, 2) + " k)")
     << (s.entry_turns && s.turn_exponent != 1 ? ", raised to 1 + " + fixed(s.turn_exponent - 1, 2) + " k" : "")
     << "; each path replayed in MuJoCo (plan::replayRoute).\n\n"
     << "| pairs | planned | reached | reach rate | mean predicted P | ECE (paths) | Brier (paths) | ECE (transitions driven) |\n"
        "|---|---|---|---|---|---|---|---|\n| "
     << s.pairs << " | " << s.planned << " | " << s.reached << " | " << fixed(s.reach_rate) << " | "
     << fixed(s.mean_predicted_p) << " | " << fixed(s.paths.ece) << " | " << fixed(s.paths.brier) << " | "
     << fixed(s.transitions.ece) << " |\n\n"
     << (s.planned ? "Were every path reached with its predicted P, independently, reaching " + std::to_string(s.reached) +
                         " or fewer would have a chance of " + chanceText(s.chance_of_at_most_reached) + ".\n\n"
                   : std::string())
     << "## Paths\n\n"
     << reliabilityTableMarkdown(s.paths, "path P") << "\n## Transitions driven (" << s.transitions.count
     << ")\n\n" << reliabilityTableMarkdown(s.transitions, "edge p") << "\n![paths](validate.png)\n\n## Failures\n\n";
  int failures = 0;
  for (const PairResult& p : result.pairs)
    if (p.planned && !p.reached) {
      ++failures;
      md << "- pair " << p.index << ": " << p.outcome << " on transition "
         << p.failed_step + 1 << " of " << p.edge_p.size() << " (edge p " << fixed(p.edge_p[p.failed_step]) << ") at ("
         << fixed(p.fail_x_m, 2) << ", " << fixed(p.fail_y_m, 2) << ") m" << (p.detail.empty() ? "" : ": " + p.detail);
      if (p.trial_outcome != "-")
        md << "; as a trial " << (p.failed_step == 0 ? std::string("from the centre at rest")
                                                        : "entered at " + fixed(p.entry_turn_rad * 180 / kPi, 0) + " deg")
           << ": " << p.trial_outcome;
      if (p.trial_repeats > 0)
        md << ", and " << p.trial_repeats_succeeded << " of " << p.trial_repeats << " jittered repeats succeeded";
      md << "\n";
    }
  if (failures == 0) md << "none\n";
  else
    md << "\nOf " << failures << " failures, " << s.failures_trial_failed
       << " also fail as the trial that labels the transition, entered as the path entered it (the map over-rated "
          "them), and "
       << s.failures_trial_succeeded << " succeed as that trial (the path failed in motion, where trials do not look).\n"
       << repeatsSentence(s) << failingTransitionsMarkdown(failingTransitions(result.pairs));
  writeFileAtomically((root / "validate.md").string(), md.str());

  std::vector<label::FigurePath> figure;
  for (const PairResult& p : result.pairs) {
    if (!p.planned) continue;
    label::FigurePath f;
    f.in_legend = false;
    f.thickness = 2;
    f.rgb = p.reached ? std::array<int, 3>{30, 160, 60} : std::array<int, 3>{220, 40, 40};
    for (const plan::Waypoint& w : p.points) f.points.push_back({w.x, w.y});
    if (!p.reached) f.failure_m = std::array<double, 2>{p.fail_x_m, p.fail_y_m};
    figure.push_back(std::move(f));
  }
  label::FigurePath ok, bad;
  ok.label = "reached (" + std::to_string(s.reached) + ")";
  ok.rgb = std::array<int, 3>{30, 160, 60};
  bad.label = "failed (" + std::to_string(s.planned - s.reached) + "), X";
  bad.rgb = std::array<int, 3>{220, 40, 40};
  figure.push_back(ok);
  figure.push_back(bad);
  label::writePathsPng((root / "validate.png").string(), terrain, figure);
}

}  // namespace travsim::app
