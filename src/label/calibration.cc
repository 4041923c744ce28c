#include "label/calibration.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace travsim::label {

namespace {
double logit(double p) {
  const double q = std::clamp(p, 1e-6, 1 - 1e-6);
  return std::log(q / (1 - q));
}
}  // namespace

double Calibration::apply(double p) const {
  if (!fitted || std::isnan(p)) return p;
  return 1.0 / (1.0 + std::exp(-(a * logit(p) + b)));
}

Calibration fitPlatt(const std::vector<double>& predicted, const std::vector<int>& outcome) {
  if (predicted.size() != outcome.size()) throw std::invalid_argument("calibration: predictions and outcomes differ in number");
  if (predicted.size() < 2) throw std::invalid_argument("calibration: needs at least 2 rows");
  double pos = 0;
  for (int y : outcome) pos += y != 0;
  const double neg = static_cast<double>(outcome.size()) - pos;
  if (pos == 0 || neg == 0) throw std::invalid_argument("calibration: needs both successes and failures");
  const double t_pos = (pos + 1) / (pos + 2), t_neg = 1 / (neg + 2);
  std::vector<double> z(predicted.size());
  for (size_t i = 0; i < z.size(); ++i) z[i] = logit(predicted[i]);
  auto loss = [&](double pa, double pb) {
    double l = 0;
    for (size_t i = 0; i < z.size(); ++i) {
      const double u = pa * z[i] + pb, t = outcome[i] ? t_pos : t_neg;
      // log(1 + e^u) without overflow
      const double softplus = u > 0 ? u + std::log1p(std::exp(-u)) : std::log1p(std::exp(u));
      l += softplus - t * u;
    }
    return l;
  };
  double a = 1, b = 0, current = loss(a, b);
  for (int it = 0; it < 100; ++it) {
    // Gradient and Hessian of the log loss; a tiny ridge keeps the Hessian invertible.
    double ga = 0, gb = 0, haa = 1e-9, hab = 0, hbb = 1e-9;
    for (size_t i = 0; i < z.size(); ++i) {
      const double q = 1.0 / (1.0 + std::exp(-(a * z[i] + b)));
      const double t = outcome[i] ? t_pos : t_neg;
      const double w = q * (1 - q);
      ga += (q - t) * z[i], gb += q - t;
      haa += w * z[i] * z[i], hab += w * z[i], hbb += w;
    }
    const double det = haa * hbb - hab * hab;
    if (!(std::abs(det) > 1e-300)) break;
    const double da = (hbb * ga - hab * gb) / det, db = (haa * gb - hab * ga) / det;
    // Damped: halve the step until the loss goes down (a full Newton step can overshoot far).
    double step = 1;
    while (step > 1e-8 && !(loss(a - step * da, b - step * db) <= current)) step *= 0.5;
    if (step <= 1e-8) break;
    a -= step * da, b -= step * db;
    const double next = loss(a, b);
    const bool converged = current - next < 1e-12 * (1 + std::abs(current));
    current = next;
    if (converged) break;
  }
  Calibration c;
  c.fitted = std::isfinite(a) && std::isfinite(b);
  c.a = c.fitted ? a : 1, c.b = c.fitted ? b : 0;
  return c;
}

Reliability reliability(const std::vector<double>& predicted, const std::vector<int>& outcome, int bins) {
  if (predicted.size() != outcome.size()) throw std::invalid_argument("reliability: predictions and outcomes differ in number");
  if (bins < 1) throw std::invalid_argument("reliability: needs at least one bin");
  Reliability r;
  r.bins.resize(static_cast<size_t>(bins));
  for (int b = 0; b < bins; ++b) r.bins[b].lo = static_cast<double>(b) / bins, r.bins[b].hi = static_cast<double>(b + 1) / bins;
  for (size_t i = 0; i < predicted.size(); ++i) {
    const double p = std::clamp(predicted[i], 0.0, 1.0);
    const double y = outcome[i] != 0;
    ReliabilityBin& bin = r.bins[std::min(bins - 1, static_cast<int>(p * bins))];
    ++bin.count;
    bin.mean_predicted += p;
    bin.observed += y;
    r.brier += (p - y) * (p - y);
    r.mean_predicted += p;
    r.observed += y;
  }
  r.count = static_cast<std::int64_t>(predicted.size());
  if (r.count == 0) return r;
  for (ReliabilityBin& b : r.bins) {
    if (b.count == 0) continue;
    b.mean_predicted /= b.count;
    b.observed /= b.count;
    r.ece += static_cast<double>(b.count) / r.count * std::abs(b.observed - b.mean_predicted);
  }
  r.brier /= r.count;
  r.mean_predicted /= r.count;
  r.observed /= r.count;
  return r;
}

}  // namespace travsim::label
