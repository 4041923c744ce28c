// Calibrated probabilities: what a model's P(success) is worth, and a monotone map that makes it honest.
//
// A path of 20 transitions reached 90 % of the time needs each chosen transition to succeed 99.5 % of
// the time, so the planner must be able to take a map's 0.99 at its word. Raw MLP outputs are not
// (the demo's summit_xl: edges rated 0.9-0.99 over-confident, < 0.1 under-confident), so a model can
// carry a calibration fitted on predictions for rows it did not train on (train --calibration-folds;
// off by default: README, Calibration).
#pragma once

#include <cstdint>
#include <vector>

namespace travsim::label {

/// Platt scaling on the logit: p' = 1 / (1 + exp(-(a logit(p) + b))). Monotone and strictly
/// increasing for a > 0, so it keeps the model's ranking of transitions: the planner still tells a 0.95
/// edge from a 0.999 one (an isotonic fit pooled every edge above 0.9 into one value, and the
/// planner then took the shortest of them). Empty = identity.
///
/// Power (closed-loop fits): p' = exp(-(a (-ln p)^k + b)), a > 0, k > 0, b >= 0: a failure hazard
/// -ln p' that grows with the planner's edge cost u = -ln p. k = 1 is linear in u (planning on
/// calibrated maps is then planning on raw ones with lambda x a plus b per edge); the closed-loop rows
/// say k ~ 2: the demo's raw forests fail 17-33 % where they say 0.5-0.7 and almost never where they
/// say 0.97, so a line through both over-rated the one and under-rated the other (README: Closed-loop
/// validation). b is the failure rate in motion that no edge escapes.
struct Calibration {
  enum class Method { Platt, Power };
  bool fitted = false;
  Method method = Method::Platt;
  double a = 1, b = 0;
  double k = 1;  ///< power fits: the hazard's exponent in -ln p (1: linear)
  /// Power fits with entry turns: a transition entered turning by k x 45 deg has p'^(1 + (turn_exponent
  /// - 1) k), p' = apply(p) (plan::CostModel::turn_exponent). 1: the turn does not matter.
  double turn_exponent = 1;
  bool empty() const { return !fitted; }
  double apply(double p) const;
};

/// Maximum-likelihood a, b on (prediction, outcome) rows (damped Newton on the log loss with the
/// targets smoothed as Platt did: (N+ + 1) / (N+ + 2) and 1 / (N- + 2), so no fit promises 0 or 1).
/// Throws std::invalid_argument on mismatched sizes, fewer than 2 rows or a single class.
Calibration fitPlatt(const std::vector<double>& predicted, const std::vector<int>& outcome);

/// Maximum-likelihood a, b and k of the power form on (prediction, outcome) rows (a in [1e-3, 1e3],
/// b in [0, 5], k in [0.5, 4]; predictions clamped to [1e-6, 1]). Throws like fitPlatt.
Calibration fitPower(const std::vector<double>& predicted, const std::vector<int>& outcome);

/// The same with each row's entry turn in 45 deg steps (0 straight on or the first leg, 1, 2, ...):
/// -ln p' = (a (-ln p)^k + b) (1 + c steps), c = turn_exponent - 1 in [0, 20], all four by maximum likelihood.
Calibration fitPowerWithTurns(const std::vector<double>& predicted, const std::vector<int>& turn_steps,
                              const std::vector<int>& outcome);
const char* calibrationMethodName(Calibration::Method m);

/// Predicted probability against observed frequency, in equal-width bins of the prediction.
struct ReliabilityBin {
  double lo = 0, hi = 0;
  std::int64_t count = 0;
  double mean_predicted = 0, observed = 0;  ///< NaN-free: 0 when the bin is empty
};
struct Reliability {
  std::vector<ReliabilityBin> bins;
  std::int64_t count = 0;
  double brier = 0;  ///< mean squared error of the probabilities
  double ece = 0;    ///< expected calibration error: sum over bins of count/N x |observed - predicted|
  double mean_predicted = 0, observed = 0;
};
Reliability reliability(const std::vector<double>& predicted, const std::vector<int>& outcome, int bins = 10);

}  // namespace travsim::label
