#include "app/calibrate.h"

#include "common/files.h"
#include "label/maps.h"
#include "plan/graph.h"

#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

namespace travsim::app {

CalibrateResult calibrateClosedLoop(const label::Model& model, const terrain::Heightmap& terrain,
                                    const std::string& terrain_name, const CalibrateConfig& config,
                                    const std::function<void(const std::string&)>& log) {
  if (config.rounds < 1 || config.rounds > 20)
    throw label::ModelError("calibrate: --rounds must be in [1, 20], got " + std::to_string(config.rounds));
  label::Model raw_model = model;
  raw_model.calibration = {};
  const label::TraversabilityMaps raw = label::computeMaps(raw_model, terrain, config.tile_m);

  CalibrateResult out;
  out.model = raw_model;
  // out.driven (pooled over rounds) as the columns the fits and the reliability table take.
  struct Columns {
    std::vector<double> predicted;
    std::vector<int> turn_steps, outcome;
  };
  const auto columns = [&out] {
    Columns c;
    for (const DrivenTransition& t : out.driven) {
      c.predicted.push_back(t.raw_p);
      c.turn_steps.push_back(t.turn_steps);
      c.outcome.push_back(t.success);
    }
    return c;
  };
  for (int round = 1; round <= config.rounds; ++round) {
    // Until there is a fit (round 1, or too few failures so far) the rounds plan on the raw maps.
    const bool fitted = !out.model.calibration.empty();
    const label::TraversabilityMaps maps = fitted ? label::computeMaps(out.model, terrain, config.tile_m) : raw;
    ValidateConfig vc = config.paths;
    vc.seed = config.paths.seed + static_cast<std::uint64_t>(round - 1);
    vc.diagnose_failures = false;  // the fit reads the replays only
    // Raw P is on another scale: neither threshold means there what it means calibrated.
    if (!fitted) vc.cost.min_probability = config.first_round_min_p, vc.min_path_probability = 0;
    const ValidateResult v = runValidation(model.robot, terrain, maps, vc);
    CalibrateRound r;
    r.round = round;
    r.summary = v.summary;
    for (const PairResult& p : v.pairs) {
      if (!p.planned) continue;
      const size_t driven = p.reached ? p.edge_p.size() : static_cast<size_t>(p.failed_step + 1);
      for (size_t e = 0; e < driven && e + 1 < p.tiles.size(); ++e) {
        const auto dir = plan::stepDirection(p.tiles[e], p.tiles[e + 1]);
        if (!dir) continue;
        const auto in = e > 0 ? plan::stepDirection(p.tiles[e - 1], p.tiles[e]) : std::nullopt;
        const int steps = in ? terrain::entryTurnSteps(*in, *dir) : 0;
        // The raw p the planner weighed this transition with: its entry's, where the maps have them.
        const int entry = raw.hasEntries() ? label::entryIndex(steps) : -1;
        const auto& band = entry >= 0 ? raw.entry_p[static_cast<size_t>(entry)] : raw.p;
        const double q = band[static_cast<size_t>(*dir)](p.tiles[e].row, p.tiles[e].col);
        const int ok = p.reached || static_cast<int>(e) != p.failed_step;
        out.driven.push_back({round, q, std::abs(steps), ok != 0});
        ++r.rows;
        r.failures += !ok;
      }
    }
    out.rows += r.rows;
    out.failures += r.failures;
    if (out.failures < kMinCalibrationFailures || out.rows - out.failures < kMinCalibrationFailures) {
      std::ostringstream o;
      if (out.rows == 0)
        o << "calibrate: no path was planned on " << terrain_name << " in " << round
          << " round(s): the maps leave no route between the pairs (a robot that fails most trials there)";
      else if (out.failures == 0 || out.failures == out.rows)
        o << "calibrate: the " << out.rows << " transitions driven on " << terrain_name << " in " << round
          << " round(s) were all " << (out.failures == 0 ? "successes" : "failures")
          << "; nothing to fit on (more --pairs, or a harder terrain)";
      else
        o << "calibrate: " << out.failures << " of the " << out.rows << " transitions driven on " << terrain_name
          << " in " << round << " round(s) failed; a fit on fewer than " << kMinCalibrationFailures
          << " failures and successes each is noise (more --pairs or --rounds)";
      if (round == config.rounds) throw label::ModelError(o.str());
      if (log) log(o.str());
      out.rounds.push_back(r);
      continue;
    }
    const Columns rows = columns();
    r.fit = config.fit_turns ? label::fitPowerWithTurns(rows.predicted, rows.turn_steps, rows.outcome)
                             : label::fitPower(rows.predicted, rows.outcome);
    out.model.calibration = r.fit;
    out.rounds.push_back(r);
    if (log) {
      char line[256];
      std::snprintf(line, sizeof line,
                    "calibrate %s round %d: reached %d of %d paths (mean predicted P %.3f), %lld transitions driven, "
                    "%lld failed; fit a %.3f, k %.2f, b %.4f, turn exponent %.2f",
                    model.robot.c_str(), round, v.summary.reached, v.summary.planned, v.summary.mean_predicted_p,
                    static_cast<long long>(r.rows), static_cast<long long>(r.failures), r.fit.a, r.fit.k,
                    r.fit.b, r.fit.turn_exponent);
      log(line);
    }
  }
  const Columns rows = columns();
  std::vector<double> calibrated(rows.predicted.size());
  for (size_t i = 0; i < calibrated.size(); ++i)
    calibrated[i] = std::pow(out.model.calibration.apply(rows.predicted[i]),
                             1 + (out.model.calibration.turn_exponent - 1) * rows.turn_steps[i]);
  out.ece_raw = label::reliability(rows.predicted, rows.outcome).ece;
  out.ece = label::reliability(calibrated, rows.outcome).ece;
  out.model.calibration_source = "closed_loop";
  out.model.calibration_folds = 0;
  out.model.calibration_rows = out.rows;
  out.model.calibration_failures = out.failures;
  out.model.calibration_terrain = terrain_name;
  out.model.calibration_ece_raw = out.ece_raw;
  out.model.calibration_ece = out.ece;
  return out;
}

void writeDrivenTransitionsCsv(const std::string& path, const std::vector<DrivenTransition>& rows) {
  std::ostringstream o;
  o.precision(9);
  o << "round,raw_p,turn_steps,success\n";
  for (const DrivenTransition& t : rows) o << t.round << ',' << t.raw_p << ',' << t.turn_steps << ',' << (t.success ? 1 : 0) << '\n';
  writeFileAtomically(path, o.str());
}

}  // namespace travsim::app
