#include "sim/drive.h"

#include "common/units.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <sstream>

namespace travsim::sim {
namespace {

// Builds a message only when a drive ends: no stream on the per-step path.
template <typename... Parts>
std::string text(const Parts&... parts) {
  std::ostringstream o;
  o.precision(3);
  (o << ... << parts);
  return o.str();
}

}  // namespace

const char* outcomeName(Outcome o) {
  switch (o) {
    case Outcome::Success: return "success";
    case Outcome::Stuck: return "stuck";
    case Outcome::Tipped: return "tipped";
    case Outcome::OffMap: return "off_map";
    case Outcome::SimError: return "sim_error";
  }
  return "?";
}

bool RestDetector::atRest(const World& w, const mjData* d) {
  constexpr double kWindowS = 0.15, kSampleS = 0.025;
  if (next_sample_s_ < 0) next_sample_s_ = d->time;
  if (d->time + 1e-9 < next_sample_s_) return false;
  next_sample_s_ += kSampleS;
  const BaseState b = baseState(w, d);
  window_.push_back({b.x, b.y, b.z, b.roll, b.pitch, b.yaw});
  const size_t n = static_cast<size_t>(std::lround(kWindowS / kSampleS));
  if (window_.size() > n + 1) window_.pop_front();
  if (window_.size() <= n) return false;
  const auto& a = window_.front();
  const auto& c = window_.back();
  const double move = std::hypot(c[0] - a[0], c[1] - a[1], c[2] - a[2]);
  const double turn = std::max({std::abs(c[3] - a[3]), std::abs(c[4] - a[4]),
                                std::abs(std::remainder(c[5] - a[5], 2 * kPi))});
  return move < 0.002 && turn < 0.3 * kPi / 180;
}

bool settle(const World& w, mjData* d, Controller& controller, double max_time_s, double* settle_time_s,
            const std::function<void(const mjData*)>& observer) {
  const mjModel* m = w.model();
  controller.stop();
  const double t0 = d->time;
  RestDetector rest;
  while (d->time - t0 < max_time_s) {
    controller.update(m, d);
    if (!stepChecked(w, d)) return false;
    if (observer) observer(d);
    if (rest.atRest(w, d)) break;
  }
  if (settle_time_s) *settle_time_s = d->time - t0;
  return true;
}

DriveResult driveToGoal(const World& w, mjData* d, Controller& controller, const DriveSpec& spec) {
  const mjModel* m = w.model();
  DriveResult r;
  controller.setGoal(spec.goal_x_m, spec.goal_y_m);
  const double t0 = d->time;
  BaseState s = baseState(w, d);
  double last_x = s.x, last_y = s.y, power_sum = 0;
  // Distance to the goal sampled every 0.1 s, to judge progress over the window.
  std::deque<std::pair<double, double>> history;
  const double lo_z = w.terrain.geometry.rows > 0 ? w.model()->geom_pos[3 * w.terrain_geom + 2] : 0;
  auto finish = [&](Outcome o, const std::string& detail) {
    r.outcome = o;
    r.detail = detail;
    r.time_s = d->time - t0;
    r.mean_power_w = r.steps > 0 ? power_sum / r.steps : 0;
    r.end = s;
    return r;
  };
  const double line_dx = spec.goal_x_m - spec.line_from_x_m, line_dy = spec.goal_y_m - spec.line_from_y_m;
  const double line_len = std::hypot(line_dx, line_dy);
  const bool follow = spec.follow_line && line_len > 1e-9;
  const double lookahead = std::max(spec.lookahead_m, w.robot.slowdown_radius_m);
  const double nominal = w.robot.nominal_speed_mps;
  auto speedLimit = [&](double dist_m) {
    if (spec.arrive_speed_mps <= 0 || spec.arrive_speed_mps >= nominal) return nominal;
    const double u = std::clamp((dist_m - spec.goal_tolerance_m) / std::max(spec.arrive_zone_m, 1e-6), 0.0, 1.0);
    return spec.arrive_speed_mps + (nominal - spec.arrive_speed_mps) * u;
  };
  while (true) {
    const double limit = speedLimit(std::hypot(spec.goal_x_m - s.x, spec.goal_y_m - s.y));
    if (follow) {
      const double along = ((s.x - spec.line_from_x_m) * line_dx + (s.y - spec.line_from_y_m) * line_dy) / line_len;
      const double t = along + lookahead;
      if (t >= line_len) controller.setGoal(spec.goal_x_m, spec.goal_y_m, limit);
      else controller.setGoal(spec.line_from_x_m + line_dx * t / line_len, spec.line_from_y_m + line_dy * t / line_len, limit);
    } else if (spec.arrive_speed_mps > 0) {
      controller.setGoal(spec.goal_x_m, spec.goal_y_m, limit);
    }
    controller.update(m, d);
    if (!stepChecked(w, d)) return finish(Outcome::SimError, "MuJoCo instability (bad qacc/qvel or runaway speed)");
    ++r.steps;
    if (spec.observer) spec.observer(d);
    s = baseState(w, d);
    for (int a = 0; a < m->nu; ++a) power_sum += std::abs(d->actuator_force[a] * d->actuator_velocity[a]);
    r.distance_m += std::hypot(s.x - last_x, s.y - last_y);
    last_x = s.x, last_y = s.y;
    r.max_abs_roll_rad = std::max(r.max_abs_roll_rad, std::abs(s.roll));
    r.max_abs_pitch_rad = std::max(r.max_abs_pitch_rad, std::abs(s.pitch));
    const double elapsed = d->time - t0;
    const double dist = std::hypot(spec.goal_x_m - s.x, spec.goal_y_m - s.y);

    if (std::abs(s.roll) > w.robot.tip_roll_rad || std::abs(s.pitch) > w.robot.tip_pitch_rad) {
      return finish(Outcome::Tipped, text("roll ", s.roll, " rad, pitch ", s.pitch, " rad beyond the limits ",
                                          w.robot.tip_roll_rad, " / ", w.robot.tip_pitch_rad));
    }
    // An hfield has no overhangs: a base well below the ground at its own position tunnelled through
    // it, which is a solver failure, not a place the robot drove to.
    if (const double ground = w.terrainHeight(s.x, s.y); !std::isnan(ground) && s.z < ground - 0.25) {
      return finish(Outcome::SimError, text("base sank ", ground - s.z, " m through the terrain (solver failure)"));
    }
    if (!w.insideTerrain(s.x, s.y) || s.z < lo_z - 1.0) {
      return finish(Outcome::OffMap, text("base at (", s.x, ", ", s.y, ", ", s.z, ") m left the terrain"));
    }
    if (dist < spec.goal_tolerance_m) return finish(Outcome::Success, "");
    if (elapsed >= spec.time_limit_s) {
      return finish(Outcome::Stuck, text("time limit ", spec.time_limit_s, " s reached ", dist, " m from the goal"));
    }
    if (history.empty() || elapsed - history.back().first >= 0.1) {
      history.emplace_back(elapsed, dist);
      while (history.size() > 1 && elapsed - history[1].first >= spec.progress_window_s) history.pop_front();
      if (elapsed - history.front().first >= spec.progress_window_s &&
          history.front().second - dist < spec.min_progress_m) {
        return finish(Outcome::Stuck, text("less than ", spec.min_progress_m, " m of progress in ",
                                           spec.progress_window_s, " s, ", dist, " m from the goal"));
      }
      const double window_s = elapsed - history.front().first;
      const double time_left_s = spec.time_limit_s - elapsed;
      if (spec.too_slow_factor > 0 && window_s >= spec.progress_window_s && elapsed >= 0.5 * spec.time_limit_s) {
        const double rate_mps = (history.front().second - dist) / window_s;
        if (dist - spec.goal_tolerance_m > spec.too_slow_factor * rate_mps * time_left_s) {
          return finish(Outcome::Stuck, text("too slow to arrive in time: ", rate_mps, " m/s over the last ", window_s,
                                             " s, ", dist, " m from the goal with ", time_left_s, " s left"));
        }
      }
    }
  }
}

TwistResult runTwist(const World& w, mjData* d, Controller& controller, double v, double yaw_rate,
                     double duration_s) {
  const mjModel* m = w.model();
  controller.setTwist(v, yaw_rate);
  TwistResult r;
  const double t0 = d->time;
  double x0 = 0, y0 = 0, t_start = 0, yaw_accum = 0, prev_yaw = 0;
  bool measuring = false;
  while (d->time - t0 < duration_s) {
    controller.update(m, d);
    if (!stepChecked(w, d)) {
      r.ok = false;
      return r;
    }
    const BaseState s = baseState(w, d);
    // A robot on its side or back still "turns" as it rolls about: that is no turn rate.
    if (std::abs(s.roll) > w.robot.tip_roll_rad || std::abs(s.pitch) > w.robot.tip_pitch_rad) {
      r.ok = false;
      return r;
    }
    if (!measuring && d->time - t0 >= 0.5 * duration_s) {
      measuring = true;
      prev_yaw = s.yaw, x0 = s.x, y0 = s.y, t_start = d->time;
    } else if (measuring) {
      yaw_accum += std::remainder(s.yaw - prev_yaw, 2 * 3.14159265358979323846);
      prev_yaw = s.yaw;
    }
  }
  const BaseState s = baseState(w, d);
  const double dt = d->time - t_start;
  if (dt > 0) {
    r.yaw_rate_radps = yaw_accum / dt;
    r.speed_mps = std::hypot(s.x - x0, s.y - y0) / dt;
  }
  return r;
}

}  // namespace travsim::sim
