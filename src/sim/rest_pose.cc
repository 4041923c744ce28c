#include "sim/rest_pose.h"

#include "common/units.h"

#include "sim/controller.h"
#include "sim/drive.h"
#include "terrain/generators.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

namespace travsim::sim {
namespace {


using Eigen::Matrix3d;
using Eigen::Vector3d;

// Points on the surface of one geom, in its own frame, with their outward normals.
void sampleGeom(const mjModel* m, int g, double spacing, std::vector<std::pair<Vector3d, Vector3d>>& out) {
  const mjtNum* s = m->geom_size + 3 * g;
  auto sphere = [&](Vector3d scale) {
    const double r = scale.maxCoeff();
    const int n = std::max(12, static_cast<int>(4 * kPi * r * r / (spacing * spacing)));
    for (int i = 0; i < n; ++i) {  // Fibonacci sphere
      const double z = 1 - 2 * (i + 0.5) / n, rad = std::sqrt(1 - z * z), phi = i * kPi * (3 - std::sqrt(5.0));
      const Vector3d u(rad * std::cos(phi), rad * std::sin(phi), z);
      out.emplace_back(u.cwiseProduct(scale), u.cwiseQuotient(scale).normalized());
    }
  };
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE: sphere(Vector3d::Constant(s[0])); break;
    case mjGEOM_ELLIPSOID: sphere(Vector3d(s[0], s[1], s[2])); break;
    case mjGEOM_CAPSULE:
    case mjGEOM_CYLINDER: {
      const double r = s[0], hl = s[1];
      const int around = std::max(12, static_cast<int>(2 * kPi * r / spacing));
      const int along = std::max(2, static_cast<int>(2 * hl / spacing) + 1);
      for (int a = 0; a < around; ++a) {
        const double phi = 2 * kPi * a / around;
        const Vector3d n(std::cos(phi), std::sin(phi), 0);
        for (int k = 0; k < along; ++k) out.emplace_back(Vector3d(r * n.x(), r * n.y(), -hl + 2 * hl * k / (along - 1)), n);
      }
      for (double cap : {-1.0, 1.0}) {
        if (m->geom_type[g] == mjGEOM_CAPSULE) {
          const int n = std::max(8, static_cast<int>(2 * kPi * r * r / (spacing * spacing)));
          for (int i = 0; i < n; ++i) {
            const double z = (i + 0.5) / n, rad = std::sqrt(1 - z * z), phi = i * kPi * (3 - std::sqrt(5.0));
            const Vector3d u(rad * std::cos(phi), rad * std::sin(phi), cap * z);
            out.emplace_back(Vector3d(0, 0, cap * hl) + r * u, u);
          }
        } else {
          for (double rr = 0; rr <= r + 1e-9; rr += spacing) {
            const int ring = std::max(1, static_cast<int>(2 * kPi * rr / spacing));
            for (int a = 0; a < ring; ++a)
              out.emplace_back(Vector3d(rr * std::cos(2 * kPi * a / ring), rr * std::sin(2 * kPi * a / ring), cap * hl),
                               Vector3d(0, 0, cap));
          }
        }
      }
      break;
    }
    case mjGEOM_BOX:
      for (int axis = 0; axis < 3; ++axis)
        for (double side : {-1.0, 1.0}) {
          const int u = (axis + 1) % 3, v = (axis + 2) % 3;
          const int nu = std::max(2, static_cast<int>(2 * s[u] / spacing) + 1), nv = std::max(2, static_cast<int>(2 * s[v] / spacing) + 1);
          for (int i = 0; i < nu; ++i)
            for (int j = 0; j < nv; ++j) {
              Vector3d p, n = Vector3d::Zero();
              p[axis] = side * s[axis], n[axis] = side;
              p[u] = -s[u] + 2 * s[u] * i / (nu - 1), p[v] = -s[v] + 2 * s[v] * j / (nv - 1);
              out.emplace_back(p, n);
            }
        }
      break;
    case mjGEOM_MESH: {
      const int id = m->geom_dataid[g];
      const float* vert = m->mesh_vert + 3 * m->mesh_vertadr[id];
      const int* face = m->mesh_face + 3 * m->mesh_faceadr[id];
      for (int f = 0; f < m->mesh_facenum[id]; ++f) {
        const Vector3d a(vert[3 * face[3 * f]], vert[3 * face[3 * f] + 1], vert[3 * face[3 * f] + 2]);
        const Vector3d b(vert[3 * face[3 * f + 1]], vert[3 * face[3 * f + 1] + 1], vert[3 * face[3 * f + 1] + 2]);
        const Vector3d c(vert[3 * face[3 * f + 2]], vert[3 * face[3 * f + 2] + 1], vert[3 * face[3 * f + 2] + 2]);
        const Vector3d n = (b - a).cross(c - a).normalized();
        const int k = std::max(1, static_cast<int>(std::max((b - a).norm(), (c - a).norm()) / spacing));
        for (int i = 0; i <= k; ++i)
          for (int j = 0; i + j <= k; ++j) out.emplace_back(a + (b - a) * i / k + (c - a) * j / k, n);
      }
      break;
    }
    default: break;
  }
}

// The lowest base height at which no support point is below the ground, for one orientation; and the
// resulting centre-of-mass height. Points over unknown ground or off the terrain carry nothing.
struct Lowered {
  double z = -std::numeric_limits<double>::infinity();
  double com_z = std::numeric_limits<double>::infinity();
};
Lowered lower(const World& w, const std::vector<Vector3d>& points, const Vector3d& com, double x, double y, const Matrix3d& R) {
  Lowered out;
  for (const Vector3d& b : points) {
    const Vector3d p = R * b;
    const double h = w.terrainHeight(x + p.x(), y + p.y());
    if (!std::isnan(h)) out.z = std::max(out.z, h - p.z());
  }
  if (std::isfinite(out.z)) out.com_z = out.z + (R * com).z();
  return out;
}

// Largest distance between two of the points, from their extents along 16 directions: within 2 % of
// the exact diameter, in linear time (a flat track can touch in hundreds of points).
double spreadOf(const std::vector<std::array<double, 2>>& pts) {
  double best = 0;
  for (int k = 0; k < 16; ++k) {
    const double c = std::cos(kPi * k / 16), s = std::sin(kPi * k / 16);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& p : pts) {
      const double v = c * p[0] + s * p[1];
      lo = std::min(lo, v), hi = std::max(hi, v);
    }
    if (!pts.empty()) best = std::max(best, hi - lo);
  }
  return best;
}

}  // namespace

PoseResult settlePhysics(const World& w, mjData* d, Controller& controller, double x, double y, double yaw,
                         double max_time_s) {
  const mjModel* m = w.model();
  placeRobotOnGround(w, d, x, y, yaw, 0.01);
  controller.stop();
  PoseResult r;
  RestDetector rest;
  bool still = false;
  while (d->time < max_time_s) {
    controller.update(m, d);
    if (!stepChecked(w, d)) return r;  // unstable: not stable, no pose
    if (rest.atRest(w, d)) {
      still = true;
      break;
    }
  }
  const BaseState s = baseState(w, d);
  r.roll_rad = s.roll, r.pitch_rad = s.pitch;
  r.height_m = s.z - w.terrainHeight(x, y);
  r.settle_s = d->time;
  r.slide_m = std::hypot(s.x - x, s.y - y);
  // Support: the step with the most robot-terrain contacts among the next 10 (a braked track hums,
  // so a single step can catch it between contacts).
  std::vector<std::array<double, 2>> pts;
  for (int k = 0; k < 10; ++k) {
    std::vector<std::array<double, 2>> now;
    for (int c = 0; c < d->ncon; ++c)
      if (d->contact[c].geom1 == w.terrain_geom || d->contact[c].geom2 == w.terrain_geom)
        now.push_back({d->contact[c].pos[0], d->contact[c].pos[1]});
    if (now.size() > pts.size()) pts = now;
    controller.update(m, d);
    if (!stepChecked(w, d)) break;
  }
  r.contacts = static_cast<int>(pts.size());
  r.spread_m = spreadOf(pts);
  r.stable = still && std::abs(s.roll) < w.robot.tip_roll_rad && std::abs(s.pitch) < w.robot.tip_pitch_rad && r.slide_m < 0.05;
  return r;
}

SupportGeometry supportGeometry(const World& world, double spacing_m) {
  // The standing configuration comes from a settle on flat ground with the robot's own controller.
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = p.size_y_m = std::max(4.0, 2 * std::max(world.robot.footprint_m[0], world.robot.footprint_m[1]) + 2);
  const World flat = buildWorld(terrain::generateTerrain(p), world.robot);
  DataPtr d = makeData(flat);
  auto controller = makeController(flat);
  settlePhysics(flat, d.get(), *controller, 0.5 * p.size_x_m, 0.5 * p.size_y_m, 0.0, 2.0);
  const mjModel* m = flat.model();
  const int base = flat.base_body;
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> Rb(d->xmat + 9 * base);
  const Vector3d xb(d->xpos[3 * base], d->xpos[3 * base + 1], d->xpos[3 * base + 2]);
  SupportGeometry sg;
  sg.com = Rb.transpose() * (Vector3d(d->subtree_com[3 * base], d->subtree_com[3 * base + 1], d->subtree_com[3 * base + 2]) - xb);
  const Vector3d down_body = Rb.transpose() * Vector3d(0, 0, -1);
  std::vector<std::pair<Vector3d, Vector3d>> local;
  std::vector<Vector3d> local_points;
  for (int g = 0; g < m->ngeom; ++g) {
    if (g == flat.terrain_geom || (m->geom_contype[g] == 0 && m->geom_conaffinity[g] == 0)) continue;
    local.clear();
    sampleGeom(m, g, spacing_m, local);
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> Rg(d->geom_xmat + 9 * g);
    const Vector3d xg(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
    for (const auto& [pt, n] : local) {
      const Vector3d pb = Rb.transpose() * (xg + Rg * pt - xb);
      const Vector3d nb = Rb.transpose() * (Rg * n);
      // Only surfaces that face down and lie below the centre of mass can carry the robot upright.
      if (nb.dot(down_body) > -0.2 && pb.z() < sg.com.z()) local_points.push_back(pb);
    }
  }
  // What touches the ground is the lowest point of each column of the body: one point per
  // spacing x spacing column (a tilt of up to ~45 deg changes which column, not which point).
  auto columns = [&](double cell, std::vector<Vector3d>& out) {
    std::map<std::pair<long, long>, Vector3d> lowest;
    for (const Vector3d& pt : local_points) {
      const std::pair<long, long> key{std::lround(pt.x() / cell), std::lround(pt.y() / cell)};
      const auto it = lowest.find(key);
      if (it == lowest.end() || pt.z() < it->second.z()) lowest[key] = pt;
    }
    for (const auto& [_, pt] : lowest) out.push_back(pt);
  };
  columns(spacing_m, sg.points);
  columns(3 * spacing_m, sg.coarse);
  return sg;
}

PoseResult settleQuasiStatic(const World& w, const SupportGeometry& sg, double x, double y, double yaw) {
  PoseResult r;
  // Start from the ground plane under the footprint.
  double roll = 0, pitch = 0;
  if (const auto plane = groundPlaneUnder(w, x, y, yaw)) roll = plane->roll_rad, pitch = plane->pitch_rad;
  // Pattern search, 2 deg steps halved down to 0.03 deg; the coarse support points guide the steps
  // above 0.15 deg (60 % of the time of a finer search with the fine points throughout; poses within
  // 0.08 deg RMS of it on rough ground).
  const std::vector<Vector3d>* points = sg.coarse.empty() ? &sg.points : &sg.coarse;
  auto f = [&](double rl, double pt) { return lower(w, *points, sg.com, x, y, orientationZYX(yaw, pt, rl).toRotationMatrix()).com_z; };
  double best = f(roll, pitch);
  if (!std::isfinite(best)) return r;
  for (double step = 2 * kPi / 180; step > 0.03 * kPi / 180; step *= 0.5) {
    if (points != &sg.points && step < 0.15 * kPi / 180) {
      points = &sg.points;
      best = f(roll, pitch);
    }
    for (int moves = 0; moves < 40; ++moves) {
      double best_r = roll, best_p = pitch, best_v = best;
      for (const auto& [dr, dp] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        const double v = f(roll + dr * step, pitch + dp * step);
        if (v < best_v - 1e-9) best_v = v, best_r = roll + dr * step, best_p = pitch + dp * step;
      }
      if (best_v >= best) break;
      roll = best_r, pitch = best_p, best = best_v;
    }
  }
  const Matrix3d R = orientationZYX(yaw, pitch, roll).toRotationMatrix();
  const Lowered low = lower(w, sg.points, sg.com, x, y, R);
  r.roll_rad = roll, r.pitch_rad = pitch;
  r.height_m = low.z - w.terrainHeight(x, y);
  std::vector<std::array<double, 2>> pts;
  for (const Vector3d& b : sg.points) {
    const Vector3d p = R * b;
    const double h = w.terrainHeight(x + p.x(), y + p.y());
    if (!std::isnan(h) && low.z + p.z() - h < 0.005) pts.push_back({p.x(), p.y()});
  }
  r.contacts = static_cast<int>(pts.size());
  r.spread_m = spreadOf(pts);
  r.stable = std::abs(roll) < w.robot.tip_roll_rad && std::abs(pitch) < w.robot.tip_pitch_rad;
  return r;
}

}  // namespace travsim::sim
