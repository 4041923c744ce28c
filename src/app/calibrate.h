// Closed-loop calibration: what a map value is worth when the robot drives a path through it.
//
// A trial measures one transition; a path chains 15-40 of them in motion, and its predicted P is
// their product, so the planner needs every chosen edge's p right to the third decimal at the top of
// the scale, where a campaign has few failures to learn from. This fits a power calibration
// (label/calibration.h: p' = exp(-(a (-ln p)^k + b)), monotone, so it keeps the ranking of edges) on the transitions
// actually driven along replayed paths: the edges a path crossed before its failure succeeded, the
// failing one failed, the rest were never tried. Round 1, and any round before the rows hold
// kMinCalibrationFailures failures, plans with the raw model (edge threshold first_round_min_p, no
// path threshold); each further round plans with the calibration so far (its paths go elsewhere) and
// the rows are pooled. Only the calibration terrain's replays are used: a
// check terrain stays unseen.
#pragma once

#include "app/validate.h"
#include "label/learn.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace travsim::app {

/// Fewest failed (and successful) driven transitions a closed-loop fit is made on: the demo's bspl5
/// drove 2 and 9 transitions with 1 and 2 failures and got a = 0.001, b = 0.69, every map value 0.5.
inline constexpr std::int64_t kMinCalibrationFailures = 5;

struct CalibrateConfig {
  ValidateConfig paths;  ///< pairs planned and driven a round (the seed advances by the round)
  int rounds = 3;
  double tile_m = 0.65;
  /// Round 1's edge threshold: raw outputs are on another scale than calibrated ones (a raw forest
  /// rarely says 0.9 where the robot succeeds 99 % of the time), so paths.cost.min_probability, meant
  /// for calibrated maps, would leave round 1 almost no paths to learn from.
  double first_round_min_p = 0.5;
  /// Fit the entry-turn exponent too (label::fitPowerWithTurns); each later round plans with it. Off
  /// by default: fitted on the ~15 failures a 3 x 40-pair calibration drives, it came out 1.0 for
  /// summit_xl and 3.1-3.5 for tradr and asguard, and the held-out reach moved within the noise of
  /// the calibration itself (README: Closed-loop validation).
  bool fit_turns = false;
};

struct CalibrateRound {
  int round = 0;                ///< 1-based
  ValidateSummary summary;      ///< this round's replays, planned with the previous rounds' fit
  std::int64_t rows = 0, failures = 0;  ///< driven transitions of this round
  label::Calibration fit;       ///< fitted on the rows of rounds 1..round
};

/// One transition driven along a replayed path: what the fit was made on.
struct DrivenTransition {
  int round = 0;         ///< 1-based
  double raw_p = 0;      ///< the raw model's p for the direction and entry turn driven
  int turn_steps = 0;    ///< 45 deg steps the path turned entering it (0 on the first leg)
  bool success = false;  ///< false only for the transition a failed path stopped on
};

struct CalibrateResult {
  label::Model model;  ///< the input model with the closed-loop calibration
  std::vector<CalibrateRound> rounds;
  std::vector<DrivenTransition> driven;  ///< every row of the fit, in the order driven
  std::int64_t rows = 0, failures = 0;
  double ece_raw = 0, ece = 0;  ///< of the pooled driven transitions, raw and calibrated (10 bins)
};

/// Throws ModelError when the replays drove no failed (or no successful) transition to fit on, and
/// what runValidation throws.
CalibrateResult calibrateClosedLoop(const label::Model& model, const terrain::Heightmap& terrain,
                                    const std::string& terrain_name, const CalibrateConfig& config,
                                    const std::function<void(const std::string&)>& log = {});

/// The fit's rows as CSV (round,raw_p,turn_steps,success), so a reader can check the calibration's
/// form against the data it was fitted on.
void writeDrivenTransitionsCsv(const std::string& path, const std::vector<DrivenTransition>& rows);

}  // namespace travsim::app
