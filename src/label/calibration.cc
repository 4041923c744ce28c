#include "label/calibration.h"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <tuple>

namespace travsim::label {

namespace {
double logit(double p) {
  const double q = std::clamp(p, 1e-6, 1 - 1e-6);
  return std::log(q / (1 - q));
}
}  // namespace

double Calibration::apply(double p) const {
  if (!fitted || std::isnan(p)) return p;
  if (method == Method::Power) return std::exp(-(a * std::pow(-std::log(std::clamp(p, 1e-6, 1.0)), k) + b));
  return 1.0 / (1.0 + std::exp(-(a * logit(p) + b)));
}

const char* calibrationMethodName(Calibration::Method m) { return m == Calibration::Method::Power ? "power" : "platt"; }

Calibration fitPower(const std::vector<double>& predicted, const std::vector<int>& outcome) {
  return fitPowerWithTurns(predicted, std::vector<int>(predicted.size(), 0), outcome);
}

Calibration fitPowerWithTurns(const std::vector<double>& predicted, const std::vector<int>& turn_steps,
                              const std::vector<int>& outcome) {
  if (predicted.size() != outcome.size() || turn_steps.size() != outcome.size())
    throw std::invalid_argument("calibration: predictions and outcomes differ in number");
  if (predicted.size() < 2) throw std::invalid_argument("calibration: needs at least 2 rows");
  std::int64_t pos = 0;
  for (int y : outcome) pos += y != 0;
  if (pos == 0 || pos == static_cast<std::int64_t>(outcome.size()))
    throw std::invalid_argument("calibration: needs both successes and failures");
  std::vector<double> u(predicted.size());
  for (size_t i = 0; i < u.size(); ++i) u[i] = -std::log(std::clamp(predicted[i], 1e-6, 1.0));
  const bool turns = std::any_of(turn_steps.begin(), turn_steps.end(), [](int k) { return k > 0; });
  // Negative log-likelihood; convex in (a, b, c, k) is not guaranteed, so a bounded pattern search on
  // (ln a, b, c, k) rather than Newton: four parameters and a few thousand rows cost nothing.
  std::vector<double> lu(u.size());
  for (size_t i = 0; i < u.size(); ++i) lu[i] = std::log(std::max(u[i], 1e-300));
  auto nll = [&](double la, double b, double c, double k) {
    const double a = std::exp(la);
    double l = 0;
    for (size_t i = 0; i < u.size(); ++i) {
      const double hazard = u[i] > 0 ? a * std::exp(k * lu[i]) : 0.0;
      const double cost = std::max((hazard + b) * (1 + c * turn_steps[i]), 1e-12);  // -ln p'
      l += outcome[i] ? cost : -std::log(-std::expm1(-cost));
    }
    return l;
  };
  struct Fit {
    double nll, la, b, c, k;
  };
  // One bounded pattern search; k stays 1 unless free_k, and a free k starts from the linear fit `from`
  // with only (k, a) on the grid (the full grid again cost 15 s on 20,000 rows).
  auto search = [&](bool free_k, const Fit* from) {
    const double la_lo = std::log(1e-3), la_hi = std::log(1e3), b_lo = 0, b_hi = 5, c_lo = 0, c_hi = turns ? 20 : 0,
                 k_lo = free_k ? 0.5 : 1.0, k_hi = free_k ? 4.0 : 1.0;
    Fit f{nll(0, 0.01, 0, 1), 0, 0.01, 0, 1};
    // Coarse grid first: the likelihood can be flat in one direction far from the optimum.
    const std::vector<double> c_grid = turns ? std::vector<double>{0, 0.5, 1, 2, 4, 8} : std::vector<double>{0};
    const std::vector<double> b_grid = {0.0, 1e-4, 3e-4, 1e-3, 3e-3, 0.01, 0.03, 0.1, 0.3, 1.0};
    if (from) f = *from;
    for (double gk : free_k ? std::vector<double>{0.5, 1.0, 1.5, 2.0, 3.0, 4.0} : std::vector<double>{1.0})
      for (double gla = la_lo; gla <= la_hi + 1e-9; gla += 0.25)
        for (double gb : from ? std::vector<double>{from->b} : b_grid)
          for (double gc : from ? std::vector<double>{from->c} : c_grid) {
            const double v = nll(gla, gb, gc, gk);
            if (v < f.nll) f = {v, gla, gb, gc, gk};
          }
    double sa = 0.25, sb = std::max(1e-4, 0.5 * f.b), sc = turns ? 0.5 : 0.0, sk = free_k ? 0.25 : 0.0;
    for (int it = 0; it < 800 && (sa > 1e-7 || sb > 1e-9 || sc > 1e-7 || sk > 1e-7); ++it) {
      bool moved = false;
      for (const auto& [da, db, dc, dk] :
           {std::tuple{sa, 0.0, 0.0, 0.0}, {-sa, 0.0, 0.0, 0.0}, {0.0, sb, 0.0, 0.0}, {0.0, -sb, 0.0, 0.0},
            {0.0, 0.0, sc, 0.0}, {0.0, 0.0, -sc, 0.0}, {0.0, 0.0, 0.0, sk}, {0.0, 0.0, 0.0, -sk},
            // a and k trade off along a ridge (a u^k at the rows' typical u): move them together too
            {sa, 0.0, 0.0, sk}, {-sa, 0.0, 0.0, -sk}, {sa, 0.0, 0.0, -sk}, {-sa, 0.0, 0.0, sk}}) {
        const Fit n{0, std::clamp(f.la + da, la_lo, la_hi), std::clamp(f.b + db, b_lo, b_hi),
                    std::clamp(f.c + dc, c_lo, c_hi), std::clamp(f.k + dk, k_lo, k_hi)};
        const double v = nll(n.la, n.b, n.c, n.k);
        if (v < f.nll - 1e-12) f = {v, n.la, n.b, n.c, n.k}, moved = true;
      }
      if (!moved) sa *= 0.5, sb *= 0.5, sc *= 0.5, sk *= 0.5;
    }
    return f;
  };
  // The bend k is one more parameter, fitted on the few failures a calibration drives; it is kept only
  // where the rows demand it (BIC: 2 x the log-likelihood gained > ln N). Otherwise k = 1: a free k
  // fitted on tradr's 17 failures (gain 1.7 nats) read its top edges as safer than a held-out terrain
  // found them (README: Closed-loop validation).
  const Fit linear = search(false, nullptr), bent = search(true, &linear);
  const Fit& f = 2 * (linear.nll - bent.nll) > std::log(static_cast<double>(u.size())) ? bent : linear;
  Calibration out;
  out.method = Calibration::Method::Power;
  out.fitted = std::isfinite(f.la) && std::isfinite(f.b) && std::isfinite(f.c) && std::isfinite(f.k);
  out.a = out.fitted ? std::exp(f.la) : 1, out.b = out.fitted ? f.b : 0;
  out.turn_exponent = out.fitted ? 1 + f.c : 1;
  out.k = out.fitted ? f.k : 1;
  return out;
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
